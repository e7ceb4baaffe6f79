"""Default rules on a broken, scattered mesh: what finding real defects costs at real size.

The mesh is bench_ensemble's coastal-like unstructured TIN (vertices and faces in random
order, so the S/M/T kernels run on their internal Z-order copy) with one fin (a third face
on an interior edge) and one reversed face: M201, M203 and G406 fail and list where. Each
run is a fresh process on the saved arrays (``--cache DIR`` keeps them); with ``--before
REV`` the same runs alternate with the package as it was at git revision REV (extracted
with ``git archive``), so the two are measured in one run.

Each tree gets a warm-up run first (run 0: numba compiles into an extracted tree's own
cache). Run:
``MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=68719476736 python benchmarks/bench_broken.py
[--faces 1e7] [--repeat 2] [--before REV] [--cache DIR]``. It prints, per run, the wall
seconds of ``validate``, the seconds of M201, M203 and G406, and the peak RSS above the
loaded mesh (GiB).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import resource, sys, time
import numpy as np
from tinvalidate import TriMesh, keep_freed_memory, validate
keep_freed_memory()
v, f = np.load(sys.argv[1]), np.load(sys.argv[2])
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t = time.perf_counter()
r = validate(TriMesh(v, f))
wall = time.perf_counter() - t
peak = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) / 2**20
tm = r.timings
codes = {c.code: c.status for ly in r.layers for c in ly.checks}
assert all(codes[k] == "fail" for k in ("M201", "M203", "G406")), codes
print(f"wall {wall:.2f} s, M201 {tm['M201']:.2f}, M203 {tm['M203']:.2f}, "
      f"G406 {tm['G406']:.2f}, peak +{peak:.2f} GiB")
"""


def broken_mesh(n_faces: float, folder: str) -> tuple[str, str]:
    """Paths of the saved vertex and face arrays (built on the first call)."""
    vp, fp = (os.path.join(folder, f"broken-{n_faces:g}-{k}.npy") for k in "vf")
    if not (os.path.exists(vp) and os.path.exists(fp)):
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from bench_ensemble import unstructured

        mesh, _ = unstructured(n_faces)
        v, f = mesh.vertices, mesh.faces
        for row in range(len(f)):  # a fin on the first face's first side that is interior
            a, b = f[row, 0], f[row, 1]
            if np.count_nonzero((f == a).any(axis=1) & (f == b).any(axis=1)) == 2:
                break
        v = np.vstack([v, (v[a] + v[b]) / 2 + [1e-4, 1e-4, 5.0]])
        f = np.vstack([f, [[a, b, len(v) - 1]]])
        f[row + 1] = f[row + 1, ::-1]  # and the next face reversed
        np.save(vp, v)
        np.save(fp, f)
    return vp, fp


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=float, default=1e7)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--before", help="a git revision to alternate with")
    ap.add_argument("--cache", help="folder that keeps the mesh between runs")
    a = ap.parse_args()
    print("malloc:", {k: v for k, v in os.environ.items() if k.startswith("MALLOC_")})
    with tempfile.TemporaryDirectory() as tmp:
        vp, fp = broken_mesh(a.faces, a.cache or tmp)
        trees = [("now", str(ROOT))]
        if a.before:
            old = os.path.join(tmp, "before")
            os.mkdir(old)
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", a.before],
                                     check=True, capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", old], input=archive, check=True)
            trees.insert(0, (a.before, old))
        for i in range(-1, a.repeat):  # run 0: a warm-up (an extracted tree compiles)
            for name, tree in trees:
                # the numba kernels on both trees at any size (an extracted tree's cache
                # starts cold, and below 5M faces a cold cache means the numpy kernels)
                env = dict(os.environ, PYTHONPATH=tree,
                           TINVALIDATE_NUMBA=os.environ.get("TINVALIDATE_NUMBA", "1"))
                out = subprocess.run([sys.executable, "-c", CHILD, vp, fp], env=env,
                                     cwd=tree, capture_output=True, text=True)
                said = out.stdout.strip() or out.stderr.strip().splitlines()[-1]
                print(f"run {i + 1} {name}: {said}", flush=True)


if __name__ == "__main__":
    main()
