"""Benchmark: the whole R8xx layer beside the whole G4xx layer, on a grid TIN and on an
unstructured mesh in random order, with the paired R/G CPU ratio (the issue's target:
R8xx at most the cost of G4xx at 10 M faces).

Usage: ``MALLOC_MMAP_MAX_=0 python benchmarks/bench_readiness.py [--repeat 3]
[--rows 2000 --cols 2500] [--vertices 5000000] [--only grid|unstructured]``, with
``TINVALIDATE_NUMBA=0`` for the numpy-only path. The grid is 2000 x 2500 vertices (9,991,002
faces) in projected metres with a random-walk depth of 5..~300 m (``--geographic``: lon/lat);
the unstructured mesh is ``meshgen.unstructured`` (5 M vertices, 9,995,526 faces, vertex and
face order random; building it with Qhull takes a minute or two). Both layers run their
checks' ``run`` on a fresh context that already holds the edge incidence, boundary loops,
t(v) and twin pairs, which the S/M/T layers build in every normal run (``_setup.py``, shared
with bench_geometry.py); R801 runs with a time step (``readiness.dt = 1``), R806 with its
default float32 trial. After one warm-up of each, G and R run in turn ``--repeat`` times and
each R run is divided by the G run just before it.

R8xx's costs are one pass over the faces (``readiness.face_pass``: R803/R804's face field,
R801's shortest edge per node from the face sides, R806's float32 candidates; each face's
corner rows gathered once, a block at a time), R801's node loop, and what only R8xx does:
four summaries (percentiles, histograms) of float64 values, ordering and reporting the
failing nodes (at dt = 1 s most grid nodes have C > 0.5), R806's file precision and its
coincidence hash. G4xx's cached measures (float32 shape measures, area, orientation) are
nothing R8xx needs (depth gradients, longest and shortest edges), so R8xx shares the vertex
rows, the frame decision and the context's topology with it, not its face measures.

Measured 2026-12-16 on the shared 2-core machine (load average 7-25, so wall times are
several times the CPU times), numba 0.68, ``MALLOC_MMAP_MAX_=0``, ``--repeat 3``; CPU s,
medians, and the median of the three paired R/G ratios (the pairs in brackets):

====================================  ===============  ===============  =================
mesh, kernels                         G4xx CPU s       R8xx CPU s       R8xx / G4xx
====================================  ===============  ===============  =================
grid 9,991,002 faces, numba           2.33             1.82             0.73 [0.73 0.93
                                                                        0.73]
unstructured 9,995,526, numba         6.08             4.47             0.73 [0.62 0.77
                                                                        0.73]
grid, numpy (``TINVALIDATE_NUMBA=0``)  2.72             2.68             0.98 [0.98 0.77
                                                                        1.07]
unstructured, numpy                   4.39             3.57             0.80 [0.74 0.80
                                                                        0.90]
====================================  ===============  ===============  =================

The starting commit (cf42d09) measured in the same way on the same day: grid numba R/G
1.16-1.19 (R 2.3-3.2 s), unstructured numba 1.03 (R 5.5 s, of which 4.0 s in three
separate gather-bound loops), grid numpy 1.55 (R 4.6 s). The two unstructured rows were
measured on earlier commits of this branch (numba: before R806's unchanged-trial skip,
R805's boundary reuse, R803's map loop and the numba error model; numpy: before the
16384-face blocks), later changes meant to make R8xx cheaper, not re-measured on that
mesh. The numpy grid is at the target, not below it (one pair of
three above 1); the other three are below it with a margin larger than this machine's
noise. What R8xx still spends beyond its face pass (~0.3 s numba, ~1.1 s numpy on the grid)
is mostly the four summaries and reporting millions of failing R801 nodes.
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
from meshgen import mesh_files, unstructured


def grid(rows: int, cols: int, geographic: bool) -> TriMesh:
    """The grid TIN with a random-walk depth of 5..~300 m (elevation ``-depth``)."""
    rng = np.random.default_rng(0)
    depth = 5.0 + np.abs(rng.normal(size=(rows, cols)).cumsum(axis=1))
    return grid_mesh(rows, cols, geographic, -depth)


def coastal(n_vertices: int, cache: str | None = None) -> TriMesh:
    """meshgen's coastal-like unstructured TIN (random vertex and face order, metres); with
    ``cache`` kept in that folder as bench_core and bench_geometry keep it."""
    if cache is None:
        v, f = unstructured(n_vertices)
    else:
        rows, cols = (2000, n_vertices // 2000) if n_vertices % 2000 == 0 else (1, n_vertices)
        vp, fp = mesh_files("unstructured", rows, cols, cache)
        v, f = np.load(vp), np.load(fp)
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
    ap.add_argument("--cache", help="folder keeping the unstructured mesh between runs")
    a = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)
    print(f"MALLOC_MMAP_MAX_={os.environ.get('MALLOC_MMAP_MAX_', '(unset)')}; "
          f"TINVALIDATE_NUMBA={os.environ.get('TINVALIDATE_NUMBA', '(unset)')}; "
          f"freed memory kept (keep_freed_memory); "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    rules = load_rules({"extends": "default", "select": ["G", "R"],
                        "readiness": {"dt": 1.0}})
    ratios = {}
    if a.only != "unstructured":
        kind = "geographic" if a.geographic else "projected"
        ratios["grid"] = compare(f"grid {a.rows} x {a.cols} ({kind})",
                                 grid(a.rows, a.cols, a.geographic), rules, a.repeat)
    if a.only != "grid":
        ratios["unstructured"] = compare("unstructured (random order)",
                                         coastal(a.vertices, a.cache), rules, a.repeat)
    print("R8xx / G4xx CPU: " + ", ".join(f"{k} {v:.2f}" for k, v in ratios.items())
          + f" (load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
