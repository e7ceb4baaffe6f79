"""Element geometry of geographic meshes on the sphere: unit vectors, not a lon/lat plane.

A lon/lat plane is a chart that breaks at the poles (a pole is a line in it, the faces
around it look folded) and distorts angles as the latitude grows. Here every vertex is a
unit vector ``p = (cos lat cos lon, cos lat sin lon, sin lat)`` and every edge the great
circle arc between its ends, which is what a model on the sphere computes with:

- orientation: the sign of the triple product ``det[a, b, c] = a . (b x c)`` (positive:
  counter-clockwise seen from outside the globe); a float filter decides it, and faces
  inside the filter's error bound are re-evaluated in exact rational arithmetic on the
  same (floating-point) unit vectors;
- angles: between the great circles at each corner, ``atan2(|det|, u.w - |u|^2 |w|^2 / 4)``
  with ``u``, ``w`` the chords from the corner (the angle between the normals ``a x b`` and
  ``a x c``, written in differences so that small faces lose no digits);
- area: the spherical excess, ``tan(E/2) = det / (1 + a.b + b.c + c.a)`` (Van Oosterom and
  Strackee 1983), times R^2, signed by orientation;
- q and 2r/R: of the chord triangle (the flat triangle on the three unit vectors), which
  for any mesh element is the spherical one to within its excess.

The plan-view embedding test (G406) also lives on the sphere: ``sphere_certificate`` is a
covering argument with solid angles (exact up to float rounding of sums of integers times
4 pi), and ``overlapping_face_pairs_sphere`` runs the planar pairwise test in the six
gnomonic charts of a cube (a gnomonic projection maps great circles to straight lines, so
a spherical triangle is a straight triangle there).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from .geometry import BLOCK
from .geometry.embedding import (
    EmbeddingCertificate,
    _cycle_order,
    dominant_orientation,
    faces_near,
    overlapping_face_pairs,
    simple_loops,
)
from .geometry.frames import EARTH_RADIUS_M
from .geometry.measures import FaceGeometry

_EPS = np.finfo(np.float64).eps / 2
_FOUR_PI = 4.0 * np.pi
# every point of a cube chart's core is within 54.74 degrees of its axis and every point of
# a face within its longest edge of each corner, so faces with edges under 35.26 degrees of
# arc lie in the hemisphere of every chart they meet; larger ones are declined, not missed
MAX_CHART_CHORD = 0.6  # chord of 34.9 degrees of arc


def _cos_sin_deg(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of angles in degrees, exact at multiples of 90 (so the poles are one
    point and the equator has z = 0 whatever the longitude convention)."""
    r = np.radians(a)
    cos, sin = np.cos(r), np.sin(r)
    q = np.mod(a, 90.0) == 0
    if q.any():
        k = (np.round(np.mod(a[q], 360.0) / 90.0).astype(np.int64)) % 4
        cos[q] = np.array([1.0, 0.0, -1.0, 0.0])[k]
        sin[q] = np.array([0.0, 1.0, 0.0, -1.0])[k]
    return cos, sin


def unit_vectors(lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
    """(N, 3) unit vectors of longitudes/latitudes in degrees."""
    cl, sl = _cos_sin_deg(np.asarray(lon, np.float64))
    cp, sp = _cos_sin_deg(np.asarray(lat, np.float64))
    return np.column_stack([cp * cl, cp * sl, sp])


def _det_exact(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> int:
    """Exact sign of det[a, b, c] for float 3-vectors (rational arithmetic)."""
    ax, ay, az = (Fraction(float(t)) for t in a)
    bx, by, bz = (Fraction(float(t)) for t in b)
    cx, cy, cz = (Fraction(float(t)) for t in c)
    d = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return (d > 0) - (d < 0)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def face_geometry_sphere(p: np.ndarray, faces: np.ndarray, block: int = BLOCK,
                         dtype: type = np.float32) -> FaceGeometry:
    """Per-face measures on the sphere (see the module docstring) from unit vectors ``p``.

    ``area`` is in square metres (R = EARTH_RADIUS_M); ``orient`` is the exact sign of the
    triple product of the (rounded) unit vectors, 0 only when they are exactly coplanar
    with the centre (on one great circle) or two coincide. ``solid_angle_sum`` is the
    float64 sum of the signed solid angles (G406's certificate)."""
    m = len(faces)
    out = FaceGeometry(*(np.empty(m, dtype) for _ in range(5)), np.empty(m, np.int8),
                       mode="plan")
    r2 = EARTH_RADIUS_M * EARTH_RADIUS_M
    px, py, pz = (np.ascontiguousarray(p[:, k]) for k in range(3))
    n_exact = 0
    total = 0.0
    for start in range(0, m, block):
        s = slice(start, min(start + block, m))
        i0, i1, i2 = faces[s].T.astype(np.intp)
        ax, ay, az = px[i0], py[i0], pz[i0]
        ux, uy, uz = px[i1] - ax, py[i1] - ay, pz[i1] - az
        wx, wy, wz = px[i2] - ax, py[i2] - ay, pz[i2] - az
        t1, t2 = uy * wz, uz * wy
        t3, t4 = uz * wx, ux * wz
        t5, t6 = ux * wy, uy * wx
        nx, ny, nz = t1 - t2, t3 - t4, t5 - t6
        det = ax * nx + ay * ny + az * nz  # = det[a, b, c]
        # float filter: a generous multiple of the rounding in the chords, the cross
        # product and the dot (each term bounded by |a_i| |u_j| |w_k|)
        perm = (np.abs(ax) * (np.abs(t1) + np.abs(t2)) + np.abs(ay) * (np.abs(t3) + np.abs(t4))
                + np.abs(az) * (np.abs(t5) + np.abs(t6)))
        o = np.sign(det).astype(np.int8)
        unsure = np.flatnonzero(np.abs(det) <= 16.0 * _EPS * perm)
        for k in unsure.tolist():
            j = start + k
            o[k] = _det_exact(p[faces[j, 0]], p[faces[j, 1]], p[faces[j, 2]])
        n_exact += len(unsure)
        vx, vy, vz = wx - ux, wy - uy, wz - uz
        du = ux * ux + uy * uy + uz * uz
        dw = wx * wx + wy * wy + wz * wz
        dv = vx * vx + vy * vy + vz * vz
        uw = ux * wx + uy * wy + uz * wz
        uv = ux * vx + uy * vy + uz * vz
        wv = wx * vx + wy * vy + wz * vz
        ad = np.abs(det)
        ang = np.arctan2(ad, uw - du * dw * 0.25)
        lo, hi = ang, ang.copy()
        ang = np.arctan2(ad, -uv - du * dv * 0.25)
        np.minimum(lo, ang, out=lo)
        np.maximum(hi, ang, out=hi)
        ang = np.arctan2(ad, wv - dw * dv * 0.25)
        np.minimum(lo, ang, out=lo)
        np.maximum(hi, ang, out=hi)
        ssum = du + dw + dv
        excess = 2.0 * np.arctan2(det, 4.0 - 0.5 * ssum)
        excess[o == 0] = 0.0
        total += float(excess.sum())
        out.orient[s] = o
        out.area[s] = excess * r2
        out.min_angle[s] = np.degrees(lo)
        out.max_angle[s] = np.degrees(hi)
        cross = np.sqrt(nx * nx + ny * ny + nz * nz)  # twice the chord triangle's area
        with np.errstate(invalid="ignore", divide="ignore"):
            q = 2.0 * np.sqrt(3.0) * cross / ssum
            la, lb, lc = np.sqrt(du), np.sqrt(dw), np.sqrt(dv)
            rr = 4.0 * cross * cross / ((la + lb + lc) * la * lb * lc)
        q[ssum == 0] = 0.0
        rr[~np.isfinite(rr)] = 0.0
        out.q[s] = q
        out.radius_ratio[s] = np.minimum(rr, 1.0)
    out.exact_evaluations = n_exact
    out.solid_angle_sum = total
    return out


def _excess(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    u, w, v = b - a, c - a, c - b
    det = _dot(a, np.cross(u, w))
    return 2.0 * np.arctan2(det, 4.0 - 0.5 * (_dot(u, u) + _dot(w, w) + _dot(v, v)))


# --- the covering certificate ------------------------------------------------------------
def _rings(he_start: np.ndarray, he_end: np.ndarray, n_vertices: int
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | str:
    """Boundary half-edges grouped into loops: (order, ring index of each ordered half-edge,
    ring starts) or the reason they do not form disjoint loops."""
    nb = len(he_start)
    out_deg = np.bincount(he_start, minlength=n_vertices)
    in_deg = np.bincount(he_end, minlength=n_vertices)
    if (out_deg > 1).any() or (in_deg != out_deg).any():
        return "boundary vertices are not on exactly one loop"
    out_of = np.full(n_vertices, -1, np.int64)
    out_of[he_start] = np.arange(nb)
    lab, pos = _cycle_order(out_of[he_end])
    order = np.lexsort((pos, lab))
    ring_of = lab[order]
    starts = np.flatnonzero(np.append(True, ring_of[1:] != ring_of[:-1]))
    ring_idx = np.repeat(np.arange(len(starts)), np.diff(np.append(starts, nb)))
    if (np.bincount(ring_idx) < 3).any():
        return "a boundary loop has fewer than 3 edges"
    return order, ring_idx, starts


def _chart_coordinates(p: np.ndarray, axis: int, sign: int) -> tuple[np.ndarray, np.ndarray]:
    """Gnomonic coordinates of ``p`` in the cube chart (axis, sign), and whether each point
    lies in that chart's open hemisphere (others get NaN)."""
    h = sign * p[:, axis]
    ok = h > 0
    j, k = [(1, 2), (2, 0), (0, 1)][axis]
    with np.errstate(invalid="ignore", divide="ignore"):
        xy = np.column_stack([p[:, j] / h, p[:, k] / h])
    xy[~ok] = np.nan
    return xy, ok


CHARTS = [(axis, sign) for axis in range(3) for sign in (1, -1)]
_CORE = 1.0 + 1e-9  # the cube face, slightly enlarged: every point is in one chart's core


def _in_core(xy_items: np.ndarray) -> np.ndarray:
    """Whether items ((K, n, 2) chart coordinates, all finite) have a bounding box that
    meets the chart's core square."""
    lo, hi = xy_items.min(axis=1), xy_items.max(axis=1)
    return (lo <= _CORE).all(axis=1) & (hi >= -_CORE).all(axis=1)


def boundary_crossings(p: np.ndarray, seg_a: np.ndarray, seg_b: np.ndarray) -> int:
    """Number of pairs of boundary arcs (``seg_a[i]`` to ``seg_b[i]``, vertex positions) that
    meet other than at the vertex two consecutive arcs share: the loops are simple and
    pairwise disjoint iff it is 0. Tested in the cube charts with shapely."""
    import shapely

    found: set[tuple[int, int]] = set()
    for axis, sign in CHARTS:
        xy, ok = _chart_coordinates(p, axis, sign)
        sel = np.flatnonzero(ok[seg_a] & ok[seg_b])
        if len(sel) == 0:
            continue
        seg = np.stack([xy[seg_a[sel]], xy[seg_b[sel]]], axis=1)
        keep = _in_core(seg)
        sel, seg = sel[keep], seg[keep]
        lines = shapely.linestrings(seg.reshape(-1, 2), indices=np.repeat(np.arange(len(sel)), 2))
        i, j = shapely.STRtree(lines).query(lines, predicate="intersects")
        m = i < j
        i, j = sel[i[m]], sel[j[m]]
        share = ((seg_a[i] == seg_a[j]) | (seg_a[i] == seg_b[j]) | (seg_b[i] == seg_a[j])
                 | (seg_b[i] == seg_b[j]))
        # arcs that share their vertex only meet there unless one folds back on the other
        ia, ib = i[share], j[share]
        if len(ia):
            shared = np.where((seg_a[ia] == seg_a[ib]) | (seg_a[ia] == seg_b[ib]),
                              seg_a[ia], seg_b[ia])
            o1 = np.where(seg_a[ia] == shared, seg_b[ia], seg_a[ia])
            o2 = np.where(seg_a[ib] == shared, seg_b[ib], seg_a[ib])
            pc, p1, p2 = p[shared], p[o1], p[o2]
            coplanar = _dot(pc, np.cross(p1, p2)) == 0
            fold = coplanar & (_dot(p1 - pc, p2 - pc) > 0)
            found.update(zip(ia[fold].tolist(), ib[fold].tolist(), strict=True))
        found.update(zip(i[~share].tolist(), j[~share].tolist(), strict=True))
    return len(found)


def sphere_certificate(p: np.ndarray, solid_angle_sum: float, orient: np.ndarray,
                       he_start: np.ndarray, he_end: np.ndarray,
                       interior_ok: bool) -> EmbeddingCertificate:
    """Certificate that no two faces overlap on the sphere.

    Argument: let every face have the same orientation (say positive) on a consistently
    oriented manifold, and let ``n(y)`` count the faces over a point ``y`` of the sphere.
    Across an interior edge ``n`` does not change; across a boundary arc it drops by one
    from the faces' side to the other. If the boundary loops ``L_i`` are simple and
    pairwise disjoint, and ``D_i`` is the region on the far side of ``L_i``, then
    ``n(y) + #{i : y in D_i}`` changes nowhere, so it is a constant ``c`` and, integrating
    over the sphere, ``4 pi c = (sum of the faces' solid angles) + sum_i area(D_i)``. Then
    ``n <= c`` everywhere: ``c = 1`` certifies the embedding. ``c`` is an integer computed
    from floating-point sums whose error is many orders below 2 pi, so rounding it is
    exact. A closed surface (no loops) is covered once iff the solid angles sum to 4 pi.
    ``solid_angle_sum`` is that sum over the faces (``FaceGeometry.solid_angle_sum``).

    ``area(D_i)`` comes from the loop's fan of solid angles from its centroid: the fan is
    the area on the faces' side up to a multiple of 4 pi, so modulo 4 pi it is exact.
    Loop simplicity and disjointness are tested in the cube's gnomonic charts.
    """
    if not interior_ok:
        return EmbeddingCertificate(False, "the mesh is not a consistently oriented manifold")
    sign, problem = dominant_orientation(orient)
    if sign < 0:
        he_start, he_end = he_end, he_start
    total = sign * solid_angle_sum
    holes = 0.0
    n_rings = 0
    if len(he_start):
        rings = _rings(he_start, he_end, len(p))
        if isinstance(rings, str):
            return EmbeddingCertificate(False, rings)
        order, ring_idx, starts = rings
        n_rings = len(starts)
        if boundary_crossings(p, he_start, he_end):
            return EmbeddingCertificate(False, "boundary loops cross or touch on the sphere",
                                        n_rings)
        a = he_start[order]
        b = he_end[order]
        centre = np.zeros((n_rings, 3))
        np.add.at(centre, ring_idx, p[a])
        norm = np.linalg.norm(centre, axis=1)
        centre = np.where(norm[:, None] > 1e-6, centre / np.maximum(norm, 1e-300)[:, None],
                          [[0.0, 0.0, 1.0]])
        apex = centre[ring_idx]
        fan = np.bincount(ring_idx, weights=_excess(apex, p[a], p[b]), minlength=n_rings)
        near_side = np.mod(fan, _FOUR_PI)  # the area on the faces' side of each loop
        if ((near_side < 1e-12) | (near_side > _FOUR_PI - 1e-12)).any():
            return EmbeddingCertificate(False, "a boundary loop encloses no area on one side",
                                        n_rings)
        holes = float((_FOUR_PI - near_side).sum())
    c = (total + holes) / _FOUR_PI
    cover = round(c)
    if abs(c - cover) > 1e-6:
        return EmbeddingCertificate(False, f"the covering number {c:.9f} is not an integer",
                                    n_rings)
    if problem is not None:
        return EmbeddingCertificate(False, problem, n_rings, localizable=cover == 1)
    if cover != 1:
        return EmbeddingCertificate(False, f"the faces cover the sphere {cover} times "
                                    "(solid angles plus the areas beyond the boundary loops)",
                                    n_rings)
    where = (f"inside {simple_loops(n_rings)}" if n_rings else
             "closed surface whose solid angles sum to 4 pi")
    return EmbeddingCertificate(True, f"consistently oriented faces on the sphere, {where}: "
                                "every point of the sphere is covered at most once", n_rings)


# --- pairwise search in the cube charts ---------------------------------------------------
def overlapping_face_pairs_sphere(p: np.ndarray, faces: np.ndarray,
                                  candidates: np.ndarray,
                                  minority: np.ndarray | None = None
                                  ) -> tuple[np.ndarray, np.ndarray] | str:
    """All pairs (i < j, face positions) among ``candidates`` whose spherical triangles'
    interiors meet, or the reason the search does not apply. With ``minority`` (faces of
    the minority orientation) only faces near them are searched (see
    ``EmbeddingCertificate.localizable``).

    Each pair that meets does so at a point in some chart's core square, and both faces
    lie in that chart's hemisphere when faces are smaller than ``MAX_CHART_CHORD``; there
    the spherical triangles are straight ones, so the planar exact-zero test applies.
    """
    f = faces[candidates]
    pa, pb, pc = p[f[:, 0]], p[f[:, 1]], p[f[:, 2]]
    chord = np.sqrt(np.maximum(np.maximum(_dot(pb - pa, pb - pa), _dot(pc - pa, pc - pa)),
                               _dot(pc - pb, pc - pb)))
    if len(chord) and float(chord.max()) > MAX_CHART_CHORD:
        return (f"a face spans more than {np.degrees(2 * np.arcsin(MAX_CHART_CHORD / 2)):.0f} "
                "degrees of arc")
    out: list[np.ndarray] = []
    for axis, sign in CHARTS:
        xy, ok = _chart_coordinates(p, axis, sign)
        inside = ok[f].all(axis=1)
        sel = np.flatnonzero(inside)
        if len(sel) == 0:
            continue
        corners = xy[f[sel]]
        keep = _in_core(corners)
        sel = sel[keep]
        if minority is not None:
            tgt = np.flatnonzero(np.isin(candidates[sel], minority))
            if len(tgt) == 0:
                continue
            sel = sel[faces_near(xy, f[sel], tgt)]
        if len(sel) < 2:
            continue
        a, b = overlapping_face_pairs(xy[f[sel]])
        out.append(np.column_stack([candidates[sel[a]], candidates[sel[b]]]))
    if not out:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pairs = np.concatenate(out).astype(np.int64)
    lo, hi = pairs.min(axis=1), pairs.max(axis=1)
    key = np.unique(lo * (int(hi.max(initial=0)) + 1) + hi)
    k = int(hi.max(initial=0)) + 1
    return key // k, key % k
