"""What touching memory again costs on this machine (why ``tinvalidate._memory`` exists).

Allocates and fills a ``--gib`` GiB numpy array, frees it, waits ``s`` seconds and fills a
new one of the same size, for each wait in ``--waits``; each in a fresh process, first with
glibc's default allocator (large arrays are mmap'd and unmapped when freed) and then with
``keep_freed_memory()`` (freed memory stays in the process). On a virtual machine that
returns free pages to its host (free page reporting), the default's cost per GiB grows with
the wait, the kept one does not. Run: ``python benchmarks/bench_memory.py [--gib 1]
[--waits 0,1,4]``.
"""

from __future__ import annotations

import argparse
import json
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--gib", type=float, default=1.0)
    ap.add_argument("--waits", default="0,1,4")
    ap.add_argument("--child", choices=["system", "keep"], help=argparse.SUPPRESS)
    a = ap.parse_args()
    waits = [float(w) for w in a.waits.split(",")]
    if a.child:
        child(a.gib, waits, a.child == "keep")
        return 0
    for mode in ("system", "keep"):
        p = subprocess.run([sys.executable, __file__, "--child", mode, "--gib", str(a.gib),
                            "--waits", a.waits], capture_output=True, text=True, check=True)
        r = json.loads(p.stdout)
        waits_text = ", ".join(f"after {w:g} s {r[str(w)]:.2f}" for w in waits)
        print(f"{mode:>6}: s per GiB filled: first {r['first']:.2f}; freed then filled "
              f"again {waits_text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
