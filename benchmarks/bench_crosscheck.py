"""Time the cross-check layer (X601 pymeshlab, X602 manifold3d) against a strict run without it.

Target (issue 5): on the 1M-face grid the two cross-checks together must not cost more than
the strict run without them (i.e. at most double its time).

    MALLOC_MMAP_MAX_=0 python benchmarks/bench_crosscheck.py            # 1M and 10M faces
    python benchmarks/bench_crosscheck.py --faces 1e6 --repeat 3

Each size: one warm-up run, then ``--repeat`` runs of ``strict`` with ``X`` ignored and of
``strict`` in full; medians are reported, with the engine's own per-check timings for X601
and X602 and the parts inside them (the pymeshlab child, the proxy, manifold3d). Peak RSS
of this process and of the pymeshlab children is printed at the end (Linux ``ru_maxrss``).

``--memory`` instead runs each library once per size in a fresh process (pymeshlab in that
process, manifold3d on the skirted proxy) and prints its peak memory above the process's
state just before the call, per face: the figures behind the size-guard messages.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import time

import numpy as np

from tinvalidate import TriMesh, validate
from tinvalidate.context import MeshContext
from tinvalidate.crosscheck.manifold import manifold3d_model, manifold3d_verdict
from tinvalidate.crosscheck.meshlab import (
    compare_measures,
    meshlab_model,
    pymeshlab_measures,
    start_pymeshlab,
)
from tinvalidate.crosscheck.proxy import skirted_proxy
from tinvalidate.triangulate import grid_tin


def grid(n_faces: float) -> TriMesh:
    n = int(np.sqrt(n_faces / 2) + 0.5) + 1
    z = np.random.default_rng(0).random((n, n)) * 100
    v, f = grid_tin(z, np.arange(n, dtype=float) * 10 + 5e5,
                    np.arange(n, dtype=float)[::-1] * 10 + 4e6, "main")
    return TriMesh(v, f)


def timed_run(mesh: TriMesh, ignore: list[str]) -> tuple[float, dict[str, float], str]:
    t0 = time.perf_counter()
    r = validate(mesh, rules="strict", ignore=ignore)
    return time.perf_counter() - t0, dict(r.timings), r.verdict


#: Largest peak RSS of a pymeshlab child seen by :func:`parts` (the child's own figure: a
#: forkserver's children are not this process's, so ``RUSAGE_CHILDREN`` never sees them).
CHILD_PEAK = [0]


def parts(mesh: TriMesh) -> dict[str, float]:
    """The pieces of X601/X602 timed one by one on a fresh context."""
    ctx = MeshContext(mesh)
    out = {}
    t = time.perf_counter()
    pending = start_pymeshlab(mesh.vertices, ctx.faces)
    theirs = pending.result()
    out["pymeshlab child"] = time.perf_counter() - t
    CHILD_PEAK[0] = max(CHILD_PEAK[0], pending.child_peak_rss_bytes)
    t = time.perf_counter()
    ours = meshlab_model(ctx)
    out["meshlab model (incl. shared ctx data)"] = time.perf_counter() - t
    assert not compare_measures(ours, theirs), compare_measures(ours, theirs)
    t = time.perf_counter()
    model = manifold3d_model(ctx)
    out["manifold3d model"] = time.perf_counter() - t
    t = time.perf_counter()
    proxy = skirted_proxy(ctx)
    out["skirted proxy"] = time.perf_counter() - t
    said = manifold3d_verdict(proxy)
    out["manifold3d Manifold(Mesh64)"] = said.seconds
    assert said.status == model.status and said.genus == model.genus, (said, model)
    return out


def memory_probe(which: str, n_faces: float) -> None:
    """One library, once, in this (fresh) process: peak RSS growth per face."""
    mesh = grid(n_faces)
    ctx = MeshContext(mesh)
    _ = ctx.boundary  # the gate's own data, computed before the library runs
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    if which == "pymeshlab":
        pymeshlab_measures(mesh.vertices, ctx.faces, isolate=False)
    else:
        manifold3d_verdict(skirted_proxy(ctx))
    dt = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"{which:10s} {mesh.n_faces:>11,} faces {dt:7.2f} s  before {base / 2**20:5.2f} GiB "
          f"peak {peak / 2**20:5.2f} GiB  -> {(peak - base) * 1024 / mesh.n_faces:4.0f} B/face")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--faces", type=float, nargs="+", default=[1e6, 1e7])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--memory", action="store_true", help="peak memory per face instead")
    ap.add_argument("--ignore-also", nargs="*", default=[], metavar="CODE",
                    help="leave these out of both runs too (e.g. F, to see the ratio without "
                         "the filtration layer)")
    ap.add_argument("--probe", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)
    if args.probe:
        memory_probe(args.probe[0], float(args.probe[1]))
        return 0
    if args.memory:
        import subprocess

        for nf in args.faces:
            for which in ("pymeshlab", "manifold3d"):
                subprocess.run([sys.executable, __file__, "--probe", which, str(nf)],
                               check=True)
        return 0
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, "
          f"MALLOC_MMAP_MAX_={os.environ.get('MALLOC_MMAP_MAX_', '(unset)')}, "
          f"{os.cpu_count()} cpus")
    for nf in args.faces:
        mesh = grid(nf)
        print(f"\n== grid TIN: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces")
        also = list(args.ignore_also)
        if also:
            print(f"(both runs also ignore {', '.join(also)})")
        timed_run(mesh, ["X", *also])  # warm-up
        base, full, x601, x602 = [], [], [], []
        for _ in range(args.repeat):
            base.append(timed_run(mesh, ["X", *also])[0])
            t, tim, verdict = timed_run(mesh, also)
            full.append(t)
            x601.append(tim.get("X601", float("nan")))
            x602.append(tim.get("X602", float("nan")))
        b, f = statistics.median(base), statistics.median(full)
        a1, a2 = statistics.median(x601), statistics.median(x602)
        print(f"strict without X : {b:7.2f} s")
        if also:
            print(f"  (and without {', '.join(also)})")
        print(f"strict with X    : {f:7.2f} s   (verdict {verdict})")
        print(f"  X601 pymeshlab : {a1:7.2f} s")
        print(f"  X602 manifold3d: {a2:7.2f} s")
        print(f"  X601 + X602    : {a1 + a2:7.2f} s = {(a1 + a2) / b:4.2f} x the strict run "
              f"without them (target <= 1.00 at 1M faces)")
        for k, v in parts(mesh).items():
            print(f"    {k:40s} {v:7.2f} s")
        del mesh
    self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    child_kb = max(CHILD_PEAK[0] / 1024, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    print(f"\npeak RSS: this process {self_kb / 2**20:.2f} GiB, largest pymeshlab child "
          f"{child_kb / 2**20:.2f} GiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
