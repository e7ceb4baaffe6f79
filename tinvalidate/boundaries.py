"""Declared boundaries of a coastal mesh (fort.14 / hgrid.gr3 boundary sections).

A reader that finds a boundary section puts one :class:`BoundaryDeclarations` into
``TriMesh.boundaries``:

* ``open``: the open (elevation-specified) segments, NOPE of them, each with its node list;
* ``land``: the land / island / flux / barrier segments, NBOU of them, each with ``ibtype``;
* ``neta`` / ``nvel``: the totals the header *declares* (checked by B702 against the lists);
* line numbers of every header so findings and errors point into the file.

Node lists hold vertex *positions* (0-based rows of ``TriMesh.vertices``), not file labels.
The columns of each land type are the ones ADCIRC's reader reads (adcirc/adcirc
``src/mesh.F``, ``read14``): internal barriers 4/24/64 and 5/25 carry the paired back-face
node (IBCONN) of every node in ``paired``, the periodic type 94 the partner node; the other
columns (crest heights, weir coefficients, pipe data) are kept by ADCIRC name in
``values``. ``generic`` holds the optional generic boundaries after the land section
(count, total nodes, then per boundary a node count and its nodes).

This module also turns the declarations into the topology the modeller intended
(``expected: from-boundaries``). The unit is a *chain*: the node list of a segment, and for
a barrier with back faces (4/24/64/5/25) its back chain as a second one. Chains sharing a
node belong to one declared loop; a barrier's front and back chain are one loop only where
its end pairs are mesh edges (a levee cut out of the mesh as a slit), otherwise each lies on
the loop of the land it meets (a weir that separates two pieces of mesh). A loop with an
open segment is an outer boundary (one mesh component), a loop of island (1/11/21) or
barrier chains only is a hole, any other loop is a hole exactly when it lies inside another.
The barrier pairs then join the mesh pieces into the model's domains: ADCIRC passes flow
across every pair, so pieces a barrier separates are expected, and counted as joined.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from . import units
from .expected import ResolvedExpectation
from .mesh import BoundaryLines, TriMesh

ISLAND_TYPES = frozenset({1, 11, 21})
#: Land types ADCIRC reads as a node list only (``read14``: simple flux boundaries).
SIMPLE_TYPES = frozenset({0, 1, 2, 10, 11, 12, 20, 21, 22, 30, 32, 52, 102, 112, 122, 152})
EXTERNAL_BARRIER_TYPES = frozenset({3, 13, 23})
VEW_TYPES = frozenset({64})  # vertical element walls: front and back node coincide
PERIODIC_TYPES = frozenset({94})
#: IBTYPE -> the columns of a node line after the node number (ADCIRC ``read14``).
EXTRA_COLUMNS: dict[int, tuple[str, ...]] = {
    **{t: ("BARLANHT", "BARLANCFSP") for t in EXTERNAL_BARRIER_TYPES},
    **{t: ("IBCONN", "BARINHT", "BARINCFSB", "BARINCFSP") for t in (4, 24, 64)},
    **{t: ("IBCONN", "BARINHT", "BARINCFSB", "BARINCFSP", "PIPEHT", "PIPECOEF", "PIPEDIAM")
       for t in (5, 25)},
    94: ("IBCONN",),
}
#: Barriers with a back face: IBCONN is the node on the other side, a second chain.
PAIRED_TYPES = frozenset({4, 24, 64, 5, 25})
#: Every type whose node line names a partner node (back face or periodic partner).
LINKED_TYPES = PAIRED_TYPES | PERIODIC_TYPES
NO_PAIRS = "the boundary section declares no barrier or periodic pairs"
NO_LINES = ("the mesh has no boundary line elements (gmsh line elements, UGRID "
            "boundary_node_connectivity)")
#: Every land type ADCIRC accepts; any other makes it stop ("IBTYPE n is not allowed").
ADCIRC_LAND_TYPES = (SIMPLE_TYPES | EXTERNAL_BARRIER_TYPES | PAIRED_TYPES | PERIODIC_TYPES)


@dataclass(frozen=True, eq=False)
class BoundarySegment:
    """One declared segment: its kind, ADCIRC type, nodes and where it is in the file."""

    kind: Literal["open", "land", "generic"]
    number: int  # 1-based number within its section (open boundary 1, land boundary 3)
    ibtype: int | None  # None: an open boundary without IBTYPEE, a one-number gr3 header
    nodes: np.ndarray  # (n,) vertex positions, in file order
    line: int  # file line of the segment header ("NVELL IBTYPE")
    paired: np.ndarray | None = None  # (n,) IBCONN positions for 4/24/64/5/25 and 94
    values: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return f"{self.kind} boundary {self.number}"

    @property
    def closes(self) -> bool:
        """An island segment is a closed ring even when its last node is not repeated."""
        return self.ibtype in ISLAND_TYPES and len(self.nodes) > 2

    @property
    def back(self) -> np.ndarray | None:
        """The back-face chain of a barrier with back faces (4/24/64/5/25), else None."""
        return self.paired if self.ibtype in PAIRED_TYPES else None

    def chains(self) -> list[np.ndarray]:
        """The node chains the segment lays along the boundary: its nodes, and a barrier's
        back chain."""
        b = self.back
        return [self.nodes] if b is None else [self.nodes, b]

    def links(self) -> np.ndarray:
        """(n, 2) (node, partner) pairs ADCIRC connects across a barrier or a periodic
        boundary; empty for other types."""
        if self.paired is None or self.ibtype not in LINKED_TYPES:
            return np.zeros((0, 2), np.int64)
        return np.column_stack([self.nodes, self.paired]).astype(np.int64)

    def end_links(self) -> np.ndarray:
        """The two (front, back) end pairs of a barrier with back faces: boundary edges
        where the barrier is a slit in the mesh, a step across the barrier otherwise."""
        b = self.back
        if b is None or not len(b):
            return np.zeros((0, 2), np.int64)
        e = np.array([[self.nodes[0], b[0]], [self.nodes[-1], b[-1]]], np.int64)
        return e[e[:, 0] != e[:, 1]]

    def chain_edges(self, c: np.ndarray) -> np.ndarray:
        """Consecutive pairs of one chain, with an island's closing pair; a repeated node
        (first == last) adds no zero-length pair."""
        e = np.column_stack([c[:-1], c[1:]])
        if self.closes and len(c) > 2 and c[0] != c[-1] and self.back is None:
            e = np.vstack([e, [[c[-1], c[0]]]])
        return e[e[:, 0] != e[:, 1]]

    def edges(self) -> np.ndarray:
        """(k, 2) vertex pairs the segment declares as consecutive boundary nodes, over
        all its chains (end links not included: see :meth:`end_links`)."""
        parts = [self.chain_edges(c) for c in self.chains()]
        return np.vstack(parts) if parts else np.zeros((0, 2), np.int64)


@dataclass(frozen=True, eq=False)
class BoundaryDeclarations:
    """The boundary section of a fort.14 / gr3 (see the module docstring)."""

    open: list[BoundarySegment]
    land: list[BoundarySegment]
    neta: int
    nvel: int
    neta_line: int
    nvel_line: int
    trailing_line: int | None = None  # first non-blank line after the last section read
    generic: list[BoundarySegment] = field(default_factory=list)
    dialect: Literal["adcirc", "schism"] = "adcirc"
    last_section: str = "land boundaries"  # the section ``trailing_line`` comes after
    trailing_lines: int = 0  # lines ignored from ``trailing_line`` on
    trailing_text: str = ""  # the first of them, cut short

    @property
    def segments(self) -> list[BoundarySegment]:
        return [*self.open, *self.land, *self.generic]

    def counted_neta(self) -> int:
        return int(sum(len(s.nodes) for s in self.open))

    def counted_nvel(self) -> int:
        """Land nodes as ADCIRC counts them: barrier pairs (4/24/64/5/25) count twice."""
        return int(sum(len(s.nodes) * (2 if s.ibtype in PAIRED_TYPES else 1)
                       for s in self.land))

    def chains(self) -> tuple[list[np.ndarray], np.ndarray]:
        """Every chain (see the module docstring) and the segment index of each."""
        out, owner = [], []
        for k, s in enumerate(self.segments):
            for c in s.chains():
                out.append(c)
                owner.append(k)
        return out, np.array(owner, np.int64)

    def links(self) -> tuple[np.ndarray, np.ndarray]:
        """All (node, partner) pairs of barriers and periodic boundaries, with the segment
        index of each."""
        parts = [s.links() for s in self.segments]
        owner = np.repeat(np.arange(len(parts)), [len(p) for p in parts]).astype(np.int64)
        return (np.vstack(parts) if parts else np.zeros((0, 2), np.int64)), owner


def declarations(mesh: TriMesh, sections: bool = False) -> BoundaryDeclarations | None:
    """The mesh's declarations when they declare a segment; with ``sections`` also a
    boundary section that declares none (its trailing data still needs reporting)."""
    b = mesh.boundaries
    if not isinstance(b, BoundaryDeclarations):
        return None
    return b if b.segments or (sections and b.trailing_line is not None) else None


def declared_coincident_pairs(mesh: TriMesh) -> np.ndarray:
    """(k, 2) vertex pairs the file declares coincident by design: the front and back
    node of each vertical element wall pair (IBTYPE 64)."""
    d = declarations(mesh)
    if d is None:
        return np.zeros((0, 2), np.int64)
    parts = [s.links() for s in d.land if s.ibtype in VEW_TYPES]
    return np.vstack(parts) if parts else np.zeros((0, 2), np.int64)


@dataclass(frozen=True)
class DeclaredPairs:
    """Every vertex pair the declarations say is a boundary edge (lo <= hi)."""

    pairs: np.ndarray  # (P, 2)
    owner: np.ndarray  # (P,) segment index (into decl.segments)
    chain: np.ndarray  # (P,) chain index (into decl.chains())
    optional: np.ndarray  # (P,) a barrier end link: an edge only where the barrier is a slit


def segment_edges(decl: BoundaryDeclarations) -> DeclaredPairs:
    """The consecutive pairs of every chain and the end links of every barrier."""
    chains, cowner = decl.chains()
    segs = decl.segments
    parts = [segs[int(cowner[i])].chain_edges(c) for i, c in enumerate(chains)]
    first_chain = {int(k): i for i, k in reversed(list(enumerate(cowner.tolist())))}
    ends = [s.end_links() for s in segs]
    pairs = np.vstack(parts + ends) if parts else np.zeros((0, 2), np.int64)
    n_main = sum(len(p) for p in parts)
    owner = np.concatenate([np.repeat(cowner, [len(p) for p in parts]),
                            np.repeat(np.arange(len(segs)), [len(e) for e in ends])])
    chain = np.concatenate([np.repeat(np.arange(len(chains)), [len(p) for p in parts]),
                            np.repeat([first_chain.get(k, 0) for k in range(len(segs))],
                                      [len(e) for e in ends])])
    optional = np.arange(len(pairs)) >= n_main
    return DeclaredPairs(np.sort(pairs, axis=1).astype(np.int64), owner.astype(np.int64),
                         chain.astype(np.int64), optional)


def boundary_pairs(mesh: TriMesh, pairs: np.ndarray) -> np.ndarray:
    """Which vertex pairs are mesh boundary edges (exactly one face), computed on the faces
    around the pairs' nodes only."""
    if not len(pairs):
        return np.zeros(0, bool)
    f = mesh.faces
    near = f[np.isin(f, pairs.reshape(-1)).any(axis=1)]
    e = np.sort(np.concatenate([near[:, [0, 1]], near[:, [1, 2]], near[:, [2, 0]]]), axis=1)
    n = max(mesh.n_vertices, 1)
    keys, counts = np.unique(e[:, 0].astype(np.int64) * n + e[:, 1], return_counts=True)
    pk = np.sort(pairs, axis=1)
    pk = pk[:, 0].astype(np.int64) * n + pk[:, 1]
    pos = np.clip(np.searchsorted(keys, pk), 0, max(len(keys) - 1, 0))
    return (keys[pos] == pk) & (counts[pos] == 1) if len(keys) else np.zeros(len(pk), bool)


def declared_groups(decl: BoundaryDeclarations, n_vertices: int,
                    closed_barriers: np.ndarray | None = None) -> tuple[int, np.ndarray]:
    """Connected groups of chains (chains sharing a node belong together; the front and back
    chain of a barrier whose end links are boundary edges too).

    ``closed_barriers``: segment indices of those barriers. Returns
    ``(n_groups, group_of_chain)``.
    """
    chains, cowner = decl.chains()
    if not chains:
        return 0, np.zeros(0, np.int64)
    nc = len(chains)
    chain_of = np.repeat(np.arange(nc), [len(c) for c in chains])
    allnodes = np.concatenate(chains).astype(np.int64)
    rows, cols = [chain_of], [nc + allnodes]
    if closed_barriers is not None and len(closed_barriers):
        for k in closed_barriers.tolist():
            front, back = np.flatnonzero(cowner == k)[:2]
            rows.append(np.array([front]))
            cols.append(np.array([back]))
    r, c = np.concatenate(rows), np.concatenate(cols)
    # bipartite graph chain <-> node: chains sharing a node are connected
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = coo_matrix((np.ones(len(r)), (r, c)), shape=(nc + n_vertices, nc + n_vertices))
    _, lab = connected_components(g, directed=False)
    _, grp = np.unique(lab[:nc], return_inverse=True)
    return int(grp.max()) + 1, grp.astype(np.int64)


def closed_barriers(decl: BoundaryDeclarations, mesh: TriMesh) -> np.ndarray:
    """Segment indices of barriers whose two faces are one boundary loop of the mesh: end
    links that are both mesh boundary edges (a levee cut out of the mesh as a slit), or a
    vertical element wall whose faces meet at a tip node at both ends
    (:func:`vew_slit_tips`)."""
    segs = decl.segments
    ks = [k for k, s in enumerate(segs) if len(s.end_links())]
    if not ks:
        return np.zeros(0, np.int64)
    ends = [segs[k].end_links() for k in ks]
    ok = boundary_pairs(mesh, np.vstack(ends))
    per = np.split(ok, np.cumsum([len(e) for e in ends])[:-1])
    closed = {k for k, o in zip(ks, per, strict=True) if o.all()} | set(vew_slit_tips(decl,
                                                                                      mesh))
    return np.array(sorted(closed), np.int64)


def vew_slit_tips(decl: BoundaryDeclarations, mesh: TriMesh) -> dict[int, np.ndarray]:
    """Per vertical element wall (IBTYPE 64) that is a slit inside the mesh: its four tip
    edges, ``{segment index: (4, 2) vertex pairs}``.

    ADCIRC's wall is a slit: front and back are distinct coincident node strings, each a
    boundary face (``initializeBoundaries`` in adcirc/adcirc ``src/mesh.F`` walks the back
    face as a second node string), joined only through the pairs. Where the wall ends
    inside the mesh, its first (and last) front and back nodes share one neighbour on the
    mesh boundary, the tip the two faces meet at; the wall's slit is then one boundary
    loop: front, tip, back, tip. The tip edges belong to the wall's declaration.
    """
    out: dict[int, np.ndarray] = {}
    walls = [(k, s) for k, s in enumerate(decl.segments)
             if s.ibtype in VEW_TYPES and s.back is not None and len(s.nodes)]
    if not walls:
        return out
    ends = np.unique(np.concatenate([[s.nodes[0], s.nodes[-1], s.back[0], s.back[-1]]
                                     for _, s in walls]).astype(np.int64))
    f = mesh.faces
    near = f[np.isin(f, ends).any(axis=1)]
    e = np.sort(np.concatenate([near[:, [0, 1]], near[:, [1, 2]], near[:, [2, 0]]]), axis=1)
    e, counts = np.unique(e, axis=0, return_counts=True)
    e = e[counts == 1]  # boundary edges round the wall's end nodes
    nbr: dict[int, set[int]] = {}
    for a, b in e.tolist():
        nbr.setdefault(a, set()).add(b)
        nbr.setdefault(b, set()).add(a)
    for k, s in walls:
        tips = []
        for fr, bk in ((s.nodes[0], s.back[0]), (s.nodes[-1], s.back[-1])):
            common = nbr.get(int(fr), set()) & nbr.get(int(bk), set())
            if len(common) != 1:
                break
            t = common.pop()
            tips += [[int(fr), t], [int(bk), t]]
        else:
            out[k] = np.array(tips, np.int64)
    return out


def _group_polygon(chains: list[np.ndarray], xy: np.ndarray) -> np.ndarray:
    """The group's nodes as one ring: chains joined end to start, reversed when that
    joins them better (good enough for a point-in-polygon test)."""
    chain = [chains[0]]
    for c in chains[1:]:
        end = xy[chain[-1][-1]]
        fwd = np.hypot(*(xy[c[0]] - end))
        rev = np.hypot(*(xy[c[-1]] - end))
        chain.append(c if fwd <= rev else c[::-1])
    return xy[np.concatenate(chain)]


def classify_groups(decl: BoundaryDeclarations, mesh: TriMesh) -> tuple[np.ndarray,
                                                                         np.ndarray]:
    """``(group_of_chain, is_hole per group)`` following the module docstring's rule."""
    from matplotlib.path import Path as MplPath

    n, grp = declared_groups(decl, mesh.n_vertices, closed_barriers(decl, mesh))
    chains, cowner = decl.chains()
    segs = decl.segments
    xy = mesh.vertices[:, :2]
    order = np.argsort(grp, kind="stable")
    cuts = np.searchsorted(grp[order], np.arange(1, n))
    parts = np.split(order, cuts)
    kinds = [[segs[int(cowner[i])] for i in part] for part in parts]
    members = [[chains[int(i)] for i in part] for part in parts]
    hole = np.zeros(n, bool)
    undecided = []
    for g, ss in enumerate(kinds):
        if any(s.kind == "open" for s in ss):
            continue
        if all(s.ibtype in ISLAND_TYPES or s.ibtype in PAIRED_TYPES for s in ss):
            hole[g] = True
        else:
            undecided.append(g)
    if undecided and n > 1:
        und = np.array(undecided)
        pts = np.array([xy[members[g][0][len(members[g][0]) // 2]] for g in und])
        inside = np.zeros(len(und), bool)
        for h in range(n):  # one vectorised point-in-polygon test per declared group
            ring = _group_polygon(members[h], xy)
            lo, hi = ring.min(axis=0), ring.max(axis=0)
            cand = (~inside & (und != h) & np.all(pts >= lo, axis=1)
                    & np.all(pts <= hi, axis=1))
            if cand.any():
                inside[cand] |= MplPath(ring).contains_points(pts[cand])
        hole[und] = inside
    return grp, hole


def model_domains(decl: BoundaryDeclarations, grp: np.ndarray, hole: np.ndarray,
                  n_vertices: int) -> int:
    """Outer declared loops once the barrier and periodic pairs join them: the connected
    domains the model computes on (each link joins the loops of its two nodes)."""
    chains, _ = decl.chains()
    outer = np.flatnonzero(~hole)
    if not len(outer):
        return 0
    loop_of_node = np.full(n_vertices, -1, np.int64)
    for i, c in enumerate(chains):
        loop_of_node[c] = grp[i]
    links, _ = decl.links()
    a, b = loop_of_node[links[:, 0]], loop_of_node[links[:, 1]]
    ok = (a >= 0) & (b >= 0)
    ng = len(hole)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = coo_matrix((np.ones(int(ok.sum())), (a[ok], b[ok])), shape=(ng, ng))
    _, lab = connected_components(g, directed=False)
    return len(np.unique(lab[outer]))


def expectation_from_lines(mesh: TriMesh, lines: BoundaryLines) -> ResolvedExpectation | None:
    """The topology that boundary line elements declare (gmsh boundary elements and
    physical curves, UGRID ``boundary_node_connectivity``; source ``"boundary-lines"``).

    The lines must close into rings (every node on an even number of them); each ring is
    one declared boundary loop, and a ring inside an odd number of others is a hole, any
    other an outer boundary. None when the lines do not close into rings.
    """
    import shapely

    e = np.sort(np.asarray(lines.edges, np.int64), axis=1)
    e = np.unique(e[e[:, 0] != e[:, 1]], axis=0)
    if not len(e):
        return None
    n = mesh.n_vertices
    if np.any(np.bincount(e.reshape(-1), minlength=n) % 2):
        return None
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    ring_of_edge = np.unique(lab[e[:, 0]], return_inverse=True)[1]
    xy = mesh.vertices[:, :2]
    segs = shapely.linestrings(xy[e])
    rings, reps = [], []
    for r in range(int(ring_of_edge.max()) + 1):
        mine = np.flatnonzero(ring_of_edge == r)
        polys = shapely.get_parts(shapely.polygonize(segs[mine]))
        if not len(polys):
            return None
        rings.append(shapely.Polygon(shapely.get_exterior_ring(
            polys[np.argmax(shapely.area(polys))])))
        reps.append(xy[e[mine[0], 0]])
    pts = np.array(reps)
    depth = np.zeros(len(rings), np.int64)
    bounds = shapely.bounds(np.array(rings, dtype=object))
    for r, poly in enumerate(rings):  # a bounding-box filter, then one vectorised test
        lo, hi = bounds[r, :2], bounds[r, 2:]
        cand = np.flatnonzero(np.all(pts >= lo, axis=1) & np.all(pts <= hi, axis=1))
        cand = cand[cand != r]
        if len(cand):
            depth[cand] += shapely.contains_xy(poly, pts[cand, 0], pts[cand, 1])
    holes = int(np.count_nonzero(depth % 2))
    comps = len(rings) - holes
    tags = lines.tags
    names = {} if mesh.gmsh_groups is None else {
        tag: name for dim, tag, name in mesh.gmsh_groups.names if dim == 1}
    tag_text = ("" if tags is None else " (physical tags " + ", ".join(
        f"{t} {names[t]!r}" if t in names else str(t) for t in np.unique(tags).tolist()) + ")")
    return ResolvedExpectation(
        chi=comps - holes, components=comps, holes=holes, source="boundary-lines",
        detail=f"{len(lines.edges)} {lines.what}{tag_text} "
               f"close into {units.count(len(rings), 'ring')}")


def expectation_from_boundaries(mesh: TriMesh) -> ResolvedExpectation:
    """The topology the boundary section declares: components = outer declared loops,
    holes = island loops, ``chi = components - holes`` (source ``"boundaries"``); where
    barrier pairs join several outer loops, the detail says into how many model domains.

    A raster TIN's nodata layout is its declaration (source ``"raster-mask"``):
    ``TriMesh.expected_topology`` (from the mask alone, see
    :func:`tinvalidate.io.raster.mask_topology`) is used when there is no boundary
    section. Any other mesh falls back to the default disk (source ``"default"``, visible
    in the report), so one coastal rule file serves every input; the B checks then report
    that they were skipped and why.
    """
    decl = declarations(mesh)
    if decl is None:
        if mesh.boundary_lines is not None:
            from_lines = expectation_from_lines(mesh, mesh.boundary_lines)
            if from_lines is not None:
                return from_lines
        mt = mesh.expected_topology
        if isinstance(mt, dict) and "components" in mt and "holes" in mt:
            c, h = int(mt["components"]), int(mt["holes"])
            return ResolvedExpectation(chi=c - h, components=c, holes=h, source="raster-mask")
        return ResolvedExpectation.resolve(None, "default")
    grp, hole = classify_groups(decl, mesh)
    holes = int(hole.sum())
    comps = int(len(hole) - holes)
    detail = None
    if comps > 1 and len(decl.links()[0]):
        dom = model_domains(decl, grp, hole, mesh.n_vertices)
        if dom < comps:
            detail = (f"{comps} mesh pieces, joined by barrier/periodic pairs into {dom} "
                      f"model domain{'s' if dom != 1 else ''}")
    return ResolvedExpectation(chi=comps - holes, components=comps, holes=holes,
                               source="boundaries", detail=detail)
