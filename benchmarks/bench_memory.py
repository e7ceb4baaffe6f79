"""What touching memory again costs on this machine (why ``tinvalidate._memory`` exists).

Allocates and fills a ``--gib`` GiB numpy array, frees it, waits ``s`` seconds and fills a
new one of the same size, for each wait in ``--waits``; each in a fresh process, ``--pause``
seconds apart (pages another process freed a moment ago are cheap to touch): glibc's
default allocator (large arrays are mmap'd and unmapped when freed), ``keep_freed_memory()``
with numpy's huge-page advice left on (``NUMPY_MADVISE_HUGEPAGE=1``), and
``keep_freed_memory()`` as the command line runs it (freed memory stays in the process,
numpy's ``madvise(MADV_HUGEPAGE)`` off). On a virtual machine that returns free pages to its
host (free page reporting), the default's cost per GiB grows with the wait, the kept one
does not; where transparent huge pages are ``madvise`` with ``defrag`` on ``madvise``, the
first touch with numpy's advice costs tens of times more. Run: ``python
benchmarks/bench_memory.py [--gib 1] [--waits 0,1,4] [--pause 8]``.

``--pool N [--hold H]``: how much fresh memory is cheap at all. A fresh process (memory kept
as the command line keeps it) touches N GiB, one new GiB at a time, and prints what each
cost, while another process holds H GiB it touched first (a gate's main process beside its
library children). On this project's VM only the memory the host still backs is cheap, a
few GiB; past it each first touch is a host fault, which is what a strict run at 10M faces
(main process, pymeshlab's and manifold3d's children: about 14 GiB touched in all) pays.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time


def child(gib: float, waits: list[float], keep: bool) -> None:
    import numpy as np

    if keep:
        from tinvalidate._memory import keep_freed_memory

        keep_freed_memory()
    n = int(gib * 2**30) // 8

    def fill() -> float:
        t = time.perf_counter()
        a = np.ones(n, np.int64)
        dt = time.perf_counter() - t
        del a
        return dt / gib

    out = {"first": fill()}
    for w in waits:
        fill()
        time.sleep(w)
        out[str(w)] = fill()
    print(json.dumps(out))


def pool_child(gib: int) -> None:
    """Touch ``gib`` fresh GiB, one at a time, keeping each; print each GiB's seconds."""
    import resource

    import numpy as np

    from tinvalidate._memory import keep_freed_memory

    keep_freed_memory()
    kept, out = [], []
    for _ in range(gib):
        a = np.empty(2**30 // 8, np.int64)
        s0, t = resource.getrusage(resource.RUSAGE_SELF).ru_stime, time.perf_counter()
        a[::512] = 1  # one write per 4 KiB page: the first touch, nothing else
        out.append({"wall": time.perf_counter() - t,
                    "system": resource.getrusage(resource.RUSAGE_SELF).ru_stime - s0})
        kept.append(a)
    print(json.dumps(out))


def hold_child(gib: float) -> None:
    """Touch ``gib`` GiB, say so, and hold it until stdin closes."""
    import numpy as np

    from tinvalidate._memory import keep_freed_memory

    keep_freed_memory()
    a = np.ones(int(gib * 2**30) // 8, np.int64)
    print("held", flush=True)
    sys.stdin.read()
    del a


def pool(gib: int, hold: float, pause: float) -> None:
    time.sleep(pause)
    holder = None
    if hold > 0:
        holder = subprocess.Popen([sys.executable, __file__, "--hold-child", str(hold)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
    try:
        p = subprocess.run([sys.executable, __file__, "--pool-child", str(gib)],
                           capture_output=True, text=True, check=True)
    finally:
        if holder is not None:
            holder.communicate("")
    steps = json.loads(p.stdout)
    print(f"another process holding {hold:g} GiB; each fresh GiB touched in turn, "
          "s wall (system):")
    print("  " + ", ".join(f"{i + 1}: {r['wall']:.2f} ({r['system']:.2f})"
                           for i, r in enumerate(steps)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--gib", type=float, default=1.0)
    ap.add_argument("--waits", default="0,1,4")
    ap.add_argument("--pause", type=float, default=8.0)
    ap.add_argument("--child", choices=["system", "hugepages", "keep"],
                    help=argparse.SUPPRESS)
    ap.add_argument("--pool", type=int, default=0,
                    help="GiB of fresh memory to touch, one at a time (see above)")
    ap.add_argument("--hold", type=float, default=0.0,
                    help="GiB another process holds meanwhile (with --pool)")
    ap.add_argument("--pool-child", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--hold-child", type=float, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.pool_child:
        pool_child(a.pool_child)
        return 0
    if a.hold_child:
        hold_child(a.hold_child)
        return 0
    if a.pool:
        pool(a.pool, a.hold, a.pause)
        return 0
    waits = [float(w) for w in a.waits.split(",")]
    if a.child:
        child(a.gib, waits, a.child != "system")
        return 0
    with open("/sys/kernel/mm/transparent_hugepage/enabled") if sys.platform.startswith(
            "linux") else open(__file__) as fh:
        print("transparent huge pages:", fh.readline().strip()[:60])
    for mode in ("system", "hugepages", "keep"):
        time.sleep(a.pause)
        env = dict(os.environ)
        env.pop("NUMPY_MADVISE_HUGEPAGE", None)
        if mode == "hugepages":
            env["NUMPY_MADVISE_HUGEPAGE"] = "1"
        p = subprocess.run([sys.executable, __file__, "--child", mode, "--gib", str(a.gib),
                            "--waits", a.waits], capture_output=True, text=True, check=True,
                           env=env)
        r = json.loads(p.stdout)
        waits_text = ", ".join(f"after {w:g} s {r[str(w)]:.2f}" for w in waits)
        print(f"{mode:>9}: s per GiB filled: first {r['first']:.2f}; freed then filled "
              f"again {waits_text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
