"""Benchmark: the whole R8xx layer beside the whole G4xx layer on the same grid TIN.

Usage: ``MALLOC_MMAP_MAX_=0 python benchmarks/bench_readiness.py [--rows 2000 --cols 2500]``
(defaults: 2000 x 2500 vertices, 9,990,002 faces; ``--rows 1000 --cols 500`` is ~1 M). The
mesh is a main-diagonal grid TIN in projected metres with a random-walk depth of 5..~300 m
(``--geographic`` maps the grid to lon/lat). Both layers run their checks' ``run`` on a fresh
context that already holds the edge incidence, boundary loops, t(v) and twin pairs, which the
S/M/T layers build in every normal run; R801 runs with a time step (``readiness.dt``), R806
with both the file-precision and the float32 trial. Timings: medians of ``--repeat`` runs
after one warm-up, wall clock and process CPU time. The issue's target: R8xx at most the
cost of G4xx.

Measured on the shared 2-core machine, numba 0.68 installed, commit 459047d ("before", a
``git archive`` export on ``PYTHONPATH``) alternating with this code ("after"), load
average 2.1-4.1. Command: ``MALLOC_MMAP_MAX_=0 python benchmarks/bench_readiness.py
[--rows 1000 --cols 500] --repeat 3``, ``TINVALIDATE_NUMBA=0/1`` to force a path. R8xx now
has numba loops of its own (shortest edge per node, face field, R803/R804 ratios, R806's
candidate filter, map cells), chosen by ``_fast.use_fast`` exactly as G4xx's kernels, so
both layers use numpy at 1 M faces and numba at 10 M. CPU s (wall s):

====================  ========================  ========================
mesh, kernels         before: G4xx / R8xx       after: G4xx / R8xx
====================  ========================  ========================
1 M, numpy (default)  0.220 / 0.334, 1.52x      0.250 / 0.326, 1.31x
                      (0.224 / 0.414)           (0.258 / 0.329)
10 M, numba (default) 1.40 / 3.60, 2.57x        1.12 / 2.37, 2.12x
                      (1.53 / 3.94)             (1.22 / 2.67)
10 M, numpy           2.36 / 3.69, 1.56x        1.99 / 3.19, 1.60x
1 M, numba (forced)   -                         0.154 / 0.186, 1.21x
====================  ========================  ========================

(1 M = 997,002 faces, 10 M = 9,991,002.) Earlier runs of this branch at load 6-9 gave
R8xx/G4xx 1.4-2.0x CPU at 10 M with numba and 1.5-1.7x at 1 M with numpy; figures move
by 30% between runs on this machine. In these runs R8xx's own time fell by a third at
10 M with numba (3.60 -> 2.37 s CPU); at 1 M with numpy it barely moved.

The target (R8xx no dearer than G4xx) is still not met: R8xx costs 1.2-2.1x G4xx. What is
left is mostly work G4xx has no counterpart for: R806's hash sort of the rounded nodes and
its inferred file precision, R801 ordering and reporting the failing nodes with their
values (C > 0.5 at dt = 1 s on 30 m cells: 116,374 of 500,000 nodes at 1 M faces, more
at 10 M where the random-walk depth grows deeper), and four summaries (percentiles,
histograms) of float64 arrays. G4xx's cached face measures are float32 shape measures,
area and orientation, none of which R8xx uses (it needs depth gradients and longest
edges), so nothing is reused.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

import numpy as np

from tinvalidate import TriMesh
from tinvalidate.rules import load_rules

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _setup import grid_mesh, run_layer, warm_context
from meshgen import unstructured


def grid(rows: int, cols: int, geographic: bool) -> TriMesh:
    """The grid TIN with a random-walk depth of 5..~300 m (elevation ``-depth``)."""
    rng = np.random.default_rng(0)
    depth = 5.0 + np.abs(rng.normal(size=(rows, cols)).cumsum(axis=1))
    return grid_mesh(rows, cols, geographic, -depth)


def coastal(n_vertices: int) -> TriMesh:
    """meshgen's coastal-like unstructured TIN (random vertex and face order, metres)."""
    v, f = unstructured(n_vertices)
    return TriMesh(v, f, coordinates="projected")


def compare(name: str, mesh: TriMesh, rules, repeat: int) -> float:
    """Print G and R CPU/wall medians and the paired R/G CPU ratio; return that ratio."""
    print(f"mesh {name}: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces")
    warm, t_warm = warm_context(mesh)
    print(f"  shared edge incidence + boundary (not counted): {t_warm:.3f} s")
    for prefix in ("G", "R"):
        run_layer(prefix, mesh, rules, warm)  # warm-up (and numba's cache load)
    runs: dict[str, list] = {"G": [], "R": []}
    for _ in range(repeat):  # G and R in turn, so each ratio pairs neighbouring runs
        for prefix in ("G", "R"):
            runs[prefix].append(run_layer(prefix, mesh, rules, warm))
    for prefix, rs in runs.items():
        print(f"  all {prefix}: CPU median {statistics.median(r[1] for r in rs):.3f} s "
              f"{[round(r[1], 3) for r in rs]}, wall median "
              f"{statistics.median(r[0] for r in rs):.3f} s")
        print("    per check (last run, wall/CPU s): " + ", ".join(
            f"{k} {w:.3f}/{c:.3f}" for k, (w, c, _) in rs[-1][2].items()))
    ratios = [r[1] / g[1] for g, r in zip(runs["G"], runs["R"], strict=True)]
    ratio = statistics.median(ratios)
    print(f"  R8xx / G4xx CPU, paired: median {ratio:.2f} {[round(x, 2) for x in ratios]}")
    return ratio


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=2000)
    ap.add_argument("--cols", type=int, default=2500)
    ap.add_argument("--vertices", type=int, default=5_000_000,
                    help="vertices of the unstructured mesh (about twice as many faces)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--geographic", action="store_true", help="the grid in lon/lat")
    ap.add_argument("--only", choices=["grid", "unstructured"], help="one mesh only")
    a = ap.parse_args()
    print(f"MALLOC_MMAP_MAX_={os.environ.get('MALLOC_MMAP_MAX_', '(unset)')}; "
          f"TINVALIDATE_NUMBA={os.environ.get('TINVALIDATE_NUMBA', '(unset)')}; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    rules = load_rules({"extends": "default", "select": ["G", "R"],
                        "readiness": {"dt": 1.0}})
    ratios = {}
    if a.only != "unstructured":
        kind = "geographic" if a.geographic else "projected"
        ratios["grid"] = compare(f"grid {a.rows} x {a.cols} ({kind})",
                                 grid(a.rows, a.cols, a.geographic), rules, a.repeat)
    if a.only != "grid":
        ratios["unstructured"] = compare("unstructured (random order)", coastal(a.vertices),
                                         rules, a.repeat)
    print("R8xx / G4xx CPU: " + ", ".join(f"{k} {v:.2f}" for k, v in ratios.items())
          + f" (load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
