"""What the library adapters share: a context for any mesh, the faces that repeat a vertex,
half-edge stepping, a library call in a child process."""

from __future__ import annotations

import contextlib
import sys
import time
import types
from collections.abc import Callable, Iterator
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


def spatial_order(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same mesh relabelled so that neighbouring vertices have nearby numbers: vertices
    sorted by a cell of about four along row strips that alternate in direction, faces by
    their lowest new vertex, corners kept in order (orientation unchanged).

    Why: pymeshlab and manifold3d build their adjacency by gathers over the vertex numbers; on
    a mesh numbered in random spatial order (a generator's or an editor's output) every one
    misses the cache, and measured on a 1M-face unstructured mesh the libraries' calls took
    3.9 s (pymeshlab) and 4.7 s (manifold3d) CPU as numbered against 1.5 s and 0.75 s after
    this relabelling (0.35 s). Every count they report is invariant under a relabelling, and
    the permutations are plain numpy sorts, so the libraries still answer on the mesh itself,
    not on anything our topology code derived. Non-finite coordinates: returned as they are.
    """
    v = np.asarray(vertices)
    f = np.asarray(faces)
    n = len(v)
    if n < 2 or len(f) == 0 or v.ndim != 2 or v.shape[1] < 2:
        return v, f
    xy = v[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        return v, f
    k = max(1, int(np.sqrt(n / 4)))
    scale = k / np.where(hi > lo, hi - lo, 1.0)
    ix = np.minimum(((xy[:, 0] - lo[0]) * scale[0]).astype(np.int64), k - 1)
    iy = np.minimum(((xy[:, 1] - lo[1]) * scale[1]).astype(np.int64), k - 1)
    key = iy * k + np.where(iy & 1, k - 1 - ix, ix)
    del ix, iy
    perm = np.argsort(key, kind="stable")
    del key
    it = np.int32 if n < 2**31 else np.int64  # halves the temporaries a fresh child touches
    inv = np.empty(n, it)
    inv[perm] = np.arange(n, dtype=it)
    nf = inv[f]
    del inv
    nf = nf[np.argsort(nf.min(axis=1), kind="stable")]
    return v[perm], nf.astype(f.dtype, copy=False)


def _usage() -> tuple[int, float, float, int]:
    """(minor page faults, user s, system s, peak RSS bytes) of this process so far (zeros
    where ``resource`` is missing)."""
    try:
        import resource
    except ImportError:
        return 0, 0.0, 0.0, 0
    ru = resource.getrusage(resource.RUSAGE_SELF)
    peak = ru.ru_maxrss * (1 if sys.platform == "darwin" else 1024)  # bytes on macOS, else KiB
    return int(ru.ru_minflt), ru.ru_utime, ru.ru_stime, int(peak)


@contextlib.contextmanager
def _main_hidden() -> Iterator[None]:
    """A bare ``__main__`` while a spawned or forkserver child is started.

    Such a child first imports the parent's main script or module (as ``__mp_main__``), so
    a script that calls ``validate`` without an ``if __name__ == "__main__":`` guard ran
    again, whole, in every cross-check child: a strict run on a 1M-face fort.14 took 55-58 s
    from such a script against 16-21 s guarded. The children run tinvalidate's own
    functions on pickled arrays and need nothing from the parent's main."""
    main = sys.modules.get("__main__")
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        yield
    finally:
        if main is None:
            del sys.modules["__main__"]
        else:
            sys.modules["__main__"] = main


def _child_main(fn: Callable[..., Any], args: tuple, conn: Any) -> None:
    from .._memory import keep_freed_memory

    keep_freed_memory()  # the child ends with the call: its freed memory is reused, not returned
    wall, cpu, before = time.perf_counter(), time.process_time(), _usage()
    try:
        out = fn(*args)
        after = _usage()
        conn.send(("ok", out, time.process_time() - cpu, time.perf_counter() - wall,
                   {"page_faults": after[0] - before[0], "user_seconds": after[1] - before[1],
                    "system_seconds": after[2] - before[2], "peak_rss_bytes": after[3]}))
    except BaseException as exc:  # reported to the parent, whatever it is
        conn.send(("error", f"{type(exc).__name__}: {exc}", 0.0, 0.0, {}))
    finally:
        conn.close()


#: From this size on a library call runs in a fresh process (forked from a small
#: ``multiprocessing`` forkserver, its arguments pickled, the mesh as :class:`SharedArrays`),
#: not in a fork of this one: while a fork lives, every page this process writes again is
#: copied first (copy-on-write), and on
#: this project's VM a fresh page costs up to ~7 s per GiB (``tinvalidate._memory``). Measured
#: on a 1M-face unstructured strict run (load 5): page faults 322k -> 285k, CPU 11.5-13.1 s
#: -> 10.4-10.6 s with the children counted. Below it a fork's start (milliseconds, against a
#: forkserver's ~0.5 s interpreter) matters more than what it copies.
FRESH_CHILD_MIN_FACES = 500_000


def fresh_children(n_faces: int) -> bool:
    """Whether a library call on ``n_faces`` faces runs in a fresh process
    (``TINVALIDATE_CHILDREN=fork`` keeps forks, for measuring)."""
    import multiprocessing as mp
    import os

    if os.environ.get("TINVALIDATE_CHILDREN", "").strip().lower() == "fork":
        return False
    return n_faces >= FRESH_CHILD_MIN_FACES and "forkserver" in mp.get_all_start_methods()


class SharedArrays:
    """Arrays copied once into shared memory (one ``multiprocessing.RawArray``), for fresh
    children: pickled as a file descriptor, not as bytes, so every child maps the same
    pages instead of unpickling its own copy. Only while a child is being started (as a
    ``Process`` argument); index by name for the arrays.

    Why: pickled, a 10M-face mesh is ~360 MB (float64 vertices, int64 faces) that this
    process writes and each child reads into fresh memory (X601's the mesh, X602's the
    proxy, its copy), and fresh memory costs up to ~11 s per GiB on this project's VM
    (``tinvalidate._memory``); shared, it is 240 MB written once (int32 faces).
    """

    def __init__(self, **arrays: np.ndarray):
        import multiprocessing as mp

        self._where: dict[str, tuple[str, tuple[int, ...], int]] = {}
        end = 0
        for name, a in arrays.items():
            self._where[name] = (a.dtype.str, a.shape, end)
            end += -(-a.nbytes // 64) * 64
        self._raw = mp.get_context().RawArray("B", max(end, 1))
        for name, a in arrays.items():
            self[name][...] = a

    def __getitem__(self, name: str) -> np.ndarray:
        dtype, shape, at = self._where[name]
        n = int(np.prod(shape, dtype=np.int64))
        return np.frombuffer(self._raw, dtype, count=n, offset=at).reshape(shape)


def shared_mesh(vertices: np.ndarray, faces: np.ndarray) -> SharedArrays:
    """A mesh's ``vertices`` (float64) and ``faces`` (int32 where the vertex count allows:
    what pymeshlab takes, half the bytes) as :class:`SharedArrays`."""
    it = np.int32 if len(vertices) < 2**31 else np.int64
    return SharedArrays(vertices=np.asarray(vertices, np.float64),
                        faces=np.asarray(faces).reshape(-1, 3).astype(it, copy=False))


class ChildTimeoutError(RuntimeError):
    """A child gave no answer within its time limit and was killed."""


def child_time_limit(n_faces: int) -> float:
    """Seconds a library call on ``n_faces`` faces may take before it is taken for a hang:
    ten minutes, plus a minute per million faces (pymeshlab's call measured 44.9 s at 10M
    faces on a loaded 2-core machine, so the limit is far from any real run). A gate that
    hangs gets removed; one that says "pymeshlab did not answer" does not."""
    return 600.0 + 60.0 * n_faces / 1e6


class ChildCall:
    """``fn(*args)`` running in a child process; :meth:`result` waits for it.

    Forked where the platform allows (the arrays are shared, not copied; ``fn`` may then be
    a closure), else spawned (``fn`` and ``args`` are pickled); ``fresh``: forked from the
    forkserver (``fn`` a module-level function, ``args`` pickled; see
    :data:`FRESH_CHILD_MIN_FACES`). Started first and collected later, the call runs on
    another core while this process works on.
    """

    def __init__(self, fn: Callable[..., Any], args: tuple = (), what: str = "child",
                 fresh: bool = False, time_limit: float | None = None):
        import multiprocessing as mp

        self.what = what
        self.time_limit = time_limit  # seconds from the start; None: wait as long as it takes
        self.started = time.perf_counter()
        methods = mp.get_all_start_methods()
        if fresh and "forkserver" in methods:
            method = "forkserver"
        else:
            method = "fork" if "fork" in methods else "spawn"
        mpc = mp.get_context(method)
        if method == "forkserver":  # imported once in the server, shared by its children
            mpc.set_forkserver_preload(["tinvalidate.checks.crosscheck"])
        self._recv, send = mpc.Pipe(duplex=False)
        self._proc = mpc.Process(target=_child_main, args=(fn, args, send), daemon=True)
        if method == "fork":
            self._proc.start()
        else:
            with _main_hidden():
                self._proc.start()
        self._args = args  # alive until the answer (shared memory the child maps, see above)
        send.close()
        self.seconds: float | None = None  # wall time seen from here, start to result
        self.child_cpu_seconds = 0.0  # CPU and wall time of the call inside the child
        self.child_seconds = 0.0
        self.child_page_faults = 0  # minor page faults of the call inside the child
        self.child_user_seconds = 0.0  # its CPU split: user vs system (page faults are system)
        self.child_system_seconds = 0.0
        self.child_peak_rss_bytes = 0  # the child's peak RSS (its own, whoever its parent is)

    def result(self) -> Any:
        """The call's return value; RuntimeError (with the child's exit code) when it raised
        or the child died, :class:`ChildTimeoutError` when it ran past its time limit (killed)."""
        try:
            if self.time_limit is not None:
                left = self.time_limit - (time.perf_counter() - self.started)
                if not self._recv.poll(max(0.0, left)):
                    self._proc.kill()
                    raise ChildTimeoutError(f"{self.what} gave no answer within "
                                       f"{self.time_limit:.0f} s (its process was killed)")
            kind, payload, self.child_cpu_seconds, self.child_seconds, usage = (
                self._recv.recv())
            self.child_page_faults = int(usage.get("page_faults", 0))
            self.child_user_seconds = float(usage.get("user_seconds", 0.0))
            self.child_system_seconds = float(usage.get("system_seconds", 0.0))
            self.child_peak_rss_bytes = int(usage.get("peak_rss_bytes", 0))
        except EOFError:
            kind, payload = "error", f"the {self.what} process died"
        finally:
            self._args = ()
            self._recv.close()
            self._proc.join()
            self.seconds = time.perf_counter() - self.started
        if kind != "ok":
            raise RuntimeError(f"{payload} (exit code {self._proc.exitcode})")
        return payload


class ChildAfter:
    """A :class:`ChildCall` made by ``make()`` once ``before``'s process has ended, from a
    waiting thread; :meth:`result` waits for it. Two library children beside this process
    on two cores slow all three: in the 10M-face strict run, started together, pymeshlab's
    call took 32.7 s wall for 19.9 s CPU, manifold3d's 30.9 s and F501 35.6 s (20.5 s with
    one child at a time), the run 50.1 s against 45.6 s with manifold3d in X601's turn."""

    def __init__(self, before: ChildCall, make: Callable[[], ChildCall]):
        import threading

        self.what = f"{before.what}, then a call after it"
        self._made: list[ChildCall] = []
        self._failed: BaseException | None = None

        def start() -> None:
            from contextlib import suppress
            from multiprocessing.connection import wait

            with suppress(OSError, ValueError):  # its process is gone already
                wait([before._proc.sentinel])
            try:
                self._made.append(make())
            except BaseException as exc:  # reported by result()
                self._failed = exc

        self._thread = threading.Thread(target=start, daemon=True)
        self._thread.start()

    def result(self) -> Any:
        """The later call's value (as :meth:`ChildCall.result`); RuntimeError when it could
        not be started."""
        self._thread.join()
        if self._failed is not None:
            raise RuntimeError(f"the call could not start: {self._failed!r}")
        return self._made[0].result()

    @property
    def call(self) -> ChildCall | None:
        """The later call, once started."""
        return self._made[0] if self._made else None


def child_timings(pending: ChildCall | ChildAfter | None, library: str) -> dict[str, float]:
    """A library child's times for a check's ``timings``: its call's wall and CPU seconds
    inside the child and, of the CPU, the system part (mostly first touches of fresh
    memory, which cost what the machine's state makes them; ``tinvalidate._memory``)."""
    call = pending.call if isinstance(pending, ChildAfter) else pending
    if call is None:
        return {}
    return {f"{library}_{k}": float(getattr(call, k, 0.0))  # (a stand-in call has none)
            for k in ("child_seconds", "child_cpu_seconds", "child_system_seconds")}


def can_fork() -> bool:
    """Whether child processes are forked here (they then see this process's memory)."""
    import multiprocessing as mp

    return "fork" in mp.get_all_start_methods()
