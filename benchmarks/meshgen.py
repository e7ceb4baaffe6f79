"""Benchmark meshes shared by the scripts in this folder.

``unstructured(n_vertices)`` is a coastal-like unstructured TIN: a Delaunay triangulation
(Qhull) of points whose density grows 100-fold towards a winding "coastline" (as ADCIRC/SCHISM
meshes refine towards the shore), on a square with evenly spaced points along its sides (so
the hull has no slivers), bathymetry deepening away from the coast, and - like a mesh that
went through a generator and an editor - vertices and faces in random order
(``order="random"``), or in the generator's spatial order (``order="sorted"``: vertices by
x then y). ``grid(nr, nc)`` is the grid TIN of the other benchmarks. Both are deterministic
for a given seed; ``write_fort14`` writes either as a fort.14 with the project's writer, and
``square_boundaries`` gives the unstructured mesh the boundary section a coastal fort.14 has
(an open boundary along the east side, a mainland boundary around the other three), so the
boundary layer runs on it as it does on a real grid.

Run ``python benchmarks/meshgen.py N out.14 [--boundaries]`` to write one.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def grid(nr: int, nc: int) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a grid TIN with ``(nr - 1) * (nc - 1) * 2`` faces."""
    from tinvalidate.triangulate import grid_faces

    x = np.arange(nc, dtype=float)
    y = np.arange(nr, dtype=float)[::-1]
    xx, yy = np.meshgrid(x, y)
    z = np.sin(xx / 50) + np.cos(yy / 70)
    v = np.column_stack([xx.ravel(), yy.ravel(), z.ravel()])
    return v, grid_faces((nr, nc), np.ones((nr - 1, nc - 1), bool))


def _coast_distance(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Vertical distance to the coastline y = 0.55 + 0.12 sin(5 pi x) + 0.04 sin(23 x)."""
    return np.abs(y - (0.55 + 0.12 * np.sin(5 * np.pi * x) + 0.04 * np.sin(23.0 * x)))


def unstructured(n_vertices: int, seed: int = 0, order: str = "random") -> tuple[
        np.ndarray, np.ndarray]:
    """(vertices, faces) of the coastal-like unstructured TIN described above, with about
    ``n_vertices`` vertices and twice as many faces (coordinates in metres, 100 km square)."""
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(seed)
    n_side = max(4, int(np.sqrt(n_vertices) / 2))
    t = np.linspace(0.0, 1.0, n_side, endpoint=False)
    side = np.concatenate([np.column_stack([t, np.zeros_like(t)]),
                           np.column_stack([np.ones_like(t), t]),
                           np.column_stack([1 - t, np.ones_like(t)]),
                           np.column_stack([np.zeros_like(t), 1 - t])])
    want = n_vertices - len(side)
    pts: list[np.ndarray] = []
    got = 0
    while got < want:  # rejection sampling: density 1 / (d + 0.01), 100x finer at the coast
        p = rng.random((2 * want, 2))
        keep = rng.random(len(p)) < 0.01 / (_coast_distance(p[:, 0], p[:, 1]) + 0.01)
        p = p[keep]
        inside = (p > 1e-6).all(axis=1) & (p < 1 - 1e-6).all(axis=1)
        pts.append(p[inside][: want - got])
        got += len(pts[-1])
    xy = np.concatenate([side, *pts]) * 100_000.0
    tri = Delaunay(xy, qhull_options="Qbb Qc Qz Q12").simplices.astype(np.int64)
    used = np.zeros(len(xy), bool)
    used[tri.reshape(-1)] = True  # Qhull drops nothing here, but be safe
    remap = np.cumsum(used) - 1
    xy, tri = xy[used], remap[tri]
    d = _coast_distance(xy[:, 0] / 1e5, xy[:, 1] / 1e5)
    z = -(2.0 + 3000.0 * d ** 1.5) + 5.0 * np.sin(xy[:, 0] / 700.0)
    v = np.column_stack([xy, z])
    # counter-clockwise faces, as mesh generators write them
    a, b, c = v[tri[:, 0], :2], v[tri[:, 1], :2], v[tri[:, 2], :2]
    cw = ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
          - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    if order == "sorted":
        perm = np.lexsort((v[:, 1], v[:, 0]))
        fperm = None
    elif order == "random":
        perm = rng.permutation(len(v))
        fperm = rng.permutation(len(tri))
    else:
        raise ValueError(f"order must be 'random' or 'sorted', not {order!r}")
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    v, tri = v[perm], inv[tri]
    key = fperm if fperm is not None else np.argsort(tri.min(axis=1), kind="stable")
    tri = tri[key]
    return v, tri


def mesh_files(kind: str, rows: int, cols: int, folder: str) -> tuple[str, str]:
    """Paths of ``.npy`` files (vertices, faces) of ``grid(rows, cols)`` or, for ``kind``
    ``"unstructured"``, of ``unstructured(rows * cols)`` in ``folder``, built if missing (the
    unstructured mesh takes minutes to triangulate at 5M vertices)."""
    import os

    tag = f"{kind}-{rows}x{cols}"
    vp, fp = os.path.join(folder, f"{tag}-v.npy"), os.path.join(folder, f"{tag}-f.npy")
    if not (os.path.exists(vp) and os.path.exists(fp)):
        v, f = grid(rows, cols) if kind == "grid" else unstructured(rows * cols)
        np.save(vp, v)
        np.save(fp, f)
    return vp, fp


def square_boundaries(v: np.ndarray):
    """The boundary section of ``unstructured``'s square, as an ADCIRC modeller declares a
    coastal domain: open boundary 1 along the east side (x = 100 km, south to north, both
    corners included), land boundary 1 of type 20 (mainland, natural) from the north-east
    corner counter-clockwise round the other three sides back to the south-east corner, so
    every boundary edge is declared once. Found from the coordinates (the sides' points lie
    exactly on the square, every other point strictly inside), so any vertex order works."""
    from tinvalidate.boundaries import BoundaryDeclarations, BoundarySegment

    x, y = v[:, 0], v[:, 1]
    side = 100_000.0
    east = np.flatnonzero(x == side)
    east = east[np.argsort(y[east])]
    north = np.flatnonzero((y == side) & (x < side))
    west = np.flatnonzero((x == 0.0) & (y < side))
    south = np.flatnonzero((y == 0.0) & (x > 0.0) & (x < side))
    land = np.concatenate([[east[-1]], north[np.argsort(-x[north])], west[np.argsort(-y[west])],
                           south[np.argsort(x[south])], [east[0]]])
    return BoundaryDeclarations(
        open=[BoundarySegment("open", 1, None, east.astype(np.int64), 0)],
        land=[BoundarySegment("land", 1, 20, land.astype(np.int64), 0)],
        neta=len(east), nvel=len(land), neta_line=0, nvel_line=0)


def write_fort14(path: str, v: np.ndarray, f: np.ndarray, title: str = "benchmark",
                 boundaries: bool = False) -> int:
    """Write (v, f) as a fort.14, with ``square_boundaries`` when ``boundaries`` (else no
    boundary section); returns the file size in bytes."""
    from tinvalidate.io.writers import fort14_text
    from tinvalidate.mesh import TriMesh

    text = fort14_text(TriMesh(v, f), square_boundaries(v) if boundaries else None,
                       title=title)
    with open(path, "w", encoding="ascii") as fh:
        fh.write(text)
    return len(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("n_vertices", type=int)
    ap.add_argument("out")
    ap.add_argument("--order", choices=["random", "sorted"], default="random")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--boundaries", action="store_true",
                    help="add the boundary section of square_boundaries")
    a = ap.parse_args(argv)
    v, f = unstructured(a.n_vertices, a.seed, a.order)
    size = write_fort14(a.out, v, f, boundaries=a.boundaries)
    print(f"{a.out}: {len(v)} vertices, {len(f)} faces, {size / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
