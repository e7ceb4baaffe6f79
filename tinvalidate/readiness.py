"""Pure numpy kernels for the model-readiness layer (R8xx): lengths on the model's sphere,
per-node Courant numbers, per-face depth gradients and wavelengths, coordinate rounding.

Depth ``h`` is positive down: the readers store elevation ``z = -depth`` (fort.14 and gr3
depths are positive down, see ``io/adcirc.py``), so ``h = -z``. Lengths are metres on a
sphere of radius ``MODEL_EARTH_RADIUS_M`` for geographic meshes and the file's own units for
projected ones. Everything is vectorised and processed in blocks, so the temporaries stay
small at 10 M faces. One pass over the faces (``face_pass``) gives R801's shortest edge
per node, R803/R804's face field and R806's float32 candidates, so each face's corners are
gathered once. On meshes where the geometry layer uses its numba kernels
(``_fast.use_fast``), that pass, R801's node numbers and R806's tests run as numba loops
doing the same float64 operations in the same order, so both paths give identical results
(tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._fast import frozen, index_dtype, njit, use_fast
from .geometry.measures import _CCW_ERRBOUND_A, LocalOrder, _det_exact
from .geometry.neighbours import destination_buckets

# ADCIRC's Earth radius: the CPP projection of its fort.14 coordinates uses R = 6378206.4 m
# (the Clarke 1866 equatorial radius): ADCIRC's own MATLAB utility AdcircCppForward, the
# ADCIRC Surge Guidance System's adcmesh.f90 and OceanMesh2D's CPP_conv (@msh/msh.m) all
# use it. The Courant number and the largest stable time step are the model's, so they are
# measured on the model's sphere.
MODEL_EARTH_RADIUS_M = 6378206.4
GRAVITY = 9.81  # m/s^2, ADCIRC's usual G (fort.15) and OceanMesh2D's CalcCFL
M2_PERIOD_S = 12.42 * 3600.0  # principal lunar semi-diurnal tide, OceanMesh2D's wlfx
BLOCK = 1 << 16  # faces or edges per block: temporaries stay in cache (see geometry.py)
PASS_BLOCK = 1 << 14  # the numpy face pass keeps ~20 temporaries: 30% faster than BLOCK
_DEG = math.pi / 180.0


def depth_of(vertices: np.ndarray) -> np.ndarray:
    """Depth positive down (``-z``), float64."""
    return -np.asarray(vertices[:, 2], dtype=np.float64)


def edge_lengths(vertices: np.ndarray, edges: np.ndarray, geographic: bool,
                 radius: float = MODEL_EARTH_RADIUS_M) -> np.ndarray:
    """Length of each edge: great-circle (haversine) metres for lon/lat, plain Euclidean
    distance in the file's units for projected coordinates."""
    out = np.empty(len(edges), np.float64)
    x, y = np.ascontiguousarray(vertices[:, 0]), np.ascontiguousarray(vertices[:, 1])
    for s in range(0, len(edges), BLOCK):
        e = edges[s:s + BLOCK]
        a, b = np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1])
        if geographic:
            p1, p2 = y[a] * _DEG, y[b] * _DEG
            sdp = np.sin((p2 - p1) * 0.5)
            sdl = np.sin((x[b] - x[a]) * (0.5 * _DEG))
            hav = sdp * sdp + np.cos(p1) * np.cos(p2) * sdl * sdl
            np.clip(hav, 0.0, 1.0, out=hav)
            out[s:s + len(e)] = (2.0 * radius) * np.arcsin(np.sqrt(hav))
        else:
            dx = x.take(b)
            dx -= x.take(a)
            dy = y.take(b)
            dy -= y.take(a)
            dx *= dx
            dy *= dy
            dx += dy
            np.sqrt(dx, out=out[s:s + len(e)])
    return out


def min_incident_length(n_vertices: int, edges: np.ndarray, lengths: np.ndarray,
                        fast: bool | None = None) -> np.ndarray:
    """Shortest edge at each node (inf for a node on no edge): OceanMesh2D's CalcCFL dx.

    A minimum is exact whatever the order, so the numba loop and numpy's scatter agree."""
    out = np.full(n_vertices, np.inf)
    if fast is None:
        fast = use_fast(len(edges))
    if fast and len(edges):
        _min_incident_kernel(out, frozen(edges, np.int64), frozen(lengths, np.float64))
        return out
    np.minimum.at(out, edges[:, 0], lengths)
    np.minimum.at(out, edges[:, 1], lengths)
    return out


def node_dx(vertices: np.ndarray, edges: np.ndarray, geographic: bool,
            fast: bool | None = None) -> np.ndarray:
    """``min_incident_length`` of ``edge_lengths``; projected meshes on the numba path do
    both in one loop (``sqrt`` is correctly rounded in both, so the lengths agree)."""
    if fast is None:
        fast = use_fast(len(edges))
    if fast and not geographic and len(edges):
        out = np.full(len(vertices), np.inf)
        _projected_dx_kernel(frozen(vertices[:, 0], np.float64),
                             frozen(vertices[:, 1], np.float64), frozen(edges, np.int64), out)
        return out
    return min_incident_length(len(vertices), edges, edge_lengths(vertices, edges, geographic),
                               fast)


@njit(cache=True, nogil=True)
def _projected_dx_kernel(x, y, edges, out):  # pragma: no cover - compiled
    for i in range(edges.shape[0]):
        a, b = edges[i, 0], edges[i, 1]
        dx = x[b] - x[a]
        dy = y[b] - y[a]
        d = math.sqrt(dx * dx + dy * dy)
        if d < out[a] or d != d:
            out[a] = d
        if d < out[b] or d != d:
            out[b] = d


@njit(cache=True, nogil=True)
def _min_incident_kernel(out, edges, lengths):  # pragma: no cover - compiled
    for i in range(edges.shape[0]):
        d = lengths[i]
        a, b = edges[i, 0], edges[i, 1]
        if d < out[a] or d != d:  # np.minimum propagates NaN
            out[a] = d
        if d < out[b] or d != d:
            out[b] = d


@dataclass(frozen=True)
class Celerity:
    """How the signal speed of R801 is formed from the node depth."""

    gravity: float = GRAVITY
    min_depth: float = 1.0
    velocity: float = 0.0
    amplitude: float = 0.0

    def speed(self, depth: np.ndarray) -> np.ndarray:
        """``sqrt(g h) + |u_ref| + a sqrt(g / h)`` with ``h = max(depth, min_depth)``."""
        h = np.maximum(depth, self.min_depth)
        s = np.multiply(self.gravity, h)
        np.sqrt(s, out=s)
        if self.velocity:
            s += abs(self.velocity)
        if self.amplitude:
            np.divide(self.gravity, h, out=h)
            np.sqrt(h, out=h)
            h *= self.amplitude
            s += h
        return s


def courant_time_scale(dx: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """``r = dx / speed`` (seconds): the node's Courant number is exactly ``dt / r``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return dx / speed


def courant(dt: float, r: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return dt / r


@dataclass
class CourantField:
    """R801's per-node numbers: the Courant number ``c`` at ``dt`` (NaN at nodes of no face;
    None without a dt), the extreme time scales over the nodes of a face (``inf`` when
    there are none) and the largest C per map cell (-inf where none, ``map_any``: whether
    any C is finite)."""

    c: np.ndarray | None
    r_min: float
    r_max: float
    cell_max: np.ndarray | None
    map_any: bool


def courant_field(vertices: np.ndarray, depth: np.ndarray, dx: np.ndarray, used: np.ndarray,
                  cel: Celerity, dt: float | None, grid: MapGrid, fast: bool | None = None
                  ) -> CourantField:
    """``C = dt / r`` with ``r = courant_time_scale(dx, cel.speed(depth))`` at every node,
    the r range over the ``used`` nodes and the map maxima; on large meshes one numba loop
    doing the same float64 operations (identical results, tested)."""
    n = len(depth)
    if fast if fast is not None else use_fast(2 * n):
        c = np.empty(n)
        cell_max = np.full(grid.bins * grid.bins, -np.inf)
        out = _courant_kernel(frozen(vertices, np.float64), frozen(depth, np.float64),
                              frozen(dx, np.float64), frozen(used, np.bool_),
                              float(cel.gravity), float(cel.min_depth), float(cel.velocity),
                              float(cel.amplitude), math.nan if dt is None else float(dt),
                              dt is not None, float(grid.x0), float(grid.y0),
                              float(grid.bins / grid.sx), float(grid.bins / grid.sy),
                              grid.bins, c, cell_max)
        r_min, r_max, any_used, map_any = out
        if not any_used:
            r_min = r_max = math.inf
        if dt is None:
            return CourantField(None, float(r_min), float(r_max), None, False)
        return CourantField(c, float(r_min), float(r_max), cell_max, bool(map_any))
    r = courant_time_scale(dx, cel.speed(depth))
    any_used = bool(used.any())
    r_min = float(np.min(r, where=used, initial=math.inf)) if any_used else math.inf
    r_max = float(np.max(r, where=used, initial=-math.inf)) if any_used else math.inf
    if dt is None:
        return CourantField(None, r_min, r_max, None, False)
    c = courant(dt, r)
    c[~used] = np.nan
    cells = grid.cells(vertices[:, 0], vertices[:, 1])
    cell_max, map_any = grid.maxima(cells, c)
    return CourantField(c, r_min, r_max, cell_max, map_any)


@njit(cache=True, nogil=True, error_model="numpy")  # x / 0 is inf or NaN, as in numpy
def _courant_kernel(v, depth, dx, used, gravity, min_depth, velocity, amplitude, dt, has_dt,
                    gx0, gy0, fx_scale, fy_scale, bins, c, cell_max):  # pragma: no cover
    r_min, r_max = np.inf, -np.inf
    any_used = False
    map_any = False
    top = bins - 1
    for i in range(depth.shape[0]):
        d = depth[i]
        h = d if (d >= min_depth or d != d) else min_depth  # np.maximum: NaN wins
        s = math.sqrt(gravity * h)
        if velocity != 0.0:
            s += abs(velocity)
        if amplitude != 0.0:
            s += math.sqrt(gravity / h) * amplitude
        r = dx[i] / s
        if not used[i]:
            c[i] = np.nan
            continue
        if not any_used:
            any_used = True
        if r < r_min or r != r or r_min != r_min:  # np.min/np.max propagate NaN
            r_min = r if r_min == r_min else r_min
        if r > r_max or r != r or r_max != r_max:
            r_max = r if r_max == r_max else r_max
        if has_dt:
            ci = dt / r
            c[i] = ci
            if ci == ci:
                fx = min(max((v[i, 0] - gx0) * fx_scale, 0.0), top)
                fy = min(max((v[i, 1] - gy0) * fy_scale, 0.0), top)
                k = np.int16(fy) * bins + np.int16(fx)
                if ci > cell_max[k]:
                    cell_max[k] = ci
                if not map_any and math.isfinite(ci):
                    map_any = True
    return r_min, r_max, any_used, map_any


def largest_dt(c_max: float, r_min: float) -> float:
    """The largest float ``dt`` with ``dt / r_min <= c_max`` in float64, so that R801 passes
    at this dt and fails at the next representable one (division is correctly rounded and
    monotone, so ``max_v dt / r(v) == dt / min_v r(v)``)."""
    if not np.isfinite(r_min) or r_min <= 0:
        return 0.0 if r_min == 0 else math.inf
    x = c_max * r_min
    while x > 0 and x / r_min > c_max:
        x = math.nextafter(x, 0.0)
    while math.nextafter(x, math.inf) / r_min <= c_max:
        x = math.nextafter(x, math.inf)
    return x


def smallest_dt(c_min: float, r_max: float) -> float:
    """The smallest float ``dt`` with ``dt / r_max >= c_min`` (SCHISM's lower bound)."""
    if not np.isfinite(r_max) or r_max <= 0:
        return math.inf if not np.isfinite(r_max) else 0.0
    x = c_min * r_max
    while x / r_max < c_min:
        x = math.nextafter(x, math.inf)
    while x > 0 and math.nextafter(x, 0.0) / r_max >= c_min:
        x = math.nextafter(x, 0.0)
    return x


@dataclass
class FaceField:
    """Per-face depth measures in a metric plan frame."""

    depth: np.ndarray  # mean of the corner depths (positive down)
    gradient: np.ndarray  # |grad h| (dimensionless: length per length; NaN at zero area)
    longest: np.ndarray  # longest edge (m, or the file's units)
    cell: np.ndarray  # int16 map cell of the centroid (see ``MapGrid``)


def face_field(vertices: np.ndarray, faces: np.ndarray, geographic: bool,
               grid: MapGrid | None = None, radius: float = MODEL_EARTH_RADIUS_M,
               fast: bool | None = None) -> FaceField:
    """Depth gradient, mean depth, longest edge and map cell (of the centroid) of each face.

    Geographic faces are measured in a local equirectangular frame at the face's mean
    latitude on the model's sphere, with longitudes unwrapped across the antimeridian.
    ``|grad h| = |(du w - dw u)^perp| / |u x w|`` for the edge vectors u, w from corner 0 and
    the depth differences du, dw along them (the exact gradient of the linear depth)."""
    m = len(faces)
    out = FaceField(*(np.empty(m) for _ in range(3)), np.empty(m, np.int16))
    x, y = vertices[:, 0], vertices[:, 1]
    grid = grid or MapGrid.of(vertices)
    h = depth_of(vertices)
    k = radius * _DEG
    if fast is None:
        fast = use_fast(m)
    if fast and not geographic and m:  # lon/lat stays numpy: its cos is numpy's own
        _face_field_kernel(frozen(x, np.float64), frozen(y, np.float64), frozen(h, np.float64),
                           frozen(faces, index_dtype(len(vertices))), float(grid.x0),
                           float(grid.y0), float(grid.bins / grid.sx),
                           float(grid.bins / grid.sy), grid.bins, out.depth, out.gradient,
                           out.longest, out.cell)
        return out
    for s in range(0, m, BLOCK):
        f = faces[s:s + BLOCK]
        sl = slice(s, s + len(f))
        i0, i1, i2 = f[:, 0], f[:, 1], f[:, 2]
        x0, y0 = x[i0], y[i0]
        ux, wx = x[i1] - x0, x[i2] - x0
        uy, wy = y[i1] - y0, y[i2] - y0
        if geographic:
            ux -= 360.0 * np.round(ux / 360.0)
            wx -= 360.0 * np.round(wx / 360.0)
        cx = (ux + wx) / 3.0
        cx += x0
        cy = (uy + wy) / 3.0
        cy += y0
        out.cell[sl] = grid.cells(cx, cy)
        if geographic:
            kx = np.cos(cy * _DEG)
            kx *= k
            ux *= kx
            wx *= kx
            uy *= k
            wy *= k
        h0 = h[i0]
        du, dw = h[i1] - h0, h[i2] - h0
        np.add(h0, (du + dw) / 3.0, out=out.depth[sl])
        det = ux * wy
        det -= uy * wx
        np.abs(det, out=det)
        _slope_into(out.gradient[sl], du, dw, ux, uy, wx, wy, det)
        lu, lw = _side_squares(ux, uy, wx, wy)
        _longest_into(out.longest[sl], lu, lw, ux, uy, wx, wy)
    return out


@njit(cache=True, nogil=True, inline="always")
def _slack_of(e0, e1, e2, span, mag, errbound, eps4):  # pragma: no cover - compiled
    """``_slack`` for one face whose corners moved by e0, e1, e2 (their np.maximum)."""
    e = e0 if e0 >= e1 else e1
    if e0 != e0 or e1 != e1:
        e = np.nan
    if e2 > e or e2 != e2:
        e = e2
    slack = e * (2.0 * span + 8.0 * e)
    slack += errbound * mag
    slack += eps4 * (mag + slack)
    return slack


@njit(cache=True, nogil=True, inline="always")
def _slope_sides(ux, uy, wx, wy, du, dw, det):  # pragma: no cover - compiled
    """One face's ``|grad h|`` (NaN without area; ``det = |2 area|``), its longest side and
    the squares of its sides u and w, in numpy's order of operations."""
    gx = du * wy - dw * uy
    gy = dw * ux - du * wx
    g = math.sqrt(gx * gx + gy * gy)
    lu = ux * ux + uy * uy
    lw = wx * wx + wy * wy
    vx, vy = wx - ux, wy - uy
    lv = vx * vx + vy * vy
    lm = lu if lu >= lw else lw
    if lu != lu or lw != lw:
        lm = np.nan
    if lv > lm or lv != lv:  # np.maximum: NaN wins
        lm = lv
    return (np.nan if det == 0 else g / det), math.sqrt(lm), lu, lw


@njit(cache=True, nogil=True)
def _face_field_kernel(x, y, h, faces, gx0, gy0, fx_scale, fy_scale, bins, depth, gradient,
                       longest, cell):  # pragma: no cover - compiled; compared with numpy
    top = bins - 1
    for j in range(faces.shape[0]):
        i0, i1, i2 = faces[j, 0], faces[j, 1], faces[j, 2]
        x0, y0 = x[i0], y[i0]
        ux, wx = x[i1] - x0, x[i2] - x0
        uy, wy = y[i1] - y0, y[i2] - y0
        fx = (((ux + wx) / 3.0 + x0) - gx0) * fx_scale
        fy = (((uy + wy) / 3.0 + y0) - gy0) * fy_scale
        fx = min(max(fx, 0.0), top)  # np.clip; NaN cannot occur for finite coordinates
        fy = min(max(fy, 0.0), top)
        cell[j] = np.int16(fy) * bins + np.int16(fx)
        h0 = h[i0]
        du, dw = h[i1] - h0, h[i2] - h0
        depth[j] = h0 + (du + dw) / 3.0
        det = abs(ux * wy - uy * wx)
        gradient[j], longest[j], _, _ = _slope_sides(ux, uy, wx, wy, du, dw, det)


@dataclass
class FacePass:
    """What one pass over the faces gives the R8xx layer: R803/R804's face field, R801's
    shortest edge at each node, and R806's single-precision candidates (faces whose
    orientation float32 storage could flip, sorted; None when not computed here)."""

    field: FaceField
    node_dx: np.ndarray
    float32_candidates: np.ndarray | None


def face_pass(vertices: np.ndarray, faces: np.ndarray, edges: np.ndarray | None,
              geographic: bool, grid: MapGrid | None = None, fast: bool | None = None,
              local: LocalOrder | None = None) -> FacePass:
    """``face_field``, ``node_dx`` and (projected meshes) the float32 candidates of
    ``orientation_changes`` in one pass over the faces, so the corners are gathered once.

    The shortest edge at a node is the minimum over its faces' sides (every edge is a side;
    ``sqrt`` is monotone and correctly rounded, so the minimum of the squared lengths gives
    the same value); lon/lat meshes keep the per-edge haversine of ``node_dx`` (``edges``).

    ``local`` (the compiled projected path only): the same faces in a spatially ordered
    vertex numbering (``_renumber.Renumbering``), as for ``geometry.face_geometry``: the
    pass runs on that copy, whose corner gathers and shortest-edge updates hit the cache,
    and its arrays go back to the file's order. Each face reads the same coordinates in
    the same corner order and a minimum does not depend on the order: the same values."""
    m = len(faces)
    grid = grid or MapGrid.of(vertices)
    if fast is None:
        fast = use_fast(m)
    if geographic or not m:
        dx = node_dx(vertices, edges if edges is not None else np.zeros((0, 2), np.int64),
                     geographic, fast)
        return FacePass(face_field(vertices, faces, geographic, grid, fast=fast), dx, None)
    out = FaceField(*(np.empty(m) for _ in range(3)), np.empty(m, np.int16))
    dx = np.full(len(vertices), np.inf)
    emax = float32_error_bound(vertices)
    if fast and local is not None:
        return _face_pass_local(vertices, local, grid, emax, out, dx)
    if fast:
        cand = np.empty(m, np.bool_)
        _face_pass_kernel(frozen(vertices, np.float64), frozen(faces, index_dtype(len(vertices))),
                          float(grid.x0), float(grid.y0), float(grid.bins / grid.sx),
                          float(grid.bins / grid.sy), grid.bins, _CCW_ERRBOUND_A, _EPS4, emax,
                          out.depth, out.gradient, out.longest, out.cell, dx, cand)
        np.sqrt(dx, out=dx)
        return FacePass(out, dx, np.flatnonzero(cand))
    v = np.asarray(vertices, np.float64)
    found = []
    for s in range(0, m, PASS_BLOCK):
        f = faces[s:s + PASS_BLOCK]
        # whole rows, one gather a corner (take: 3-4x faster than v[f[:, 0]] here)
        c0, c1, c2 = (np.take(v, f[:, k], axis=0) for k in range(3))
        found.append(s + _pass_block(c0, c1, c2, f, grid, emax, out, slice(s, s + len(f)), dx))
    np.sqrt(dx, out=dx)
    return FacePass(out, dx, np.concatenate(found))


def _face_pass_local(vertices: np.ndarray, local: LocalOrder, grid: MapGrid, emax: float,
                     out: FaceField, dx: np.ndarray) -> FacePass:
    """``face_pass``'s compiled loop on the locally numbered copy ``local``; its per-face
    arrays scattered to the file's face order (``out``), the shortest edges to the file's
    vertex numbers (``dx``), the candidates mapped to file rows and sorted."""
    m = len(local.fperm)
    perm = frozen(local.perm, local.perm.dtype)
    v_local = np.empty((len(perm), 3))
    _gather_rows(frozen(vertices, np.float64), perm, v_local)
    loc = FaceField(*(np.empty(m) for _ in range(3)), np.empty(m, np.int16))
    dx_local = np.full(len(perm), np.inf)
    cand = np.empty(m, np.bool_)
    _face_pass_kernel(frozen(v_local, np.float64),
                      frozen(local.faces, index_dtype(len(vertices))),
                      float(grid.x0), float(grid.y0), float(grid.bins / grid.sx),
                      float(grid.bins / grid.sy), grid.bins, _CCW_ERRBOUND_A, _EPS4, emax,
                      loc.depth, loc.gradient, loc.longest, loc.cell, dx_local, cand)
    del v_local
    fperm = frozen(local.fperm, local.fperm.dtype)
    src, dst = _bucket_order(fperm)
    for a, b in ((loc.depth, out.depth), (loc.gradient, out.gradient),
                 (loc.longest, out.longest)):
        _scatter_in_order(src, dst, a, b)
    _scatter_in_order(src, dst, loc.cell, out.cell)
    del src, dst
    dx[local.perm] = dx_local
    np.sqrt(dx, out=dx)
    return FacePass(out, dx, np.sort(local.fperm[np.flatnonzero(cand)]).astype(np.int64))


@njit(cache=True, nogil=True)
def _gather_rows(v, perm, out):  # pragma: no cover - compiled
    """``out[i] = v[perm[i]]`` for rows of three."""
    for i in range(perm.shape[0]):
        p = perm[i]
        out[i, 0], out[i, 1], out[i, 2] = v[p, 0], v[p, 1], v[p, 2]


@njit(cache=True, nogil=True)
def _bucket_order(fperm):  # pragma: no cover - compiled
    """(src, dst): the rows ``j`` of a scatter ``b[fperm[j]] = a[j]`` dealt into about 256
    buckets of destination ranges (``src`` the rows, ``dst`` their destinations, bucket by
    bucket), so that each array's scatter (``_scatter_in_order``) reads 256 sequential
    streams and writes within one cache-sized range at a time instead of missing the cache
    once per row (as ``geometry.measures._scatter_rows``)."""
    m = fperm.shape[0]
    shift, cnt = destination_buckets(fperm)
    src = np.empty(m, np.int32)
    dst = np.empty(m, np.int32)
    for j in range(m):
        r = fperm[j]
        p = cnt[r >> shift]
        cnt[r >> shift] = p + 1
        src[p] = j
        dst[p] = r
    return src, dst


@njit(cache=True, nogil=True)
def _scatter_in_order(src, dst, a, b):  # pragma: no cover - compiled; tested vs numpy
    """``b[dst[p]] = a[src[p]]`` in ``_bucket_order``'s order."""
    for p in range(src.shape[0]):
        b[dst[p]] = a[src[p]]


_EPS4 = 4.0 * float(np.finfo(np.float64).eps)


def float32_error_bound(vertices: np.ndarray) -> float:
    """An upper bound of every node's float32 rounding error in x and y (half a float32
    step at the largest magnitude; inf when that is not finite, so nothing is ruled out)."""
    if not len(vertices):
        return 0.0
    if use_fast(len(vertices) // 2):
        bx, by = (float(b) for b in _abs_max_xy(frozen(vertices, np.float64)))
    else:
        bx, by = float(np.abs(vertices[:, 0]).max()), float(np.abs(vertices[:, 1]).max())
    top = float(np.finfo(np.float32).max)
    if not (bx < top and by < top):  # NaN too
        return math.inf
    # |x| < 2**k rounds to within 2**(k - 25); float32's subnormal steps are 2**-149
    big = max(bx, by)
    return max(math.ldexp(1.0, math.frexp(big)[1] - 25), math.ldexp(1.0, -150)) if big else 0.0


def _slope_into(gradient: np.ndarray, du: np.ndarray, dw: np.ndarray, ux: np.ndarray,
                uy: np.ndarray, wx: np.ndarray, wy: np.ndarray, det: np.ndarray) -> None:
    """``|grad h|`` of faces with sides (ux, uy), (wx, wy), depth changes du, dw along them
    and ``det = |2 area|`` into ``gradient`` (NaN where the face has no area)."""
    gx = du * wy
    gx -= dw * uy
    gy = dw * ux
    gy -= du * wx
    gx *= gx
    gy *= gy
    gx += gy
    np.sqrt(gx, out=gx)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(gx, det, out=gradient)
    gradient[det == 0] = np.nan


def _side_squares(ux: np.ndarray, uy: np.ndarray, wx: np.ndarray,
                  wy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The squared lengths of the sides (ux, uy) and (wx, wy) of a block of faces."""
    lu = ux * ux
    lu += uy * uy
    lw = wx * wx
    lw += wy * wy
    return lu, lw


def _longest_into(longest: np.ndarray, lu: np.ndarray, lw: np.ndarray, ux: np.ndarray,
                  uy: np.ndarray, wx: np.ndarray, wy: np.ndarray) -> None:
    """The longest side of faces with squared sides ``lu``, ``lw`` and sides (ux, uy),
    (wx, wy) into ``longest`` (``lu``, ``wx``, ``wy`` are overwritten)."""
    wx -= ux
    wy -= uy
    wx *= wx
    wy *= wy
    wx += wy
    np.maximum(lu, lw, out=lu)
    np.maximum(lu, wx, out=lu)
    np.sqrt(lu, out=longest)


def _pass_block(c0: np.ndarray, c1: np.ndarray, c2: np.ndarray, f: np.ndarray,
                grid: MapGrid, emax: float, out: FaceField, sl: slice,
                dx2: np.ndarray) -> np.ndarray:
    """``face_pass`` on one block of corner rows (x, y, z): ``face_field``'s projected
    arithmetic, the squared sides lowered into ``dx2``; returns the block's float32
    candidates (``_candidates_numpy``'s test, run only where the error bound ``emax``
    leaves a doubt: the slack grows with the error, also in floating point)."""
    x0, y0 = c0[:, 0], c0[:, 1]
    ux, wx = c1[:, 0] - x0, c2[:, 0] - x0
    uy, wy = c1[:, 1] - y0, c2[:, 1] - y0
    cx = (ux + wx) / 3.0
    cx += x0
    cy = (uy + wy) / 3.0
    cy += y0
    out.cell[sl] = grid.cells(cx, cy)
    h0 = -c0[:, 2]
    du, dw = -c1[:, 2] - h0, -c2[:, 2] - h0
    np.add(h0, (du + dw) / 3.0, out=out.depth[sl])
    dl = ux * wy
    dr = uy * wx
    det = dl - dr
    np.abs(det, out=det)
    _slope_into(out.gradient[sl], du, dw, ux, uy, wx, wy, det)
    lu, lw = _side_squares(ux, uy, wx, wy)
    np.subtract(c2[:, 0], c1[:, 0], out=cx)  # the third side itself
    np.subtract(c2[:, 1], c1[:, 1], out=cy)
    cx *= cx
    cy *= cy
    cx += cy
    np.minimum.at(dx2, f[:, 0], np.minimum(lu, lw))
    np.minimum.at(dx2, f[:, 1], np.minimum(lu, cx))
    np.minimum.at(dx2, f[:, 2], np.minimum(lw, cx))
    np.abs(dl, out=dl)
    dl += np.abs(dr, out=dr)  # mag
    span = np.abs(ux)
    span += np.abs(uy)
    span += np.abs(wx)
    span += np.abs(wy)
    slack = _slack(emax, span, dl)
    doubt = np.flatnonzero(det <= slack)
    if len(doubt):
        e = None
        for c in (c0, c1, c2):
            xy = c[doubt, :2]
            d = xy.astype(np.float32).astype(np.float64)
            d -= xy
            np.abs(d, out=d)
            ec = np.maximum(d[:, 0], d[:, 1])
            e = ec if e is None else np.maximum(e, ec, out=e)
        doubt = doubt[det[doubt] <= _slack(e, span[doubt], dl[doubt])]
    _longest_into(out.longest[sl], lu, lw, ux, uy, wx, wy)
    return doubt


def _slack(e: float | np.ndarray, span: np.ndarray, mag: np.ndarray) -> np.ndarray:
    """The orient2d determinant's largest change for coordinates moved by ``e`` plus the
    filter's own error bound, as ``_candidates_numpy`` computes it."""
    slack = e * (2.0 * span + 8.0 * e)
    slack += _CCW_ERRBOUND_A * mag
    slack += _EPS4 * (mag + slack)
    return slack


@njit(cache=True, nogil=True)
def _lower(dx2, i, s):  # pragma: no cover - compiled
    if s < dx2[i] or s != s:  # np.minimum propagates NaN
        dx2[i] = s


@njit(cache=True, nogil=True)
def _min2(a, b):  # pragma: no cover - compiled; np.minimum (NaN propagates)
    if a != a or b != b:
        return np.nan
    return a if a <= b else b


@njit(cache=True, nogil=True)
def _f32_error(x, y):  # pragma: no cover - compiled
    ex = abs(np.float64(np.float32(x)) - x)
    ey = abs(np.float64(np.float32(y)) - y)
    if ex != ex or ey != ey:
        return np.nan
    return ex if ex >= ey else ey


@njit(cache=True, nogil=True, error_model="numpy")  # its divisions are guarded or by 3
def _face_pass_kernel(v, faces, gx0, gy0, fx_scale, fy_scale, bins, errbound, eps4, emax,
                      depth, gradient, longest, cell, dx2, cand):  # pragma: no cover - vs numpy
    # three phases per block of faces: gather the corner rows (a short loop, so the CPU
    # keeps many cache misses in flight on a mesh in random order), compute, scatter
    top = bins - 1
    nb = 1024
    c = np.empty((nb, 3, 3))
    sq = np.empty((nb, 3))
    m = faces.shape[0]
    for start in range(0, m, nb):
        n = min(nb, m - start)
        for t in range(n):
            for k in range(3):
                i = faces[start + t, k]
                c[t, k, 0] = v[i, 0]
                c[t, k, 1] = v[i, 1]
                c[t, k, 2] = v[i, 2]
        for t in range(n):
            j = start + t
            x0, y0, h0 = c[t, 0, 0], c[t, 0, 1], -c[t, 0, 2]
            x1, y1, h1 = c[t, 1, 0], c[t, 1, 1], -c[t, 1, 2]
            x2, y2, h2 = c[t, 2, 0], c[t, 2, 1], -c[t, 2, 2]
            ux, wx = x1 - x0, x2 - x0
            uy, wy = y1 - y0, y2 - y0
            fx = (((ux + wx) / 3.0 + x0) - gx0) * fx_scale
            fy = (((uy + wy) / 3.0 + y0) - gy0) * fy_scale
            fx = min(max(fx, 0.0), top)  # np.clip; NaN cannot occur for finite coordinates
            fy = min(max(fy, 0.0), top)
            cell[j] = np.int16(fy) * bins + np.int16(fx)
            du, dw = h1 - h0, h2 - h0
            depth[j] = h0 + (du + dw) / 3.0
            dl, dr = ux * wy, uy * wx
            det = abs(dl - dr)
            gradient[j], longest[j], lu, lw = _slope_sides(ux, uy, wx, wy, du, dw, det)
            ax, ay = x2 - x1, y2 - y1  # the third side itself, as the edge list has it
            sq[t, 0], sq[t, 1], sq[t, 2] = lu, lw, ax * ax + ay * ay
            mag = abs(dl) + abs(dr)
            span = abs(ux) + abs(uy) + abs(wx) + abs(wy)
            slack = emax * (2.0 * span + 8.0 * emax)  # the bound first: exact only if in doubt
            slack += errbound * mag
            slack += eps4 * (mag + slack)
            if det <= slack:
                e0, e1, e2 = _f32_error(x0, y0), _f32_error(x1, y1), _f32_error(x2, y2)
                slack = _slack_of(e0, e1, e2, span, mag, errbound, eps4)
            cand[j] = det <= slack
        for t in range(n):  # sides 01, 02, 12: corner 0 has 01 and 02, and so on
            _lower(dx2, faces[start + t, 0], _min2(sq[t, 0], sq[t, 1]))
            _lower(dx2, faces[start + t, 1], _min2(sq[t, 0], sq[t, 2]))
            _lower(dx2, faces[start + t, 2], _min2(sq[t, 1], sq[t, 2]))


def slope_ratio(ff: FaceField, min_depth: float, fast: bool | None = None
                ) -> tuple[np.ndarray, int]:
    """(``|grad h| * longest / depth`` where ``depth > min_depth`` and the gradient is
    finite, else NaN; how many faces were measured) for R803."""
    if fast if fast is not None else use_fast(len(ff.depth)):
        out = np.empty(len(ff.depth))
        n = _slope_kernel(ff.gradient, ff.longest, ff.depth, float(min_depth), out)
        return out, int(n)
    apply = ff.depth > min_depth
    apply &= np.isfinite(ff.gradient)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = ff.gradient * ff.longest
        ratio /= ff.depth
    ratio[~apply] = np.nan
    return ratio, int(apply.sum())


def wave_ratio(ff: FaceField, gravity: float, period: float, min_depth: float,
               fast: bool | None = None) -> tuple[np.ndarray, int]:
    """(``period * sqrt(g * max(depth, 0)) / longest`` where ``depth > min_depth`` and the
    longest edge is positive, else NaN; how many faces were measured) for R804."""
    if fast if fast is not None else use_fast(len(ff.depth)):
        out = np.empty(len(ff.depth))
        n = _wave_kernel(ff.longest, ff.depth, float(gravity), float(period),
                         float(min_depth), out)
        return out, int(n)
    apply = ff.depth > min_depth
    apply &= ff.longest > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(ff.depth, 0.0)
        ratio *= gravity
        np.sqrt(ratio, out=ratio)
        ratio *= period
        ratio /= ff.longest
    ratio[~apply] = np.nan
    return ratio, int(apply.sum())


@njit(cache=True, nogil=True, error_model="numpy")  # x / 0 is inf or NaN, as in numpy
def _slope_kernel(gradient, longest, depth, min_depth, out):  # pragma: no cover
    n = 0
    for j in range(depth.shape[0]):
        d, g = depth[j], gradient[j]
        if d > min_depth and math.isfinite(g):
            out[j] = g * longest[j] / d
            n += 1
        else:
            out[j] = np.nan
    return n


@njit(cache=True, nogil=True, error_model="numpy")  # no division by zero checks: guarded
def _wave_kernel(longest, depth, gravity, period, min_depth, out):  # pragma: no cover
    n = 0
    for j in range(depth.shape[0]):
        d, dx = depth[j], longest[j]
        if d > min_depth and dx > 0:
            out[j] = math.sqrt((d if d > 0.0 else 0.0) * gravity) * period / dx
            n += 1
        else:
            out[j] = np.nan
    return n


def written_decimals(values: np.ndarray, max_decimals: int = 15,
                     fast: bool | None = None, columns: int | None = None) -> int | None:
    """The fewest decimal places that reproduce every value exactly as read (the precision
    the file was written with), or None when none up to ``max_decimals`` does.
    ``columns``: only the first ones of a 2-D ``values``."""
    v = np.asarray(values, dtype=np.float64)
    if fast if fast is not None else use_fast(v.size // 2):
        a = frozen(v.reshape(len(v), -1) if v.ndim else v.reshape(1, 1), np.float64)
        k = a.shape[1] if columns is None else columns
        if not _any_finite(a, k):
            return None
        for d in range(max_decimals + 1):  # a wrong d fails within the first few values
            if _reproduces(a, k, float(10 ** d)):
                return d
        return None
    v = v.reshape(len(v), -1) if v.ndim else v.reshape(1, 1)
    if columns is not None:
        v = v[:, :columns]
    if not v.size or (not np.isfinite(float(v.min()) + float(v.max()))
                      and not np.isfinite(v).any()):
        return None
    sample = v[:: max(1, len(v) // 10000)]
    for d in range(max_decimals + 1):  # blocks of rows: no copy of the column pair
        if _round_trips(sample, d) and all(_round_trips(v[s:s + BLOCK], d)
                                           for s in range(0, len(v), BLOCK)):
            return d
    return None


def _round_trips(b: np.ndarray, d: int) -> bool:
    """Whether every finite value of ``b`` is unchanged by ``np.round(b, d)``."""
    same = np.round(b, d) == b
    return bool(same.all()) or bool((same | ~np.isfinite(b)).all())


@njit(cache=True, nogil=True)
def _any_finite(a, k):  # pragma: no cover - compiled
    for i in range(a.shape[0]):
        for c in range(k):
            if math.isfinite(a[i, c]):
                return True
    return False


@njit(cache=True, nogil=True)
def _reproduces(a, k, f):  # pragma: no cover - compiled; np.round(x, d) is rint(x * f) / f
    for i in range(a.shape[0]):
        for c in range(k):
            x = a[i, c]
            if math.isfinite(x) and np.rint(x * f) / f != x:
                return False
    return True


@dataclass(frozen=True)
class Rounding:
    """A stored precision R806 tries: ``decimals`` places, or IEEE single (``None``)."""

    decimals: int | None = None

    def apply(self, a: np.ndarray) -> np.ndarray:
        """``a`` as stored at this precision (float64)."""
        if self.decimals is None:
            return np.asarray(a, np.float64).astype(np.float32).astype(np.float64)
        return np.round(np.asarray(a, np.float64), self.decimals)

    def moves(self, xy: np.ndarray, fast: bool | None = None) -> bool:
        """Whether this rounding changes any x or y of ``xy`` (a NaN counts as changed):
        when it changes none, no node can newly coincide and no face can flip."""
        if fast if fast is not None else use_fast(2 * len(xy)):
            return bool(_moves(frozen(xy, np.float64), self.code))
        return not all(np.array_equal(self.apply(xy[s:s + BLOCK, :2]), xy[s:s + BLOCK, :2])
                       for s in range(0, len(xy), BLOCK))

    @property
    def code(self) -> float:
        """The kernels' form: the scale ``10**decimals``, or -1 for float32."""
        return -1.0 if self.decimals is None else float(10 ** self.decimals)


@njit(cache=True, nogil=True)
def _moves(xy, code):  # pragma: no cover - compiled; stops at the first changed value
    for i in range(xy.shape[0]):
        for c in range(2):
            if _rounded(xy[i, c], code) != xy[i, c]:
                return True
    return False


@njit(cache=True, nogil=True)
def _rounded(x, code):  # pragma: no cover - compiled; Rounding.apply of one value
    if code < 0:
        return np.float64(np.float32(x))
    return np.rint(x * code) / code


def _unwrapped(x: np.ndarray, faces: np.ndarray, geographic: bool
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x0, x1, x2 = x[faces[:, 0]], x[faces[:, 1]], x[faces[:, 2]]
    if geographic:
        x1 = x1 - 360.0 * np.round((x1 - x0) / 360.0)
        x2 = x2 - 360.0 * np.round((x2 - x0) / 360.0)
    return x0, x1, x2


def _orient_exact(x0, y0, x1, y1, x2, y2, idx: np.ndarray, out: np.ndarray) -> None:
    for j in idx.tolist():
        d = _det_exact(float(x1[j]), float(y1[j]), float(x2[j]), float(y2[j]),
                       float(x0[j]), float(y0[j]))
        out[j] = (d > 0) - (d < 0)


def _orient_float_then_exact(x0, y0, x1, y1, x2, y2) -> np.ndarray:
    dl, dr = (x1 - x0) * (y2 - y0), (y1 - y0) * (x2 - x0)
    det = dl - dr
    o = np.sign(det).astype(np.int8)
    _orient_exact(x0, y0, x1, y1, x2, y2,
                  np.flatnonzero(np.abs(det) <= _CCW_ERRBOUND_A * (np.abs(dl) + np.abs(dr))), o)
    return o


def orientation_changes(xy: np.ndarray, faces: np.ndarray, geographic: bool,
                        roundings: list[Rounding], fast: bool | None = None,
                        candidates: list[np.ndarray | None] | None = None
                        ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """For each rounding of ``xy``: (faces whose exact plan-view orientation sign
    changes, sign before, sign after), signs +1 ccw, -1 cw, 0 collinear.

    Only faces that rounding could flip are decided: with every coordinate moved by at most
    ``e`` (the face's largest rounding error), the orient2d determinant moves by at most
    ``2 e (|ux| + |uy| + |wx| + |wy|) + 8 e^2``, so a face whose floating-point determinant
    exceeds that plus the filter's own error bound keeps its sign; the candidates are decided
    before and after rounding by Shewchuk's filter and exact rational arithmetic.
    Longitudes are unwrapped per face for geographic meshes. ``candidates``: a
    trial's candidate faces when already found (``face_pass``), else None."""
    cands = list(candidates) if candidates is not None else [None] * len(roundings)
    todo = [k for k, c in enumerate(cands) if c is None]
    if fast is None:
        fast = use_fast(len(faces))
    if todo and fast and len(faces):
        mask = np.zeros((len(todo), len(faces)), np.bool_)
        _candidates_kernel(frozen(xy, np.float64), frozen(faces, index_dtype(len(xy))),
                           np.array([roundings[k].code for k in todo]), geographic,
                           _CCW_ERRBOUND_A, _EPS4, mask)
        found = [np.flatnonzero(row) for row in mask]
    elif todo:
        plan = xy[:, :2]
        errs = []
        for k in todo:
            d = roundings[k].apply(plan)
            d -= plan
            np.abs(d, out=d)
            errs.append(np.maximum(d[:, 0], d[:, 1]))
        found = _candidates_numpy(xy[:, 0], xy[:, 1], faces, geographic, errs)
    for k, c in zip(todo, found if todo else [], strict=True):
        cands[k] = c
    out = []
    for rnd, cand in zip(roundings, cands, strict=True):
        parts = []
        if len(cand) and not rnd.moves(xy, fast):
            cand = cand[:0]
        for s in range(0, len(cand), BLOCK):
            c = cand[s:s + BLOCK]
            sub = xy[faces[c].reshape(-1), :2]  # the candidates' corners, rounded below
            local = np.arange(len(sub)).reshape(-1, 3)
            r = rnd.apply(sub)
            before = _orient_float_then_exact(*_corners(sub[:, 0], sub[:, 1], local,
                                                        geographic))
            after = _orient_float_then_exact(*_corners(r[:, 0], r[:, 1], local, geographic))
            diff = before != after
            if diff.any():
                parts.append((c[diff], before[diff], after[diff]))
        if parts:
            out.append(tuple(np.concatenate(p) for p in zip(*parts, strict=True)))
        else:
            out.append((np.zeros(0, np.int64), np.zeros(0, np.int8), np.zeros(0, np.int8)))
    return out  # type: ignore[return-value]


def _corners(x: np.ndarray, y: np.ndarray, f: np.ndarray, geographic: bool) -> tuple:
    x0, x1, x2 = _unwrapped(x, f, geographic)
    return x0, y[f[:, 0]], x1, y[f[:, 1]], x2, y[f[:, 2]]


def _candidates_numpy(x: np.ndarray, y: np.ndarray, faces: np.ndarray, geographic: bool,
                      errs: list[np.ndarray]) -> list[np.ndarray]:
    """Per trial, the faces whose determinant is within the rounding slack (sorted)."""
    found: list[list[np.ndarray]] = [[] for _ in errs]
    eps4 = 4.0 * np.finfo(np.float64).eps
    for s in range(0, len(faces), BLOCK):
        f = faces[s:s + BLOCK]
        x0, x1, x2 = _unwrapped(x, f, geographic)
        y0, y1, y2 = y[f[:, 0]], y[f[:, 1]], y[f[:, 2]]
        ux, uy, wx, wy = x1 - x0, y1 - y0, x2 - x0, y2 - y0
        dl, dr = ux * wy, uy * wx
        det = np.abs(dl - dr)
        mag = np.abs(dl)
        mag += np.abs(dr)
        np.abs(ux, out=ux)
        np.abs(uy, out=uy)
        np.abs(wx, out=wx)
        np.abs(wy, out=wy)
        span = ux + uy
        span += wx
        span += wy
        for k, err in enumerate(errs):
            e = np.maximum(np.maximum(err[f[:, 0]], err[f[:, 1]]), err[f[:, 2]])
            slack = e * (2.0 * span + 8.0 * e)
            slack += _CCW_ERRBOUND_A * mag
            slack += eps4 * (mag + slack)
            found[k].append(s + np.flatnonzero(det <= slack))
    return [np.concatenate(c) if c else np.zeros(0, np.int64) for c in found]


@njit(cache=True, nogil=True)
def _corner_error(xy, i, code):  # pragma: no cover - compiled
    x, y = xy[i, 0], xy[i, 1]
    ex = abs(_rounded(x, code) - x)
    ey = abs(_rounded(y, code) - y)
    if ex != ex or ey != ey:  # np.maximum propagates NaN
        return np.nan
    return ex if ex >= ey else ey


@njit(cache=True, nogil=True)
def _candidates_kernel(xy, faces, codes, geographic, errbound, eps4,
                       mask):  # pragma: no cover - compiled; compared with numpy
    for j in range(faces.shape[0]):
        i0, i1, i2 = faces[j, 0], faces[j, 1], faces[j, 2]
        x0, x1, x2 = xy[i0, 0], xy[i1, 0], xy[i2, 0]
        if geographic:
            x1 = x1 - 360.0 * np.rint((x1 - x0) / 360.0)
            x2 = x2 - 360.0 * np.rint((x2 - x0) / 360.0)
        y0 = xy[i0, 1]
        ux, uy, wx, wy = x1 - x0, xy[i1, 1] - y0, x2 - x0, xy[i2, 1] - y0
        dl, dr = ux * wy, uy * wx
        det = abs(dl - dr)
        mag = abs(dl) + abs(dr)
        span = abs(ux) + abs(uy) + abs(wx) + abs(wy)
        for k in range(codes.shape[0]):
            e0 = _corner_error(xy, i0, codes[k])
            e1 = _corner_error(xy, i1, codes[k])
            e2 = _corner_error(xy, i2, codes[k])
            slack = _slack_of(e0, e1, e2, span, mag, errbound, eps4)
            mask[k, j] = det <= slack


def coincident_groups(xy: np.ndarray, rounding: Rounding | None = None,
                      fast: bool | None = None) -> np.ndarray:
    """Group id per node (ids shared only by nodes at exactly the same x, y; -1 for a node
    alone at its position). One sort of a 64-bit hash of the two coordinates' bits finds the
    few hash values that repeat; only the nodes holding them are compared exactly (so hash
    collisions cannot merge nodes)."""
    n = len(xy)
    gid = np.full(n, -1, np.int64)
    if n < 2:
        return gid
    key = np.empty(n, np.uint64)
    if fast if fast is not None else use_fast(n):
        _position_keys(frozen(xy, np.float64), 0.0 if rounding is None else rounding.code,
                       key)
    else:
        for s in range(0, n, BLOCK):
            b = xy[s:s + BLOCK, :2] if rounding is None else rounding.apply(xy[s:s + BLOCK, :2])
            key[s:s + BLOCK] = _mix(b[:, 0] + 0.0, b[:, 1] + 0.0)  # -0.0 and 0.0: one place
    srt = np.sort(key)
    dup = srt[1:][srt[1:] == srt[:-1]]
    del srt
    if not len(dup):
        return gid
    dup = np.unique(dup)
    pos = np.minimum(np.searchsorted(dup, key), len(dup) - 1)
    idx = np.flatnonzero(dup[pos] == key)
    p = xy[idx, :2] if rounding is None else rounding.apply(xy[idx, :2])
    x, y = p[:, 0] + 0.0, p[:, 1] + 0.0
    sub = np.lexsort((y, x))
    xs, ys = x[sub], y[sub]
    start = np.ones(len(idx), bool)
    start[1:] = (xs[1:] != xs[:-1]) | (ys[1:] != ys[:-1])
    g = np.cumsum(start) - 1
    keep = np.bincount(g)[g] >= 2
    gid[idx[sub][keep]] = g[keep]
    return gid


_MUL = np.uint64(0x9E3779B97F4A7C15)
_MUL2 = np.uint64(0xBF58476D1CE4E5B9)


def _mix(bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """A 64-bit hash of both coordinates' bits (a grid's raw bits collide)."""
    with np.errstate(over="ignore"):
        k = bx.view(np.uint64) * _MUL
        k ^= k >> np.uint64(31)
        k += by.view(np.uint64)
        k *= _MUL2
        k ^= k >> np.uint64(29)
    return k


@njit(cache=True, nogil=True)
def _position_keys(xy, code, out):  # pragma: no cover - compiled; the same hash as _mix
    buf = np.empty(2, np.float64)
    bits = buf.view(np.uint64)
    s31, s29 = np.uint64(31), np.uint64(29)
    for i in range(xy.shape[0]):
        x, y = xy[i, 0], xy[i, 1]
        if code != 0.0:
            x, y = _rounded(x, code), _rounded(y, code)
        buf[0] = x + 0.0
        buf[1] = y + 0.0
        k = bits[0] * _MUL
        k ^= k >> s31
        k += bits[1]
        k *= _MUL2
        k ^= k >> s29
        out[i] = k


@dataclass(frozen=True)
class MapGrid:
    """A ``bins`` x ``bins`` plan grid over the vertices' extent, for the value maps of the
    HTML report (one int16 cell id per node or face instead of stored coordinates)."""

    x0: float
    y0: float
    sx: float
    sy: float
    bins: int = 64

    @classmethod
    def of(cls, vertices: np.ndarray, bins: int = 64) -> MapGrid:
        if use_fast(len(vertices) // 2):  # the same extremes in one compiled pass
            ok, x0, x1, y0, y1 = _finite_extent(frozen(vertices, np.float64))
            if not ok:
                return cls(0.0, 0.0, 1.0, 1.0, bins)
            if 0.0 not in (x0, x1, y0, y1):  # a zero extreme: numpy's choice of its sign
                return cls(float(x0), float(y0), (float(x1) - x0) or 1.0,
                           (float(y1) - y0) or 1.0, bins)
        x, y = vertices[:, 0], vertices[:, 1]
        fin = np.isfinite(x) & np.isfinite(y)
        if not fin.any():
            return cls(0.0, 0.0, 1.0, 1.0, bins)
        if not fin.all():
            x, y = x[fin], y[fin]
        x0, y0 = float(x.min()), float(y.min())
        return cls(x0, y0, (float(x.max()) - x0) or 1.0, (float(y.max()) - y0) or 1.0, bins)

    def cells(self, x: np.ndarray, y: np.ndarray, fast: bool = False) -> np.ndarray:
        """Cell id ``row * bins + column`` (positions outside the extent are clipped;
        ``fast``: one numba loop, the same arithmetic)."""
        b = self.bins
        if fast and len(x):
            out = np.empty(len(x), np.int16)
            _cells_kernel(frozen(x, np.float64), frozen(y, np.float64), float(self.x0),
                          float(self.y0), float(b / self.sx), float(b / self.sy), b, out)
            return out
        fx = (x - self.x0) * (b / self.sx)
        fy = (y - self.y0) * (b / self.sy)
        np.clip(fx, 0, b - 1, out=fx)
        np.clip(fy, 0, b - 1, out=fy)
        c = fy.astype(np.int16)
        c *= b
        c += fx.astype(np.int16)
        return c

    def value_map(self, cells: np.ndarray, values: np.ndarray) -> dict:
        """The largest value in each cell (None where empty or every value is NaN)."""
        return self.map_of(*self.maxima(cells, values))

    def maxima(self, cells: np.ndarray, values: np.ndarray, fast: bool = False
               ) -> tuple[np.ndarray, bool]:
        """(the largest value in each cell, -inf where none; whether any value is finite);
        ``fast``: one numba loop."""
        grid = np.full(self.bins * self.bins, -np.inf)
        if fast and len(cells):
            return grid, bool(_maxima_kernel(frozen(cells, np.int16),
                                             frozen(values, np.float64), grid))
        if not np.isfinite(values).any():
            return grid, False
        for s in range(0, len(cells), BLOCK):
            np.fmax.at(grid, cells[s:s + BLOCK], values[s:s + BLOCK])  # fmax skips NaN
        return grid, True

    def map_of(self, grid: np.ndarray, any_finite: bool) -> dict:
        """``value_map``'s output from ``maxima``."""
        if not any_finite:
            return {}
        b = self.bins
        rows = grid.reshape(b, b).tolist()
        return {"x_edges": np.linspace(self.x0, self.x0 + self.sx, b + 1).tolist(),
                "y_edges": np.linspace(self.y0, self.y0 + self.sy, b + 1).tolist(),
                "max": [[c if np.isfinite(c) else None for c in row] for row in rows]}


@njit(cache=True, nogil=True)
def _finite_extent(v):  # pragma: no cover - compiled; tested against MapGrid's numpy path
    """(any point with finite x and y, min x, max x, min y, max y over those points)."""
    x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
    ok = False
    for i in range(v.shape[0]):
        x, y = v[i, 0], v[i, 1]
        if np.isfinite(x) and np.isfinite(y):
            ok = True
            x0, x1 = min(x0, x), max(x1, x)
            y0, y1 = min(y0, y), max(y1, y)
    return ok, x0, x1, y0, y1


@njit(cache=True, nogil=True)
def _abs_max_xy(v):  # pragma: no cover - compiled; tested against numpy
    """(max |x|, max |y|) over the rows of ``v``; NaN when one is NaN (as np.max)."""
    bx, by = 0.0, 0.0
    for i in range(v.shape[0]):
        ax, ay = abs(v[i, 0]), abs(v[i, 1])
        if not ax <= bx:  # larger, or NaN
            bx = ax if bx == bx else bx
        if not ay <= by:
            by = ay if by == by else by
    return bx, by


@njit(cache=True, nogil=True)
def _maxima_kernel(cells, values, grid):  # pragma: no cover - compiled; np.fmax.at
    finite = False
    for i in range(cells.shape[0]):
        x = values[i]
        if x > grid[cells[i]]:  # False for NaN: fmax skips it
            grid[cells[i]] = x
        if not finite and math.isfinite(x):
            finite = True
    return finite


@njit(cache=True, nogil=True)
def _cells_kernel(x, y, gx0, gy0, fx_scale, fy_scale, bins, out):  # pragma: no cover
    top = bins - 1
    for i in range(x.shape[0]):
        fx = min(max((x[i] - gx0) * fx_scale, 0.0), top)
        fy = min(max((y[i] - gy0) * fy_scale, 0.0), top)
        out[i] = np.int16(fy) * bins + np.int16(fx)
