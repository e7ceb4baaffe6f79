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
    return _applied
