"""The skirted proxy: a terrain patch closed into a solid, for libraries that want one."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..context import MeshContext
from ..mesh import TriMesh
from ..topology import edge_incidence, twin_pairs
from .common import _next_in_face, as_context, degenerate_face_mask


@dataclass(frozen=True)
class SkirtedProxy:
    """A closed version of a patch for manifold3d.

    ``vertices`` are recentred (``offset`` subtracted) float64; ``faces`` index them
    (uint64): first the patch faces, then two wall triangles per boundary edge, then one
    cap triangle per boundary edge. Only vertices that faces use are kept.
    """

    vertices: np.ndarray
    faces: np.ndarray
    offset: np.ndarray
    base_z: float
    n_top_faces: int
    n_boundary_edges: int
    n_loops: int
    unresolved_ends: int = 0

    @property
    def n_faces(self) -> int:
        return len(self.faces)


def _reduced_context(ctx: MeshContext) -> tuple[MeshContext, int]:
    """The mesh without faces that repeat a vertex (manifold3d drops them), and their count."""
    def compute() -> tuple[MeshContext, int]:
        if ctx.n_faces == 0:
            return ctx, 0
        deg = degenerate_face_mask(ctx.faces)
        k = int(np.count_nonzero(deg))
        if k == 0:
            return ctx, 0
        m = ctx.mesh
        kept = TriMesh(m.vertices, m.faces[~deg])
        return MeshContext(kept), k
    return ctx.cached("crosscheck.reduced", compute)


def _boundary_successors(ctx: MeshContext, bh: np.ndarray) -> tuple[np.ndarray, int]:
    """For each boundary half-edge ``a -> b``, the boundary half-edge leaving ``b`` that
    continues the same fan at ``b``, found by rotating round ``b`` across the edges with two
    faces (all boundary edges walk together, one gather per step).

    Where the walk cannot finish (a non-manifold edge, an inconsistent orientation) the
    leftover ends are paired at each vertex in sorted order, so the walls still close
    wherever in- and out-going boundary half-edges balance. Returns (successor position in
    ``bh`` for each, number of ends paired that way).
    """
    nb = len(bh)
    if nb == 0:
        return np.zeros(0, np.int64), 0
    # only faces at boundary vertices matter: every edge the walks cross has the vertex
    # rotated round as an end, so all of its faces are among them
    faces = ctx.faces
    gflat = faces.reshape(-1)
    on_b = np.zeros(ctx.n_vertices, bool)
    on_b[gflat[bh]] = True
    sel = np.flatnonzero(on_b[faces].any(axis=1))
    sub = faces[sel].astype(np.int64)
    flat = sub.reshape(-1)
    n_he = len(flat)
    _, h1, h2 = twin_pairs(edge_incidence(sub, ctx.n_vertices))
    twin = np.full(n_he, -1, np.int64)
    twin[h1] = h2
    twin[h2] = h1
    lbh = 3 * np.searchsorted(sel, bh // 3) + bh % 3  # local ids of the boundary half-edges
    pos_of_he = np.full(n_he, -1, np.int64)
    pos_of_he[lbh] = np.arange(nb)
    succ = np.full(nb, -1, np.int64)
    target = flat[_next_in_face(lbh)]  # the vertex we rotate round
    cur = _next_in_face(lbh)  # a half-edge leaving the target vertex
    active = np.arange(nb)
    # a walk turns round its target past each of its faces at most once (all in ``sub``)
    steps = int(np.bincount(flat, minlength=ctx.n_vertices)[target].max(initial=0)) + 1
    for _ in range(steps):
        if len(active) == 0:
            break
        p = pos_of_he[cur]
        found = p >= 0
        succ[active[found]] = p[found]
        tw = twin[cur]
        go = ~found & (tw >= 0)
        nxt = _next_in_face(np.where(go, tw, 0))
        go &= flat[np.where(go, nxt, 0)] == target[active]
        active, cur = active[go], nxt[go]
    # two ends claiming one successor happens only off a manifold: keep the first claim
    got = np.flatnonzero(succ >= 0)
    _, first_claim = np.unique(succ[got], return_index=True)
    drop = np.ones(len(got), bool)
    drop[first_claim] = False
    succ[got[drop]] = -1
    claimed = np.zeros(nb, bool)
    claimed[succ[succ >= 0]] = True
    open_in = np.flatnonzero(succ < 0)
    n_left = len(open_in)
    if n_left:
        # the k-th open end arriving at a vertex meets the k-th unclaimed one leaving it
        open_out = np.flatnonzero(~claimed)
        key_in = _group_rank_keys(target[open_in], nb)
        key_out = _group_rank_keys(flat[lbh[open_out]], nb)
        oi, ki = open_in[key_in[0]], key_in[1]
        oo, ko = open_out[key_out[0]], key_out[1]
        j = np.clip(np.searchsorted(ko, ki), 0, max(len(ko) - 1, 0))
        ok = ko[j] == ki if len(ko) else np.zeros(len(ki), bool)
        succ[oi[ok]] = oo[j[ok]]
        rest = oi[~ok]  # nothing to meet: closes on itself (the proxy stays open)
        succ[rest] = rest
    return succ, n_left


def _group_rank_keys(vertex: np.ndarray, nb: int) -> tuple[np.ndarray, np.ndarray]:
    """Order by vertex, and sorted keys ``vertex * (nb + 1) + rank within the vertex``."""
    o = np.argsort(vertex, kind="stable")
    v = vertex[o].astype(np.int64)
    rank = np.arange(len(v)) - np.searchsorted(v, v)
    return o, v * (nb + 1) + rank


@dataclass(frozen=True)
class Skirt:
    """Everything of a skirted proxy but the patch's own arrays: the base vertices and the
    wall and cap faces (a few per boundary edge), so a fresh child can be sent these and
    the patch's shared vertices and faces, and close the patch itself
    (:meth:`close`), instead of being sent the whole proxy as bytes."""

    offset: np.ndarray
    base_z: float
    base_vertices: np.ndarray  # (B + L, 3) float64, recentred: one per boundary edge end, caps
    skirt_faces: np.ndarray  # (3B, 3) uint64: walls (b, a, a'), (b, a', b'), caps (c, b', a')
    used: np.ndarray | None  # vertices some face uses, None when every one is
    n_top_faces: int
    n_boundary_edges: int
    n_loops: int
    unresolved_ends: int = 0
    drops_degenerate: bool = False  # the patch's faces that repeat a vertex are left out

    def close(self, points: np.ndarray, faces: np.ndarray) -> SkirtedProxy:
        """The proxy of the patch (``points``, ``faces``: the mesh's vertices and faces,
        those that repeat a vertex still in when ``drops_degenerate``)."""
        if self.drops_degenerate:
            faces = faces[~degenerate_face_mask(faces)]
        if self.used is not None and not self.used.any():
            return SkirtedProxy(np.zeros((0, 3)), np.zeros((0, 3), np.uint64), np.zeros(3),
                                0.0, 0, 0, 0)
        nv, nf, nb = len(points), len(faces), self.n_boundary_edges
        verts = np.empty((nv + len(self.base_vertices), 3), np.float64)
        np.subtract(points, self.offset, out=verts[:nv])
        verts[nv:] = self.base_vertices
        allf = np.empty((nf + 3 * nb, 3), np.uint64)
        allf[:nf] = faces
        allf[nf:] = self.skirt_faces
        if self.used is not None:
            # drop stray vertices (manifold3d refuses them on an otherwise empty mesh)
            keep = np.ones(len(verts), bool)
            keep[:nv] = self.used
            remap = (np.cumsum(keep) - 1).astype(np.uint64)
            allf = remap[allf]
            verts = verts[keep]
        return SkirtedProxy(verts, allf, self.offset, self.base_z, nf, nb, self.n_loops,
                            self.unresolved_ends)


def skirted_proxy(mesh: TriMesh | MeshContext, depth: float | None = None) -> SkirtedProxy:
    """Close a patch into a solid: walls down from every boundary edge to a flat base below
    the lowest vertex, each boundary loop capped there by a fan from its centroid.

    For boundary half-edge ``a -> b`` (as its face runs it) the wall is ``(b, a, a')``,
    ``(b, a', b')`` and the cap ``(c, b', a')``, so every new edge is used once in each
    direction and the proxy is oriented like the patch. The base copy ``b'`` belongs to the
    *end* of ``a -> b`` and the start of its successor round ``b`` in the same fan, so two
    loops touching at a pinched vertex stay apart. Each new vertex and face adds to ``chi``:
    +L in all (L loops), so a patch with ``chi = 2C - L`` closes into C spheres.

    Faces that repeat a vertex are left out (manifold3d drops them too). Coordinates are
    recentred on the bounding box of the used vertices; ``depth`` (default a tenth of the
    largest extent, 1 where that is 0) is the base's distance below the lowest vertex.
    """
    ctx = as_context(mesh)
    return skirt_of(ctx, depth).close(ctx.mesh.vertices, ctx.faces)


def skirt_of(mesh: TriMesh | MeshContext, depth: float | None = None) -> Skirt:
    """The :class:`Skirt` that :func:`skirted_proxy` closes the patch with."""
    ctx, k = _reduced_context(as_context(mesh))
    faces = ctx.faces
    pts = ctx.mesh.vertices
    used = np.ones(ctx.n_vertices, bool)
    used[ctx.orphan_vertices] = False
    if not used.any():
        return Skirt(np.zeros(3), 0.0, np.zeros((0, 3)), np.zeros((0, 3), np.uint64), used,
                     0, 0, 0, 0, k > 0)
    all_used = bool(used.all())
    up = pts if all_used else pts[used]
    lo, hi = up.min(axis=0), up.max(axis=0)
    del up
    offset = (lo + hi) / 2
    extent = float((hi - lo).max())
    if depth is None:
        depth = 0.1 * extent if extent > 0 else 1.0
    base_z = float(lo[2] - offset[2] - depth)

    sides = ctx.boundary_sides  # on the renumbered path without the file-order edge table
    bh, a_v, b_v = sides.half_edge, sides.start, sides.end
    nb = len(bh)
    succ, n_left = _boundary_successors(ctx, bh)
    # base vertex ``V + i`` sits under the end of boundary half-edge i
    pred = np.arange(nb)
    pred[succ] = np.arange(nb)
    nv = ctx.n_vertices
    a_base = nv + pred
    b_base = nv + np.arange(nb)
    # loops of the proxy's own successor permutation, one cap centre each
    if nb:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        g = coo_matrix((np.ones(nb, np.int8), (np.arange(nb), succ)), shape=(nb, nb))
        n_loops, loop = connected_components(g, directed=True, connection="weak")
    else:
        n_loops, loop = 0, np.zeros(0, np.int64)
    c_v = nv + nb + loop
    base_xy = pts[b_v, :2] - offset[:2]
    cnt = np.bincount(loop, minlength=n_loops).astype(np.float64)
    cx = np.bincount(loop, weights=base_xy[:, 0], minlength=n_loops) / np.maximum(cnt, 1)
    cy = np.bincount(loop, weights=base_xy[:, 1], minlength=n_loops) / np.maximum(cnt, 1)
    base = np.empty((nb + n_loops, 3), np.float64)
    base[:nb, :2] = base_xy
    base[:nb, 2] = base_z
    base[nb:, 0], base[nb:, 1], base[nb:, 2] = cx, cy, base_z
    skirt = np.empty((3 * nb, 3), np.uint64)
    w1, w2, cap = skirt[:nb], skirt[nb:2 * nb], skirt[2 * nb:]
    w1[:, 0], w1[:, 1], w1[:, 2] = b_v, a_v, a_base  # wall (b, a, a')
    w2[:, 0], w2[:, 1], w2[:, 2] = b_v, a_base, b_base  # wall (b, a', b')
    cap[:, 0], cap[:, 1], cap[:, 2] = c_v, b_base, a_base  # cap (c, b', a')
    return Skirt(offset, base_z, base, skirt, None if all_used else used, len(faces), nb,
                 int(n_loops), int(n_left), k > 0)
