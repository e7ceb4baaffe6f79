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
