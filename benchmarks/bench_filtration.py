"""Filtration-layer benchmark: exact ECC + Betti curves of a ~10M-face grid TIN beside a plain
numpy sort-and-search ECC and gudhi, and raster 4/8 ECCs of a ~10M-pixel raster beside
per-threshold ``skimage.measure.euler_number``.

Run: ``MALLOC_MMAP_MAX_=0 python benchmarks/bench_filtration.py [--faces 1e7] [--pixels 1e7]
[--gudhi-faces 1e6] [--skimage-thresholds 5]``. Every timed step runs once as a warm-up first
(PERFORMANCE.md: freshly mapped memory costs 1.2-2.6 s per GiB on these machines). gudhi
and skimage are timed on a smaller mesh / a few thresholds and scaled, as stated in the
output; each result is also checked against the reference implementation.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def timed(fn, repeat=3):
    """(result of the fastest run, its seconds) over ``repeat`` runs after a warm-up."""
    fn()
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        res = fn()
        dt = time.perf_counter() - t
        if dt < best:
            best, out = dt, res
    return out, best


def terrain(nr: int, nc: int, seed: int = 0) -> np.ndarray:
    """A rough synthetic terrain (cumulative random walks), float64, many distinct values."""
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((nr, nc)).cumsum(0)
    z += rng.standard_normal((nr, nc)).cumsum(1)
    return z


def jacksboro_like(nr: int, nc: int) -> np.ndarray:
    """matplotlib's Jacksboro DEM bilinearly resampled to ``nr x nc`` (real relief, float
    values, few spurious minima)."""
    from scipy.ndimage import zoom

    from tinvalidate.samples import sample_raster

    z = np.asarray(sample_raster("jacksboro")[0], np.float64)
    return zoom(z, (nr / z.shape[0], nc / z.shape[1]), order=1)[:nr, :nc]


def bench_tin(n_faces: float, gudhi_faces: float, kind: str) -> None:
    from tinvalidate import TriMesh
    from tinvalidate import filtration as fl
    from tinvalidate.context import MeshContext
    from tinvalidate.triangulate import grid_tin

    nc = int(np.sqrt(n_faces / 2 * 2)) + 1
    nr = int(n_faces / 2 / (nc - 1)) + 1
    z = terrain(nr, nc) if kind == "random-walk" else jacksboro_like(nr, nc)
    v, f = grid_tin(z, np.arange(nc, dtype=float), -np.arange(nr, dtype=float))
    mesh = TriMesh(v, f)
    print(f"grid TIN {nr} x {nc}, {kind} terrain: V={mesh.n_vertices:,} F={mesh.n_faces:,}")
    th = np.linspace(z.min(), z.max(), 401)

    def edges():
        ctx = MeshContext(mesh)
        ctx.incidence  # noqa: B018 - the shared edge incidence every check uses
        return ctx

    ctx, t_inc = timed(edges, 1)
    print(f"  edge incidence (shared by all checks, ctx.edges)     {t_inc:7.2f} s")

    def ours():
        c = MeshContext(mesh)
        c.__dict__["incidence"] = ctx.incidence  # reuse the shared incidence
        t = [time.perf_counter(), time.process_time()]
        fl.ecc_exact(c)
        t += [time.perf_counter(), time.process_time()]
        fl.beta0_exact(c)
        t += [time.perf_counter(), time.process_time()]
        fl.betti_refusal(c)
        t += [time.perf_counter(), time.process_time()]
        cur = fl.betti_curves(c, th)  # sampling the cached step functions at 401 thresholds
        t += [time.perf_counter(), time.process_time()]
        return cur, np.diff(np.reshape(t, (-1, 2)), axis=0)

    (cur, stages), t_ours = timed(ours)
    names = ("exact ECC (radix order + Euler deltas)", "beta0 (basin-contracted spanning forest)",
             "H2 refusal test (standalone: face components)", "sampling at 401 thresholds")
    for name, (w, cpu) in zip(names, stages, strict=True):
        print(f"    {name:<48} {w:6.2f} s wall {cpu:6.2f} s cpu")
    print(f"  exact ECC + beta0 + beta1 total, 401 thresholds        {t_ours:7.2f} s wall")
    core = stages[0] + stages[1] + stages[3]
    print(f"  ... without the standalone H2 test (in the engine it reuses M202/T302's cached "
          f"fans and components): {core[0]:.2f} s wall, {core[1]:.2f} s cpu")

    def ecc_only():
        c = MeshContext(mesh)
        c.__dict__["incidence"] = ctx.incidence
        return fl.ecc(c, th)

    chi, t_ecc = timed(ecc_only)
    print(f"    ECC alone (ecc(mesh, 401 thresholds))                {t_ecc:7.2f} s")

    def numpy_ecc():
        zz = mesh.vertices[:, 2]
        e = ctx.edges
        out = np.searchsorted(np.sort(zz), th, "right")
        out -= np.searchsorted(np.sort(np.maximum(zz[e[:, 0]], zz[e[:, 1]])), th, "right")
        out += np.searchsorted(np.sort(zz[mesh.faces].max(1)), th, "right")
        return out

    ref, t_np = timed(numpy_ecc)
    print(f"  plain numpy sort-and-search ECC, 401 th              {t_np:7.2f} s")
    assert np.array_equal(ref, chi) and np.array_equal(cur.chi, chi), "ECC mismatch"
    assert cur.beta1 is not None and cur.beta0[-1] == 1 and cur.beta1[-1] == 0

    if gudhi_faces <= 0:
        return
    try:
        import gudhi
    except ImportError:
        print("  gudhi not installed: skipped")
        return
    gnc = int(np.sqrt(gudhi_faces / 2)) + 1
    gnr = int(gudhi_faces / 2 / (gnc - 1)) + 1
    gz = terrain(gnr, gnc, 1)
    gv, gf = grid_tin(gz, np.arange(gnc, dtype=float), -np.arange(gnr, dtype=float))

    ge = MeshContext(TriMesh(gv, gf)).edges
    gzv = gv[:, 2]

    def run_gudhi():
        # lower-star filtration: vertices, then edges and faces at the max of their vertices
        st = gudhi.SimplexTree()
        # (int64 indices: gudhi 3.13's insert_batch mis-reads a one-row int32 array)
        st.insert_batch(np.arange(len(gv), dtype=np.int64)[None, :], gzv)
        st.insert_batch(np.asarray(ge.T, np.int64), np.maximum(gzv[ge[:, 0]], gzv[ge[:, 1]]))
        st.insert_batch(np.asarray(gf.T, np.int64), gzv[gf].max(1))
        st.compute_persistence(persistence_dim_max=True)
        return st

    t = time.perf_counter()
    st = run_gudhi()
    t_g = time.perf_counter() - t
    scale = len(f) / len(gf)
    print(f"  gudhi SimplexTree lower-star + persistence, F={len(gf):,}: {t_g:.2f} s "
          f"-> x{scale:.1f} linear extrapolation to F={len(f):,}: ~{t_g * scale:.1f} s")
    gmesh = TriMesh(gv, gf)
    gth = np.linspace(gz.min(), gz.max(), 9)
    ours_g = fl.betti_curves(gmesh, gth)
    theirs = [[*st.persistent_betti_numbers(h, h), 0, 0][:2] for h in gth]
    ok = (ours_g.beta0.tolist() == [b[0] for b in theirs]
          and ours_g.beta1.tolist() == [b[1] for b in theirs])
    print(f"  gudhi Betti numbers at 9 thresholds agree with ours: {ok}")
    print(f"  ratio (gudhi extrapolated / ours): x{t_g * scale / t_ours:.1f}")


def bench_raster(n_pixels: float, sk_thresholds: int) -> None:
    from tinvalidate.raster_ecc import raster_ecc

    n = int(np.sqrt(n_pixels))
    z = terrain(n, n, 2)
    th = np.linspace(z.min(), z.max(), 401)
    print(f"raster {n} x {n} = {z.size:,} pixels, 401 thresholds")
    (r4, r8), t_ours = timed(lambda: (raster_ecc(z, th, 1)[1], raster_ecc(z, th, 2)[1]))
    print(f"  ours, both connectivities                            {t_ours:7.2f} s")
    try:
        from skimage.measure import euler_number
    except ImportError:
        print("  scikit-image not installed: skipped")
        return
    pick = np.linspace(0, 400, sk_thresholds).round().astype(int)
    tot = 0.0
    for conn, mine in ((1, r4), (2, r8)):
        t = time.perf_counter()
        vals = [euler_number(z <= th[k], connectivity=conn) for k in pick]
        dt = time.perf_counter() - t
        tot += dt / len(pick) * 401
        assert vals == mine[pick].tolist(), f"raster ECC mismatch (connectivity {conn})"
        print(f"  skimage connectivity={conn}: {dt / len(pick):.3f} s per threshold -> "
              f"~{dt / len(pick) * 401:.1f} s for 401 (agrees at {len(pick)} thresholds)")
    print(f"  speed-up over per-threshold skimage (both): x{tot / t_ours:.0f}")
    print(f"  load average now {os.getloadavg()[0]:.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--faces", type=float, default=1e7)
    ap.add_argument("--gudhi-faces", type=float, default=1e6)
    ap.add_argument("--pixels", type=float, default=1e7)
    ap.add_argument("--skimage-thresholds", type=int, default=5)
    ap.add_argument("--terrain", choices=["jacksboro", "random-walk", "both"], default="both")
    a = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)
    print(f"MALLOC_MMAP_MAX_={os.environ.get('MALLOC_MMAP_MAX_', '(unset)')}, "
          f"numpy {np.__version__}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f} (wall times stretch when other jobs share the cores; "
          "cpu times do not)")
    kinds = ["jacksboro", "random-walk"] if a.terrain == "both" else [a.terrain]
    for i, kind in enumerate(kinds):
        bench_tin(a.faces, a.gudhi_faces if i == 0 else 0, kind)
    if a.pixels > 0:
        bench_raster(a.pixels, a.skimage_thresholds)


if __name__ == "__main__":
    main()
