"""Pure numpy kernels for the combinatorics of a triangle list.

One sort of packed half-edge keys serves every edge-based check (unique edges, edge-face
counts, orientation, twin pairing); vertex fans come from pointer doubling on "darts" (a
corner and one of its two sides), so no Python loop ever runs over vertices, edges or faces.
Half-edge ``h = 3 f + s`` runs from ``faces[f, s]`` to ``faces[f, (s + 1) % 3]``; the corner
``c = 3 f + s`` is face ``f`` seen from vertex ``faces[f, s]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _fast


def _index_dtype(n: int) -> type:
    return np.int32 if n < 2**31 - 1 else np.int64


# Below this many graph edges, components come from the numpy labelling below instead of
# scipy.sparse.csgraph, whose import (0.3-0.5 s) would dominate a small run.
SMALL_GRAPH = 200_000


def connected_labels(n: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """Components of the undirected graph on ``0..n-1`` with edges ``(a[i], b[i])``:
    ``(count, label)``, components numbered by their smallest node, as
    ``scipy.sparse.csgraph.connected_components`` numbers them (tests compare the two).

    Small graphs: min-root hooking with full path compression (every round at least halves
    the trees of each component, so O(log n) vectorised rounds); large ones: scipy.
    """
    a = np.asarray(a, np.int64)
    b = np.asarray(b, np.int64)
    if len(a) >= SMALL_GRAPH:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        g = coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(n, n))
        count, lab = connected_components(g, directed=False)
        return int(count), lab
    parent = np.arange(n, dtype=np.int64)
    while True:
        pa, pb = parent[a], parent[b]
        differ = pa != pb
        if not differ.any():
            break
        pa, pb = pa[differ], pb[differ]
        np.minimum.at(parent, np.maximum(pa, pb), np.minimum(pa, pb))
        while True:  # compress: every node points at its root
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    roots = parent == np.arange(n)
    rank = np.cumsum(roots) - 1
    return int(roots.sum()), rank[parent]


@dataclass(frozen=True)
class EdgeIncidence:
    """Unique undirected edges and how the half-edges of the faces fall on them."""

    edges: np.ndarray  # (E, 2) int64, lo <= hi, sorted lexicographically
    face_count: np.ndarray  # (E,) number of half-edges (face sides) on each edge
    order: np.ndarray  # (3F,) half-edge ids grouped by edge (sorted by edge key)
    first: np.ndarray  # (E,) position in ``order`` of each edge's first half-edge


def edge_incidence(faces: np.ndarray, n_vertices: int) -> EdgeIncidence:
    """Unique edges with their face counts from a single sort of packed keys.

    The key ``lo << sbits | (hi - lo)`` (``sbits`` enough for the largest index span of an
    edge) is packed with the half-edge id into one int64 when it fits, so a plain ``sort``
    replaces a three-times slower ``argsort`` and decoding needs only shifts; otherwise a
    stable argsort of the edge key is the fallback.
    """
    n_he = 3 * len(faces)
    if n_he == 0:
        z = np.zeros(0, np.int64)
        return EdgeIncidence(np.zeros((0, 2), np.int64), z, z, z)
    if _fast.use_fast(len(faces)):
        edges, counts, order, first, t, d = _fast.edge_table(faces, n_vertices)
        inc = EdgeIncidence(edges, counts, order, first)
        object.__setattr__(inc, "_vertex_counts", (t, d))
        return inc
    f = np.asarray(faces)
    start = f.reshape(-1)
    end = np.empty_like(f)
    end[:, 0], end[:, 1], end[:, 2] = f[:, 1], f[:, 2], f[:, 0]
    end = end.reshape(-1)
    lo = np.minimum(start, end).astype(np.int64)
    span = np.maximum(start, end).astype(np.int64)
    del end
    span -= lo
    sbits = max(1, int(span.max()).bit_length())
    hbits = max(1, (n_he - 1).bit_length())
    vbits = max(1, int(max(n_vertices, 1)).bit_length())
    if vbits + sbits > 63:  # the edge key itself does not fit: sort (lo, hi) pairs
        order = np.lexsort((span, lo))
        lo, span = lo[order], span[order]
        new = np.empty(n_he, dtype=bool)
        new[0] = True
        new[1:] = (lo[1:] != lo[:-1]) | (span[1:] != span[:-1])
        first = np.flatnonzero(new)
        edges = np.column_stack([lo[first], lo[first] + span[first]])
        return EdgeIncidence(edges, np.diff(first, append=n_he), order, first)
    key = lo
    key <<= sbits
    key |= span
    del span
    if vbits + sbits + hbits <= 63:
        key <<= hbits
        key |= np.arange(n_he, dtype=np.int64)
        key.sort()
        order = key & ((1 << hbits) - 1)
        key >>= hbits
    else:
        order = np.argsort(key, kind="stable")
        key = key[order]
    new = np.empty(n_he, dtype=bool)
    new[0] = True
    np.not_equal(key[1:], key[:-1], out=new[1:])
    first = np.flatnonzero(new)
    del new
    counts = np.diff(first, append=n_he)
    uk = key[first]
    del key
    edges = np.empty((len(uk), 2), np.int64)
    np.right_shift(uk, sbits, out=edges[:, 0])
    np.bitwise_and(uk, (1 << sbits) - 1, out=edges[:, 1])
    edges[:, 1] += edges[:, 0]
    return EdgeIncidence(edges, counts, order, first)


def vertex_degrees(edges: np.ndarray, n_vertices: int) -> np.ndarray:
    """d(v): unique edges incident to each vertex (a self-loop counts twice)."""
    return np.bincount(edges.reshape(-1), minlength=n_vertices).astype(np.int64)


def vertex_face_counts(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """t(v): faces incident to each vertex."""
    return np.bincount(faces.reshape(-1), minlength=n_vertices).astype(np.int64)


def kernel_vertex_counts(inc: EdgeIncidence) -> tuple[np.ndarray, np.ndarray] | None:
    """(t(v), d(v)) when the compiled edge table counted them with ``inc``, else None."""
    return inc.__dict__.get("_vertex_counts")


def kernel_links(faces: np.ndarray, inc: EdgeIncidence, n_vertices: int) -> tuple:
    """``_fast.links`` on ``inc`` (fans, special corners, their labels, component count,
    vertex components, same-way edges), computed once per incidence (compiled path only)."""
    cached = inc.__dict__.get("_links")
    if cached is None:
        counts = kernel_vertex_counts(inc)
        t = counts[0] if counts is not None else np.bincount(
            faces.reshape(-1), minlength=n_vertices)
        cached = _fast.links(faces, inc.edges, inc.face_count, inc.order, inc.first, t,
                             n_vertices)
        object.__setattr__(inc, "_links", cached)
    return cached


def cached_twin_pairs(inc: EdgeIncidence) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``twin_pairs(inc)`` if some check already computed it, else None (costs nothing)."""
    return inc.__dict__.get("_twins")


def twin_pairs(inc: EdgeIncidence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every edge with exactly two face sides: (edge ids, half-edge 1, half-edge 2).

    Computed once per incidence and kept on it (M203 and the fans both need it).
    """
    cached = inc.__dict__.get("_twins")
    if cached is None:
        e2 = np.flatnonzero(inc.face_count == 2)
        pos = inc.first[e2]
        cached = (e2, inc.order[pos], inc.order[pos + 1])
        object.__setattr__(inc, "_twins", cached)
    return cached


def _corner_after(h: np.ndarray) -> np.ndarray:
    """Corner at the end of half-edge h (the next corner of the same face)."""
    r = h % 3
    return h - r + (r + 1) % 3


def _dart_fans(faces: np.ndarray, inc: EdgeIncidence, n_vertices: int) -> tuple[
        np.ndarray, np.ndarray]:
    """General fans: pointer doubling on darts (corner, side); any orientation.

    Faces are glued across edges with exactly two faces; the walk bounces back at sides on
    boundary or non-manifold edges, so a path fan and a cycle fan are both a single dart
    cycle, labelled by its smallest dart in ``ceil(log2(longest cycle))`` rounds. Returns a
    fan label per corner (3F) and the number of fans per vertex.
    """
    n_c = 3 * len(faces)
    if n_c == 0:
        return np.zeros(0, np.int64), np.zeros(n_vertices, np.int64)
    it = _index_dtype(2 * n_c)
    _, h1, h2 = twin_pairs(inc)
    flat = faces.reshape(-1)
    same = flat[h1] == flat[h2]
    s1, e1 = h1, _corner_after(h1)
    s2, e2 = h2, _corner_after(h2)
    # dart = 2 * corner + side; side 0 is the half-edge leaving the corner, side 1 the one
    # arriving at it. Leaving through a dart reaches its mate; go on out of the mate's other
    # side. With no mate, bounce back to the other side of the same corner.
    nxt = np.arange(2 * n_c, dtype=it)
    nxt ^= 1
    a1 = 2 * s1
    b1 = 2 * e1 + 1
    a2 = np.where(same, 2 * s2, 2 * e2 + 1)
    b2 = np.where(same, 2 * e2 + 1, 2 * s2)
    nxt[a1] = a2 ^ 1
    nxt[a2] = a1 ^ 1
    nxt[b1] = b2 ^ 1
    nxt[b2] = b1 ^ 1
    t = np.bincount(flat, minlength=n_vertices)
    rounds = max(1, int(np.ceil(np.log2(max(2 * int(t.max()), 2)))))
    lab = np.arange(2 * n_c, dtype=it)
    for _ in range(rounds):
        np.minimum(lab, lab[nxt], out=lab)
        nxt = nxt[nxt]
    fan = np.minimum(lab[0::2], lab[1::2]).astype(np.int64)
    roots = np.flatnonzero(fan // 2 == np.arange(n_c))
    fans = np.bincount(flat[roots], minlength=n_vertices).astype(np.int64)
    return fan, fans


def _orbit_lengths(succ: np.ndarray, start: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Steps until each walk ``c -> succ[c]`` from ``start`` returns to its start or falls
    off a boundary (``succ < 0``); -1 where that takes more than ``limit`` steps.

    All walks advance together, one gather per step; the arrays are compacted only when at
    least half of the walks have finished, so a few long fans do not cost full passes.
    """
    n = len(start)
    out = np.full(n, -1, np.int64)
    idx = np.arange(n)
    cur, st, lim = start.copy(), start, limit
    alive = np.ones(n, bool)
    step = 0
    while len(idx):
        step += 1
        nxt = succ[cur]
        fin = alive & ((nxt < 0) | (nxt == st))
        out[idx[fin]] = step
        alive &= ~fin
        alive &= step < lim
        n_alive = int(np.count_nonzero(alive))
        if n_alive * 2 <= len(idx):
            idx, cur, st, lim = idx[alive], nxt[alive], st[alive], lim[alive]
            alive = np.ones(len(idx), bool)
        else:
            cur = np.where(alive, nxt, cur)  # finished walks stand still (a valid corner)
    return out


@dataclass(frozen=True)
class Fans:
    """Fans of faces around each vertex.

    ``per_vertex[v]`` is the exact number of fans (0 for an unused vertex). Vertices with
    one fan are *simple*; for the others, ``special_corners`` (sorted global corner ids)
    carry a fan label each in ``special_labels``.
    """

    per_vertex: np.ndarray
    special_corners: np.ndarray
    special_labels: np.ndarray
    n_vertices: int

    def label(self, corners: np.ndarray, flat: np.ndarray) -> np.ndarray:
        """A fan label for each corner: the vertex id at a simple vertex, else ``V +`` the
        corner's fan label."""
        out = flat[corners].astype(np.int64)
        if len(self.special_corners):
            pos = np.searchsorted(self.special_corners, corners)
            pos = np.clip(pos, 0, len(self.special_corners) - 1)
            hit = self.special_corners[pos] == corners
            out[hit] = self.n_vertices + self.special_labels[pos[hit]]
        return out


def vertex_fans(faces: np.ndarray, inc: EdgeIncidence, n_vertices: int,
                t: np.ndarray | None = None) -> Fans:
    """Count the fans of faces around every vertex, exactly.

    Fast path: at a vertex whose edges are all manifold and consistently oriented, with 0
    or 2 boundary edges, walk the rotation from one corner (from the boundary corner on a
    boundary vertex) and compare the orbit length with ``t(v)``: equal means one fan. All
    vertices walk together, one gather per step, for ``max t(v)`` steps at most. Every other
    vertex (and any whose walk is short) is solved by the general dart method on the faces
    around it only.
    """
    n_c = 3 * len(faces)
    flat = faces.reshape(-1)
    if _fast.use_fast(len(faces)):
        per_vertex, corners, labels = kernel_links(faces, inc, n_vertices)[:3]
        return Fans(per_vertex, corners, labels, n_vertices)
    if t is None:
        t = np.bincount(flat, minlength=n_vertices)
    used = t > 0
    special = np.zeros(n_vertices, bool)
    cnt = inc.face_count
    nonman = inc.edges[cnt > 2]
    special[nonman.reshape(-1)] = True
    bed = inc.edges[cnt == 1]
    bdeg = np.bincount(bed.reshape(-1), minlength=n_vertices)
    special |= (bdeg != 0) & (bdeg != 2)
    e2, h1, h2 = twin_pairs(inc)
    bad_orient = flat[h1] == flat[h2]
    special[inc.edges[e2[bad_orient]].reshape(-1)] = True
    it = _index_dtype(n_c)
    # succ[c]: the corner at the same vertex across the edge leaving c (-1 on a boundary)
    succ = np.full(n_c, -1, dtype=it)
    succ[h1] = _corner_after(h2)
    succ[h2] = _corner_after(h1)
    # representative corner: any corner; at a boundary vertex the corner whose incoming
    # half-edge is a boundary edge (the head of the fan's chain)
    rep = np.full(n_vertices, -1, dtype=it)
    rep[flat] = np.arange(n_c, dtype=it)
    bh = inc.order[inc.first[cnt == 1]]
    heads = _corner_after(bh)
    hv = flat[heads]
    nheads = np.bincount(hv, minlength=n_vertices)
    rep[hv] = heads
    special |= (bdeg == 2) & (nheads != 1)
    cand = np.flatnonzero(used & ~special)
    done_len = _orbit_lengths(succ, rep[cand], t[cand])
    single = done_len == t[cand]
    special[cand[~single]] = True
    fans = np.zeros(n_vertices, np.int64)
    fans[cand[single]] = 1
    sp_v = np.flatnonzero(special & used)
    if len(sp_v) == 0:
        z = np.zeros(0, np.int64)
        return Fans(fans, z, z, n_vertices)
    face_sel = np.flatnonzero(special[faces].any(axis=1))
    sub = faces[face_sel]
    sub_inc = edge_incidence(sub, n_vertices)
    sub_fan, sub_fans = _dart_fans(sub, sub_inc, n_vertices)
    fans[sp_v] = sub_fans[sp_v]
    sub_c = np.arange(3 * len(sub))
    at_special = special[sub.reshape(-1)]
    gcorner = (3 * face_sel[:, None] + np.arange(3)).reshape(-1)[at_special]
    glabel = sub_fan[sub_c[at_special]]
    o = np.argsort(gcorner)
    return Fans(fans, gcorner[o], glabel[o], n_vertices)


@dataclass(frozen=True)
class BoundaryLoops:
    """Boundary edges (exactly one face side) chained into loops through the vertex fans."""

    edges: np.ndarray  # (B,) unique-edge ids of boundary edges
    loop_of_edge: np.ndarray  # (B,) loop id of each boundary edge
    n_loops: int
    closed: np.ndarray  # (n_loops,) True where every vertex of the loop continues it
    vertex_boundary_degree: np.ndarray  # (V,) boundary edges at each vertex


@dataclass(frozen=True)
class BoundarySides:
    """Each boundary edge's one side, in ascending edge order: the vertices its face
    traverses it from and to (face orientation), and its loop."""

    start: np.ndarray  # (B,) vertex positions
    end: np.ndarray  # (B,)
    loop_of_edge: np.ndarray  # (B,) as BoundaryLoops.loop_of_edge
    n_loops: int
    half_edge: np.ndarray  # (B,) the side as half-edge ``3 * face + corner``


def boundary_sides(flat: np.ndarray, inc_order: np.ndarray, inc_first: np.ndarray,
                   bedges: np.ndarray, loop_of_edge: np.ndarray, n_loops: int,
                   relabel: np.ndarray | None = None,
                   face_rows: np.ndarray | None = None) -> BoundarySides:
    """:class:`BoundarySides` of edges ``bedges`` of an edge table (``order``, ``first``)
    over the corners ``flat``; ``relabel`` maps its vertex numbers to the file's,
    ``face_rows`` its face rows (corner order within a row kept)."""
    h = inc_order[inc_first[bedges]].astype(np.int64)
    start, end = flat[h], flat[_corner_after(h)]
    if relabel is not None:
        start, end = relabel[start], relabel[end]
    if face_rows is not None:
        h = 3 * face_rows[h // 3].astype(np.int64) + h % 3
    return BoundarySides(start.astype(np.int64), end.astype(np.int64), loop_of_edge, n_loops,
                         h)


@dataclass(frozen=True)
class BoundarySummary:
    """What the manifold and topology layers report of the boundary loops."""

    n_edges: int  # boundary edges
    n_loops: int
    closed: np.ndarray  # (n_loops,) as BoundaryLoops.closed
    pinched: np.ndarray  # vertices with more than two boundary edges, ascending
    pinched_degree: np.ndarray  # their boundary edges
    n_nodes: int  # vertices on at least one boundary edge


def boundary_loops(faces: np.ndarray, inc: EdgeIncidence, fans: Fans,
                   n_vertices: int, bedges: np.ndarray | None = None) -> BoundaryLoops:
    """Trace boundary loops: at each fan, its two boundary sides continue one loop.

    Going through fans rather than vertices keeps two loops apart where they touch at a
    pinched vertex. A fan with other than two boundary sides (a fan ending on a
    non-manifold edge) leaves its loop open. Loops are numbered by their first edge in
    ``bedges`` (the edges with one face, ascending, unless the caller gives them in
    another order).
    """
    if bedges is None:
        bedges = np.flatnonzero(inc.face_count == 1)
    nb = len(bedges)
    bdeg = np.bincount(inc.edges[bedges].reshape(-1), minlength=n_vertices).astype(np.int64)
    if nb == 0:
        return BoundaryLoops(bedges, np.zeros(0, np.int64), 0, np.zeros(0, bool), bdeg)
    flat = faces.reshape(-1)
    h = inc.order[inc.first[bedges]]
    corners = np.concatenate([h, _corner_after(h)])
    ends_fan = fans.label(corners, flat)
    ends_edge = np.concatenate([np.arange(nb), np.arange(nb)])
    o = np.argsort(ends_fan, kind="stable")
    fs, es = ends_fan[o], ends_edge[o]
    newf = np.empty(len(fs), bool)
    newf[0] = True
    newf[1:] = fs[1:] != fs[:-1]
    starts = np.flatnonzero(newf)
    sizes = np.diff(starts, append=len(fs))
    pair = starts[sizes == 2]
    n_loops, lab = connected_labels(nb, es[pair], es[pair + 1])
    bad_fans = np.repeat(sizes != 2, sizes)
    open_loops = np.unique(lab[es[bad_fans]])
    closed = np.ones(n_loops, bool)
    closed[open_loops] = False
    return BoundaryLoops(bedges, lab.astype(np.int64), int(n_loops), closed, bdeg)


def face_components(edges: np.ndarray, faces: np.ndarray, n_vertices: int) -> tuple[
        int, np.ndarray]:
    """Components of faces connected through shared vertices.

    Returns ``(count, vertex_component)``; vertices no face uses get ``-1`` and are not
    counted (they are orphans, S104).
    """
    if len(faces) == 0:
        return 0, np.full(n_vertices, -1, np.int64)
    if _fast.use_fast(len(faces)):
        n, comp = _fast.components(edges, faces, n_vertices)
        return int(n), comp
    if len(edges) < SMALL_GRAPH:
        n_lab, lab = connected_labels(n_vertices, edges[:, 0], edges[:, 1])
    else:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import connected_components

        # edges are sorted by (lo, hi): they already are the CSR rows of the lo -> hi graph
        it = _index_dtype(max(n_vertices, len(edges)) + 1)
        indptr = np.zeros(n_vertices + 1, it)
        np.cumsum(np.bincount(edges[:, 0], minlength=n_vertices), out=indptr[1:])
        g = csr_matrix((np.ones(len(edges), np.int8), edges[:, 1].astype(it), indptr),
                       shape=(n_vertices, n_vertices))
        n_lab, lab = connected_components(g, directed=False)
    used = np.zeros(n_vertices, bool)
    used[faces.reshape(-1)] = True
    has_face = np.zeros(n_lab, bool)
    has_face[lab[used]] = True
    new_id = np.cumsum(has_face) - 1
    out = np.where(used, new_id[lab], -1).astype(np.int64)
    return int(has_face.sum()), out


def repeated_index(faces: np.ndarray) -> np.ndarray:
    """Mask of the faces that name one vertex twice (S102's; every later layer leaves them
    to it)."""
    f = faces
    if _fast.use_fast(len(f)):
        return _fast.repeated_index(f)
    return (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
