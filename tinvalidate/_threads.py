"""Running one compiled kernel on several ranges at once, one thread per range.

The kernels are numba functions compiled with ``nogil=True``: called from Python threads
they run truly in parallel. The edge table, the vertex links, the face renumbering, the
per-row passes of S101/S102/S105 and the reader's line index and fort.14 body split their
work into ranges of vertices, faces, rows, bytes or blocks whose writes never meet, and
merge the ranges in order, so every result is the same for any number of threads (tests
compare 1, 2, 3 and 7 on broken meshes, and read every test file in 3-line blocks on 3
threads). ``TINVALIDATE_THREADS`` sets the number (``1``: the calling thread alone); by
default it is the CPUs this process may run on, at most MAX_THREADS, and one below
PARALLEL_MIN_FACES, where starting threads costs more than it saves.
"""

from __future__ import annotations

import itertools
import os
import threading
from typing import Any

# Below this many faces the kernels take milliseconds: one thread.
PARALLEL_MIN_FACES = 500_000
# More ranges read the faces more often (each range's pass reads them all): a few suffice.
MAX_THREADS = 4


def count(n_faces: int) -> int:
    """Threads for a kernel over ``n_faces`` faces (``TINVALIDATE_THREADS`` overrides)."""
    env = os.environ.get("TINVALIDATE_THREADS", "")
    if env.isdigit() and int(env) > 0:
        return int(env)
    if n_faces < PARALLEL_MIN_FACES:
        return 1
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        cpus = os.cpu_count() or 1
    return max(1, min(MAX_THREADS, cpus))


def ranges(n: int, k: int) -> list[tuple[int, int]]:
    """``k`` consecutive ranges covering ``0..n`` (fewer when ``n`` is small)."""
    k = max(1, min(k, n))
    bounds = [n * i // k for i in range(k + 1)]
    return list(itertools.pairwise(bounds))


def run(kernel: Any, args: list[tuple]) -> list[Any]:
    """``kernel(*a)`` for every ``a`` in ``args``, the last in this thread, the others in
    threads of their own; results in the order of ``args``, the first error raised."""
    if len(args) <= 1:
        return [kernel(*a) for a in args]
    if hasattr(kernel, "compile"):  # a LazyKernel: make its dispatcher once, here
        kernel.compile()
    out: list[Any] = [None] * len(args)
    errors: list[BaseException] = []

    def one(i: int) -> None:
        try:
            out[i] = kernel(*args[i])
        except BaseException as exc:  # re-raised in the caller's thread
            errors.append(exc)

    threads = [threading.Thread(target=one, args=(i,), daemon=True)
               for i in range(len(args) - 1)]
    for th in threads:
        th.start()
    one(len(args) - 1)
    for th in threads:
        th.join()
    if errors:
        raise errors[0]
    return out
