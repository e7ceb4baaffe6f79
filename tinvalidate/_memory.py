"""Keep the memory a run frees inside the process, for the rest of the run (glibc only).

Why: glibc hands numpy's large arrays (above 32 MiB at most) to ``mmap`` and unmaps them
when they are freed, and shrinks its heap when its top is free. A run of the checks frees
and allocates gigabytes of temporaries, so each new array is memory the kernel must hand
out again. On virtual machines that return free guest pages to the host (virtio-balloon
free page reporting, as on this project's Firecracker VM: ``page_reporting_order=11``),
that costs the host's page faults: measured here 0.2 s per GB for pages freed a moment ago,
1.6 s after 1 s, 7–9 s after 4–8 s (``benchmarks/bench_memory.py``). Runs longer than about
a second then pay it on every array, which made the default rules cost 4.7× more per face
at 40M faces than at 1M (``benchmarks/bench_scaling.py``, issue 16).

``keep_freed_memory`` sets glibc's ``M_MMAP_MAX`` to 0 (every allocation from the heap) and
``M_TRIM_THRESHOLD`` to its maximum (the heap never shrinks), the same as the environment
``MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=...``: freed arrays are reused by the next
ones. The cost is that the process keeps its peak until it exits, which is why the command
line, whose process ends with the run, calls it and the Python API does not unless asked.
``TINVALIDATE_MALLOC=system`` leaves the allocator as it is.

It also turns off numpy's ``madvise(MADV_HUGEPAGE)`` on its large arrays (numpy does it by
default on Linux unless ``NUMPY_MADVISE_HUGEPAGE`` says otherwise; a value set there is
left alone). Where transparent huge pages are ``madvise`` with ``defrag`` at ``madvise``
(this VM's setting, a common one), each fault on such an array compacts memory for a
2 MiB page: a fresh process's first touch of 1 GiB measured 12.0-12.8 s with it and
0.40-0.41 s without (``benchmarks/bench_memory.py --hugepages``), and the default rules on
the 10M-face fort.14 took 18.2-23.4 s against 10.1-10.6 s (read 7.2-12.0 s against 3.2-3.3
s, G401 4.9-5.4 s against 0.8-0.9 s), while the in-process S+M+T timings after a warm-up
were the same (0.95 / 0.98 s grid, 2.31 / 2.23 s unstructured).
"""

from __future__ import annotations

import os
import sys

M_TRIM_THRESHOLD = -1  # glibc malloc.h
M_MMAP_MAX = -4
_applied: bool | None = None


def keep_freed_memory() -> bool:
    """Make glibc keep freed memory for reuse; True when it did (or had already)."""
    global _applied
    if _applied is not None:
        return _applied
    _applied = False
    if os.environ.get("TINVALIDATE_MALLOC", "").strip().lower() == "system":
        return False
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
        libc.gnu_get_libc_version  # noqa: B018 (glibc only: musl's mallopt is a stub)
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    # -1 as the threshold is SIZE_MAX inside glibc: the heap is never trimmed
    _applied = bool(mallopt(M_MMAP_MAX, 0)) and bool(mallopt(M_TRIM_THRESHOLD, -1))
    no_numpy_hugepages()
    return _applied


def no_numpy_hugepages() -> bool:
    """Stop numpy from asking for transparent huge pages on its arrays (see the module
    docstring) unless ``NUMPY_MADVISE_HUGEPAGE`` is set; True when it was turned off.
    Before numpy is imported this sets ``NUMPY_MADVISE_HUGEPAGE=0``, which numpy reads on
    import (``tinvalidate --help`` imports no numpy; child processes inherit it)."""
    if "NUMPY_MADVISE_HUGEPAGE" in os.environ or not sys.platform.startswith("linux"):
        return False
    if "numpy" not in sys.modules:
        os.environ["NUMPY_MADVISE_HUGEPAGE"] = "0"
        return True
    try:
        from numpy._core.multiarray import _set_madvise_hugepage
    except ImportError:  # numpy < 2
        try:
            from numpy.core.multiarray import _set_madvise_hugepage
        except ImportError:
            return False
    _set_madvise_hugepage(False)
    return True


def heap_free() -> int:
    """Bytes free inside this process's malloc heap (glibc's ``mallinfo2().fordblks``; 0
    where there is no glibc 2.33 or later): memory a later allocation here reuses without
    asking the machine. With :func:`keep_freed_memory` every array a run has freed stays
    there (resident, counted in the process's RSS, not in MemAvailable), so a guard that
    asks whether a computation fits in this process counts it beside MemAvailable (in the
    whole strict run on a 40M-face grid TIN, 0.95 GiB of the process's 6.75 GiB at the
    points ensemble's guard, all of it reused by the ensemble)."""
    if not sys.platform.startswith("linux"):
        return 0
    import ctypes

    class MallInfo2(ctypes.Structure):
        _fields_ = tuple((name, ctypes.c_size_t) for name in (
            "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks",
            "uordblks", "fordblks", "keepcost"))

    try:
        fn = ctypes.CDLL(None).mallinfo2
    except (OSError, AttributeError):
        return 0
    fn.restype = MallInfo2
    fn.argtypes = []
    info = fn()
    return int(info.fordblks - info.fsmblks)  # fast bins hold small chunks only
