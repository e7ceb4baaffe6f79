"""The command line keeps freed memory in its process (tinvalidate._memory): a freed 256 MiB
array stays resident for the next one instead of going back to the kernel (and, on a VM with
free page reporting, to the host: benchmarks/bench_memory.py)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or os.confstr("CS_GNU_LIBC_VERSION") is None,
    reason="glibc's mallopt")

PROBE = """
import os, sys
import numpy as np
{setup}
page = os.sysconf("SC_PAGE_SIZE")
def resident():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * page
a = np.ones(2**25, np.int64)  # 256 MiB
before = resident()
del a
print("released", before - resident())
"""


def released(setup: str, **env: str) -> int:
    """Bytes the probe's process gave back to the kernel when it freed 256 MiB."""
    out = subprocess.run([sys.executable, "-c", PROBE.format(setup=setup)], check=True,
                         capture_output=True, text=True,
                         env={**os.environ, **env}).stdout
    return int(out.rsplit("released ", 1)[1])


def test_glibc_default_returns_a_freed_large_array():
    assert released("") > 200 * 2**20


def test_keep_freed_memory_keeps_it():
    setup = "from tinvalidate._memory import keep_freed_memory\nassert keep_freed_memory()"
    assert released(setup) < 16 * 2**20


def test_the_command_line_keeps_it():
    setup = ("from tinvalidate.cli import main\n"
             "assert main(['checks']) == 0\n")
    assert released(setup) < 16 * 2**20


def test_tinvalidate_malloc_system_leaves_the_allocator_alone():
    setup = ("from tinvalidate._memory import keep_freed_memory\n"
             "assert not keep_freed_memory()\n")
    assert released(setup, TINVALIDATE_MALLOC="system") > 200 * 2**20


HUGEPAGE_PROBE = """
{setup}
import numpy as np
a = np.ones(2**23, np.int64)  # 64 MiB: numpy advises huge pages from 4 MiB
addr = a.ctypes.data + a.nbytes // 2  # the advice starts at the next page boundary
flags = ""
with open("/proc/self/smaps") as f:
    inside = False
    for line in f:
        head = line.split()[0]
        if "-" in head and not head.endswith(":"):
            lo, hi = (int(x, 16) for x in head.split("-"))
            inside = lo <= addr < hi
        elif inside and head == "VmFlags:":
            flags = line
print("hugepage-advised", "hg" in flags.split())
"""


def hugepage_advised(setup: str, **env: str) -> bool:
    """Whether the kernel marks a 64 MiB numpy array's mapping as advised for transparent
    huge pages (``hg`` in its ``/proc/self/smaps`` VmFlags)."""
    clean = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
    out = subprocess.run([sys.executable, "-c", HUGEPAGE_PROBE.format(setup=setup)],
                         check=True, capture_output=True, text=True,
                         env={**clean, **env}).stdout
    return out.rsplit("hugepage-advised ", 1)[1].strip() == "True"


def test_keep_freed_memory_stops_numpys_hugepage_advice():
    """numpy advises huge pages on large arrays; where THP is ``madvise`` with defrag on
    ``madvise`` each fault then compacts memory (a fresh process's first GiB: 8-13 s
    against 0.4 s here, benchmarks/bench_memory.py). The command line's allocator setting
    turns the advice off; an explicit NUMPY_MADVISE_HUGEPAGE is the user's and stays."""
    if not hugepage_advised(""):
        pytest.skip("numpy does not advise huge pages here (no THP in this kernel)")
    keep = ("import numpy\nfrom tinvalidate._memory import keep_freed_memory\n"
            "assert keep_freed_memory()")  # numpy imported first: its switch
    assert not hugepage_advised(keep)
    assert not hugepage_advised("from tinvalidate.cli import main\nassert main(['checks']) == 0")
    assert hugepage_advised(keep, NUMPY_MADVISE_HUGEPAGE="1")
    # before numpy is imported (the command line imports none for --help): the variable
    early = ("import sys\nfrom tinvalidate._memory import keep_freed_memory\n"
             "assert keep_freed_memory() and 'numpy' not in sys.modules")
    assert not hugepage_advised(early)
