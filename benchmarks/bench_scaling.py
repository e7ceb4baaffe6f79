"""Scaling benchmark: the cost of each layer per million faces from 1M to 40M faces (issue 16:
"the cost of every layer grows no faster than linearly from 1M to 40M faces").

For every size (``--sizes``, faces: ``1M,4M,10M,40M`` by default; ``k``/``M`` suffixes or
plain numbers) and mesh (``--meshes``: the grid TIN of meshgen.py, optionally its coastal-like
unstructured mesh in random order), a fresh process builds the mesh and times, in process on
the mesh in memory, one warm-up then the median of ``--repeat`` runs of:

- ``S``, ``M``, ``T``: the layer's checks in turn on one fresh context, as the engine runs
  them, so each layer counts what it is the first to build (M: the edge incidence, fans and
  boundary loops);
- ``G``, ``R``: the layer's checks on a fresh context that already holds what S/M/T built
  (``_setup.run_layer``, as bench_geometry/bench_readiness time them; R801 at dt = 1 s);
- ``ECC``: F's exact Euler characteristic curve (``filtration.ecc_exact``) on a context
  holding the edge incidence;
- ``default``: ``validate(mesh)`` with the default rule set as a whole (S, M, T, G and the
  report; no reading).

It prints CPU and wall seconds per million faces per layer, then per layer and mesh the
ratio (s/Mface at the largest size) / (s/Mface at the smallest), flagged ``OVER`` when it
exceeds ``--tolerance`` (1.25: linear within this machine's noise). The numba kernels are
forced on (``TINVALIDATE_NUMBA=1``) unless the variable is set, so every size runs the
same kernels (by default they switch on at 2M faces; see the README). Each child keeps
its freed memory as the command line does (``tinvalidate._memory``;
``TINVALIDATE_MALLOC=system`` measures glibc's default). Run:
``python benchmarks/bench_scaling.py [--sizes 1M,4M] [--repeat 3]
[--meshes grid,unstructured] [--cache DIR]`` (40M faces peaks at about 6 GiB; the
unstructured mesh takes minutes to triangulate above 1M faces, ``--cache`` keeps it).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

LAYERS = ("S", "M", "T", "G", "R", "ECC", "default")


def parse_size(text: str) -> int:
    """``"4M"`` -> 4_000_000, ``"3k"`` -> 3000, ``"1e6"`` -> 1_000_000 faces."""
    m = re.fullmatch(r"\s*([0-9.eE+]+)\s*([kKmM]?)\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"not a size: {text!r}")
    scale = {"": 1, "k": 10**3, "m": 10**6}[m.group(2).lower()]
    return round(float(m.group(1)) * scale)


def mesh_shape(faces: int) -> tuple[int, int]:
    """(rows, cols) of vertices of a 4:5 grid TIN with about ``faces`` faces."""
    r = max(2, round((faces / 2 * 0.8) ** 0.5))
    return r + 1, max(2, round(faces / 2 / r)) + 1


def load_mesh(kind: str, faces: int, folder: str):
    """The benchmark mesh of about ``faces`` faces: meshgen's grid, or its unstructured mesh
    kept as ``.npy`` files in ``folder`` as bench_core/bench_readiness keep it (10M faces is
    their 2000 x 2500-vertex mesh; a missing size is built and written there)."""
    from meshgen import grid, mesh_files

    from tinvalidate import TriMesh

    if kind == "grid":  # seconds to build: not cached
        return TriMesh(*grid(*mesh_shape(faces)), coordinates="projected")
    nv = faces // 2
    rows, cols = (2000, nv // 2000) if nv % 2000 == 0 else (1, nv)
    vp, fp = mesh_files(kind, rows, cols, folder)
    return TriMesh(np.load(vp), np.load(fp), coordinates="projected")


def layer_timers(mesh) -> dict:
    """Per layer a function returning (wall, CPU) seconds of one run of it on ``mesh``."""
    from _setup import fresh_context, run_layer, time_checks, warm_context

    from tinvalidate import validate
    from tinvalidate.context import MeshContext
    from tinvalidate.filtration import ecc_exact
    from tinvalidate.rules import load_rules

    rules = load_rules({"extends": "default", "select": ["S", "M", "T", "G", "R"],
                        "readiness": {"dt": 1.0}})
    warm, _ = warm_context(mesh)
    smt: dict[str, tuple[float, float]] = {}

    def core(prefix: str) -> tuple[float, float]:
        if prefix == "S":  # S, M, T in turn on one fresh context, as the engine runs them
            ctx = fresh_context(mesh, rules, None)
            for p in "SMT":
                smt[p] = time_checks(p, ctx, rules)[:2]
        return smt.pop(prefix)

    def ecc() -> tuple[float, float]:
        ctx = MeshContext(mesh)
        ctx.__dict__["incidence"] = warm.incidence
        w, c = time.perf_counter(), time.process_time()
        ecc_exact(ctx)
        return time.perf_counter() - w, time.process_time() - c

    def default() -> tuple[float, float]:
        w, c = time.perf_counter(), time.process_time()
        validate(mesh, "default")
        return time.perf_counter() - w, time.process_time() - c

    return {"S": lambda: core("S"), "M": lambda: core("M"), "T": lambda: core("T"),
            "G": lambda: run_layer("G", mesh, rules, warm)[:2],
            "R": lambda: run_layer("R", mesh, rules, warm)[:2], "ECC": ecc,
            "default": default}


def child(kind: str, faces: int, repeat: int, folder: str) -> None:
    """Time every layer on one mesh (this process only); one JSON line per layer. The
    allocator is set as the command line sets it (``tinvalidate._memory``)."""
    from tinvalidate._memory import keep_freed_memory

    keep_freed_memory()
    mesh = load_mesh(kind, faces, folder)
    timers = layer_timers(mesh)
    runs: dict[str, list[tuple[float, float]]] = {k: [] for k in LAYERS}
    for i in range(repeat + 1):  # the first round is the warm-up (numba's cache load)
        for layer in LAYERS:
            r = timers[layer]()
            if i:
                runs[layer].append(r)
    for layer in LAYERS:
        print(json.dumps({"mesh": kind, "faces": mesh.n_faces, "layer": layer,
                          "wall": [w for w, _ in runs[layer]],
                          "cpu": [c for _, c in runs[layer]]}))


def measure(kind: str, faces: int, a: argparse.Namespace, folder: str) -> list[dict]:
    """Run one child; its JSON lines (an empty list, and a message, when it failed)."""
    env = dict(os.environ)
    env.setdefault("TINVALIDATE_NUMBA", "1")
    p = subprocess.run([sys.executable, __file__, "--child", kind, str(faces),
                        "--repeat", str(a.repeat), "--cache", folder],
                       capture_output=True, text=True, env=env)
    if p.returncode:
        print(f"{kind} {faces:,}: failed: {p.stderr.strip().splitlines()[-1:]}")
        return []
    return [json.loads(line) for line in p.stdout.splitlines() if line.startswith("{")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="1M,4M,10M,40M",
                    help="faces, comma-separated (k/M suffixes)")
    ap.add_argument("--meshes", default="grid", help="grid and/or unstructured")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tolerance", type=float, default=1.25,
                    help="largest allowed (s/Mface largest) / (s/Mface smallest)")
    ap.add_argument("--cache", help="folder keeping the meshes' .npy files between runs")
    ap.add_argument("--child", nargs=2, metavar=("MESH", "FACES"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        child(a.child[0], int(a.child[1]), a.repeat, a.cache)
        return 0
    sizes = sorted(parse_size(s) for s in a.sizes.split(","))
    print(f"sizes {sizes}; median of {a.repeat} after a warm-up; TINVALIDATE_NUMBA="
          f"{os.environ.get('TINVALIDATE_NUMBA', '1 (set by this script)')}; allocator: "
          f"{os.environ.get('TINVALIDATE_MALLOC') or 'freed memory kept (as the CLI)'}; "
          f"{os.cpu_count()} cores")
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for kind in a.meshes.split(","):
            per: dict[str, list[tuple[int, float, float]]] = {k: [] for k in LAYERS}
            for faces in sizes:
                load = os.getloadavg()[0]
                for r in measure(kind, faces, a, a.cache or tmp):
                    mf = r["faces"] / 1e6
                    cpu, wall = statistics.median(r["cpu"]), statistics.median(r["wall"])
                    per[r["layer"]].append((r["faces"], cpu / mf, wall / mf))
                    print(f"{kind} {r['faces']:,} faces {r['layer']}: CPU {cpu:.3f} s, wall "
                          f"{wall:.3f} s; {cpu / mf:.4f} CPU s/Mface, {wall / mf:.4f} wall "
                          f"s/Mface (load {load:.1f})")
            bad += report_ratios(kind, per, a.tolerance)
    print(f"layers over the tolerance {a.tolerance}: {bad}")
    return 0


def report_ratios(kind: str, per: dict, tolerance: float) -> int:
    """Print each layer's largest/smallest s/Mface ratio; return how many exceed it."""
    bad = 0
    for layer, rows in per.items():
        if len(rows) < 2:
            continue
        (f0, c0, w0), (f1, c1, w1) = rows[0], rows[-1]
        rc, rw = c1 / c0 if c0 else float("inf"), w1 / w0 if w0 else float("inf")
        over = rc > tolerance
        bad += over
        print(f"ratio {kind} {layer} {f1:,}/{f0:,} faces: CPU {rc:.2f}, wall {rw:.2f}"
              + (f" OVER {tolerance}" if over else ""))
    return bad


if __name__ == "__main__":
    sys.exit(main())
