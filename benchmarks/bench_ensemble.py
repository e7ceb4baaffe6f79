"""Points-ensemble benchmark (F501/F502 on a mesh without a source raster).

Builds an unstructured coastal-like mesh (variable resolution: dense along a wavy
"coastline", sparse offshore; a few islands as holes; vertex numbers in random order),
then times, in this one process:

- the old ensemble (Qhull Delaunay clipped by matplotlib's point location, numpy Lawson
  rounds; the module as it was at commit ``OLD_COMMIT``, loaded from git) and the new one
  (``tinvalidate.alternatives``: Triangle's constrained Delaunay, compiled flips), each
  with the ECCs of its members, as F501 computes them;
- F501 through the engine (``timings['F501']``, the ensemble included);
- whole ``strict`` and ``default`` runs on the same in-memory mesh, and their ratio.

Run: ``python benchmarks/bench_ensemble.py [--faces 1e6] [--repeat 3] [--no-old]``. Each
timed step runs once as a warm-up (numba compile / cache load, first-touch memory) and
then ``repeat`` times; the best is reported. The machine is shared: quote ratios.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_filtration import timed  # noqa: E402 (the benchmarks folder is not a package)

OLD_COMMIT = "68ad594"  # last commit with the Qhull + matplotlib ensemble


def unstructured(n_faces: float, seed: int = 0):
    """(TriMesh, seconds to build): points with a density falling off with the distance
    to a wavy coastline, triangulated (Triangle), faces inside three islands dropped,
    vertices renumbered in random order; z a smooth bathymetry plus noise."""
    import triangle

    from tinvalidate import TriMesh

    t = time.perf_counter()
    rng = np.random.default_rng(seed)
    n_pts = int(n_faces / 2)
    # rejection sampling: density ~ 1 / (0.01 + d)^1.5, d = distance to y = 0.5 + 0.1 sin
    pts = np.empty((0, 2))
    while len(pts) < n_pts:
        c = rng.random((2 * n_pts, 2))
        d = np.abs(c[:, 1] - 0.5 - 0.1 * np.sin(6 * np.pi * c[:, 0]))
        keep = rng.random(len(c)) < (0.01 / (0.01 + d)) ** 1.5
        pts = np.vstack([pts, c[keep]])
    pts = pts[:n_pts]
    tri = triangle.triangulate({"vertices": pts}, "Q")["triangles"].astype(np.int64)
    cen = pts[tri].mean(axis=1)
    holes = [(0.2, 0.8, 0.05), (0.6, 0.25, 0.08), (0.8, 0.7, 0.04)]
    keep = np.ones(len(tri), bool)
    for x0, y0, r in holes:
        keep &= np.hypot(cen[:, 0] - x0, cen[:, 1] - y0) > r
    tri = tri[keep]
    used = np.unique(tri)
    perm = rng.permutation(len(used))  # random vertex order
    new = np.full(len(pts), -1, np.int64)
    new[used] = perm
    v = np.empty((len(used), 3))
    v[perm, :2] = pts[used]
    x, y = v[:, 0], v[:, 1]
    v[:, 2] = (-50 * (y - 0.5 - 0.1 * np.sin(6 * np.pi * x)) + 5 * np.sin(9 * x) * np.cos(7 * y)
               + rng.normal(0, 0.2, len(v)))
    mesh = TriMesh(v * [1e5, 1e5, 1], new[tri], coordinates="projected")
    return mesh, time.perf_counter() - t


def old_module():
    """The ensemble module as it was at OLD_COMMIT (None when git cannot show it)."""
    try:
        src = subprocess.run(["git", "-C", str(ROOT), "show",
                              f"{OLD_COMMIT}:tinvalidate/alternatives.py"],
                             capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    spec = importlib.util.spec_from_loader("tinvalidate._alternatives_old", loader=None)
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = "tinvalidate"
    sys.modules[spec.name] = mod  # dataclasses look the module up
    exec(compile(src, "alternatives_old.py", "exec"), mod.__dict__)
    return mod


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=float, default=1e6)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-old", action="store_true", help="skip the old ensemble")
    a = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)

    from tinvalidate import alternatives as alt
    from tinvalidate import filtration as fl
    from tinvalidate.engine import validate

    mesh, t_build = unstructured(a.faces)
    print(f"mesh: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces, random vertex "
          f"order (built in {t_build:.1f} s)")
    th = fl.threshold_grid(mesh, 401)

    def new():
        ens = alt.point_alternatives(mesh)
        return ens, {x.name: fl.ecc(x.context, th) for x in ens.members}

    (ens, _curves), t_new = timed(new, a.repeat)
    print(f"new ensemble + ECCs: {t_new:.2f} s  ({ens.note()})")
    if ens.refused:
        print("  refused:", {x.name: x.refused for x in ens.refused})
    t_old = None
    old = None if a.no_old else old_module()
    if old is not None:
        def run_old():
            alts = old.point_alternatives(mesh)
            return {x.name: fl.ecc(x.mesh, th) for x in alts}

        t = time.perf_counter()
        run_old()  # once: tens of seconds
        t_old = time.perf_counter() - t
        print(f"old ensemble + ECCs (one run): {t_old:.2f} s  -> new is {t_old / t_new:.1f}x "
              "faster")

    def engine(rules, select=None):
        rep = validate(mesh, rules, select=select)
        return rep

    rep, t_f = timed(lambda: engine("strict", ["F501"]), a.repeat)
    f501 = next(c for layer in rep.layers for c in layer.checks if c.code == "F501")
    print(f"F501 via the engine: {rep.timings['F501']:.2f} s inside a {t_f:.2f} s run "
          f"({f501.status}: {f501.message})")
    strict, t_s = timed(lambda: engine("strict"), a.repeat)
    _default, t_d = timed(lambda: engine("default"), a.repeat)
    top = sorted(((v, k) for k, v in strict.timings.items() if k != "total"), reverse=True)[:5]
    print(f"strict {t_s:.2f} s, default {t_d:.2f} s: strict / default = {t_s / t_d:.2f} "
          f"(goal <= 3); strict's largest: "
          + ", ".join(f"{k} {v:.2f} s" for v, k in top))
    skipped = [c.code for layer in strict.layers for c in layer.checks if c.status == "skipped"
               and c.code in ("F501", "F502")]
    print("F501/F502 skipped:", skipped or "no")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
