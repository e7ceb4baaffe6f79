"""Per-face measures: smallest and largest angle, q, radius ratio, signed area, orientation.

Orientation is decided exactly: a floating-point determinant is accepted when it exceeds
Shewchuk's error bound for orient2d, and the few uncertain faces are re-evaluated in exact
rational arithmetic on the same (unwrapped) input coordinates. So "zero area" means the
three input points are exactly collinear, and "inverted" is never a rounding artefact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

import numpy as np

from .._fast import frozen, index_dtype, njit
from . import BLOCK
from . import CHUNK as _CHUNK
from .frames import _DEG, _K, Frame, count_wrapped
from .neighbours import destination_buckets

_EPS = np.finfo(np.float64).eps / 2  # unit roundoff, as in Shewchuk's predicates
_CCW_ERRBOUND_A = (3.0 + 16.0 * _EPS) * _EPS


@dataclass
class FaceGeometry:
    """Per-face measures. Angles in degrees; ``area`` is the signed plan-view area in the
    frame's units squared (positive counter-clockwise), ``orient`` its exact sign."""

    min_angle: np.ndarray
    max_angle: np.ndarray
    q: np.ndarray
    radius_ratio: np.ndarray
    area: np.ndarray
    orient: np.ndarray  # int8: +1 ccw, -1 cw, 0 exactly collinear
    wrapped_faces: int = 0  # faces unwrapped across the antimeridian
    exact_evaluations: int = 0  # faces whose orientation needed exact arithmetic
    mode: str = "plan"
    solid_angle_sum: float | None = None  # steradians, float64 (sphere frame only)


def _det_exact(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """The orient2d determinant in exact rational arithmetic, correctly rounded to float
    (its sign is exact; it is 0.0 only for exactly collinear points, barring underflow)."""
    fx, fy = Fraction(cx), Fraction(cy)
    det = (Fraction(ax) - fx) * (Fraction(by) - fy) - (Fraction(ay) - fy) * (Fraction(bx) - fx)
    if det == 0:
        return 0.0
    f = float(det)
    return f if f != 0.0 else math.copysign(5e-324, det)


def _angles_into(four_a: np.ndarray, dmin: np.ndarray, dmid: np.ndarray, out: FaceGeometry,
                 s: slice) -> None:
    """Smallest and largest angle (degrees) from ``4A`` and the denominators
    ``b^2 + c^2 - a^2`` of the smallest and the middle angle, in float64, stored in ``out``
    at ``s``. One function for the numpy and the numba path, so both give the same values
    (``dmin``/``dmid`` are used as scratch space)."""
    np.arctan2(four_a, dmin, out=dmin)
    np.arctan2(four_a, dmid, out=dmid)
    dmid += dmin
    np.subtract(np.pi, dmid, out=dmid)
    np.multiply(dmin, 180.0 / np.pi, out=out.min_angle[s])
    np.multiply(dmid, 180.0 / np.pi, out=out.max_angle[s])


def _shape_measures(lu: np.ndarray, lw: np.ndarray, lv: np.ndarray, cross_abs: np.ndarray,
                    out: FaceGeometry, s: slice) -> None:
    """Angles, q and 2r/R from the squared edge lengths and |cross| = 2 * area.

    The squared-length arrays are used as scratch space."""
    ssum = lu + lw
    ssum += lv
    lmin = np.minimum(lu, lw)
    np.minimum(lmin, lv, out=lmin)
    lmid = np.maximum(lu, lw)
    np.maximum(lmid, lv, out=lmid)
    lmid += lmin
    np.subtract(ssum, lmid, out=lmid)  # the middle squared length
    four_a = cross_abs + cross_abs
    # tan(angle opposite a) = 4 A / (b^2 + c^2 - a^2): no arccos, no sqrt, exact at 0. The
    # smallest and the middle angle are below 90 degrees; the largest is 180 minus both
    # (accurate near 180, and 180 for every zero-area face)
    lmin *= -2.0
    lmin += ssum
    lmid *= -2.0
    lmid += ssum
    _angles_into(four_a, lmin, lmid, out, s)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.divide(cross_abs, ssum, out=four_a)  # 4 sqrt(3) A / (a^2 + b^2 + c^2)
        q *= 2.0 * np.sqrt(3.0)
        # 2 r / R = 16 A^2 / ((a + b + c) a b c) = 4 cross^2 / ((a + b + c) a b c)
        a, b, c = np.sqrt(lu, out=lu), np.sqrt(lw, out=lw), np.sqrt(lv, out=lv)
        per = a + b
        per += c
        a *= b
        a *= c
        a *= per
        rr = np.multiply(cross_abs, cross_abs, out=b)
        rr *= 4.0
        rr /= a
    np.minimum(rr, 1.0, out=rr)
    bad = ssum == 0  # all three corners at one point
    if bad.any():
        q[bad] = 0.0
    bad = ~np.isfinite(rr)
    if bad.any():
        rr[bad] = 0.0
    out.q[s] = q
    out.radius_ratio[s] = rr


def face_geometry(vertices: np.ndarray, faces: np.ndarray, frame: Frame = Frame(),
                  mode: Literal["plan", "3d"] = "plan", block: int = BLOCK,
                  dtype: type = np.float32, fast: bool | None = None,
                  local: LocalOrder | None = None) -> FaceGeometry:
    """Per-face minimum/maximum angle, q, radius ratio, signed plan area and exact
    orientation of a triangle list.

    Arithmetic is float64; the per-face results are stored as ``dtype`` (float32 by
    default: 7 significant digits are plenty for a quality measure, and at 10 M faces the
    output is half the memory, which on these machines is half the page-fault time).

    ``mode="3d"`` measures angles, q and 2r/R on the 3-D triangles (x, y in the frame's
    metres, z as given); area and orientation always stay plan-view.

    Plan mode on large meshes runs one fused numba loop when numba is installed
    (``tinvalidate[fast]``; ``fast``/``TINVALIDATE_NUMBA`` as for the topology kernels);
    otherwise numpy in blocks of ``block`` faces. Both give the same answers (tested).

    ``local`` (the compiled plan path only): the same faces in a spatially ordered vertex
    numbering (``_renumber.Renumbering``). The loop then runs on that copy, whose corner
    gathers hit the cache (on a mesh in random vertex order they miss it: 2.1 s against
    0.3 s at 10M faces), and the results are scattered back to the file's face order. Every
    face's arithmetic reads the same three coordinates in the same corner order, so the
    arrays are bit for bit those of the plain path (tested).
    """
    from .._fast import HAVE_NUMBA, use_fast

    if frame.system == "geographic" and frame.kind == "sphere":
        if mode == "plan":
            return sphere_face_geometry(vertices, faces, None, block, dtype)
        frame = Frame("geographic", "per-face")  # 3-D shapes: x, y in the per-face frame
    if fast is None:
        fast = use_fast(len(faces))
    if fast and HAVE_NUMBA and mode == "plan" and len(faces):
        if local is not None:
            return _face_geometry_local(vertices, local, frame, dtype)
        return _face_geometry_numba(vertices[:, 0], vertices[:, 1], faces, frame, dtype)
    return _face_geometry_numpy(vertices, faces, frame, mode, block, dtype)


def sphere_face_geometry(vertices: np.ndarray, faces: np.ndarray,
                         unit: np.ndarray | None = None, block: int = BLOCK,
                         dtype: type = np.float32) -> FaceGeometry:
    """``face_geometry`` in the sphere frame (``unit``: the vertices' unit vectors, if
    already computed)."""
    from ..sphere import face_geometry_sphere, unit_vectors

    if unit is None:
        unit = unit_vectors(vertices[:, 0], vertices[:, 1])
    out = face_geometry_sphere(unit, faces, block, dtype)
    out.wrapped_faces = count_wrapped(vertices[:, 0], faces)
    _lonlat_collinear(vertices, faces, out)
    return out


# a face collinear in lon/lat is a sliver on the sphere with a smallest angle of about
# (L / R) tan(lat) / 8 radians: below this for elements up to ~10 km at mid-latitudes
LONLAT_COLLINEAR_MAX_DEG = 0.01


def _lonlat_collinear(vertices: np.ndarray, faces: np.ndarray, out: FaceGeometry) -> None:
    """Zero orientation and area, on the sphere, for faces whose three corners lie exactly
    on one straight line of the file's (unwrapped) lon/lat coordinates and whose smallest
    spherical angle is below ``LONLAT_COLLINEAR_MAX_DEG``: degenerate in the plane a model
    such as ADCIRC (CPP projection) computes in, and a sliver on the sphere whose
    orientation only reflects how a lon/lat line bows against the great circle. Faces with
    a corner at a pole (where longitude means nothing) are left to the sphere."""
    cand = np.flatnonzero(out.min_angle < LONLAT_COLLINEAR_MAX_DEG)
    if len(cand) == 0:
        return
    lon, lat = vertices[:, 0], vertices[:, 1]
    # only faces the float orient2d filter cannot call nonzero need the exact test
    f = faces[cand]
    x0, x1, x2 = lon[f[:, 0]], lon[f[:, 1]], lon[f[:, 2]]
    # unwrapped exactly as the exact test below unwraps them (same inputs for both)
    x1 = np.where(np.abs(x1 - x0) > 180, x1 - 360.0 * np.round((x1 - x0) / 360.0), x1)
    x2 = np.where(np.abs(x2 - x0) > 180, x2 - 360.0 * np.round((x2 - x0) / 360.0), x2)
    ux, wx = x1 - x0, x2 - x0
    uy, wy = lat[f[:, 1]] - lat[f[:, 0]], lat[f[:, 2]] - lat[f[:, 0]]
    dl, dr = ux * wy, uy * wx
    cand = cand[np.abs(dl - dr) <= 4.0 * _CCW_ERRBOUND_A * (np.abs(dl) + np.abs(dr))]
    for j in cand.tolist():
        i0, i1, i2 = (int(t) for t in faces[j])
        if max(abs(lat[i0]), abs(lat[i1]), abs(lat[i2])) >= 90.0:
            continue
        x0, x1, x2 = lon[i0], lon[i1], lon[i2]
        x1 = x1 - 360.0 * round((x1 - x0) / 360.0) if abs(x1 - x0) > 180 else x1
        x2 = x2 - 360.0 * round((x2 - x0) / 360.0) if abs(x2 - x0) > 180 else x2
        if _det_exact(x1, lat[i1], x2, lat[i2], x0, lat[i0]) == 0.0:
            out.orient[j] = 0
            out.area[j] = 0.0


def _exact_fixup(lon: np.ndarray, lat: np.ndarray, faces: np.ndarray, idx: np.ndarray,
                 frame: Frame, out: FaceGeometry) -> None:
    """Re-decide orientation and area of faces ``idx`` exactly (after the float filter)."""
    geo = frame.system == "geographic"
    for j in idx.tolist():
        i0, i1, i2 = (int(t) for t in faces[j])
        x0, x1, x2 = lon[i0], lon[i1], lon[i2]
        if geo:
            x1 = x1 - 360.0 * round((x1 - x0) / 360.0) if abs(x1 - x0) > 180 else x1
            x2 = x2 - 360.0 * round((x2 - x0) / 360.0) if abs(x2 - x0) > 180 else x2
        det = _det_exact(x1, lat[i1], x2, lat[i2], x0, lat[i0])
        scale = 1.0
        if geo:
            lat_ref = frame.lat0 if frame.kind == "mean-latitude" else (
                lat[i0] + lat[i1] + lat[i2]) / 3.0
            scale = _K * math.cos(lat_ref * _DEG) * _K
        out.orient[j] = (det > 0) - (det < 0)
        out.area[j] = 0.5 * det * scale


@dataclass(frozen=True)
class LocalOrder:
    """A mesh's faces in a spatially ordered vertex numbering: ``perm[new] = old`` vertex,
    ``faces`` the rows in new numbers (each row's corner order kept), ``fperm[new row] =
    old row``."""

    perm: np.ndarray
    faces: np.ndarray
    fperm: np.ndarray


def _face_geometry_local(vertices: np.ndarray, local: LocalOrder, frame: Frame,
                         dtype: type) -> FaceGeometry:
    """The compiled pass on the locally numbered copy, its arrays scattered back."""
    n = len(local.perm)
    lon, lat = np.empty(n), np.empty(n)
    _gather_xy(frozen(vertices, np.float64), frozen(local.perm, local.perm.dtype), lon, lat)
    g = _face_geometry_numba(lon, lat, local.faces, frame, dtype)
    m = len(local.fperm)
    out = FaceGeometry(*(np.empty(m, dtype) for _ in range(5)), np.empty(m, np.int8),
                       g.wrapped_faces, g.exact_evaluations, g.mode, g.solid_angle_sum)
    _scatter_rows(frozen(local.fperm, local.fperm.dtype), g.min_angle, g.max_angle, g.q,
                  g.radius_ratio, g.area, g.orient, out.min_angle, out.max_angle, out.q,
                  out.radius_ratio, out.area, out.orient)
    return out


@njit(cache=True, nogil=True)
def _gather_xy(xyz, perm, x_out, y_out):  # pragma: no cover - compiled
    """x and y of the vertices ``perm`` from the rows of ``xyz``: one cache miss per
    vertex in random order, not one per coordinate (nor two column copies first)."""
    for i in range(perm.shape[0]):
        p = perm[i]
        x_out[i] = xyz[p, 0]
        y_out[i] = xyz[p, 1]


@njit(cache=True, nogil=True)
def _scatter_rows(fperm, a, b, c, d, e, o, a2, b2, c2, d2, e2, o2
                  ):  # pragma: no cover - compiled
    """Row ``j`` of the local arrays to row ``fperm[j]`` of the file-order ones. A direct
    scatter in random order misses the cache once per row and array (1.1-1.3 s at 10M
    faces, this 0.5 s): one pass deals the rows, with their destinations, into 256 buckets
    of destination ranges (256 sequential streams), a second scatters each bucket within
    its own cache-sized range."""
    m = fperm.shape[0]
    shift, cnt = destination_buckets(fperm)
    vals = np.empty((m, 6), a.dtype)
    dst = np.empty(m, fperm.dtype)
    for j in range(m):
        r = fperm[j]
        p = cnt[r >> shift]
        cnt[r >> shift] = p + 1
        dst[p] = r
        vals[p, 0] = a[j]
        vals[p, 1] = b[j]
        vals[p, 2] = c[j]
        vals[p, 3] = d[j]
        vals[p, 4] = e[j]
        vals[p, 5] = o[j]
    for p in range(m):
        r = dst[p]
        a2[r] = vals[p, 0]
        b2[r] = vals[p, 1]
        c2[r] = vals[p, 2]
        d2[r] = vals[p, 3]
        e2[r] = vals[p, 4]
        o2[r] = np.int8(vals[p, 5])


def _face_geometry_numba(lon: np.ndarray, lat: np.ndarray, faces: np.ndarray, frame: Frame,
                         dtype: type) -> FaceGeometry:
    m = len(faces)
    out = FaceGeometry(*(np.empty(m, dtype) for _ in range(5)), np.empty(m, np.int8))
    lon = np.ascontiguousarray(lon)
    lat = np.ascontiguousarray(lat)
    geo = frame.system == "geographic"
    k_mean = _K * math.cos(frame.lat0 * _DEG) if geo and frame.kind == "mean-latitude" \
        else 0.0
    unsure = np.zeros(m, np.bool_)
    faces = frozen(faces, index_dtype(len(lon)))
    lon, lat = frozen(lon, np.float64), frozen(lat, np.float64)
    # the kernel leaves 4A and the two angle denominators in float64 chunk buffers; the
    # angles come from them through the numpy path's own function (identical values)
    n_buf = min(m, _CHUNK)
    four_a, dmin, dmid = (np.empty(n_buf) for _ in range(3))
    wrapped = 0
    for c in range(0, m, _CHUNK):
        sl = slice(c, min(c + _CHUNK, m))
        n = sl.stop - sl.start
        wrapped += _face_kernel(lon, lat, faces[sl], geo, float(k_mean), _K, _DEG / 3.0,
                                _CCW_ERRBOUND_A, four_a[:n], dmin[:n], dmid[:n], out.q[sl],
                                out.radius_ratio[sl], out.area[sl], out.orient[sl],
                                unsure[sl])
        _angles_into(four_a[:n], dmin[:n], dmid[:n], out, sl)
    out.wrapped_faces = int(wrapped)
    idx = np.flatnonzero(unsure)
    out.exact_evaluations = len(idx)
    if len(idx):
        _exact_fixup(lon, lat, faces, idx, frame, out)
    return out


def _face_geometry_numpy(vertices: np.ndarray, faces: np.ndarray, frame: Frame,
                         mode: str, block: int, dtype: type) -> FaceGeometry:
    m = len(faces)
    out = FaceGeometry(*(np.empty(m, dtype) for _ in range(5)), np.empty(m, np.int8),
                       mode=mode)
    lon = vertices[:, 0].copy()
    lat = vertices[:, 1].copy()
    z = vertices[:, 2].copy() if mode == "3d" else None
    geo = frame.system == "geographic"
    k_mean = _K * np.cos(frame.lat0 * _DEG) if geo and frame.kind == "mean-latitude" else None
    n_exact = 0
    for start in range(0, m, block):
        s = slice(start, min(start + block, m))
        i0, i1, i2 = faces[s].T.astype(np.intp)
        x0, x1, x2 = lon[i0], lon[i1], lon[i2]
        y0, y1, y2 = lat[i0], lat[i1], lat[i2]
        # corner 0 is the reference: u = p1 - p0, w = p2 - p0 (raw units)
        ux, wx = x1 - x0, x2 - x0
        uy, wy = y1 - y0, y2 - y0
        if geo and (np.abs(ux).max(initial=0) > 180 or np.abs(wx).max(initial=0) > 180):
            wrap = (np.abs(ux) > 180) | (np.abs(wx) > 180)
            out.wrapped_faces += int(wrap.sum())
            x1 = x1 - 360.0 * np.round(ux / 360.0)
            x2 = x2 - 360.0 * np.round(wx / 360.0)
            ux, wx = x1 - x0, x2 - x0
        # exact orientation: Shewchuk's orient2d filter on the raw (unwrapped) coordinates
        dl = ux * wy
        dr = uy * wx
        det = dl - dr
        np.abs(dl, out=dl)
        np.abs(dr, out=dr)
        dl += dr
        dl *= _CCW_ERRBOUND_A
        cross_abs = np.abs(det)
        o = out.orient[s]
        np.sign(det, out=o, casting="unsafe")
        unsure = cross_abs <= dl
        area = det * 0.5
        if unsure.any():
            idx = np.flatnonzero(unsure)
            # zero for certain: two corners coincide, or all three share an x or a y
            a, b, c, d = ux[idx] == 0, uy[idx] == 0, wx[idx] == 0, wy[idx] == 0
            idx = idx[~((a & b) | (c & d) | (a & c) | (b & d))]
            n_exact += len(idx)
            exact = np.array([_det_exact(x1[j], y1[j], x2[j], y2[j], x0[j], y0[j])
                              for j in idx.tolist()])
            # orientation and area exact; the shape measures of these near-degenerate
            # faces stay as computed in floating point (the numba path does the same)
            o[idx] = np.sign(exact)
            area[idx] = 0.5 * exact
        # metric frame: every frame scales x and y by positive factors, so the metric cross
        # product is the raw determinant times kx * ky
        if geo:
            kx = (k_mean if k_mean is not None
                  else _K * np.cos((y0 + y1 + y2) * (_DEG / 3.0)))
            ux *= kx
            wx *= kx
            uy *= _K
            wy *= _K
            scale = kx * _K
            area *= scale
            cross_abs *= scale
        out.area[s] = area
        if mode == "3d":
            zu, zw = z[i1] - z[i0], z[i2] - z[i0]
            cross = det * scale if geo else det
            cy_ = uy * zw - zu * wy
            cx_ = zu * wx - ux * zw
            cross_abs = np.sqrt(cx_ * cx_ + cy_ * cy_ + cross * cross)
            lu = ux * ux + uy * uy + zu * zu
            lw = wx * wx + wy * wy + zw * zw
            vx, vy, vz = wx - ux, wy - uy, zw - zu
            lv = vx * vx + vy * vy + vz * vz
        else:
            lu = ux * ux
            lu += np.multiply(uy, uy, out=dr)
            lw = wx * wx
            lw += np.multiply(wy, wy, out=dr)
            wx -= ux
            wy -= uy
            lv = np.multiply(wx, wx, out=ux)
            lv += np.multiply(wy, wy, out=uy)
        _shape_measures(lu, lw, lv, cross_abs, out, s)
    out.exact_evaluations = n_exact
    return out


@njit(cache=True, nogil=True)
def _face_kernel(lon, lat, faces, geo, k_mean, k, deg3, errb, o_four, o_dmin, o_dmid, o_q,
                 o_rr, o_area, o_orient, unsure):  # pragma: no cover - compiled; vs numpy
    """The numpy path's arithmetic, face by face in one pass (same formulas, same order
    of operations for the orientation filter). Returns the number of unwrapped faces."""
    wrapped = 0
    s3 = 2.0 * np.sqrt(3.0)
    for j in range(faces.shape[0]):
        i0, i1, i2 = faces[j, 0], faces[j, 1], faces[j, 2]
        x0, x1, x2 = lon[i0], lon[i1], lon[i2]
        y0, y1, y2 = lat[i0], lat[i1], lat[i2]
        ux, wx = x1 - x0, x2 - x0
        uy, wy = y1 - y0, y2 - y0
        if geo and (abs(ux) > 180.0 or abs(wx) > 180.0):
            wrapped += 1
            x1 = x1 - 360.0 * round(ux / 360.0)
            x2 = x2 - 360.0 * round(wx / 360.0)
            ux, wx = x1 - x0, x2 - x0
        dl = ux * wy
        dr = uy * wx
        det = dl - dr
        ad = abs(det)
        if ad <= errb * (abs(dl) + abs(dr)) and not (
                (ux == 0 and uy == 0) or (wx == 0 and wy == 0) or (ux == 0 and wx == 0)
                or (uy == 0 and wy == 0)):
            unsure[j] = True
        o_orient[j] = 1 if det > 0 else (-1 if det < 0 else 0)
        area = 0.5 * det
        if geo:
            kx = k_mean if k_mean != 0.0 else k * np.cos((y0 + y1 + y2) * deg3)
            ux *= kx
            wx *= kx
            uy *= k
            wy *= k
            area *= kx * k
            ad *= kx * k
        o_area[j] = area
        lu = ux * ux + uy * uy
        lw = wx * wx + wy * wy
        vx, vy = wx - ux, wy - uy
        lv = vx * vx + vy * vy
        ssum = lu + lw + lv
        lmin = min(lu, lw, lv)
        lmax = max(lu, lw, lv)
        lmid = ssum - (lmax + lmin)  # the numpy path's order of operations
        # 4A and the denominators of the smallest and the middle angle; atan2 runs
        # vectorised afterwards (libm's scalar atan2 would cost more than all of this)
        o_four[j] = ad + ad
        o_dmin[j] = ssum + -2.0 * lmin
        o_dmid[j] = ssum + -2.0 * lmid
        o_q[j] = ad / ssum * s3 if ssum > 0 else 0.0
        sa, sb, sc = np.sqrt(lu), np.sqrt(lw), np.sqrt(lv)
        den = (sa * sb * sc) * (sa + sb + sc)
        rr = 4.0 * ad * ad / den if den > 0 else 0.0
        o_rr[j] = rr if rr < 1.0 else 1.0
    return wrapped
