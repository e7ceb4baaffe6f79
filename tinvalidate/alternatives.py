"""Alternative triangulations of an arbitrary TIN's own points, for ECC ensembles.

A raster source has its four diagonal rules; an arbitrary TIN has no such family, so the
ensemble is built from the same vertices (same elevations) with other connectivity:

- ``delaunay``: the Delaunay triangulation of the plan-view points (``scipy.spatial``),
  clipped to the mesh's own domain (a triangle is kept when its centroid falls inside some
  mesh face) so that concave coasts and islands are not bridged by hull triangles;
- ``lawson``: the mesh itself with every flippable non-Delaunay edge flipped (Lawson's
  algorithm, in vectorised rounds of independent flips), which keeps the mesh's boundary and
  holes and only changes interior diagonals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh import TriMesh
from .topology import edge_incidence, twin_pairs


@dataclass
class Alternative:
    """One alternative triangulation and how it was obtained."""

    name: str
    mesh: TriMesh
    note: str


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    return ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
            - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def incircle(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> tuple[
        np.ndarray, np.ndarray]:
    """``(det, scale)``: ``det > 0`` when ``d`` is inside the circle through the CCW triangle
    ``a, b, c``; ``scale`` is the sum of the absolute terms, for a relative tolerance."""
    ad, bd, cd = a - d, b - d, c - d
    la, lb, lc = (ad ** 2).sum(1), (bd ** 2).sum(1), (cd ** 2).sum(1)
    t1 = la * (bd[:, 0] * cd[:, 1] - bd[:, 1] * cd[:, 0])
    t2 = lb * (cd[:, 0] * ad[:, 1] - cd[:, 1] * ad[:, 0])
    t3 = lc * (ad[:, 0] * bd[:, 1] - ad[:, 1] * bd[:, 0])
    scale = (la * (np.abs(bd[:, 0] * cd[:, 1]) + np.abs(bd[:, 1] * cd[:, 0]))
             + lb * (np.abs(cd[:, 0] * ad[:, 1]) + np.abs(cd[:, 1] * ad[:, 0]))
             + lc * (np.abs(ad[:, 0] * bd[:, 1]) + np.abs(ad[:, 1] * bd[:, 0])))
    return t1 + t2 + t3, scale


def lawson_flip(mesh: TriMesh, max_rounds: int = 500, rtol: float = 1e-9) -> tuple[
        TriMesh, int, int]:
    """Flip non-Delaunay interior edges until none is left: ``(mesh, flips, rounds)``.

    An edge with exactly two faces is flipped when the opposite vertex of one face lies
    strictly inside the other's circumcircle (beyond ``rtol`` of the determinant's scale, so
    co-circular quads such as raster cells stay as they are) and the quad is strictly
    convex (the flip keeps the plan view an embedding). Each round flips an independent set
    (no two in one face): an edge is flipped when it has the largest violation in both its
    faces. Boundary, holes and vertex set are untouched.
    """
    xy = mesh.vertices[:, :2]
    f = mesh.faces.copy()
    n = mesh.n_vertices
    total, rounds = 0, 0
    for rounds in range(1, max_rounds + 1):  # noqa: B007 - rounds is reported
        if len(f) == 0:
            break
        inc = edge_incidence(f, n)
        _, h1, h2 = twin_pairs(inc)
        flat = f.reshape(-1)
        f1, s1 = h1 // 3, h1 % 3
        f2, s2 = h2 // 3, h2 % 3
        p, q = flat[h1], f[f1, (s1 + 1) % 3]
        r1, r2 = f[f1, (s1 + 2) % 3], f[f2, (s2 + 2) % 3]
        o1 = _orient(xy[p], xy[q], xy[r1])
        sgn = np.sign(o1)
        det, scale = incircle(xy[p], xy[q], xy[r1], xy[r2])
        viol = sgn * det
        convex = ((_orient(xy[p], xy[q], xy[r2]) * o1 < 0)
                  & (_orient(xy[r1], xy[r2], xy[p]) * _orient(xy[r1], xy[r2], xy[q]) < 0))
        cand = np.flatnonzero((viol > rtol * scale) & convex & (r1 != r2))
        if len(cand) == 0:
            break
        # the flipped edge r1-r2 must not exist already (possible only in a non-embedding)
        lo, hi = np.minimum(r1[cand], r2[cand]), np.maximum(r1[cand], r2[cand])
        ekeys = inc.edges[:, 0] * n + inc.edges[:, 1]
        pos = np.clip(np.searchsorted(ekeys, lo * n + hi), 0, len(ekeys) - 1)
        cand = cand[ekeys[pos] != lo * n + hi]
        if len(cand) == 0:
            break
        prio = np.empty(len(cand), np.int64)
        prio[np.lexsort((cand, viol[cand] / np.maximum(scale[cand], 1e-300)))] = np.arange(
            len(cand))
        best = np.full(len(f), -1, np.int64)
        np.maximum.at(best, f1[cand], prio)
        np.maximum.at(best, f2[cand], prio)
        win = (best[f1[cand]] == prio) & (best[f2[cand]] == prio)
        c = cand[win]
        a, b, u, v = p[c], q[c], r1[c], r2[c]
        f[f1[c]] = np.column_stack([a, v, u])
        f[f2[c]] = np.column_stack([v, b, u])
        total += len(c)
    out = TriMesh(mesh.vertices, f, mesh.vertex_labels, None, mesh.source, mesh.format,
                  mesh.coordinates, mesh.crs)
    return out, total, rounds


def delaunay(mesh: TriMesh, clip: bool = True) -> tuple[TriMesh, str]:
    """Delaunay triangulation of the plan-view points (same vertices and elevations).

    With ``clip`` the triangles whose centroid lies outside the mesh's own faces are
    dropped (via matplotlib's trapezoid-map point location on the mesh); if the mesh is not
    a valid plan triangulation for that, the unclipped hull triangulation is returned and
    the note says so. Points Qhull drops as coincident stay as unused vertices.
    """
    from scipy.spatial import Delaunay, QhullError

    xy = mesh.vertices[:, :2]
    try:
        faces = Delaunay(xy).simplices.astype(np.int64)
    except (QhullError, ValueError) as exc:  # fewer than 3 points, all collinear, ...
        reason = str(exc).splitlines()[0]
        return (TriMesh(mesh.vertices, np.zeros((0, 3), np.int64), mesh.vertex_labels),
                f"no Delaunay triangulation of the plan-view points ({reason})")
    # CCW in plan view
    o = _orient(xy[faces[:, 0]], xy[faces[:, 1]], xy[faces[:, 2]])
    faces[o < 0] = faces[o < 0][:, ::-1]
    note = "Delaunay triangulation of the plan-view points"
    if clip and mesh.n_faces:
        try:
            from matplotlib.tri import Triangulation

            used = np.unique(mesh.faces.reshape(-1))
            t = Triangulation(xy[:, 0], xy[:, 1], mesh.faces)
            cen = xy[faces].mean(axis=1)
            inside = t.get_trifinder()(cen[:, 0], cen[:, 1]) >= 0
            faces = faces[inside & np.all(np.isin(faces, used), axis=1)]
            note += ", clipped to the mesh's domain"
        except (RuntimeError, ValueError) as exc:
            note += f", not clipped (mesh not usable for point location: {exc})"
    return TriMesh(mesh.vertices, faces, mesh.vertex_labels, None, mesh.source,
                   mesh.format, mesh.coordinates, mesh.crs), note


def point_alternatives(mesh: TriMesh, max_rounds: int = 500) -> list[Alternative]:
    """The alternatives used for an arbitrary TIN: clipped Delaunay and Lawson-flipped."""
    d, note = delaunay(mesh)
    lw, flips, rounds = lawson_flip(mesh, max_rounds)
    return [Alternative("delaunay", d, note),
            Alternative("lawson", lw, f"the mesh with {flips} non-Delaunay edges flipped "
                        f"({rounds} rounds)")]
