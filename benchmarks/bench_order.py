"""Does vertex order matter? The S+M+T+G layers on the coastal-like unstructured mesh of
meshgen.py in random vertex order beside the same mesh renumbered along a Z-order (Morton)
curve, in one process, the two alternating (issue 16/22: "unstructured as fast as grids").

Prints the cheap locality measure (median |f[:,0] - f[:,1]| / V: 0.29 for random order),
the cost of a numpy renumbering, and median CPU seconds of ``validate`` for each order,
with the numpy kernels and with the numba ones; with numba, the random order also without
the internal renumbering (``TINVALIDATE_RENUMBER=0``; tinvalidate._renumber), which is what
the numba kernels cost before it. Run:
``python benchmarks/bench_order.py [--vertices 500000] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from meshgen import unstructured


def morton(xy: np.ndarray, bits: int = 16) -> np.ndarray:
    """Z-order keys of plan points on a 2^bits grid over their bounding box."""
    span = float(np.ptp(xy, axis=0).max()) or 1.0
    q = ((xy - xy.min(axis=0)) / span * (2**bits - 1)).astype(np.uint64)

    def spread(x: np.ndarray) -> np.ndarray:
        x = x & 0xFFFF
        x = (x | (x << 8)) & 0x00FF00FF
        x = (x | (x << 4)) & 0x0F0F0F0F
        x = (x | (x << 2)) & 0x33333333
        return (x | (x << 1)) & 0x55555555

    return spread(q[:, 0]) | (spread(q[:, 1]) << np.uint64(1))


def locality(f: np.ndarray, n: int) -> float:
    return float(np.median(np.abs(f[:, 0].astype(np.int64) - f[:, 1]))) / n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vertices", type=int, default=500_000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)
    from tinvalidate import TriMesh

    v, f = unstructured(a.vertices)
    c = time.process_time()
    perm = np.argsort(morton(v[:, :2]), kind="stable")
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    f2 = inv[f]
    f2 = f2[np.argsort(f2.min(axis=1), kind="stable")]
    cost = time.process_time() - c
    print(f"{len(v):,} vertices, {len(f):,} faces; load average {os.getloadavg()[0]:.1f}")
    print(f"locality random {locality(f, len(v)):.3g}, Z-order {locality(f2, len(v)):.3g}; "
          f"numpy Z-order renumbering {cost:.2f} s CPU")
    meshes = {"random": TriMesh(v, f), "z-order": TriMesh(v[perm], f2)}
    for env, kernels in (("0", "numpy"), ("1", "numba")):
        os.environ["TINVALIDATE_NUMBA"] = env
        runs = [(k, m, None) for k, m in meshes.items()]
        if env == "1":
            runs.insert(1, ("random, not renumbered", meshes["random"], "0"))
        res: dict[str, list[float]] = {k: [] for k, _, _ in runs}
        for _, m, ren in runs:  # warm-up (numba compiles or loads its cache here)
            _validate(m, ren)
        for _ in range(a.repeat):
            for k, m, ren in runs:
                c = time.process_time()
                _validate(m, ren)
                res[k].append(time.process_time() - c)
        print(f"{kernels}: " + ", ".join(f"{k} {statistics.median(t):.2f} s CPU"
                                         for k, t in res.items()) + f" (median of {a.repeat})")


def _validate(mesh, renumber: str | None) -> None:
    from tinvalidate import validate

    os.environ.pop("TINVALIDATE_RENUMBER", None)
    if renumber is not None:
        os.environ["TINVALIDATE_RENUMBER"] = renumber
    validate(mesh, rules={"select": ["S", "M", "T", "G"]})


if __name__ == "__main__":
    main()
