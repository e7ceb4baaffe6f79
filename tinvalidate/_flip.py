"""Edge flips on a plan-view triangulation: Lawson's algorithm and elevation-driven diagonal
choices, as one compiled kernel (numba) with a vectorised numpy fallback.

Both keep the vertex set, the boundary edges and the holes (only edges with exactly two
consistently oriented faces and a strictly convex quad are flipped), so every result is a
triangulation of the same domain. Modes:

- ``DELAUNAY``: flip while the opposite vertex lies strictly inside the circumcircle
  (beyond ``rtol`` of the determinant's scale): Lawson's algorithm, which ends in the
  constrained Delaunay triangulation of the domain with its boundary edges as constraints;
- ``ADAPTIVE``: flip a near-co-circular quad (``|incircle| <= rtol * scale``, so both
  diagonals are Delaunay within the tolerance) when the other diagonal's endpoints differ
  strictly less in elevation: the raster ``adaptive`` rule, where the points leave the
  diagonal open. Each flip strictly lowers the sum of ``|dz|`` over the edges, so it ends.

The compiled kernel works through a stack of edges (each flip re-queues the quad's four
sides), the fallback in rounds of independent flips (no two in one face), so they may
stop in different triangulations where flips are ambiguous; both return a triangulation in
which no flippable edge is left.
"""

from __future__ import annotations

import os

import numpy as np

from . import _fast
from ._fast import njit

DELAUNAY, ADAPTIVE = 0, 1
# below this the numpy rounds (no JIT compile or cache load for small meshes); above it the
# rounds' repeated edge tables cost more than the kernel's cache load
FLIP_FAST_MIN_FACES = 20_000


@njit(cache=True, nogil=True)
def _orient(ax, ay, bx, by, cx, cy):  # pragma: no cover - compiled
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True, nogil=True)
def _incircle(ax, ay, bx, by, cx, cy, dx, dy):  # pragma: no cover - compiled
    adx, ady, bdx, bdy, cdx, cdy = ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy
    la, lb, lc = adx * adx + ady * ady, bdx * bdx + bdy * bdy, cdx * cdx + cdy * cdy
    det = (la * (bdx * cdy - bdy * cdx) + lb * (cdx * ady - cdy * adx)
           + lc * (adx * bdy - ady * bdx))
    scale = (la * (abs(bdx * cdy) + abs(bdy * cdx)) + lb * (abs(cdx * ady) + abs(cdy * adx))
             + lc * (abs(adx * bdy) + abs(ady * bdx)))
    return det, scale


@njit(cache=True, nogil=True)
def _flip_kernel(f, twin, x, y, z, mode, rtol, max_flips):  # pragma: no cover - compiled
    n_he = twin.shape[0]
    stack = np.empty_like(twin)  # each half-edge id at most once (``queued``)
    queued = np.zeros(n_he, np.bool_)
    top = 0
    for h in range(n_he):
        if twin[h] > h:
            stack[top] = h
            queued[h] = True
            top += 1
    flips = 0
    while top > 0:
        top -= 1
        h = stack[top]
        queued[h] = False
        t = twin[h]
        if t < 0:
            continue
        f1, s1 = h // 3, h % 3
        f2, s2 = t // 3, t % 3
        p, q, r1 = f[f1, s1], f[f1, (s1 + 1) % 3], f[f1, (s1 + 2) % 3]
        if f[f2, s2] != q or f[f2, (s2 + 1) % 3] != p:
            continue  # inconsistent orientation: not a flippable interior edge
        r2 = f[f2, (s2 + 2) % 3]
        if r1 == r2:
            continue
        o1 = _orient(x[p], y[p], x[q], y[q], x[r1], y[r1])
        o2 = _orient(x[q], y[q], x[p], y[p], x[r2], y[r2])
        if o1 * o2 <= 0:
            continue
        if (_orient(x[r1], y[r1], x[r2], y[r2], x[p], y[p])
                * _orient(x[r1], y[r1], x[r2], y[r2], x[q], y[q])) >= 0:
            continue  # quad not strictly convex
        det, scale = _incircle(x[p], y[p], x[q], y[q], x[r1], y[r1], x[r2], y[r2])
        viol = det if o1 > 0 else -det
        if mode == 0:
            if not viol > rtol * scale:
                continue
        else:
            if abs(viol) > rtol * scale:
                continue
            if not abs(z[r1] - z[r2]) < abs(z[p] - z[q]):
                continue
        if flips >= max_flips:
            return flips, True
        a = np.int64(twin[3 * f1 + (s1 + 1) % 3])  # outer side q-r1
        b = np.int64(twin[3 * f1 + (s1 + 2) % 3])  # outer side r1-p
        c = np.int64(twin[3 * f2 + (s2 + 1) % 3])  # outer side p-r2
        d = np.int64(twin[3 * f2 + (s2 + 2) % 3])  # outer side r2-q
        f[f1, 0], f[f1, 1], f[f1, 2] = p, r2, r1
        f[f2, 0], f[f2, 1], f[f2, 2] = r2, q, r1
        new_he = (3 * f1, 3 * f1 + 1, 3 * f1 + 2, 3 * f2, 3 * f2 + 1, 3 * f2 + 2)
        outer = (c, 3 * f2 + 2, b, d, a, 3 * f1 + 1)
        for k in range(6):
            twin[new_he[k]] = outer[k]
            if outer[k] >= 0:
                twin[outer[k]] = new_he[k]
        for k in (0, 2, 3, 4):
            e = new_he[k]
            if outer[k] >= 0 and not queued[e] and not queued[outer[k]]:
                stack[top] = e
                queued[e] = True
                top += 1
        flips += 1
    return flips, False


def use_kernel(n_faces: int) -> bool:
    """The points ensemble's compiled kernels (flips, the domain's flood fill) from
    FLIP_FAST_MIN_FACES faces on, when numba is there, unless ``TINVALIDATE_NUMBA`` says
    otherwise (``1`` forces them, ``0`` turns them off)."""
    env = os.environ.get("TINVALIDATE_NUMBA")
    return _fast.HAVE_NUMBA and env != "0" and (env == "1" or n_faces >= FLIP_FAST_MIN_FACES)


@njit(cache=True, nogil=True)
def _twins_kernel(order, first, count, out):  # pragma: no cover - compiled
    for h in range(out.shape[0]):
        out[h] = -1
    for e in range(count.shape[0]):
        if count[e] == 2:
            a, b = order[first[e]], order[first[e] + 1]
            out[a] = b
            out[b] = a
    return out


def twins(faces: np.ndarray, inc) -> np.ndarray:
    """Half-edge ``3 * face + slot`` (from corner ``slot`` to the next) to the half-edge of
    the other face on the same edge, -1 on boundary and non-manifold edges; in the index
    type (int32 below 2^31 half-edges), read off the edge table in one compiled pass (the
    flips' peak: numpy's pairs and an int64 table cost 96 B per vertex more)."""
    it = _fast.index_dtype(3 * len(faces))
    return _twins_kernel(_fast.frozen(inc.order, it), _fast.frozen(inc.first, np.int64),
                         _fast.frozen(inc.face_count, np.int64), np.empty(3 * len(faces), it))


def flip(faces: np.ndarray, n_vertices: int, xyz: np.ndarray, mode: int = DELAUNAY,
         rtol: float = 1e-9, fast: bool | None = None, inc=None) -> tuple[
             np.ndarray, int, bool]:
    """``(faces, flips, exhausted)``: a copy of ``faces`` with every flippable edge flipped
    under ``mode``; ``exhausted`` says the flip budget (10 per face, plus 1,000) ran out
    first. ``xyz`` gives plan x, y and the elevation. Compiled kernel when numba is there
    (``fast=None``: from FLIP_FAST_MIN_FACES faces on, unless ``TINVALIDATE_NUMBA=0``), else
    vectorised rounds. ``inc``: the edge incidence of ``faces`` if already built."""
    from .topology import edge_incidence

    f = np.ascontiguousarray(faces, dtype=np.int64).copy()
    if len(f) == 0:
        return f, 0, False
    budget = 10 * len(f) + 1000
    x, y, z = (np.ascontiguousarray(xyz[:, k], dtype=np.float64) for k in range(3))
    if fast is None:
        fast = use_kernel(len(f))
    if fast:
        tw = twins(f, inc if inc is not None else edge_incidence(f, n_vertices))
        flips, exhausted = _flip_kernel(f, tw, x, y, z, int(mode), float(rtol), budget)
        return f, int(flips), bool(exhausted)
    return _flip_rounds(f, n_vertices, x, y, z, mode, rtol, budget)


def _orient_np(xa, ya, xb, yb, xc, yc):
    return (xb - xa) * (yc - ya) - (yb - ya) * (xc - xa)


def _flip_rounds(f: np.ndarray, n: int, x: np.ndarray, y: np.ndarray, z: np.ndarray,
                 mode: int, rtol: float, budget: int) -> tuple[np.ndarray, int, bool]:
    """The numpy fallback: rounds of independent flips (an edge flips when it has the
    highest priority in both its faces)."""
    from .topology import edge_incidence, twin_pairs

    total = 0
    while True:
        inc = edge_incidence(f, n)
        _, h1, h2 = twin_pairs(inc)
        flat = f.reshape(-1)
        f1, s1, f2, s2 = h1 // 3, h1 % 3, h2 // 3, h2 % 3
        p, q = flat[h1], f[f1, (s1 + 1) % 3]
        r1, r2 = f[f1, (s1 + 2) % 3], f[f2, (s2 + 2) % 3]
        ok = (flat[h2] == q) & (f[f2, (s2 + 1) % 3] == p) & (r1 != r2)
        o1 = _orient_np(x[p], y[p], x[q], y[q], x[r1], y[r1])
        o2 = _orient_np(x[q], y[q], x[p], y[p], x[r2], y[r2])
        ok &= (o1 * o2 > 0) & (_orient_np(x[r1], y[r1], x[r2], y[r2], x[p], y[p])
                               * _orient_np(x[r1], y[r1], x[r2], y[r2], x[q], y[q]) < 0)
        det, scale = _incircle_np(x, y, p, q, r1, r2)
        viol = np.where(o1 > 0, det, -det)
        if mode == DELAUNAY:
            ok &= viol > rtol * scale
            prio = viol / np.maximum(scale, 1e-300)
        else:
            ok &= np.abs(viol) <= rtol * scale
            old, new = np.abs(z[p] - z[q]), np.abs(z[r1] - z[r2])
            ok &= new < old
            prio = old - new
        cand = np.flatnonzero(ok)
        if len(cand) == 0:
            return f, total, False
        rank = np.empty(len(cand), np.int64)
        rank[np.lexsort((cand, prio[cand]))] = np.arange(len(cand))
        best = np.full(len(f), -1, np.int64)
        np.maximum.at(best, f1[cand], rank)
        np.maximum.at(best, f2[cand], rank)
        c = cand[(best[f1[cand]] == rank) & (best[f2[cand]] == rank)]
        if total + len(c) > budget:
            return f, total, True
        a, b, u, v = p[c], q[c], r1[c], r2[c]
        f[f1[c]] = np.column_stack([a, v, u])
        f[f2[c]] = np.column_stack([v, b, u])
        total += len(c)


def _incircle_np(x, y, p, q, r1, r2):
    adx, ady = x[p] - x[r2], y[p] - y[r2]
    bdx, bdy = x[q] - x[r2], y[q] - y[r2]
    cdx, cdy = x[r1] - x[r2], y[r1] - y[r2]
    la, lb, lc = adx * adx + ady * ady, bdx * bdx + bdy * bdy, cdx * cdx + cdy * cdy
    det = (la * (bdx * cdy - bdy * cdx) + lb * (cdx * ady - cdy * adx)
           + lc * (adx * bdy - ady * bdx))
    scale = (la * (np.abs(bdx * cdy) + np.abs(bdy * cdx))
             + lb * (np.abs(cdx * ady) + np.abs(cdy * adx))
             + lc * (np.abs(adx * bdy) + np.abs(ady * bdx)))
    return det, scale
