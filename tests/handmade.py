"""Tiny hand-made meshes with answers worked out by hand (see each docstring)."""

from __future__ import annotations

import numpy as np

from tinvalidate import TriMesh


def square() -> TriMesh:
    """Unit square, two triangles: V=4, E=5, F=2, chi=1, one boundary loop of 4 edges."""
    v = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    return TriMesh(v, [(0, 1, 2), (0, 2, 3)])


def fan(n: int = 6) -> TriMesh:
    """A closed fan of n triangles round vertex 0: V=n+1, E=2n, F=n, chi=1; d(0)=t(0)=n."""
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = np.vstack([[0, 0, 0], np.column_stack([np.cos(ang), np.sin(ang), np.zeros(n)])])
    f = [(0, 1 + i, 1 + (i + 1) % n) for i in range(n)]
    return TriMesh(v, f)


def annulus() -> TriMesh:
    """Square with a square hole: outer ring 0-3, inner ring 4-7, 8 faces.

    V=8, E=16, F=8, chi=0, two boundary loops, one hole.
    """
    v = [(0, 0, 0), (3, 0, 0), (3, 3, 0), (0, 3, 0), (1, 1, 0), (2, 1, 0), (2, 2, 0), (1, 2, 0)]
    f = []
    for i in range(4):
        j = (i + 1) % 4
        f += [(i, j, 4 + j), (i, 4 + j, 4 + i)]
    return TriMesh(v, f)


def two_squares() -> TriMesh:
    """Two disjoint unit squares: chi=2, two components, no holes."""
    a = square()
    v = np.vstack([a.vertices, a.vertices + np.array([5.0, 0.0, 0.0])])
    return TriMesh(v, np.vstack([a.faces, a.faces + 4]))


def bowtie() -> TriMesh:
    """Two triangles meeting only at vertex 0: V=5, E=6, F=2, chi=1; vertex 0 has 2 fans
    and 4 boundary edges; one component (through the shared vertex), two boundary loops."""
    v = [(0, 0, 0), (1, 0.5, 0), (1, -0.5, 0), (-1, -0.5, 0), (-1, 0.5, 0)]
    return TriMesh(v, [(0, 2, 1), (0, 4, 3)])


def fin() -> TriMesh:
    """Three triangles on the edge (0, 1): that edge has 3 faces. V=5, E=7, F=3, chi=1."""
    v = [(0, 0, 0), (1, 0, 0), (0.5, 1, 0), (0.5, -1, 0), (0.5, 0, 1)]
    return TriMesh(v, [(0, 1, 2), (1, 0, 3), (0, 1, 4)])


def grid(nr: int = 4, nc: int = 4) -> TriMesh:
    """nr x nc vertex grid, main diagonals, counter-clockwise: chi=1."""
    from tinvalidate.triangulate import grid_tin

    z = np.zeros((nr, nc))
    v, f = grid_tin(z, np.arange(nc, dtype=float), np.arange(nr, dtype=float)[::-1], "main")
    return TriMesh(v, f)


def holed_grid() -> TriMesh:
    """A 6 x 6-vertex grid with one cell removed: chi = 0, one hole, two boundary loops."""
    from tinvalidate.triangulate import grid_faces

    x, y = np.meshgrid(np.arange(6.0), np.arange(6.0))
    v = np.column_stack([x.ravel(), y.ravel(), np.sin(x.ravel())])
    valid = np.ones((5, 5), bool)
    valid[2, 2] = False
    f = grid_faces((6, 6), np.ones((5, 5), bool))[np.repeat(valid.ravel(), 2)]
    return TriMesh(v, f, coordinates="projected")


def flipped_face() -> tuple[TriMesh, int]:
    """4x4 grid with the first face of the centre cell reversed; all three of its edges are
    interior, so M203 finds exactly 3 edges. Returns (mesh, flipped face index)."""
    g = grid(4, 4)
    f = g.faces.copy()
    k = 2 * (1 * 3 + 1)  # cell (row 1, col 1), first triangle
    f[k] = f[k][::-1]
    return TriMesh(g.vertices, f), k


def moebius(n: int = 6) -> TriMesh:
    """A Möbius strip of n quads: top t_i = i, bottom b_i = n + i, the last quad glued with
    a twist (t_{n-1} to b_0, b_{n-1} to t_0). Every edge is manifold; exactly one edge,
    (t_0, b_0), is traversed in the same direction by both faces. chi = 0, one boundary
    loop, so 2C - L - chi = 1 (not a planar patch)."""
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    top = np.column_stack([np.cos(ang), np.sin(ang), np.full(n, 0.2)])
    bot = np.column_stack([1.5 * np.cos(ang), 1.5 * np.sin(ang), np.full(n, -0.2)])
    v = np.vstack([top, bot])
    f = []
    for i in range(n - 1):
        t0, b0, t1, b1 = i, n + i, i + 1, n + i + 1
        f += [(t0, b0, b1), (t0, b1, t1)]
    t0, b0, t1, b1 = n - 1, 2 * n - 1, n, 0  # twist: next top is b_0, next bottom is t_0
    f += [(t0, b0, b1), (t0, b1, t1)]
    return TriMesh(v, f)


def double_cone() -> TriMesh:
    """Two closed fans (4 triangles each) sharing only their apex 0, no boundary at 0:
    vertex 0 has 2 fans although it has no boundary edge (a link of two cycles). The
    rims 1-4 and 5-8 are boundary loops. chi = 9 - 16 + 8 = 1."""
    ring = [(1, 0, 1), (0, 1, 1), (-1, 0, 1), (0, -1, 1)]
    v = [(0, 0, 0), *ring, *[(x, y, -1) for x, y, _ in ring]]
    f = [(0, 1 + i, 1 + (i + 1) % 4) for i in range(4)]
    f += [(0, 5 + (i + 1) % 4, 5 + i) for i in range(4)]
    return TriMesh(v, f)


def write_ugrid(path, xy: np.ndarray, tris: np.ndarray, bnd: list[tuple[int, int]] | None = None,
                x_attrs: dict | None = None, y_attrs: dict | None = None, *, start: int = 1,
                fill: int | None = None, z: np.ndarray | None = None,
                z_attrs: dict | None = None, face_dimension: bool = False) -> None:
    """A UGRID NetCDF file (scipy's netcdf3 writer): a ``mesh2d`` topology with node
    coordinates ``x``, ``y`` (with ``x_attrs``/``y_attrs`` as their attributes), faces from
    the 0-based rows of ``tris`` counted from ``start_index`` ``start`` (rows wider than 3
    are quads or padded: a negative entry is written as the ``_FillValue`` ``fill``), with
    ``z`` a node variable ``node_z`` (attributes ``z_attrs``), with ``face_dimension`` that
    attribute, and, with ``bnd``, 1-based boundary edges ``bnd`` as its
    ``boundary_node_connectivity``."""
    from scipy.io import netcdf_file

    tris = np.asarray(tris)
    with netcdf_file(str(path), "w") as f:
        f.createDimension("nNodes", len(xy))
        f.createDimension("nFaces", len(tris))
        width = "Three" if tris.shape[1] == 3 else "nMax"
        f.createDimension(width, tris.shape[1])
        m = f.createVariable("mesh2d", "i", ())
        m.cf_role, m.topology_dimension = "mesh_topology", 2
        m.node_coordinates, m.face_node_connectivity = "x y", "faces"
        if face_dimension:
            m.face_dimension = "nFaces"
        for name, col, attrs in (("x", 0, x_attrs), ("y", 1, y_attrs)):
            v = f.createVariable(name, "d", ("nNodes",))
            v[:] = xy[:, col]
            for key, value in (attrs or {}).items():
                setattr(v, key, value)
        if z is not None:
            v = f.createVariable("node_z", "d", ("nNodes",))
            v[:] = z
            for key, value in (z_attrs or {}).items():
                setattr(v, key, value)
        c = f.createVariable("faces", "i", ("nFaces", width))
        if fill is not None:
            c._FillValue = fill
        c.start_index = start
        c[:] = np.where(tris >= 0, tris + start, fill if fill is not None else -1)
        if bnd is not None:
            f.createDimension("nBnd", len(bnd))
            f.createDimension("Two", 2)
            m.boundary_node_connectivity = "bnd"
            b = f.createVariable("bnd", "i", ("nBnd", "Two"))
            b.start_index = 1
            b[:] = np.array(bnd) + 1
