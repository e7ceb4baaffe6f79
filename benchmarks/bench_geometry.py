"""Benchmark: all G4xx checks on the 10-million-face grid TIN and on the coastal-like
unstructured mesh of meshgen.py (random vertex order, 5M vertices) beside pymeshlab's
``compute_scalar_by_aspect_ratio_per_face`` in the same run.

Usage: ``MALLOC_MMAP_MAX_=0 python benchmarks/bench_geometry.py [--rows 2000 --cols 2500]
[--meshes grid,unstructured] [--cache DIR]`` (``--cache`` keeps the unstructured mesh's
``.npy`` files between runs: it takes minutes to triangulate)
(the malloc setting keeps freed pages with the process; see PERFORMANCE.md). The mesh is a
main-diagonal grid TIN of 2000 x 2500 vertices (9,990,002 faces) in projected metres; the
geographic variant maps the same grid to lon/lat and runs the per-face frame.

Timings: medians of ``--repeat`` runs after one warm-up, wall clock and process CPU time
(user + system; every kernel here is single-threaded, so on a quiet machine wall equals
CPU, while on a shared one the CPU time is the fairer figure). "All G4xx" is the seven
checks' ``run`` on a fresh context that already holds the edge incidence, boundary loops
and interior twin pairs, which the M/T layers build in every normal run before G4xx. With
numba installed (``tinvalidate[fast]``) the per-face pass is one fused loop; run with
``TINVALIDATE_NUMBA=0`` for the numpy-only figure.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np

from tinvalidate import TriMesh
from tinvalidate.context import MeshContext
from tinvalidate.engine import Engine
from tinvalidate.rules import load_rules

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _setup import fresh_context, grid_mesh, run_layer, warm_context

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from meshgen import mesh_files


def build(rows: int, cols: int, geographic: bool) -> TriMesh:
    z = np.random.default_rng(0).normal(size=(rows, cols)).cumsum(axis=1)
    return grid_mesh(rows, cols, geographic, z)


run_g4xx = partial(run_layer, "G")  # the seven G4xx checks' run(), in code order


def run_engine(mesh: TriMesh, rules, warm: MeshContext) -> float:
    ctx = fresh_context(mesh, rules, warm)
    t0 = time.perf_counter()
    Engine(rules).run(ctx)
    return time.perf_counter() - t0


def run_pymeshlab(mesh: TriMesh) -> tuple[float, float]:
    """(wall, CPU) seconds of one aspect-ratio pass (mesh construction not counted)."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(mesh.vertices, mesh.faces.astype(np.int32)))
    t0, c0 = time.perf_counter(), time.process_time()
    ms.compute_scalar_by_aspect_ratio_per_face()
    return time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=2000)
    ap.add_argument("--cols", type=int, default=2500)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-pymeshlab", action="store_true")
    ap.add_argument("--geographic", action="store_true", help="also run the lon/lat variant")
    ap.add_argument("--meshes", default="grid,unstructured")
    ap.add_argument("--cache", help="folder keeping the unstructured mesh between runs")
    a = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)
    print(f"MALLOC_MMAP_MAX_={os.environ.get('MALLOC_MMAP_MAX_', '(unset)')} "
          f"MALLOC_TRIM_THRESHOLD_={os.environ.get('MALLOC_TRIM_THRESHOLD_', '(unset)')}; "
          f"freed memory kept (keep_freed_memory); "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    rules = load_rules({"extends": "default", "select": ["G"]})
    variants = [("grid", False)] * ("grid" in a.meshes) + [("grid", True)] * a.geographic \
        + [("unstructured", False)] * ("unstructured" in a.meshes)
    tmp = tempfile.TemporaryDirectory()
    for shape, geographic in variants:
        if shape == "grid":
            mesh = build(a.rows, a.cols, geographic)
            kind = "grid, " + ("geographic, per-face frame" if geographic else "projected")
        else:
            vp, fp = mesh_files("unstructured", a.rows, a.cols, a.cache or tmp.name)
            mesh = TriMesh(np.load(vp), np.load(fp), coordinates="projected")
            kind = "unstructured, random vertex order, projected"
        print(f"mesh: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces ({kind})")
        warm, t_warm = warm_context(mesh)
        print(f"  edge incidence + boundary loops (shared with M/T, not counted): "
              f"{t_warm:.3f} s")
        run_g4xx(mesh, rules, warm)  # warm-up
        runs = [run_g4xx(mesh, rules, warm) for _ in range(a.repeat)]
        walls = [r[0] for r in runs]
        cpus = [r[1] for r in runs]
        tw, tc = statistics.median(walls), statistics.median(cpus)
        print(f"  all G4xx: wall median {tw:.3f} s {[round(x, 3) for x in walls]}, "
              f"CPU median {tc:.3f} s {[round(x, 3) for x in cpus]}")
        last = runs[-1][2]
        print("  per check (last run, wall/CPU s, passed): " + ", ".join(
            f"{k} {w:.3f}/{c:.3f} {'pass' if ok else 'FAIL'}" for k, (w, c, ok) in last.items()))
        print(f"  engine run (S101/S106 gates + G4xx + report): "
              f"{run_engine(mesh, rules, warm):.3f} s")
        if not a.no_pymeshlab and not geographic:
            run_pymeshlab(mesh)
            pm = [run_pymeshlab(mesh) for _ in range(a.repeat)]
            pmw = statistics.median(x[0] for x in pm)
            pmc = statistics.median(x[1] for x in pm)
            print(f"  pymeshlab compute_scalar_by_aspect_ratio_per_face: wall median "
                  f"{pmw:.3f} s {[round(x[0], 3) for x in pm]}, CPU median {pmc:.3f} s")
            print(f"  ratio all-G4xx / pymeshlab one metric: wall {tw / pmw:.2f}, "
                  f"CPU {tc / pmc:.2f}")
        del mesh, warm


if __name__ == "__main__":
    main()
