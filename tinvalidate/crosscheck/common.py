"""What the library adapters share: a context for any mesh, the faces that repeat a vertex,
half-edge stepping, a library call in a child process."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..context import MeshContext
from ..mesh import TriMesh


def as_context(mesh: TriMesh | MeshContext) -> MeshContext:
    """Any TriMesh works; a MeshContext is reused so derived data is shared with the checks."""
    return mesh if isinstance(mesh, MeshContext) else MeshContext(mesh)


def degenerate_face_mask(faces: np.ndarray) -> np.ndarray:
    """Faces that repeat a vertex index (S102)."""
    f = np.asarray(faces)
    return (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])


def _next_in_face(h: np.ndarray) -> np.ndarray:
    """The half-edge after ``h`` in its face (it starts where ``h`` ends)."""
    r = h % 3
    return h - r + (r + 1) % 3


def _child_main(fn: Callable[..., Any], args: tuple, conn: Any) -> None:
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        out = fn(*args)
        conn.send(("ok", out, time.process_time() - cpu, time.perf_counter() - wall))
    except BaseException as exc:  # reported to the parent, whatever it is
        conn.send(("error", f"{type(exc).__name__}: {exc}", 0.0, 0.0))
    finally:
        conn.close()


class ChildCall:
    """``fn(*args)`` running in a child process; :meth:`result` waits for it.

    Forked where the platform allows (the arrays are shared, not copied; ``fn`` may then be
    a closure), else spawned (``fn`` and ``args`` are pickled). Started first and collected
    later, the call runs on another core while this process works on.
    """

    def __init__(self, fn: Callable[..., Any], args: tuple = (), what: str = "child"):
        import multiprocessing as mp

        self.what = what
        self.started = time.perf_counter()
        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        mpc = mp.get_context(method)
        self._recv, send = mpc.Pipe(duplex=False)
        self._proc = mpc.Process(target=_child_main, args=(fn, args, send), daemon=True)
        self._proc.start()
        send.close()
        self.seconds: float | None = None  # wall time seen from here, start to result
        self.child_cpu_seconds = 0.0  # CPU and wall time of the call inside the child
        self.child_seconds = 0.0

    def result(self) -> Any:
        """The call's return value; RuntimeError (with the child's exit code) when it raised
        or the child died."""
        try:
            kind, payload, self.child_cpu_seconds, self.child_seconds = self._recv.recv()
        except EOFError:
            kind, payload = "error", f"the {self.what} process died"
        finally:
            self._recv.close()
            self._proc.join()
            self.seconds = time.perf_counter() - self.started
        if kind != "ok":
            raise RuntimeError(f"{payload} (exit code {self._proc.exitcode})")
        return payload


def can_fork() -> bool:
    """Whether child processes are forked here (they then see this process's memory)."""
    import multiprocessing as mp

    return "fork" in mp.get_all_start_methods()
