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
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def _index_dtype(n: int) -> type:
    return np.int32 if n < 2**31 - 1 else np.int64


@dataclass(frozen=True)
class EdgeIncidence:
    """Unique undirected edges and how the half-edges of the faces fall on them."""

    edges: np.ndarray  # (E, 2) int64, lo <= hi, sorted lexicographically
    face_count: np.ndarray  # (E,) number of half-edges (face sides) on each edge
    he_edge: np.ndarray  # (3F,) unique-edge id of each half-edge
    order: np.ndarray  # (3F,) half-edge ids grouped by edge (sorted by edge key)
    first: np.ndarray  # (E,) position in ``order`` of each edge's first half-edge


def edge_incidence(faces: np.ndarray, n_vertices: int) -> EdgeIncidence:
    """Unique edges with their face counts from a single sort of packed keys.

    The key ``lo * D + (hi - lo)`` (``D`` the largest index span of an edge plus one) is
    packed with the half-edge id into one int64 when it fits, so a plain ``sort`` replaces
    a three-times slower ``argsort``; otherwise a stable argsort is the fallback.
    """
    n_he = 3 * len(faces)
    if n_he == 0:
        z = np.zeros(0, np.int64)
        return EdgeIncidence(np.zeros((0, 2), np.int64), z, z, z, z)
    start = faces.reshape(-1)
    end = faces[:, [1, 2, 0]].reshape(-1)
    lo = np.minimum(start, end)
    span = np.maximum(start, end)
    span -= lo
    d = int(span.max()) + 1
    hbits = max(1, (n_he - 1).bit_length())
    if (max(n_vertices, 1) * d).bit_length() + hbits <= 63:
        key = lo * d
        key += span
        key <<= hbits
        key |= np.arange(n_he, dtype=np.int64)
        key.sort()
        order = key & ((1 << hbits) - 1)
        key >>= hbits
    else:
        key = lo * d + span
        order = np.argsort(key, kind="stable")
        key = key[order]
    del lo, span
    new = np.empty(n_he, dtype=bool)
    new[0] = True
    np.not_equal(key[1:], key[:-1], out=new[1:])
    first = np.flatnonzero(new)
    counts = np.diff(np.append(first, n_he))
    uk = key[first]
    elo = uk // d
    edges = np.column_stack([elo, elo + uk % d])
    eid_sorted = np.cumsum(new, dtype=np.int64)
    eid_sorted -= 1
    he_edge = np.empty(n_he, dtype=np.int64)
    he_edge[order] = eid_sorted
    return EdgeIncidence(edges, counts, he_edge, order, first)


def vertex_degrees(edges: np.ndarray, n_vertices: int) -> np.ndarray:
    """d(v): unique edges incident to each vertex (a self-loop counts twice)."""
    return np.bincount(edges.reshape(-1), minlength=n_vertices).astype(np.int64)


def vertex_face_counts(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """t(v): faces incident to each vertex."""
    return np.bincount(faces.reshape(-1), minlength=n_vertices).astype(np.int64)


def twin_pairs(inc: EdgeIncidence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every edge with exactly two face sides: (edge ids, half-edge 1, half-edge 2)."""
    e2 = np.flatnonzero(inc.face_count == 2)
    pos = inc.first[e2]
    return e2, inc.order[pos], inc.order[pos + 1]


def _corner_after(h: np.ndarray) -> np.ndarray:
    """Corner at the end of half-edge h (the next corner of the same face)."""
    return h - h % 3 + (h % 3 + 1) % 3


def vertex_fans(faces: np.ndarray, inc: EdgeIncidence, n_vertices: int) -> tuple[
        np.ndarray, np.ndarray]:
    """Connected fans of faces around each vertex, glued across edges with exactly two faces.

    Returns ``(fan_of_corner, fans_per_vertex)``: a fan id (the smallest dart id in it) for
    each of the 3F corners, and the number of fans at each vertex. Orientation-agnostic: the
    walk around a vertex goes through darts (corner, side), so a flipped face does not split
    a fan. Sides on boundary or non-manifold edges end the walk (it bounces back), so a path
    fan and a cycle fan are both one dart cycle, found by ``ceil(log2(longest cycle))``
    rounds of pointer doubling.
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
    # arriving at it.
    mate = np.arange(2 * n_c, dtype=it)
    mate ^= 1  # default: bounce back to the other side of the same corner
    a1 = 2 * s1
    b1 = 2 * e1 + 1
    a2 = np.where(same, 2 * s2, 2 * e2 + 1)
    b2 = np.where(same, 2 * e2 + 1, 2 * s2)
    # leaving through a dart reaches the mate dart; continue out of the mate's other side
    mate[a1] = a2 ^ 1
    mate[a2] = a1 ^ 1
    mate[b1] = b2 ^ 1
    mate[b2] = b1 ^ 1
    nxt = mate
    t = np.bincount(flat, minlength=n_vertices)
    longest = 2 * int(t.max())
    rounds = max(1, int(np.ceil(np.log2(max(longest, 2)))))
    lab = np.arange(2 * n_c, dtype=it)
    for _ in range(rounds):
        np.minimum(lab, lab[nxt], out=lab)
        nxt = nxt[nxt]
    fan = np.minimum(lab[0::2], lab[1::2]).astype(np.int64)
    roots = np.flatnonzero(fan // 2 == np.arange(n_c))
    fans = np.bincount(flat[roots], minlength=n_vertices).astype(np.int64)
    return fan, fans


@dataclass(frozen=True)
class BoundaryLoops:
    """Boundary edges (exactly one face side) chained into loops through the vertex fans."""

    edges: np.ndarray  # (B,) unique-edge ids of boundary edges
    loop_of_edge: np.ndarray  # (B,) loop id of each boundary edge
    n_loops: int
    closed: np.ndarray  # (n_loops,) True where every vertex of the loop continues it
    vertex_boundary_degree: np.ndarray  # (V,) boundary edges at each vertex


def boundary_loops(faces: np.ndarray, inc: EdgeIncidence, fan_of_corner: np.ndarray,
                   n_vertices: int) -> BoundaryLoops:
    """Trace boundary loops: at each fan, its two boundary sides continue one loop.

    Going through fans rather than vertices keeps two loops apart where they touch at a
    pinched vertex. A fan with other than two boundary sides (a fan ending on a
    non-manifold edge) leaves its loop open.
    """
    bedges = np.flatnonzero(inc.face_count == 1)
    nb = len(bedges)
    bdeg = np.bincount(inc.edges[bedges].reshape(-1), minlength=n_vertices).astype(np.int64)
    if nb == 0:
        return BoundaryLoops(bedges, np.zeros(0, np.int64), 0, np.zeros(0, bool), bdeg)
    h = inc.order[inc.first[bedges]]
    ends_fan = np.concatenate([fan_of_corner[h], fan_of_corner[_corner_after(h)]])
    ends_edge = np.concatenate([np.arange(nb), np.arange(nb)])
    o = np.argsort(ends_fan, kind="stable")
    fs, es = ends_fan[o], ends_edge[o]
    newf = np.empty(len(fs), bool)
    newf[0] = True
    newf[1:] = fs[1:] != fs[:-1]
    starts = np.flatnonzero(newf)
    sizes = np.diff(np.append(starts, len(fs)))
    pair = starts[sizes == 2]
    g = coo_matrix((np.ones(len(pair)), (es[pair], es[pair + 1])), shape=(nb, nb))
    n_loops, lab = connected_components(g, directed=False)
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
    g = coo_matrix((np.ones(len(edges), np.int8), (edges[:, 0], edges[:, 1])),
                   shape=(n_vertices, n_vertices)).tocsr()
    _, lab = connected_components(g, directed=False)
    used = np.zeros(n_vertices, bool)
    used[faces.reshape(-1)] = True
    ids, inv = np.unique(lab[used], return_inverse=True)
    out = np.full(n_vertices, -1, np.int64)
    out[used] = inv
    return len(ids), out
