"""The ECC's radix sort (``tinvalidate._ranks._radix_order``) by digit size, per key, from
0.5M to 20M elevations (issue 16: the ECC's cost per face grew from 1M to 40M faces).

Elevations: the grid TINs of meshgen.py (what ``bench_scaling.py``'s ECC row sorts) and a
random walk with both signs. For each size and digit size it prints the best of
``--repeat`` sorts in ns per key, after a warm-up that compiles the kernel. Run:
``python benchmarks/bench_radix.py [--bits 7,8,9,10,11] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bits", default="7,8,9,10,11")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    from meshgen import grid

    from tinvalidate import _ranks
    from tinvalidate._fast import frozen

    bits = [int(b) for b in a.bits.split(",")]
    rng = np.random.default_rng(0)
    print(f"default digit: {_ranks.DIGIT_BITS} bits; ns per key, best of {a.repeat}")
    for rows, cols in ((500, 1000), (2000, 2500), (4000, 5000)):
        z_grid = grid(rows, cols)[0][:, 2].copy()
        n = len(z_grid)
        walk = np.cumsum(rng.normal(size=n)) * 0.37 - 50.0
        for name, z in (("grid", z_grid), ("walk", walk)):
            key = _ranks._keys(frozen((z + 0.0).view(np.uint64), np.uint64))
            _ranks._radix_order(key[:1000], np.empty(1000, np.int32), bits[0])  # compile
            best = {}
            for _ in range(a.repeat):
                for b in bits:
                    idx = np.empty(n, np.int32)
                    t = time.perf_counter()
                    _ranks._radix_order(key, idx, b)
                    best[b] = min(best.get(b, np.inf), time.perf_counter() - t)
            print(f"{name} {n:>11,}: " + ", ".join(f"{b} bits {best[b] / n * 1e9:6.1f}"
                                                   for b in bits), flush=True)


if __name__ == "__main__":
    main()
