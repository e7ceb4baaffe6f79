"""Lower-star elevation filtrations of a TIN: exact ECCs, Betti curves, ensemble envelopes.

The sublevel complex ``K_h`` holds every simplex whose highest vertex has ``z <= h`` (paper,
eq. 14): a vertex is born at its elevation, an edge at the higher of its two ends, a face at
the highest of its three corners. Every birth is therefore one of the vertex elevations, so
the whole curve is a step function over the *distinct* elevations. Ranking the vertices once
and counting births per rank with ``np.bincount`` gives ``chi(K_h) = V_h - E_h + F_h`` exactly
(integers) at every step, with no per-threshold pass and no float sort of the edge and face
births; any sample of the curve is a ``searchsorted`` lookup into it.

``beta0`` comes from a minimum spanning forest of the vertex-edge graph weighted by edge
birth (every minimum spanning forest has the same multiset of weights, so ties do not
matter): ``beta0(h) = V_h - #(forest edges born <= h)``. Each basin of descent is first
contracted into its local minimum, and the forest between basins comes from a sort-free
vectorised Boruvka (tested against scipy's ``minimum_spanning_tree``). ``beta1 = beta0 -
chi`` holds because a sublevel complex of a 2-manifold patch with boundary has no 2-cycles;
that assumption is checked (:func:`betti_refusal`) and beta1 is refused when it fails.

The functions take a :class:`~tinvalidate.mesh.TriMesh` or a
:class:`~tinvalidate.context.MeshContext` (whose cached edge incidence is reused).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _fast, _ranks
from .context import MeshContext
from .mesh import TriMesh
from .topology import twin_pairs

MeshLike = TriMesh | MeshContext


def as_context(mesh: MeshLike) -> MeshContext:
    return mesh if isinstance(mesh, MeshContext) else MeshContext(mesh)


# --- births and the exact step function ------------------------------------------------
def births(z: np.ndarray, edges: np.ndarray, faces: np.ndarray) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """Lower-star birth values ``(vertex z, edge max z, face max z)`` as float64 arrays."""
    z = np.asarray(z, np.float64)
    eb = np.maximum(z[edges[:, 0]], z[edges[:, 1]]) if len(edges) else np.zeros(0)
    fb = z[faces].max(axis=1) if len(faces) else np.zeros(0)
    return z.copy(), eb, fb


@dataclass(frozen=True)
class LowerStar:
    """Birth ranks of a lower-star filtration.

    ``values`` are the distinct finite vertex elevations, ascending; ``vertex_rank``,
    ``edge_rank`` and ``face_rank`` index into them (``len(values)`` = never born, for
    non-finite elevations). ``counts`` is ``(K, 3)``: vertices, edges and faces born at
    each value.
    """

    values: np.ndarray
    vertex_rank: np.ndarray
    edge_rank: np.ndarray
    face_rank: np.ndarray
    edges: np.ndarray

    @property
    def n_levels(self) -> int:
        return len(self.values)

    def counts(self) -> np.ndarray:
        k = self.n_levels
        out = np.empty((k, 3), np.int64)
        for j, r in enumerate((self.vertex_rank, self.edge_rank, self.face_rank)):
            out[:, j] = np.bincount(r, minlength=k + 1)[:k]
        return out


def _ranks_numpy(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct finite values and the rank of each entry (``len(values)`` if not finite)."""
    z = np.asarray(z, np.float64).reshape(-1)
    fin = np.isfinite(z)
    itype = np.int32 if len(z) < 2**31 - 1 else np.int64
    if fin.all():
        values, inv = np.unique(z, return_inverse=True)
        return values, inv.astype(itype, copy=False).reshape(-1)
    values, inv = np.unique(z[fin], return_inverse=True)
    rank = np.full(len(z), len(values), itype)
    rank[fin] = inv.reshape(-1)
    return values, rank


def vertex_ranks(ctx: MeshContext) -> tuple[np.ndarray, np.ndarray]:
    """The distinct finite elevations and every vertex's rank among them, cached per context:
    compiled radix ranks (``_ranks``) where the topology kernels are compiled, else numpy's."""
    def compute() -> tuple[np.ndarray, np.ndarray]:
        z = ctx.mesh.vertices[:, 2]
        if _fast.use_fast(ctx.n_faces) and np.isfinite(z).all():
            return _ranks.finite_ranks(z)
        return _ranks_numpy(z)

    return ctx.cached("filtration.vertex_ranks", compute)


def _counted_complex(ctx: MeshContext, per_vertex: np.ndarray) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """(``per_vertex``, unique edges, faces) in the numbering the counts are taken in: the
    Z-order copy's on the renumbered path (its edge table, no file-order one; the callers
    only count), else the mesh's."""
    r = ctx.renumbering
    if r is not None:
        return per_vertex[r.perm], r.table[0], r.faces
    return per_vertex, ctx.edges, ctx.faces


def lower_star(mesh: MeshLike) -> LowerStar:
    """Birth ranks of every vertex, unique edge (``ctx.edges``) and face; cached per context.

    On the renumbered path (``MeshContext.renumbering``) all of it is in the Z-order copy's
    numbering (its edge table, no file-order one: its callers only count)."""
    ctx = as_context(mesh)

    def compute() -> LowerStar:
        values, vr = vertex_ranks(ctx)
        vr, edges, f = _counted_complex(ctx, vr)
        er = (np.maximum(vr[edges[:, 0]], vr[edges[:, 1]]) if len(edges)
              else np.zeros(0, vr.dtype))
        fr = (np.maximum(np.maximum(vr[f[:, 0]], vr[f[:, 1]]), vr[f[:, 2]]) if len(f)
              else np.zeros(0, vr.dtype))
        return LowerStar(values, vr, er, fr, edges)

    return ctx.cached("filtration.lower_star", compute)


def ecc_exact(mesh: MeshLike) -> tuple[np.ndarray, np.ndarray]:
    """The ECC as a step function: ``(values, chi)`` with ``chi[k] = chi(K_h)`` for
    ``values[k] <= h < values[k+1]`` (and 0 below ``values[0]``). Exact integers."""
    ctx = as_context(mesh)

    def compute() -> tuple[np.ndarray, np.ndarray]:
        z = ctx.mesh.vertices[:, 2]
        if (_fast.use_fast(ctx.n_faces) and not ctx.computed("filtration.lower_star")
                and np.isfinite(z).all()):  # compiled: no ranks, one gather in z order
            z, edges, faces = _counted_complex(ctx, z)
            srt = ctx.cached("filtration.z_sorted", lambda: _ranks.sorted_elevations(z))
            return _ranks.ecc_steps(z, edges, faces, srt)
        ls = lower_star(ctx)
        c = ls.counts()
        return ls.values, np.cumsum(c[:, 0] - c[:, 1] + c[:, 2])

    return ctx.cached("filtration.ecc_exact", compute)


def sample_step(values: np.ndarray, steps: np.ndarray, thresholds: np.ndarray,
                below: int = 0) -> np.ndarray:
    """Evaluate a right-continuous step function (``steps[k]`` on ``[values[k], values[k+1])``)
    at ``thresholds`` (inclusive: ``h == values[k]`` already includes step ``k``)."""
    th = np.asarray(thresholds, np.float64)
    idx = np.searchsorted(values, th, side="right") - 1
    out = np.where(idx >= 0, steps[np.clip(idx, 0, None)] if len(steps) else below, below)
    return out.astype(np.asarray(steps).dtype if len(steps) else np.int64)


def ecc(mesh: MeshLike, thresholds: np.ndarray | int = 401) -> np.ndarray:
    """``chi(K_h)`` at each threshold ``h`` (sublevel sets ``z <= h``, inclusive), exact.

    ``thresholds`` may be an array (any order) or a count ``n``: ``n`` evenly spaced values
    over the mesh's own elevation range, as the paper uses (401).
    """
    values, chi = ecc_exact(mesh)
    return sample_step(values, chi, threshold_grid(mesh, thresholds))


def threshold_grid(mesh: MeshLike | np.ndarray, thresholds: np.ndarray | int) -> np.ndarray:
    """An explicit threshold array, or ``n`` values ``linspace(min z, max z, n)``."""
    if not np.isscalar(thresholds):
        return np.asarray(thresholds, np.float64)
    z = mesh if isinstance(mesh, np.ndarray) else as_context(mesh).mesh.vertices[:, 2]
    z = np.asarray(z, np.float64)
    z = z[np.isfinite(z)]
    n = int(thresholds)  # type: ignore[arg-type]
    if n < 1:
        raise ValueError("the number of thresholds must be >= 1")
    if len(z) == 0:
        return np.zeros(0)
    return np.linspace(float(z.min()), float(z.max()), n)


# --- Betti curves ------------------------------------------------------------------------
def _basin_roots(ls: LowerStar, n: int) -> np.ndarray:
    """For every vertex, the local minimum reached by always stepping to *some* strictly
    lower neighbour (strict order: rank, then vertex index); minima are their own root.

    A descending edge is born together with its upper end, whose lower end is already
    there, and the descent from any born vertex only visits older vertices over older
    edges; so contracting every descent tree into its minimum changes no sublevel component
    count (the tree's birth is its minimum's). Any lower neighbour will do, so one scatter
    picks them (last write wins), and pointer doubling finds the roots in ``log2(longest
    descent)`` gathers.
    """
    a, b = ls.edges[:, 0], ls.edges[:, 1]  # a <= b by index
    vr = ls.vertex_rank
    # b is the upper end when its rank is higher, or equal (then its index is higher).
    # Edges touching a never-born vertex only ever hang never-born vertices on others, and
    # self-loops point a vertex at itself: neither changes a born component.
    hi = np.where(vr[b] >= vr[a], b, a)
    lo = a + b - hi
    itype = np.int32 if n < 2**31 - 1 else np.int64
    root = np.arange(n, dtype=itype)
    root[hi] = lo
    while True:
        nxt = root[root]
        if np.array_equal(nxt, root):
            return root
        root = nxt


def _forest_weights(u: np.ndarray, v: np.ndarray, w: np.ndarray, n: int) -> np.ndarray:
    """Weights of the minimum spanning forest of the multigraph ``(u, v)`` on ``n`` nodes,
    edge order ``(w, position)``: Boruvka's algorithm, vectorised.

    Each round every component takes its cheapest edge (``np.minimum.at``; these edges are
    all in the forest, a mutual choice counted once), components hook along them and are
    relabelled by pointer doubling, and edges inside one component are dropped. No sort at
    all, and parallel edges need no deduplication (scipy's ``minimum_spanning_tree`` would
    need both: building its CSR input sums duplicates).
    """
    m = len(u)
    key = w.astype(np.int64) * max(m, 1) + np.arange(m, dtype=np.int64)
    big = np.iinfo(np.int64).max
    out = []
    u, v = u.astype(np.int64), v.astype(np.int64)
    while len(u):
        best = np.full(n, big, np.int64)
        np.minimum.at(best, u, key)
        np.minimum.at(best, v, key)
        mu, mv = key == best[u], key == best[v]
        out.append(key[mu | mv] // max(m, 1))
        parent = np.arange(n, dtype=np.int64)
        parent[u[mu]] = v[mu]
        parent[v[mv]] = u[mv]
        both = mu & mv  # the edge is the cheapest of both its components: a 2-cycle
        lo = np.minimum(u[both], v[both])
        parent[lo] = lo
        while True:
            nxt = parent[parent]
            if np.array_equal(nxt, parent):
                break
            parent = nxt
        u, v = parent[u], parent[v]
        keep = u != v
        u, v, key = u[keep], v[keep], key[keep]
        if len(u):
            lut = np.cumsum(parent == np.arange(n)) - 1
            n = int(lut[-1]) + 1
            u, v = lut[u], lut[v]
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def beta0_exact(mesh: MeshLike) -> tuple[np.ndarray, np.ndarray]:
    """``(values, beta0)``: connected components of ``K_h`` at every distinct elevation.

    A minimum spanning forest of the vertex-edge graph weighted by birth rank gives
    ``beta0(h) = V_h - #(forest edges born <= h)``. Two steps make it cheap: each vertex is
    first contracted along a descending edge into its basin's local minimum
    (:func:`_basin_roots`; an edge born together with its upper end, whose lower end is
    older, can be contracted without changing any sublevel component count), and the
    forest of the remaining edges between basins comes from :func:`_forest_weights`. Then
    ``beta0(h) = #minima born <= h - #(basin-forest edges born <= h)``.
    """
    ctx = as_context(mesh)

    def compute() -> tuple[np.ndarray, np.ndarray]:
        ls = lower_star(ctx)
        k, n = ls.n_levels, ctx.n_vertices
        root = _basin_roots(ls, n)
        is_min = root == np.arange(n)
        roots_born = np.cumsum(np.bincount(ls.vertex_rank[is_min], minlength=k + 1)[:k])
        e = ls.edges
        if len(e) == 0:
            return ls.values, roots_born
        ra, rb = root[e[:, 0]], root[e[:, 1]]
        cross = np.flatnonzero((ra != rb) & (ls.edge_rank < k))
        if len(cross) == 0:
            return ls.values, roots_born
        fw = _forest_weights(ra[cross], rb[cross], ls.edge_rank[cross], n)
        merged = np.cumsum(np.bincount(fw, minlength=k)[:k])
        return ls.values, roots_born - merged

    return ctx.cached("filtration.beta0", compute)


def betti_refusal(mesh: MeshLike) -> str | None:
    """Why ``beta1 = beta0 - chi`` would be wrong for this mesh, or None when it is valid.

    The identity needs ``H2(K_h) = 0`` for every sublevel complex. A 2-cycle is a set of
    faces covering each of its edges an even number of times; with at most two faces per
    edge that is a whole edge-connected component of faces with no boundary edge. So it
    fails exactly with an edge on more than two faces (M201; a duplicated interior face is
    one, S103), or a closed component (a sphere, or a face and its duplicate alone).
    """
    ctx = as_context(mesh)

    def compute() -> str | None:
        n_bad = len(ctx.nonmanifold_edges[0])  # M201's (no file-order table when none)
        if n_bad:
            return (f"{n_bad} edges have more than two faces (non-manifold or duplicated "
                    "faces, M201/S103): a sublevel complex may hold a 2-cycle, so beta1 = "
                    "beta0 - chi is not valid; beta1 is not reported")
        nf = ctx.n_faces
        if nf == 0:
            return None
        closed = _closed_components_from_cache(ctx)
        if closed is None:
            closed = _closed_face_components(ctx)
        if closed:
            return (f"{closed} face components are closed surfaces (no boundary edge): "
                    "their sublevel complexes can hold a 2-cycle, so beta1 = beta0 - chi "
                    "is not valid; beta1 is not reported")
        return None

    return ctx.cached("filtration.betti_refusal", compute)


def _closed_components_from_cache(ctx: MeshContext) -> int | None:
    """Closed components from the fans and vertex components other checks (M202, T302)
    already cached, or None when they are not there or a vertex is non-manifold.

    Without non-manifold vertices (and with at most two faces per edge) faces meeting at a
    vertex lie in one fan, so vertex components are edge-connected components. On the
    renumbered path (``MeshContext.renumbering``) the compiled fans pass has them already
    (M202's most fans at a vertex, T302's components, T304's components with a boundary),
    without the file-order edge table the scipy pass would build (4.9 s at 10M faces).
    """
    if "renumbering" in ctx.__dict__ and ctx.renumbering is not None:
        if ctx.nonmanifold_vertices[2] > 1:
            return None
        return ctx.n_components - ctx.components_with_boundary
    if "fans" not in ctx.__dict__ or "_components" not in ctx.__dict__:
        return None
    if np.any(ctx.fans_per_vertex > 1):
        return None
    be = ctx.boundary_edges if "boundary" in ctx.__dict__ else ctx.edges[
        ctx.edge_face_count == 1]
    with_boundary = np.unique(ctx.vertex_component[be[:, 0]]) if len(be) else []
    return ctx.n_components - len(with_boundary)


def _closed_face_components(ctx: MeshContext) -> int:
    """Edge-connected face components with no boundary edge (scipy connected components on
    one entry per interior edge)."""
    nf = ctx.n_faces
    _, h1, h2 = twin_pairs(ctx.incidence)
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    g = csr_matrix((np.ones(len(h1), np.int8), (h1 // 3, h2 // 3)), shape=(nf, nf))
    nc, lab = connected_components(g, directed=False)
    inc = ctx.incidence
    bh = inc.order[inc.first[ctx.edge_face_count == 1]]
    has_boundary = np.zeros(nc, bool)
    has_boundary[lab[bh // 3]] = True
    return int(np.count_nonzero(~has_boundary))


@dataclass
class Curves:
    """Curves of one mesh sampled at ``thresholds``; ``beta1`` is None when refused."""

    thresholds: np.ndarray
    chi: np.ndarray
    beta0: np.ndarray | None = None
    beta1: np.ndarray | None = None
    beta1_refused: str | None = None

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"thresholds": self.thresholds.tolist(), "chi": self.chi.tolist()}
        if self.beta0 is not None:
            d["beta0"] = self.beta0.tolist()
        d["beta1"] = None if self.beta1 is None else self.beta1.tolist()
        if self.beta1_refused:
            d["beta1_refused"] = self.beta1_refused
        return d


def betti_curves(mesh: MeshLike, thresholds: np.ndarray | int = 401) -> Curves:
    """chi, beta0 and (when :func:`betti_refusal` allows) beta1 at the thresholds."""
    ctx = as_context(mesh)
    th = threshold_grid(ctx, thresholds)
    values, chi = ecc_exact(ctx)
    c = sample_step(values, chi, th)
    v0, b0 = beta0_exact(ctx)
    b = sample_step(v0, b0, th)
    why = betti_refusal(ctx)
    return Curves(th, c, b, None if why else b - c, why)


# --- ensembles ---------------------------------------------------------------------------
@dataclass
class Envelope:
    """``U(h) = max_r chi_r(h) - min_r chi_r(h)`` over named member curves (paper, eq. 16)."""

    thresholds: np.ndarray
    members: dict[str, np.ndarray]
    lower: np.ndarray = field(init=False)
    upper: np.ndarray = field(init=False)
    width: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        c = np.array(list(self.members.values()))
        self.lower, self.upper = c.min(axis=0), c.max(axis=0)
        self.width = self.upper - self.lower

    @property
    def mean(self) -> float:
        return float(self.width.mean()) if len(self.width) else 0.0

    @property
    def max(self) -> int:
        return int(self.width.max(initial=0))

    @property
    def argmax(self) -> float | None:
        """Threshold of the widest point (the first one if several tie)."""
        return float(self.thresholds[int(np.argmax(self.width))]) if len(self.width) else None

    def pairwise_mad(self) -> dict[str, float]:
        """Mean absolute ECC difference for each pair of members, keyed ``"a-b"``."""
        return {f"{a}-{b}": float(np.abs(self.members[a] - self.members[b]).mean())
                for a, b in itertools.combinations(self.members, 2)}

    def outside(self, chi: np.ndarray) -> np.ndarray:
        """How far ``chi`` lies outside ``[lower, upper]`` at each threshold (0 inside)."""
        return np.maximum(np.maximum(chi - self.upper, self.lower - chi), 0)

    def summary(self) -> dict[str, Any]:
        return {"members": list(self.members), "mean": self.mean, "max": self.max,
                "argmax": self.argmax, "pairwise_mad": self.pairwise_mad()}

    def as_dict(self) -> dict[str, Any]:
        return {**self.summary(), "thresholds": self.thresholds.tolist(),
                "lower": self.lower.tolist(), "upper": self.upper.tolist(),
                "width": self.width.tolist(),
                "curves": {k: v.tolist() for k, v in self.members.items()}}


def envelope(meshes: dict[str, MeshLike], thresholds: np.ndarray | int = 401) -> Envelope:
    """Envelope of the ECCs of several triangulations at common thresholds (a count takes
    the range of the first member)."""
    if not meshes:
        raise ValueError("an envelope needs at least one member")
    first = next(iter(meshes.values()))
    th = threshold_grid(first, thresholds)
    return Envelope(th, {k: ecc(m, th) for k, m in meshes.items()})


def grid_ensemble(z: np.ndarray, x: np.ndarray, y: np.ndarray, stride: int = 1,
                  thresholds: np.ndarray | int = 401,
                  rules: tuple[str, ...] | None = None) -> Envelope:
    """The paper's ensemble: the four diagonal rules on the same (strided) raster, with
    ``n`` thresholds over the strided array's own min..max."""
    from .triangulate import RULES, grid_tin

    zs = np.asarray(z)[::stride, ::stride]
    th = threshold_grid(zs.astype(np.float64), thresholds)
    members = {}
    for r in rules or RULES:
        v, f = grid_tin(z, x, y, r, stride)  # type: ignore[arg-type]
        members[r] = ecc(TriMesh(v, f), th)
    return Envelope(th, members)


def resolution_sensitivity(z: np.ndarray, x: np.ndarray, y: np.ndarray,
                           strides: tuple[int, ...] = (1, 2, 4, 8), rule: str = "adaptive",
                           thresholds: np.ndarray | int = 401) -> dict[str, Any]:
    """Normalised ECCs ``chi/V`` of one rule at several strides on one common threshold set
    (a count spans the full unstrided range), with RMSE and MAE against the first stride,
    both x 10^4 as the paper's Table 3 reports them."""
    from .triangulate import grid_tin

    th = threshold_grid(np.asarray(z, np.float64), thresholds)
    curves: dict[int, np.ndarray] = {}
    rows = []
    for s in strides:
        v, f = grid_tin(z, x, y, rule, s)  # type: ignore[arg-type]
        curves[s] = ecc(TriMesh(v, f), th) / len(v)
        d = curves[s] - curves[strides[0]]
        rows.append({"stride": s, "vertices": len(v),
                     "rmse_1e4": float(np.sqrt(np.mean(d ** 2)) * 1e4),
                     "mae_1e4": float(np.mean(np.abs(d)) * 1e4)})
    return {"rule": rule, "thresholds": th, "curves": curves, "table": rows}


def curvature_sensitivity(a: MeshLike, b: MeshLike) -> dict[str, float]:
    """How local Euler curvature ``k(v)`` moves between two triangulations of the same
    vertices (paper, 4.2): changed fraction (%), RMSE and max absolute change."""
    ca, cb = as_context(a), as_context(b)
    if ca.n_vertices != cb.n_vertices:
        raise ValueError("curvature sensitivity needs the same vertices in both meshes")
    d = (ca.six_k - cb.six_k) / 6.0
    return {"changed_percent": float(np.count_nonzero(d) / max(len(d), 1) * 100),
            "rmse": float(np.sqrt(np.mean(d ** 2))) if len(d) else 0.0,
            "max_abs": float(np.abs(d).max(initial=0.0))}


def attached_raster(mesh: TriMesh) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, str] | None:
    """``(z, x, y, stride, rule)`` of the raster a grid TIN was built from, when the mesh
    carries one (:class:`tinvalidate.mesh.SourceRaster`: the raster readers, ``sample:`` and
    ``tinvalidate ecc`` attach it). Nodata stays NaN in ``z``, so the mesh may have fewer
    vertices than the strided raster.
    """
    r = mesh.raster
    if r is None:
        return None
    return np.asarray(r.z), np.asarray(r.x), np.asarray(r.y), int(r.stride), str(r.rule)


def raster_source(mesh: TriMesh) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, str] | None:
    """:func:`attached_raster` when the mesh has exactly the strided raster's vertices (no
    nodata dropped), so vertex ``i`` is sample ``i`` of the strided raster."""
    src = attached_raster(mesh)
    if src is None or src[0][::src[3], ::src[3]].size != mesh.n_vertices:
        return None
    return src
