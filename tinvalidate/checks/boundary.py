"""Boundary-declaration layer (B7xx): does the boundary section of a coastal mesh describe
the mesh it comes with?

ADCIRC and SCHISM read the open and land boundaries from the fort.14 / hgrid.gr3 and abort
(or silently misbehave) when they do not follow the mesh boundary. These checks compare the
declarations (``TriMesh.boundaries``, see :mod:`tinvalidate.boundaries`) with the
boundary loops the core traced (``ctx.boundary``). B701, B702, B703 and B705 are skipped
on a mesh without a boundary section; B704 (pinched nodes) and B706 (hanging nodes) need
no declarations and run on every mesh.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from .. import units
from ..boundaries import (
    ADCIRC_LAND_TYPES,
    ISLAND_TYPES,
    NO_LINES,
    NO_PAIRS,
    PAIRED_TYPES,
    VEW_TYPES,
    BoundaryDeclarations,
    classify_groups,
    declarations,
    declared_coincident_pairs,
    segment_edges,
    vew_slit_tips,
)
from ..context import MeshContext
from ..coordinates import coordinates_of
from .base import Check, CheckParams, FindingSet, Layer, Outcome, Severity, SkipCheck


def _decl(ctx: MeshContext, sections: bool = False) -> BoundaryDeclarations:
    d = declarations(ctx.mesh, sections)
    if d is None:
        raise SkipCheck("the mesh has no boundary declarations (fort.14 / gr3 boundary "
                        "section)")
    return d


@dataclass(frozen=True)
class Coverage:
    """Declared pairs matched against the mesh edges (computed once for B701/B703/B705)."""

    pairs: np.ndarray  # (P, 2) declared vertex pairs, lo <= hi
    owner: np.ndarray  # (P,) segment index (into decl.segments) of each pair
    chain: np.ndarray  # (P,) chain index (into decl.chains()) of each pair
    edge_id: np.ndarray  # (P,) unique-edge id of the pair, -1 where the nodes share no edge
    on_boundary: np.ndarray  # (P,) the pair is a mesh boundary edge
    bpos: np.ndarray  # (P,) position of the pair in ctx.boundary.edges (-1 if not boundary)
    cover: np.ndarray  # (B,) declared pairs on each mesh boundary edge


def coverage(ctx: MeshContext) -> Coverage:
    def compute() -> Coverage:
        decl = _decl(ctx)
        dp = segment_edges(decl)
        pairs, owner = dp.pairs, dp.owner
        edge_id = ctx.find_edges(pairs)[0]
        b = ctx.boundary
        bpos = _positions(b.edges, edge_id)
        on_b = bpos >= 0
        # a barrier's end link is a boundary edge only where the barrier is a slit; else it
        # is the step across the barrier that the pair itself explains
        keep = ~dp.optional | on_b
        pairs, owner, edge_id, on_b, bpos = (a[keep] for a in (pairs, owner, edge_id, on_b,
                                                                bpos))
        chain = dp.chain[keep]
        # a vertical element wall's slit closes at its tips: those edges are the wall's
        tips = vew_slit_tips(decl, ctx.mesh)
        if tips:
            tp = np.sort(np.vstack(list(tips.values())), axis=1)
            t_edge = ctx.find_edges(tp)[0]
            t_bpos = _positions(b.edges, t_edge)
            t_owner = np.repeat(list(tips), [len(t) for t in tips.values()])
            first_chain = {int(k): i for i, k in reversed(list(enumerate(
                decl.chains()[1].tolist())))}
            pairs = np.vstack([pairs, tp])
            owner = np.concatenate([owner, t_owner])
            chain = np.concatenate([chain, [first_chain[int(k)] for k in t_owner]])
            edge_id = np.concatenate([edge_id, t_edge])
            on_b = np.concatenate([on_b, t_bpos >= 0])
            bpos = np.concatenate([bpos, t_bpos])
        cover = np.bincount(bpos[on_b], minlength=len(b.edges))
        return Coverage(pairs, owner, chain, edge_id, on_b, bpos, cover)

    return ctx.cached("boundary.coverage", compute)


def _positions(sorted_ids: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Where each of ``ids`` stands in the ascending ``sorted_ids`` (the boundary's edge
    ids), -1 where it is not there (a negative id, an edge that is no boundary edge)."""
    pos = np.minimum(np.searchsorted(sorted_ids, ids), max(len(sorted_ids) - 1, 0))
    hit = (sorted_ids[pos] == ids) & (ids >= 0) if len(sorted_ids) else np.zeros(len(ids), bool)
    return np.where(hit, pos, -1)


def _names(decl: BoundaryDeclarations, seg_idx: np.ndarray) -> list[str]:
    segs = decl.segments
    return [segs[int(i)].name for i in seg_idx]


B701_CONSEQUENCE = {
    "adcirc": "ADCIRC computes wrong boundary normals along the segment",
    "schism": "SCHISM aborts in aquire_hgrid: 'Illegal bnd node' (a declared node off the mesh "
              "boundary)"}
B701_TWICE = ("ADCIRC imposes both segments' conditions on an edge two of them declare (an "
              "elevation and a land condition at once)")


class BoundaryCoverage(Check):
    """The declared segments run along mesh boundary edges, each edge declared once.

    Invalid example: edge 2-3 is in the open boundary and in the land boundary::

        fort14 = ["square", "2 4", "1 0 0 5", "2 100 0 5", "3 100 100 5", "4 0 100 5",
                  "1 3 1 2 3", "2 3 1 3 4",
                  "1", "3", "3", "1", "2", "3", "1", "4", "4 0", "2", "3", "4", "1"]

    Findings: edges covered twice (an edge both an open and a land boundary claims gets two
    conditions), consecutive declared nodes that share no mesh edge or share an interior
    edge (ADCIRC computes the boundary normal from consecutive nodes, so it is wrong there),
    and declared nodes that are not on the mesh boundary at all (SCHISM aborts: "Illegal bnd
    node"). Island segments close on themselves; a barrier with back faces (4/24/64/5/25)
    declares its front and its back chain, and its end pairs are edges only where the
    barrier is a slit in the mesh: elsewhere the step from front to back is the pair itself.
    Boundary edges no segment declares are B709.

    Source: SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``)
    aborts on a node its segments list that has not exactly one element whose side from
    the node to its successor is a boundary side ("Illegal bnd node"): a node off the
    mesh boundary has none. It reads node flags only (``isbnd_global``: open segment
    number, -1 for land), so steps and edges declared twice (a land node on an open
    boundary stays open there) are no SCHISM error: under ``--target schism`` a failure
    with no off-boundary node is a warning.

    Source: ADCIRC's ``initializeBoundaries`` (adcirc/adcirc ``src/mesh.F``) takes each
    flow boundary node's neighbours from the segment, not from the mesh (``NBVJ =
    NBVV(K,I+1)``, ``NBVK = NBVV(K,I-1)``): the outward normal ``CSII = SFMX*(YGJ-YGK)/XL``,
    ``SIII = (XGK-XGJ)/XL`` and the boundary integral weight ``BNDLEN2O3 = 2/3`` of the
    distance to the next declared node. Consecutive nodes that share no boundary edge,
    or a node off the boundary, get a wrong normal and a wrong boundary length: ADCIRC
    computes wrongly, an error. An edge two segments declare gets both conditions (an
    open boundary's elevation and a land segment's flux at its nodes; consequence
    reasoned).
    """

    code, name, layer = "B701", "boundary-coverage", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = B701_CONSEQUENCE
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        decl = _decl(ctx)
        cv = coverage(ctx)
        b = ctx.boundary
        sets: list[FindingSet] = []
        dbl = np.flatnonzero(cv.cover > 1)
        if len(dbl):
            owners = [_names(decl, np.unique(cv.owner[cv.bpos == i])) for i in dbl[:1000]]
            notes = [f"covered {cv.cover[i]} times: " + ", ".join(o)
                     for i, o in zip(dbl, owners, strict=False)]
            notes += ["covered more than once"] * (len(dbl) - len(notes))
            sets.append(FindingSet("edge", b.edges[dbl], cv.cover[dbl].astype(float), notes))
        interior = np.flatnonzero((cv.edge_id >= 0) & ~cv.on_boundary)
        if len(interior):
            sets.append(FindingSet("edge", cv.edge_id[interior], note=[
                f"{n} runs along an interior edge" for n in _names(decl, cv.owner[interior])]))
        apart = np.flatnonzero(cv.edge_id < 0)
        if len(apart):
            sets.append(FindingSet("vertex", cv.pairs[apart, 0], note=[
                f"{n}: consecutive nodes {a} and {c} share no mesh edge" for n, a, c in zip(
                    _names(decl, cv.owner[apart]),
                    ctx.mesh.vertex_label(cv.pairs[apart, 0]).tolist(),
                    ctx.mesh.vertex_label(cv.pairs[apart, 1]).tolist(), strict=True)]))
        seg_nodes = [np.concatenate([s.nodes] + ([s.paired] if s.paired is not None else []))
                     for s in decl.segments]  # periodic partners must be boundary nodes too
        node_owner = np.repeat(np.arange(len(seg_nodes)), [len(s) for s in seg_nodes])
        allnodes = np.concatenate(seg_nodes) if seg_nodes else np.zeros(0, np.int64)
        off = b.vertex_boundary_degree[allnodes] == 0
        if off.any():
            sets.append(FindingSet("vertex", allnodes[off], note=[
                f"{n}: node is not on the mesh boundary (SCHISM: Illegal bnd node)"
                for n in _names(decl, node_owner[off])]))
        measured = {"boundary_edges": len(b.edges),
                    "multiply_covered": len(dbl), "interior_pairs": len(interior),
                    "non_adjacent_pairs": len(apart), "off_boundary_nodes": int(off.sum()),
                    "declared_pairs": len(cv.pairs)}
        n = sum(len(s) for s in sets)
        what = {"multiply_covered": "boundary edges covered more than once",
                "interior_pairs": "declared pairs on interior edges",
                "non_adjacent_pairs": "declared pairs that share no edge",
                "off_boundary_nodes": "declared nodes off the mesh boundary"}
        parts = [units.count(measured[k], units.singular(w), w) for k, w in what.items()
                 if measured[k]]
        covered = int(np.count_nonzero(cv.cover))
        segs = units.count(len(decl.segments), "declared segment runs", "declared segments run")
        msg = (f"the {segs} along {covered} of the {units.count(len(b.edges), 'boundary edge')}"
               ", each declared once" if n == 0 else "; ".join(parts))
        return Outcome(n == 0, msg, measured, {"max_count": 0}, sets,
                       consequence=_coverage_consequence(measured))


def _coverage_consequence(measured: dict[str, int]) -> dict[str, str]:
    """What ADCIRC and SCHISM do with the kinds of B701 findings there are."""
    out: dict[str, str] = {}
    steps = measured["interior_pairs"] + measured["non_adjacent_pairs"]
    if steps or measured["off_boundary_nodes"]:
        out["adcirc"] = B701_CONSEQUENCE["adcirc"]
    elif measured["multiply_covered"]:
        out["adcirc"] = B701_TWICE
    if measured["off_boundary_nodes"]:
        out["schism"] = B701_CONSEQUENCE["schism"]
    return out


class BoundaryCounts(Check):
    """The header totals of the boundary section match its node lists (NETA the open
    boundary nodes, NVEL the land boundary nodes), and nothing follows the last section.

    Invalid example: NETA says 4 open boundary nodes, the segment lists 3::

        fort14 = ["square", "2 4", "1 0 0 5", "2 100 0 5", "3 100 100 5", "4 0 100 5",
                  "1 3 1 2 3", "2 3 1 3 4",
                  "1", "4", "3", "1", "2", "3", "1", "3", "3 0", "3", "4", "1"]

    Barrier pairs (IBTYPE 4/24/64/5/25) count twice in NVEL, as ADCIRC counts them.
    ADCIRC recounts both totals and only warns ("Number of open boundary nodes was set to
    N but M were found", adcirc/adcirc ``src/mesh.F`` ``read14_findDims``), so this is a
    warning under coastal and ``--target adcirc``; SCHISM aborts on them
    ("neta_global /= total # of open bnd nodes", "nvel_global /= total # of land bnd
    nodes", schism-dev/schism ``grid_subs.F90`` ``aquire_hgrid``), an error under
    ``--target schism``. ``nvel_count`` says whose count NVEL must match: ``adcirc`` (the
    default; barrier pairs twice) or ``schism`` (one node per node line; rules/schism.yaml),
    so a fort.14 with barriers whose NVEL is right for ADCIRC fails under ``--target
    schism``, as SCHISM stops on it. Lines after the last section the file declares (land or generic
    boundaries) are read by neither model: the finding names the line, how many lines are
    ignored and what the first says (an NBOU too small?).

    Source: ADCIRC's ``read14_findDims`` (adcirc/adcirc ``src/mesh.F``) counts the nodes
    of every segment and only warns: "Number of open boundary nodes was set to N but M
    were found." and "Number of land boundary nodes was set to N but M were found." (the
    totals are used for nothing else). SCHISM's ``aquire_hgrid`` (schism-dev/schism
    ``src/Hydro/grid_subs.F90``) aborts: "neta_global /= total # of open bnd nodes" and
    "AQUIRE_HGRID: nvel_global /= total # of land bnd nodes" (it counts one node per node
    line, so a fort.14 whose NVEL counts barrier pairs twice, as ADCIRC wants, fails
    there). Lines after the last section: neither reader reads past it (verified in
    ``read14``, which closes the file after its land boundaries; ``aquire_hgrid`` likewise
    after the land segments).
    """

    code, name, layer = "B702", "boundary-counts", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = {
        "schism": "SCHISM aborts in aquire_hgrid: 'neta_global /= total # of open bnd nodes' / "
                  "'nvel_global /= total # of land bnd nodes'",
    }

    class Params(CheckParams):
        nvel_count: Literal["adcirc", "schism"] = Field(
            "adcirc", description="how NVEL counts a barrier pair: twice (adcirc, "
            "read14_findDims) or once, one node per node line (schism, aquire_hgrid)")

    def run(self, ctx: MeshContext, params: Params) -> Outcome:  # type: ignore[override]
        d = _decl(ctx, sections=True)
        notes, lines = [], []
        neta = d.counted_neta()
        single = sum(len(s.nodes) for s in d.land)
        nvel = d.counted_nvel() if params.nvel_count == "adcirc" else single
        if neta != d.neta:
            notes.append(f"NETA declares {units.count(d.neta, 'open boundary node')}, the "
                         f"{units.count(len(d.open), 'open segment lists', 'open segments list')}"
                         f" {neta}")
            lines.append(d.neta_line)
        if nvel != d.nvel:
            if params.nvel_count == "schism":
                hint = (" (barrier pairs counted twice, as ADCIRC counts them; SCHISM counts "
                        "one node per node line)" if d.counted_nvel() == d.nvel else "")
            else:
                hint = " (barrier pairs counted once)" if single == d.nvel else ""
            notes.append(f"NVEL declares {units.count(d.nvel, 'land boundary node')}, the "
                         f"{units.count(len(d.land), 'land segment lists', 'land segments list')}"
                         f" {nvel}{hint}")
            lines.append(d.nvel_line)
        if d.trailing_line is not None:
            first = d.trailing_text
            hint = (f" (NBOU = {len(d.land)} too small?)" if d.last_section ==
                    "land boundaries" else "")
            ignored = units.count(d.trailing_lines, "line", "lines")
            verb = "is" if d.trailing_lines == 1 else "are"
            notes.append(f"{ignored} from line {d.trailing_line} after the {d.last_section} "
                         f"{verb} ignored (ADCIRC and SCHISM stop reading there); the first "
                         f"reads {first!r}{hint}")
            lines.append(d.trailing_line)
        measured = {"NETA": d.neta, "open_nodes": neta, "NVEL": d.nvel, "land_nodes": nvel,
                    "ignored_lines": d.trailing_lines}
        if not notes:
            return Outcome(True, f"NETA = {neta} and NVEL = {nvel} match the node lists",
                           measured)
        fs = FindingSet("mesh", np.zeros(len(notes), np.int64), note=notes,
                        extra={"line": np.array(lines)})
        return Outcome(False, "; ".join(notes), measured, {"max_count": 0}, [fs])


class LoopedOpenBoundary(Check):
    """An open boundary that closes on itself: its first and last node are the same, or it
    alone covers a whole boundary loop of the mesh.

    Invalid example: the only open boundary runs round the whole mesh and back to node 1::

        fort14 = ["square", "2 4", "1 0 0 5", "2 100 0 5", "3 100 100 5", "4 0 100 5",
                  "1 3 1 2 3", "2 3 1 3 4",
                  "1", "5", "5", "1", "2", "3", "4", "1", "0", "0"]

    An open boundary must start and end on land; SCHISM aborts on a looped one and ADCIRC
    has no land to attach its ends to.

    Source: SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``)
    aborts on an open segment whose first and last node are the same ("Looped open
    bnd:"): an error under ``--target schism``. Not checked by ADCIRC's reader
    (``read14`` and ``initializeBoundaries`` in adcirc/adcirc ``src/mesh.F`` copy open
    segments into ``NBD`` as they are); consequence reasoned: an open boundary that is a
    whole loop has no land to end on, a design error ADCIRC runs with: a warning under
    coastal and ``--target adcirc``.
    """

    code, name, layer = "B703", "looped-open-boundary", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = {
        "schism": "SCHISM aborts in aquire_hgrid: 'Looped open bnd'",
    }
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        d = _decl(ctx)
        cv = coverage(ctx)
        b = ctx.boundary
        loop_len = np.bincount(b.loop_of_edge, minlength=b.n_loops)
        bad, notes = [], []
        for k, s in enumerate(d.open):
            mine = cv.bpos[(cv.owner == k) & cv.on_boundary]
            loops = np.unique(b.loop_of_edge[mine])
            full = [int(lp) for lp in loops
                    if len(np.unique(mine[b.loop_of_edge[mine] == lp])) == loop_len[lp]]
            if len(s.nodes) > 1 and s.nodes[0] == s.nodes[-1]:
                bad.append(int(s.nodes[0]))
                notes.append(f"{s.name} starts and ends at the same node (SCHISM aborts: "
                             "Looped open bnd)")
            elif full:
                bad.append(int(s.nodes[0]))
                notes.append(f"{s.name} covers the whole boundary loop {full[0]} (no land "
                             "for its ends)")
        fs = FindingSet("vertex", np.array(bad, np.int64), note=notes)
        return self.count_outcome(fs, "looped open boundaries", open_boundaries=len(d.open))


class PinchedBoundaryNode(Check):
    """A boundary node with more than two boundary edges: two boundary loops (or two parts
    of one) touch at a single node.

    Invalid example: the boundary passes twice through vertex 0 (a bowtie)::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
        faces = [(0, 1, 2), (0, 3, 4)]

    The number one coastal-mesh defect (OCSMesh and oceanmesh both remove them): the node
    has two fans, no consistent boundary normal, and ADCIRC/SCHISM boundary tracing breaks
    there. Each finding's value is the node's boundary-edge count. This check needs no
    declarations and runs on every mesh.

    Source: a pinched node has two boundary fans: SCHISM's ball walk in ``aquire_hgrid``
    (schism-dev/schism ``src/Hydro/grid_subs.F90``) finds two starting elements where a
    segment lists the node ("Illegal bnd node") and meets the boundary early where none
    does ("Incomplete ball"); it aborts either way.

    Source: not checked by ADCIRC's reader (adcirc/adcirc ``src/mesh.F`` ``read14``);
    consequence reasoned from ``initializeBoundaries``: each segment through the node gives
    it a boundary entry with its own normal, and the momentum boundary array ``ME2GW``
    keeps both (its overlap test compares only consecutive entries): two normal-flow
    conditions on one velocity. An error for both.
    """

    code, name, layer = "B704", "pinched-boundary-node", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC gives the pinched node two boundary normals, one per loop through it",
        "schism": "SCHISM aborts in aquire_hgrid: 'Illegal bnd node' or 'Incomplete ball'",
    }
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        bs = ctx.boundary_summary  # on the renumbered path without the file-order edges
        fs = FindingSet("vertex", bs.pinched, bs.pinched_degree.astype(float))
        return self.count_outcome(fs, "pinched boundary nodes", boundary_nodes=bs.n_nodes)


class DeclaredIslands(Check):
    """The boundary loops the declarations describe are the boundary loops of the mesh:
    every mesh loop is declared by exactly one group of connected segments, every declared
    group lies on exactly one mesh loop, and the declared holes equal the mesh's holes.

    Invalid example: the mesh's island 5-6-7-8 is in no segment (only the outer boundary is
    declared)::

        fort14 = ["ring", "8 8", "1 0 0 5", "2 3 0 5", "3 3 3 5", "4 0 3 5", "5 1 1 5",
                  "6 2 1 5", "7 2 2 5", "8 1 2 5", "1 3 1 2 6", "2 3 1 6 5", "3 3 2 3 7",
                  "4 3 2 7 6", "5 3 3 4 8", "6 3 3 8 7", "7 3 4 1 5", "8 3 4 5 8",
                  "1", "3", "3", "1", "2", "3", "1", "3", "3 0", "3", "4", "1"]

    Why it matters: an island in the mesh but not in the declarations has no land condition of its
    own (ADCIRC imposes boundary conditions only at listed nodes, see B709), and a declared island
    the mesh does not have means the boundary section and the mesh come from different versions, the
    usual mix-up when a mesh is edited and its boundary section kept; the expected topology read
    from the declarations (``expected: from-boundaries``) is then wrong too.

    The declared topology (:func:`tinvalidate.boundaries.expectation_from_boundaries`,
    ``expected: from-boundaries``): a group with an open segment is an outer boundary, a
    group of island (1/11/21) or barrier segments is a hole, a mainland-only group is a hole
    when it lies inside another group. Findings: undeclared mesh loops (a missing island or
    an accidental hole), loops declared in pieces, declared islands the mesh does not have.
    A vertical element wall (IBTYPE 64) inside the mesh is one hole, not two: its front
    and back face are the two sides of one slit, meeting at its tips
    (:func:`tinvalidate.boundaries.vew_slit_tips`); its pairs join them only in the
    solve, as a weir's pairs join a levee's two faces.

    Source: not checked by either reader: neither ADCIRC (adcirc/adcirc ``src/mesh.F``
    ``read14``, ``initializeBoundaries``, which even closes an island segment whose last
    node is not its first: "CLOSE AN UNCLOSED INTERNAL", IBTYPE 1/11/21) nor SCHISM
    (schism-dev/schism ``src/Hydro/grid_subs.F90`` ``aquire_hgrid``) compares the
    declared loops with the mesh's. Consequence reasoned: a missing or extra island is
    a topology the modeller did not intend, which both models run: a warning under every
    target rule set (``--rules strict`` makes it an error).
    """

    code, name, layer = "B705", "declared-islands", Layer.BOUNDARY
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        d = _decl(ctx)
        cv = coverage(ctx)
        b = ctx.boundary
        grp, hole = classify_groups(d, ctx.mesh)
        ng = len(hole)
        pg = grp[cv.chain]
        on = cv.on_boundary
        lp = b.loop_of_edge[cv.bpos[on]]
        # incidence loop x group through the declared pairs on boundary edges
        lg = np.unique(np.column_stack([lp, pg[on]]), axis=0) if on.any() else np.zeros(
            (0, 2), np.int64)
        groups_per_loop = np.bincount(lg[:, 0], minlength=b.n_loops)
        loops_per_group = np.bincount(lg[:, 1], minlength=ng)
        sets = []
        loops_none = np.flatnonzero(groups_per_loop == 0)
        loops_many = np.flatnonzero(groups_per_loop > 1)
        if len(loops_none):
            sets.append(FindingSet("loop", loops_none, note=[
                "boundary loop not declared (missing island, or a hole in the mesh)"]
                * len(loops_none)))
        if len(loops_many):
            sets.append(FindingSet("loop", loops_many, groups_per_loop[loops_many] * 1.0,
                                   note=["boundary loop declared by several unconnected "
                                         "segment groups"] * len(loops_many)))
        segs = d.segments
        chains, cowner = d.chains()
        first_chain = np.unique(grp, return_index=True)[1].astype(np.int64)
        first_seg = cowner[first_chain]
        g_none = np.flatnonzero(loops_per_group == 0)
        g_many = np.flatnonzero(loops_per_group > 1)
        for gs, why in ((g_none, "lies on no boundary loop of the mesh"),
                        (g_many, "spans several boundary loops of the mesh")):
            if len(gs):
                notes = []
                for g in gs:
                    s = segs[int(first_seg[g])]
                    kind = "island" if s.ibtype in ISLAND_TYPES else "group"
                    notes.append(f"declared {kind} starting with {s.name} {why}")
                sets.append(FindingSet("vertex", np.array(
                    [int(chains[int(first_chain[g])][0]) for g in gs], np.int64), note=notes))
        dh, dc = int(hole.sum()), int(ng - hole.sum())
        measured = {"declared_holes": dh, "declared_outer": dc, "mesh_holes": ctx.n_holes,
                    "mesh_loops": b.n_loops, "mesh_components": ctx.n_components}
        n = sum(len(s) for s in sets)
        ok = n == 0 and dh == ctx.n_holes
        msg = (f"{units.count(dh, 'declared island/hole', 'declared islands/holes')} and "
               f"{units.count(dc, 'outer boundary', 'outer boundaries')} match the mesh's "
               f"{units.count(b.n_loops, 'boundary loop')}" if ok else
               f"declared {units.count(dh, 'hole')}, the mesh has {ctx.n_holes}; "
               f"{units.count(n, 'loop/group', 'loops/groups')} mismatched")
        return Outcome(ok, msg, measured, {"max_count": 0}, sets)


class HangingNode(Check["HangingNode.Params"]):
    """A boundary loop that encloses no area: a hanging node (T-junction) or a slit, where an
    element edge has a node of its neighbours lying on it.

    Invalid example: node 6 lies on edge 4-5 of face 1 (a T-junction)::

        vertices = [(-1, -1, 0), (3, -1, 0), (3, 1, 0), (-1, 1, 0), (0, 0, 0), (2, 0, 0),
                    (1, 0, 0)]
        faces = [(0, 1, 5), (0, 5, 4), (0, 4, 3), (1, 2, 5), (4, 6, 3), (6, 5, 2), (6, 2, 3)]

    On a conforming mesh every node on an element edge is one of its two ends. A hanging
    node ``v`` on edge ``a-b`` leaves ``a-b``, ``a-v`` and ``v-b`` as boundary edges: a
    loop whose shoelace area (over the boundary half-edges, in plan view) is zero. Loops
    with ``|area| <= rel_tol * perimeter^2`` are reported with their area as value. ADCIRC
    and SCHISM need conforming elements; the loop also counts as a spurious hole in T303.
    Needs no declarations.

    Source: not checked by either reader as such. SCHISM's ``aquire_hgrid``
    (schism-dev/schism ``src/Hydro/grid_subs.F90``) builds sides from shared node pairs
    and ADCIRC (adcirc/adcirc ``src/mesh.F`` ``initializeMesh``, ``neighb``) its
    neighbour tables from the elements' nodes, so the elements on either side of a
    hanging node share no side; consequence reasoned: both models compute a zero-width
    wall there (no flow across the non-conforming edge), which the modeller did not
    declare: an error for both.

    Vertical element walls (IBTYPE 64) are slits by design: the wall's front and back
    nodes are distinct nodes at one place that ADCIRC joins only through the pair (it sums
    the pair's GWCE rows while the wall is submerged, ``vew1d_sum_front_and_back_side``
    in adcirc/adcirc ``src/``), and the string ends where front and back faces meet. A
    zero-area loop made of declared wall pairs (both nodes of each on the loop) and at most
    two other nodes, the slit's ends, is therefore not reported (``vew_slits`` counts them).
    """

    code, name, layer = "B706", "hanging-node", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC computes the slit as a zero-width wall (no flow across the non-"
                  "conforming edge)",
        "schism": "SCHISM computes the slit as a zero-width wall (no flow across the non-"
                  "conforming edge)",
    }
    requires = ("S101", "S102")

    class Params(CheckParams):
        rel_tol: float = 1e-9

    def run(self, ctx: MeshContext, params: Params) -> Outcome:
        b = ctx.boundary_sides
        if b.n_loops == 0:
            return Outcome(True, "no boundary loops", {"count": 0})
        xy = ctx.mesh.vertices[:, :2]
        p, q = xy[b.start], xy[b.end]
        ref = p.min(axis=0) if len(p) else np.zeros(2)
        pr, qr = p - ref, q - ref  # local origin keeps the cross products well conditioned
        cross = pr[:, 0] * qr[:, 1] - qr[:, 0] * pr[:, 1]
        length = np.hypot(*(q - p).T)
        area = np.abs(np.bincount(b.loop_of_edge, cross, b.n_loops)) / 2
        per = np.bincount(b.loop_of_edge, length, b.n_loops)
        flat = area <= params.rel_tol * per ** 2
        walls = flat & _vew_slits(ctx)
        bad = np.flatnonzero(flat & ~walls)
        fs = FindingSet("loop", bad, area[bad], note=[
            "boundary loop encloses no area: hanging node or slit (the elements do not "
            "conform there)"] * len(bad))
        n_walls = int(walls.sum())
        ok = ("no zero-area boundary loops (hanging nodes)" + (
            f" other than {units.count(n_walls, 'vertical element wall slit')} (IBTYPE 64, by "
            "design)"
            if n_walls else ""))
        return self.count_outcome(fs, "zero-area boundary loops (hanging nodes)", ok,
                                  boundary_loops=b.n_loops, vew_slits=n_walls)


def _vew_slits(ctx: MeshContext) -> np.ndarray:
    """Per boundary loop: it is the slit a vertical element wall (IBTYPE 64) cuts, i.e. it
    carries both nodes of at least one declared wall pair, and every node of it but the
    slit's two ends (where front and back face meet) is a wall node whose partner is on
    the same loop."""
    b = ctx.boundary_sides
    out = np.zeros(b.n_loops, bool)
    pairs = declared_coincident_pairs(ctx.mesh)
    if not len(pairs):
        return out
    n = ctx.n_vertices
    ev = np.column_stack([b.start, b.end])
    lv = np.unique(np.repeat(b.loop_of_edge, 2).astype(np.int64) * n + ev.reshape(-1))
    loop, vert = lv // n, lv % n
    partner = np.full(n, -1, np.int64)
    partner[pairs[:, 0]], partner[pairs[:, 1]] = pairs[:, 1], pairs[:, 0]
    key = loop * n + partner[vert]
    pos = np.clip(np.searchsorted(lv, key), 0, len(lv) - 1)
    walled = (partner[vert] >= 0) & (lv[pos] == key)
    has_pair = np.bincount(loop, walled, b.n_loops) > 0
    others = np.bincount(loop, ~walled, b.n_loops)
    return has_pair & (others <= 2)


class BoundaryType(Check):
    """Every land boundary type is one the target model reads.

    Invalid example: land boundary IBTYPE 7 is not an ADCIRC type::

        fort14 = ["square", "2 4", "1 0 0 5", "2 100 0 5", "3 100 100 5", "4 0 100 5",
                  "1 3 1 2 3", "2 3 1 3 4",
                  "1", "3", "3", "1", "2", "3", "1", "3", "3 7", "3", "4", "1"]

    Findings: the first node of each segment with a rejected type, with the header's line.

    Source: ADCIRC's ``read14_findDims`` (adcirc/adcirc ``src/mesh.F``, the version with
    IBTYPE 64) accepts IBTYPE 0, 1, 2, 10, 11, 12, 20, 21, 22, 30, 32, 52, 94, 102, 112,
    122, 152 (node lists; 94 periodic pairs), 3/13/23 (external barriers), 4/24/64
    (internal barriers, vertical element walls) and 5/25 (barriers with pipes); on any
    other it stops before reading the mesh: "The boundary type n was found in the file
    but is not valid." (``read14`` itself has the same list and would stop with "IBTYPE n
    is not allowed."). Types 40 and 41, which ``initializeBoundaries`` describes, are not
    in the reader's list. SCHISM's ``aquire_hgrid`` (schism-dev/schism
    ``src/Hydro/grid_subs.F90``) reads only the node count of a land header (``read(14,*)
    nn``), so no type is rejected: a warning under ``--target schism``.
    """

    code, name, layer = "B707", "boundary-type", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC stops in read14_findDims: 'The boundary type n was found in the file "
                  "but is not valid.'",
    }

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        d = _decl(ctx)
        if d.dialect == "schism":
            return Outcome(True, "SCHISM reads only the node count of the "
                           f"{units.count(len(d.land), 'land header')}: no type to reject",
                           {"rejected": 0})
        bad = [s for s in d.land if s.ibtype not in ADCIRC_LAND_TYPES and len(s.nodes)]
        fs = FindingSet("vertex", np.array([int(s.nodes[0]) for s in bad], np.int64), note=[
            f"{s.name}: IBTYPE {s.ibtype} is not allowed (ADCIRC stops reading the mesh)"
            for s in bad], extra={"line": np.array([s.line for s in bad], np.int64)})
        if not bad:
            n = len(d.land)
            said = ("the land boundary's type is one" if n == 1
                    else f"all {n} land boundary types are ones")
            return Outcome(True, f"{said} ADCIRC reads", {"rejected": 0})
        types = sorted({int(s.ibtype) for s in bad if s.ibtype is not None})
        have = units.count(len(bad), "land boundary has", "land boundaries have")
        return Outcome(False, f"{have} an IBTYPE ADCIRC rejects "
                       f"({', '.join(map(str, types))}): ADCIRC stops reading the mesh",
                       {"rejected": len(bad)}, {"max_count": 0}, [fs])


class BarrierPairs(Check["BarrierPairs.Params"]):
    """Every barrier or periodic pair (IBCONN of IBTYPE 4/24/64/5/25, the partner of 94)
    joins two different nodes at the distance its type requires.

    Invalid example: the internal barrier (IBTYPE 24) pairs node 3 with itself::

        fort14 = ["square", "2 4", "1 0 0 5", "2 100 0 5", "3 100 100 5", "4 0 100 5",
                  "1 3 1 2 3", "2 3 1 3 4",
                  "1", "3", "3", "1", "2", "3", "2", "5", "3 0", "3", "4", "1",
                  "1 24", "3 3 1.0 1.0 1.0"]

    ADCIRC passes flow across each pair (weir formula between front and back node, adcirc/
    adcirc ``src/weir_boundary.F``), so a pair is its only link between the two faces:
    a node paired with itself computes a flux onto itself. A vertical element wall (64)
    joins two nodes at the same place (the wall has no width); any other barrier pair spans
    the barrier, at most ``max_span`` times the boundary spacing at its nodes away. Pair
    nodes off the mesh boundary or out of order along it are B701's findings.

    Source: ADCIRC's ``read14`` (adcirc/adcirc ``src/mesh.F``) reads the partner of every
    4/24/64 and 5/25 node line (``internalFluxBoundaries(ifCount)%ibconn(j) =
    find(node_dict, n2)``) and of every 94 line (``IPERCONN``); ``initializeBoundaries``
    then walks the back face as a second node string (the partners in reverse order) and
    checks only the barrier heights against the depths ("FATAL INPUT ERROR ... THE
    INTERNAL BARRIER HEIGHT ... IS EXCEEDED BY THE DEPTH"). A periodic pair of a node with
    itself stops ADCIRC in ``PERBCSETUP`` ("Fatal error in PREBCSETUP(): the primary and
    slave node label are identical for the node"). A vertical element wall's pair is
    summed into one GWCE row while the wall is submerged
    (``vew1d_sum_front_and_back_side`` in ``src/boundaries/gwce_bc_forcing.F90``), so a
    pair whose nodes are apart joins two places; a weir pair of a node with itself, or
    across more than the barrier, computes the weir flux between the wrong nodes
    (consequence reasoned). SCHISM reads no partner column (a warning under
    ``--target schism``).
    """

    code, name, layer = "B708", "barrier-pairs", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC computes the weir or periodic flux between the wrong nodes",
    }
    requires = ("S101",)

    class Params(CheckParams):
        max_span: float = 10.0
        rel_tol: float = 1e-9

    def run(self, ctx: MeshContext, params: Params) -> Outcome:
        d = _decl(ctx)
        links, owner = d.links()
        if not len(links):
            raise SkipCheck(NO_PAIRS)
        segs = d.segments
        xy = ctx.mesh.vertices[:, :2]
        dist = np.hypot(*(xy[links[:, 0]] - xy[links[:, 1]]).T)
        ext = float(np.hypot(*(xy.max(axis=0) - xy.min(axis=0)))) if len(xy) else 0.0
        tol = params.rel_tol * max(ext, 1e-300)
        types = np.array([segs[int(k)].ibtype for k in owner])
        vew = np.isin(types, list(VEW_TYPES))
        barrier = np.isin(types, list(PAIRED_TYPES)) & ~vew
        spacing = _chain_spacing(d, owner, ctx.mesh.n_vertices, xy)
        same = links[:, 0] == links[:, 1]
        apart = vew & ~same & (dist > tol)
        far = barrier & ~same & (dist > params.max_span * np.maximum(spacing, tol))
        notes: list[str] = []
        idx: list[np.ndarray] = []
        unit = units.plan_unit(coordinates_of(ctx).system == "geographic")  # raw x, y
        for mask, why in ((same, "pairs node {a} with itself"),
                          (apart, "vertical element wall pair {a}-{b} is {d} apart, "
                                  "not coincident"),
                          (far, "pair {a}-{b} spans {d}, more than max_span times the "
                                "boundary spacing there")):
            k = np.flatnonzero(mask)
            idx.append(k)
            la = ctx.mesh.vertex_label(links[k, 0]).tolist()
            lb = ctx.mesh.vertex_label(links[k, 1]).tolist()
            notes += [f"{segs[int(owner[i])].name} (IBTYPE {types[i]}): " + why.format(
                a=a, b=b, d=units.length(float(dist[i]), unit))
                for i, a, b in zip(k, la, lb, strict=True)]
        k = np.concatenate(idx)
        measured = {"pairs": len(links), "self_pairs": int(same.sum()),
                    "vew_pairs_apart": int(apart.sum()), "too_far": int(far.sum()),
                    "max_distance": float(dist.max())}
        fs = FindingSet("vertex", links[k, 0], dist[k], note=notes)
        msg = (f"{units.count(len(links), 'pair joins', 'pairs join')} distinct nodes at the "
               "distance their type requires" if not len(k) else
               f"{len(k)} of {units.count(len(links), 'barrier/periodic pair')} "
               f"{'is' if len(k) == 1 else 'are'} wrong")
        return Outcome(len(k) == 0, msg, measured, {"max_count": 0,
                                                    "max_span": params.max_span},
                       [fs] if len(k) else [])


def _chain_spacing(d: BoundaryDeclarations, owner: np.ndarray, n: int,
                   xy: np.ndarray) -> np.ndarray:
    """For each pair of :meth:`BoundaryDeclarations.links`: the longest declared boundary
    step at its front or back node (the scale a barrier's width is measured against)."""
    longest = np.zeros(n)
    for s in d.segments:
        for c in s.chains():
            if len(c) > 1:
                step = np.hypot(*(xy[c[1:]] - xy[c[:-1]]).T)
                np.maximum.at(longest, c[1:], step)
                np.maximum.at(longest, c[:-1], step)
    links, _ = d.links()
    return np.maximum(longest[links[:, 0]], longest[links[:, 1]])


class UndeclaredBoundaryEdge(Check):
    """Every mesh boundary edge is declared by some open, land or generic segment.

    Invalid example: edge 4-1 of the mesh boundary is in no segment::

        fort14 = ["square", "2 4", "1 0 0 5", "2 100 0 5", "3 100 100 5", "4 0 100 5",
                  "1 3 1 2 3", "2 3 1 3 4",
                  "1", "3", "3", "1", "2", "3", "1", "2", "2 0", "3", "4"]

    Findings: each undeclared edge. What the models do with one differs, so the
    consequence is decided per finding: ADCIRC runs (a warning); SCHISM aborts only when an
    end of the edge is a node no open or land segment lists and its ball walk fails
    (``measured.schism_incomplete_balls``, each such node a ``vertex`` finding).

    Source: ADCIRC adds boundary terms to its GWCE load vector only for the nodes its flow
    boundary segments list (adcirc/adcirc ``src/boundaries/gwce_bc_forcing_impl.F90``
    ``apply_normal_flow_boundary_conditions``, "IMPOSE NORMAL FLOW, RADIATION OR GRADIENT
    BOUNDARY CONDITIONS ALONG FLOW BOUNDARY TO LOAD VECTOR", a loop over the NVEL listed
    nodes; ``src/mesh.F`` ``initializeBoundaries`` builds its boundary arrays from the
    listed nodes only). An edge no segment lists gets no boundary term: zero normal flux
    as a natural condition, what IBTYPE 20 declares ("NO NORMAL FLOW AS A NATURAL B.C."),
    with no essential no-normal-flow condition at nodes no segment lists. ADCIRC neither
    aborts nor warns: a warning under ``--target adcirc``.

    Source: SCHISM flags the nodes of its open and land segments (``isbnd_global``,
    reading only the first number of each node line) and walks every node's ball of
    elements (schism-dev/schism ``src/Hydro/grid_subs.F90`` ``aquire_hgrid``). A node no
    segment lists is walked as an interior node: from the first element (in file order)
    that contains it, across the side from its predecessor in each element, aborting
    with "Incomplete ball" when the walk meets a boundary side before it has visited all
    the node's elements. On a boundary node the walk completes only if that first element
    is the one whose side from the node to its successor is the boundary side; otherwise
    SCHISM aborts, an error under ``--target schism``. An undeclared edge whose ends are
    both listed nodes (katrina.14's one, between land boundaries 1 and 2) is taken as land
    there (``isbnd_global = -1``), and SCHISM runs: a warning.
    """

    code, name, layer = "B709", "undeclared-boundary-edge", Layer.BOUNDARY
    consequence: ClassVar[dict[str, str]] = {
        "schism": "SCHISM aborts in aquire_hgrid: 'Incomplete ball' (a boundary node no "
                  "segment lists)",
    }
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        d = _decl(ctx)
        cv = coverage(ctx)
        b = ctx.boundary
        unc = np.flatnonzero(cv.cover == 0)
        sets = [FindingSet("edge", b.edges[unc], note=[
            "boundary edge not declared by any segment (taken as land by default)"]
            * len(unc))] if len(unc) else []
        walk = _schism_incomplete_balls(ctx, d, ctx.edge_vertices(b.edges[unc]).reshape(-1))
        if len(walk):
            sets.append(FindingSet("vertex", walk, note=[
                "node on the mesh boundary that no open or land segment lists: SCHISM walks "
                "it as an interior node and aborts (Incomplete ball)"] * len(walk)))
        measured = {"count": len(unc), "boundary_edges": len(b.edges),
                    "schism_incomplete_balls": len(walk)}
        msg = (f"{units.count(len(unc), 'boundary edge')} no segment declares" if len(unc) else
               "no boundary edges no segment declares")
        if len(walk):
            msg += (f"; {len(walk)} of their nodes {'is' if len(walk) == 1 else 'are'} in no "
                    "segment, SCHISM's ball walk fails")
        return Outcome(len(unc) == 0, msg, measured, {"max_count": 0}, sets,
                       consequence=dict(self.consequence) if len(walk) else {})


def _schism_incomplete_balls(ctx: MeshContext, d: BoundaryDeclarations,
                             ends: np.ndarray) -> np.ndarray:
    """The nodes among ``ends`` on which SCHISM's ``aquire_hgrid`` aborts with "Incomplete
    ball": on the mesh boundary, in no open or land node list (SCHISM reads the first
    number of each node line only), and either on more than one boundary fan or with a
    first element (lowest element number) whose side from the node to its successor is
    not a boundary side (the walk from there meets the boundary too early)."""
    ends = np.unique(ends)
    if not len(ends):
        return ends
    n = ctx.n_vertices
    listed = np.zeros(n, bool)
    for s in [*d.open, *d.land]:
        listed[s.nodes] = True
    cand = ends[~listed[ends] & (ctx.boundary.vertex_boundary_degree[ends] > 0)]
    if not len(cand):
        return cand
    faces = ctx.faces
    first = np.full(n, len(faces), np.int64)
    np.minimum.at(first, faces.reshape(-1), np.repeat(np.arange(len(faces)), 3))
    f = faces[first[cand]]
    local = np.argmax(f == cand[:, None], axis=1)
    succ = f[np.arange(len(cand)), (local + 1) % 3]
    side_on_boundary = ctx.find_edges(np.column_stack([cand, succ]))[1] == 1
    fans = ctx.boundary.vertex_boundary_degree[cand] > 2
    return np.sort(cand[fans | ~side_on_boundary])


class BoundaryLines(Check):
    """Declared boundary lines lie on the mesh boundary, and every mesh boundary edge is on
    one: gmsh line elements (physical curves) and UGRID ``boundary_node_connectivity``,
    checked against the mesh as B701/B709 check a fort.14 boundary section.

    Invalid example: the gmsh line elements cover edges 1-2 and 2-3, not 3-4 and 4-1::

        msh = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", "4", "1 0 0 0",
               "2 1 0 0", "3 1 1 0", "4 0 1 0", "$EndNodes", "$Elements", "4",
               "1 1 2 1 1 1 2", "2 1 2 1 1 2 3", "3 2 2 2 2 1 2 3", "4 2 2 2 2 1 3 4",
               "$EndElements"]

    Why it matters: the physical tags are what a converter turns into boundary conditions (gmsh or
    UGRID to fort.14 or hgrid.gr3): a line off the mesh boundary becomes a declared segment on an
    interior edge (B701's error in the converted file), and an edge on no line a boundary with no
    condition (B709).

    gmsh writes a physical curve's line elements on the model's boundary curves (gmsh
    reference manual, MSH file format: elements of dimension 1 carry the curve's physical
    tag); UGRID 1.0 defines ``boundary_node_connectivity`` as the mesh's boundary edges.
    A line on an interior edge, or between nodes that share no edge, declares a boundary
    the mesh does not have; a boundary edge no line covers gets no boundary condition from
    the tags. A warning: ADCIRC and SCHISM do not read these files (the expected topology
    they give is T30x's question). Findings: each line off the mesh boundary (its edge, or
    its first node where its nodes share no edge) and each undeclared boundary edge.

    Source: ADCIRC reads fort.14 (adcirc/adcirc ``src/mesh.F`` ``read14``, or its XDMF
    form), SCHISM hgrid.gr3 (schism-dev/schism ``src/Hydro/grid_subs.F90``
    ``aquire_hgrid``); neither reads gmsh or UGRID boundary lines, so nothing a model
    computes depends on them: a warning under every rule set.
    """

    code, name, layer = "B710", "boundary-lines", Layer.BOUNDARY
    severity = Severity.WARNING
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        lines = ctx.mesh.boundary_lines
        if lines is None or not len(lines.edges):
            raise SkipCheck(NO_LINES)
        what = lines.what
        e = np.sort(np.asarray(lines.edges, np.int64).reshape(-1, 2), axis=1)
        e = np.unique(e[e[:, 0] != e[:, 1]], axis=0)  # a line two curves share counts once
        pos = ctx.find_edges(e)[0]
        is_edge = pos >= 0
        b = ctx.boundary
        bpos = _positions(b.edges, pos)
        covered = np.zeros(len(b.edges), bool)
        covered[bpos[bpos >= 0]] = True
        interior = np.unique(pos[is_edge & (bpos < 0)])
        apart = e[~is_edge]
        unc = np.flatnonzero(~covered)
        sets = []
        if len(interior):
            sets.append(FindingSet("edge", interior, note=[
                f"{what}: line on an interior edge"] * len(interior)))
        if len(apart):
            lab = ctx.mesh.vertex_label
            sets.append(FindingSet("vertex", apart[:, 0], note=[
                f"{what}: line from node {a} to node {c}, which share no mesh edge"
                for a, c in zip(lab(apart[:, 0]).tolist(), lab(apart[:, 1]).tolist(),
                                strict=True)]))
        if len(unc):
            sets.append(FindingSet("edge", b.edges[unc], note=[
                f"boundary edge on no line of the {what}"] * len(unc)))
        measured = {"lines": len(e), "interior_lines": len(interior),
                    "non_adjacent_lines": len(apart), "undeclared_boundary_edges": len(unc),
                    "boundary_edges": len(b.edges)}
        if not sets:
            return Outcome(True, f"the {len(e)} {what} run along all "
                           f"{units.count(len(b.edges), 'boundary edge')}", measured,
                           {"max_count": 0})
        parts = [f"{units.count(len(interior), 'line')} on interior edges" if len(interior)
                 else "",
                 f"{units.count(len(apart), 'line')} between nodes that share no edge"
                 if len(apart) else "",
                 f"{units.count(len(unc), 'boundary edge')} no line declares" if len(unc) else ""]
        return Outcome(False, f"{what}: " + "; ".join(p for p in parts if p), measured,
                       {"max_count": 0}, sets)


CHECKS = [BoundaryCoverage, BoundaryCounts, LoopedOpenBoundary, PinchedBoundaryNode,
          DeclaredIslands, HangingNode, BoundaryType, BarrierPairs, UndeclaredBoundaryEdge,
          BoundaryLines]
