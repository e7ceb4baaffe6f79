"""The exact plan-view embedding certificate, and the search for overlapping faces where
it fails."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._fast import HAVE_NUMBA, frozen, index_dtype, njit, use_fast
from . import CHUNK as _CHUNK
from .frames import _min3


def _cycle_order(succ: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For a permutation made of cycles: (cycle label = smallest member, position of each
    element counted from that smallest member), by pointer doubling."""
    n = len(succ)
    lab = np.arange(n)
    nxt = succ.copy()
    rounds = max(1, int(np.ceil(np.log2(max(n, 2)))))
    for _ in range(rounds):
        np.minimum(lab, lab[nxt], out=lab)
        nxt = nxt[nxt]
    # break each cycle just before its root and rank by distance to the break
    term = succ[np.arange(n)] == lab
    nxt = np.where(term, np.arange(n), succ)
    dist = np.where(term, 0, 1)
    for _ in range(rounds):
        dist = dist + dist[nxt]
        nxt = nxt[nxt]
    size = np.bincount(lab, minlength=n)
    return lab, size[lab] - 1 - dist


@dataclass
class EmbeddingCertificate:
    """The outcome of the exact plan-view embedding test."""

    certified: bool
    reason: str
    rings: int = 0
    ring_winding: np.ndarray | None = None  # winding number just inside each ring
    # True when only minority-orientation (or zero-area) faces stand in the way: every
    # overlap then lies inside a minority face, so the search can be confined to the
    # faces whose bounding boxes meet theirs
    localizable: bool = False


def dominant_orientation(orient: np.ndarray | tuple[int, int, int]) -> tuple[int, str | None]:
    """The majority sign of exact face orientations (+1 on ties) and what keeps the faces
    from all having it ("some faces have zero area", "faces have both orientations"), or
    None. Shared by the plan-view and the sphere embedding certificates. ``orient`` may
    also be its counts ``(positive, negative, all)`` (the partitioned engine's)."""
    if isinstance(orient, tuple):
        n_pos, n_neg, n_all = orient
    else:
        n_pos, n_neg = int(np.count_nonzero(orient > 0)), int(np.count_nonzero(orient < 0))
        n_all = len(orient)
    sign = 1 if n_pos >= n_neg else -1
    if n_pos + n_neg < n_all:
        return sign, "some faces have zero area"
    if n_pos and n_neg:
        return sign, "faces have both orientations"
    return sign, None


def certify_embedding(xy: np.ndarray, orient: np.ndarray | tuple[int, int, int],
                      he_start: np.ndarray,
                      he_end: np.ndarray, interior_ok: bool) -> EmbeddingCertificate:
    """Exact certificate that the plan view is an embedding (no two faces overlap).

    Argument: for a consistently oriented 2-manifold mapped linearly face by face, the
    number of faces covering a plan point ``y`` equals the winding number of the image of
    the boundary around ``y`` (interior edges cancel). If every face has the same (nonzero)
    orientation and the boundary loops are simple, pairwise disjoint rings, that winding
    number is constant between rings and changes by each ring's orientation across it; so
    the cover count is 0 or 1 everywhere iff just inside each ring the sum of the
    orientations of the rings containing it (itself included) is 0 or 1. Rings are checked
    with shapely (simplicity, disjointness, containment).

    ``xy`` is one global plan map of the vertices, ``orient`` the exact face orientations,
    ``he_start``/``he_end`` the vertex positions of the boundary half-edges in face order;
    ``interior_ok`` says every interior edge has two faces of opposite direction (and no
    edge has more than two).

    Localisation: when the boundary passes for the dominant orientation but some faces
    have the other one, the cover count at ``y`` is ``n+(y) + n-(y)`` while the winding
    gives ``n+(y) - n-(y)`` in {0, 1}; so ``y`` is covered twice exactly where some
    minority face lies, and every overlapping pair meets inside a minority face.
    """
    if not interior_ok:
        return EmbeddingCertificate(False, "the mesh is not a consistently oriented manifold")
    sign, problem = dominant_orientation(orient)
    cert = _certify_rings(xy, sign, he_start, he_end)
    if problem is None or not cert.certified:
        return cert if problem is None else EmbeddingCertificate(
            False, problem, cert.rings, cert.ring_winding)
    # the boundary is fine: the cover count is n+ - n- = winding in {0, 1}, so faces
    # overlap exactly where a minority face lies (see ``localizable``)
    return EmbeddingCertificate(False, problem, cert.rings, cert.ring_winding,
                                localizable=True)


def reoriented_suspects(xy: np.ndarray, orient: np.ndarray, faces: np.ndarray,
                        edge_face_count: np.ndarray, first: np.ndarray, order: np.ndarray,
                        max_rounds: int = 8, vertex_of: np.ndarray | None = None
                        ) -> np.ndarray | None:
    """The faces an overlap must lie in, proven on the faces all turned counter-clockwise,
    or None when the proof does not go through. For meshes that ``certify_embedding``
    cannot certify because faces are reversed (corner order swapped), duplicated or
    standing on fins: instead of a pairwise search over every face, the search runs over
    the faces near the returned ones (none: no two faces overlap).

    Argument. Reorder the corners of every clockwise face, so every face is
    counter-clockwise. For a plan point ``y`` on no edge, the winding number of a
    counter-clockwise triangle's boundary around ``y`` is 1 inside it, 0 outside; so the
    number ``n_R(y)`` of faces of a set ``R`` whose interior holds ``y`` is the winding
    number around ``y`` of the sum of their half-edges. Let the suspects ``S`` be the
    zero-area faces, the faces on an edge with three or more faces (fins, duplicates) or on
    a two-face edge that both traverse the same way after the reordering (a fold, or a
    duplicate), and ``R`` the rest. In ``R`` every edge with two faces cancels, so the sum
    is ``R``'s boundary; where a vertex has two outgoing boundary half-edges (loops that
    touch), the faces round it join ``S`` (a few rounds, at most ``max_rounds``). If the
    loops are then simple, disjoint rings with winding 0 or 1 just inside each
    (``_certify_rings``), ``n_R(y) <= 1`` everywhere. Two faces whose interiors meet share
    an open set, which holds a point ``y`` on no edge with ``n(y) >= 2``; so
    ``n_S(y) >= 1``: ``y`` lies inside a suspect face, and both faces meet it, so both
    bounding boxes meet that suspect's box. A search over the faces near ``S``
    (``faces_near``) therefore finds exactly the pairs a search over every face finds.

    Non-manifold input: fins and duplicates are suspects by their edges; a non-manifold
    vertex (two fans) shows as touching boundary loops and its faces join ``S``; faces
    with a repeated vertex index are not handled here (the caller does not ask).
    ``faces`` (M, 3); ``edge_face_count``, ``first``, ``order``: the edge incidence
    (half-edges ``3 f + side`` of edge ``e`` at ``order[first[e]:first[e] + count]``).
    ``vertex_of`` maps the faces' vertex numbers to rows of ``xy`` when they differ (a
    renumbered copy's faces; only the boundary rings' ends are looked up).
    """
    m = len(orient)
    if m == 0:
        return None
    if HAVE_NUMBA and use_fast(m):
        it = index_dtype(3 * m)
        suspect, start, end, proven = _suspects_kernel(
            frozen(faces.reshape(-1), it), frozen(orient, orient.dtype),
            frozen(edge_face_count, edge_face_count.dtype), frozen(first, first.dtype),
            frozen(order, order.dtype), len(xy), max_rounds)
    else:
        suspect, start, end, proven = _suspect_faces(faces, orient, edge_face_count, first,
                                                     order, len(xy), max_rounds)
    if not proven:
        return None
    if suspect.all():
        return np.arange(m)
    if vertex_of is not None:
        start, end = vertex_of[start].astype(np.int64), vertex_of[end].astype(np.int64)
    return np.flatnonzero(suspect) if _certify_rings(xy, 1, start, end).certified else None


def _suspect_faces(faces: np.ndarray, orient: np.ndarray, cnt: np.ndarray, first: np.ndarray,
                   order: np.ndarray, n_vertices: int, max_rounds: int
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """``_suspects_kernel`` in numpy passes (no numba): (suspect mask, start and end
    vertices of the rest's boundary half-edges, whether the rounds ended without touching
    loops)."""
    flat = faces.reshape(-1)
    flip = orient < 0
    suspect = orient == 0
    e2 = np.flatnonzero(cnt == 2)
    h1, h2 = order[first[e2]], order[first[e2] + 1]
    del e2
    f1, f2 = h1 // 3, h2 // 3
    bad = (flat[h1] == flat[h2]) != (flip[f1] != flip[f2])  # same way after the reordering
    suspect[f1[bad]] = True
    suspect[f2[bad]] = True
    ek = np.flatnonzero(cnt > 2)
    if len(ek):
        k = cnt[ek]
        pos = np.repeat(first[ek] - np.cumsum(k) + k, k) + np.arange(int(k.sum()))
        suspect[order[pos] // 3] = True
    e1 = order[first[np.flatnonzero(cnt == 1)]]
    for _ in range(max_rounds):
        r1, r2 = ~suspect[f1], ~suspect[f2]
        h = np.concatenate([e1[~suspect[e1 // 3]], h1[r1 & ~r2], h2[r2 & ~r1]])
        nxt = h - h % 3 + (h % 3 + 1) % 3
        turned = flip[h // 3]
        start = np.where(turned, flat[nxt], flat[h]).astype(np.int64)
        pinch = np.bincount(start, minlength=n_vertices) > 1
        if not pinch.any():
            end = np.where(turned, flat[h], flat[nxt]).astype(np.int64)
            return suspect, start, end, True
        suspect |= pinch[faces].any(axis=1)
    none = np.zeros(0, np.int64)
    return suspect, none, none, False


@njit(cache=True, nogil=True)
def _suspects_kernel(flat, orient, counts, first, order, n_vertices,
                     max_rounds):  # pragma: no cover - compiled
    """The suspects of ``reoriented_suspects`` and the rest's boundary in a few compiled
    passes over the edges: (suspect mask, start and end vertices of the rest's boundary
    half-edges in edge order, whether the rounds ended without touching loops)."""
    m = orient.shape[0]
    n_e = counts.shape[0]
    suspect = np.zeros(m, np.bool_)
    for f in range(m):
        suspect[f] = orient[f] == 0
    for e in range(n_e):  # folds and copies (same way after the reordering), fins
        c, i = counts[e], first[e]
        if c == 2:
            h1, h2 = order[i], order[i + 1]
            f1, f2 = h1 // 3, h2 // 3
            if (flat[h1] == flat[h2]) != ((orient[f1] < 0) != (orient[f2] < 0)):
                suspect[f1] = True
                suspect[f2] = True
        elif c > 2:
            for j in range(c):
                suspect[order[i + j] // 3] = True
    outs = np.zeros(n_vertices, np.int32)
    for _ in range(max_rounds):
        outs[:] = 0
        n_b = 0
        pinched = False
        for e in range(n_e):  # the rest's boundary: its half-edges' start vertices
            h = _rest_side(counts, first, order, suspect, e)
            if h < 0:
                continue
            s, _t = _side_ends(flat, orient, h)
            outs[s] += 1
            pinched |= outs[s] > 1
            n_b += 1
        if not pinched:
            start = np.empty(n_b, np.int64)
            end = np.empty(n_b, np.int64)
            k = 0
            for e in range(n_e):
                h = _rest_side(counts, first, order, suspect, e)
                if h >= 0:
                    start[k], end[k] = _side_ends(flat, orient, h)
                    k += 1
            return suspect, start, end, True
        for f in range(m):  # loops touch: the faces round those vertices join the suspects
            if outs[flat[3 * f]] > 1 or outs[flat[3 * f + 1]] > 1 or outs[flat[3 * f + 2]] > 1:
                suspect[f] = True
    return suspect, np.zeros(0, np.int64), np.zeros(0, np.int64), False


@njit(cache=True, nogil=True, inline="always")
def _rest_side(counts, first, order, suspect, e):  # pragma: no cover - compiled
    """The half-edge of edge ``e`` on the boundary of the faces that are not suspects, or
    -1: a one-face edge's of a non-suspect face, a two-face edge's non-suspect side when
    the other is a suspect."""
    c, i = counts[e], first[e]
    if c == 1:
        h = order[i]
        return -1 if suspect[h // 3] else h
    if c == 2:
        h1, h2 = order[i], order[i + 1]
        s1, s2 = suspect[h1 // 3], suspect[h2 // 3]
        if s1 == s2:
            return -1
        return h2 if s1 else h1
    return -1


@njit(cache=True, nogil=True, inline="always")
def _side_ends(flat, orient, h):  # pragma: no cover - compiled
    """(from, to) vertex of half-edge ``h`` with its face turned counter-clockwise."""
    nxt = h - h % 3 + (h % 3 + 1) % 3
    if orient[h // 3] < 0:
        return np.int64(flat[nxt]), np.int64(flat[h])
    return np.int64(flat[h]), np.int64(flat[nxt])


def _certify_rings(xy: np.ndarray, sign: int, he_start: np.ndarray,
                   he_end: np.ndarray) -> EmbeddingCertificate:
    """The boundary part of ``certify_embedding`` for faces of orientation ``sign``."""
    import shapely

    nb = len(he_start)
    if nb == 0:
        return EmbeddingCertificate(False, "no boundary: a closed surface cannot be embedded "
                                    "in the plan view")
    n_vertices = len(xy)
    out_of = np.full(n_vertices, -1, np.int64)
    out_deg = np.bincount(he_start, minlength=n_vertices)
    in_deg = np.bincount(he_end, minlength=n_vertices)
    if (out_deg > 1).any() or (in_deg != out_deg).any():
        return EmbeddingCertificate(False, "boundary vertices are not on exactly one loop")
    out_of[he_start] = np.arange(nb)
    succ = out_of[he_end]
    lab, pos = _cycle_order(succ)
    order = np.lexsort((pos, lab))
    ring_of = lab[order]
    starts = np.flatnonzero(np.append(True, ring_of[1:] != ring_of[:-1]))
    n_rings = len(starts)
    pts = xy[he_start[order]]
    ring_idx = np.repeat(np.arange(n_rings), np.diff(np.append(starts, nb)))
    sizes = np.bincount(ring_idx)
    if (sizes < 3).any():
        return EmbeddingCertificate(False, "a boundary loop has fewer than 3 edges", n_rings)
    rings = shapely.linearrings(pts, indices=ring_idx)
    if not shapely.is_simple(rings).all():
        return EmbeddingCertificate(False, "a boundary loop crosses itself in plan view",
                                    n_rings)
    tree = shapely.STRtree(rings)
    a, b = tree.query(rings, predicate="intersects")
    if (a != b).any():
        return EmbeddingCertificate(False, "two boundary loops touch or cross in plan view",
                                    n_rings)
    # ring orientation (shoelace), relative to the faces' orientation
    x, y = pts[:, 0], pts[:, 1]
    nxt = np.arange(nb) + 1
    ends = np.append(starts[1:], nb) - 1
    nxt[ends] = starts
    ring_area2 = np.bincount(ring_idx, weights=x * y[nxt] - x[nxt] * y, minlength=n_rings)
    ring_sign = np.sign(ring_area2).astype(np.int64) * sign
    polys = shapely.polygons(rings)
    first = shapely.points(pts[starts])
    pi, pj = shapely.STRtree(polys).query(first, predicate="within")
    keep = pi != pj
    winding = ring_sign + np.bincount(pi[keep], weights=ring_sign[pj[keep]],
                                      minlength=n_rings).astype(np.int64)
    if not np.isin(winding, (0, 1)).all():
        bad = int(np.count_nonzero(~np.isin(winding, (0, 1))))
        enclose = "boundary loop encloses" if bad == 1 else "boundary loops enclose"
        return EmbeddingCertificate(False, f"{bad} {enclose} a region covered more than once "
                                    "(or negatively)", n_rings, winding)
    return EmbeddingCertificate(True, f"consistently oriented faces inside "
                                f"{simple_loops(n_rings)}: every plan point is covered at "
                                "most once", n_rings, winding)


def simple_loops(n: int) -> str:
    """``1 simple boundary loop`` / ``3 simple, disjoint boundary loops`` (certificates)."""
    return "1 simple boundary loop" if n == 1 else f"{n} simple, disjoint boundary loops"


def faces_near(xy: np.ndarray, faces: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Faces whose bounding box meets the bounding box of one of the faces ``targets``
    (sorted positions, the targets included), in the vertex plan map ``xy``: a shapely
    STRtree of the targets' boxes, queried a chunk of faces at a time (closed boxes, as
    the pairwise search's candidate test)."""
    import shapely

    if len(targets) == 0:
        return np.zeros(0, np.int64)
    t = xy[faces[targets]]
    tl, th = t.min(axis=1), t.max(axis=1)
    tree = shapely.STRtree(shapely.box(tl[:, 0], tl[:, 1], th[:, 0], th[:, 1]))
    union_lo, union_hi = tl.min(axis=0), th.max(axis=0)
    x, y = xy[:, 0], xy[:, 1]
    # a face can only meet a target box if its own box meets the targets' overall box; with
    # finite coordinates (S106) it misses that closed box exactly when its corners share an
    # outside bit (Cohen-Sutherland outcodes, one byte a vertex): only the rest get boxes
    code = ((x < union_lo[0]).view(np.uint8) | ((x > union_hi[0]).view(np.uint8) << 1)
            | ((y < union_lo[1]).view(np.uint8) << 2) | ((y > union_hi[1]).view(np.uint8) << 3))
    out = []
    for c in range(0, len(faces), _CHUNK):
        rows = faces[c:c + _CHUNK]
        near = np.flatnonzero((code[rows[:, 0]] & code[rows[:, 1]] & code[rows[:, 2]]) == 0)
        if len(near) == 0:
            continue
        i0, i1, i2 = rows[near].T.astype(np.intp)
        lo_x, hi_x = _min3(x[i0], x[i1], x[i2])
        lo_y, hi_y = _min3(y[i0], y[i1], y[i2])
        hit, _ = tree.query(shapely.box(lo_x, lo_y, hi_x, hi_y))
        out.append(c + near[np.unique(hit)])
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def _orient_pts(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def triangles_overlap(t1: np.ndarray, t2: np.ndarray) -> np.ndarray:
    """Whether the interiors of triangle pairs intersect; ``t1``, ``t2`` are (P, 3, 2).

    Separating-line test: two triangles have disjoint interiors iff the line of some edge
    of one has the other triangle in its closed opposite half-plane. Shared vertices give
    exact zeros, so triangles that only share an edge or vertex do not overlap. Zero-area
    triangles have no interior and never overlap.
    """
    p = len(t1)
    separated = np.zeros(p, bool)
    for tri, other in ((t1, t2), (t2, t1)):
        ax, ay = tri[:, :, 0], tri[:, :, 1]
        area = _orient_pts(ax[:, 0], ay[:, 0], ax[:, 1], ay[:, 1], ax[:, 2], ay[:, 2])
        s = np.sign(area)
        separated |= s == 0
        for k in range(3):
            i, j = k, (k + 1) % 3
            # other's vertices relative to edge (i, j) of tri, signed so inside is positive
            o = np.stack([_orient_pts(ax[:, i], ay[:, i], ax[:, j], ay[:, j],
                                      other[:, m, 0], other[:, m, 1]) for m in range(3)], 1)
            o *= s[:, None]
            separated |= (o <= 0).all(axis=1)
    return ~separated


def overlapping_face_pairs(corners: np.ndarray, candidates: np.ndarray | None = None,
                           period: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (i < j) of faces whose plan-view interiors intersect.

    Candidate pairs come from a shapely STRtree of the face bounding boxes (``candidates``
    restricts the faces considered); each is then decided by ``triangles_overlap``. With
    ``period`` (360 for a geographic mesh that wraps the globe), faces reaching past
    ``x = period`` or below 0 are also tested shifted by one period, so faces are compared
    across the seam.
    """
    import shapely

    ids = np.arange(len(corners)) if candidates is None else np.asarray(candidates)
    c = corners[ids]
    if period is not None and len(c):
        xs = c[:, :, 0]
        hi_dup = np.flatnonzero(xs.max(axis=1) > period)
        lo_dup = np.flatnonzero(xs.min(axis=1) < 0)
        shift = np.zeros((1, 1, 2))
        extra = []
        for sel, d in ((hi_dup, -period), (lo_dup, period)):
            if len(sel):
                shift[0, 0, 0] = d
                extra.append((sel, c[sel] + shift))
        if extra:
            c = np.concatenate([c] + [e[1] for e in extra])
            ids = np.concatenate([ids] + [ids[e[0]] for e in extra])
    lo, hi = c.min(axis=1), c.max(axis=1)
    boxes = shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])
    tree = shapely.STRtree(boxes)
    a, b = tree.query(boxes)
    m = ids[a] < ids[b]
    a, b = a[m], b[m]
    out_a, out_b = [], []
    chunk = 1 << 20
    for s in range(0, len(a), chunk):
        aa, bb = a[s:s + chunk], b[s:s + chunk]
        hit = triangles_overlap(c[aa], c[bb])
        out_a.append(ids[aa[hit]])
        out_b.append(ids[bb[hit]])
    if not out_a:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pa, pb = np.concatenate(out_a), np.concatenate(out_b)
    if period is not None and len(pa):
        key = np.unique(pa.astype(np.int64) * (int(ids.max()) + 1) + pb)
        pa, pb = key // (int(ids.max()) + 1), key % (int(ids.max()) + 1)
    return pa, pb
