"""Manifold layer (M2xx): is the mesh a 2-manifold with boundary, consistently oriented?"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .. import units
from ..context import MeshContext
from .base import Check, CheckParams, FindingSet, Layer, Outcome

_BASE = ("S101", "S102")


class NonManifoldEdge(Check):
    """An edge with more than two incident faces (a fin).

    Invalid example: edge 0-1 has three faces (a fin)::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0), (0.5, 0.5, 1)]
        faces = [(0, 1, 2), (1, 0, 3), (0, 1, 4)]

    The value of each finding is the number of faces on the edge. A duplicate face makes
    its edges non-manifold too (S103 names the duplicate).

    Source: SCHISM's element-side-element table ``ic3gb`` (schism-dev/schism
    ``src/Hydro/grid_subs.F90`` ``aquire_hgrid``) keeps one neighbour per side, the last
    element found with both side nodes. Of three faces on an edge two traverse it the same
    way: when the kept neighbour is one of them SCHISM aborts ("Elem i and j have opposite
    orientation"); otherwise the table is not symmetric and the side numbering aborts
    ("AQUIRE_HGRID: Wrong ball info") or leaves a side unnumbered. Not checked by
    ADCIRC's reader (adcirc/adcirc ``src/mesh.F``); consequence reasoned: of three faces
    on one edge two lie on the same side of it in plan view, so ADCIRC assembles
    overlapping elements (water counted twice): an error for both.
    """

    code, name, layer = "M201", "non-manifold-edge", Layer.MANIFOLD
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC assembles overlapping elements at the fin edge (two of its three "
                  "faces lie on one side)",
        "schism": "SCHISM's side table keeps one neighbour per side: aquire_hgrid aborts ('Wrong "
                  "ball info' / 'opposite orientation') or builds wrong sides",
    }
    requires = _BASE

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        return self.outcome(*ctx.nonmanifold_edges)

    @classmethod
    def outcome(cls, bad: np.ndarray, counts: np.ndarray, max_count: int) -> Outcome:
        """Edges ``bad`` with ``counts`` faces; ``max_count`` the most on any edge."""
        return cls.count_outcome(FindingSet("edge", bad, counts),
                                 "edges with more than two faces", max_faces_on_edge=max_count)


class NonManifoldVertex(Check):
    """A vertex whose faces form more than one fan (its link is not one cycle or one path).

    Invalid example: vertex 0 joins two fans that share no edge (a bowtie)::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
        faces = [(0, 1, 2), (0, 3, 4)]

    Faces around a vertex are glued into fans across edges with exactly two faces; a
    manifold vertex has exactly one fan (a cycle when interior, a simple path on the
    boundary). A bowtie, where two fans meet at one vertex, gives 2. The value of each
    finding is the number of fans. Vertices on a non-manifold edge are left to M201 (as
    MeshLab counts them), so each defect is reported once.

    Source: SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``)
    walks every node's ball of elements: a node its open or land segments list must have
    exactly one element whose side from the node to its successor is a boundary side
    (else "Illegal bnd node"), and the walk from there across the sides may not meet the
    boundary before it has visited all the node's elements (else "Incomplete ball"); a
    node on two fans fails one or the other, listed or not.

    Source: not checked by ADCIRC's reader (adcirc/adcirc ``src/mesh.F`` ``read14``,
    ``initializeMesh``); consequence reasoned from ``initializeBoundaries``: the node is
    on two boundary loops, so each segment through it gives it a boundary entry with its
    own normal (``CSII``/``SIII`` from that segment's neighbours), and the momentum
    boundary array ``ME2GW`` keeps both (its overlap test compares only consecutive
    entries): two normal-flow conditions on one velocity. An error for
    both.
    """

    code, name, layer = "M202", "non-manifold-vertex", Layer.MANIFOLD
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC gives the node two boundary normals, one per loop through it",
        "schism": "SCHISM aborts in aquire_hgrid: 'Illegal bnd node' (declared) or 'Incomplete "
                  "ball' (undeclared)",
    }
    requires = _BASE

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        return self.outcome(*ctx.nonmanifold_vertices)

    @classmethod
    def outcome(cls, bad: np.ndarray, fans: np.ndarray, max_fans: int) -> Outcome:
        """Vertices ``bad`` with ``fans`` fans; ``max_fans`` the most at any vertex."""
        return cls.count_outcome(FindingSet("vertex", bad, fans),
                                 "vertices where several fans meet", max_fans=max_fans)


class InconsistentOrientation(Check):
    """An interior edge traversed in the same direction by both of its faces.

    Invalid example: faces 0 and 1 both run edge 2-0 from 2 to 0::

        vertices = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
        faces = [(0, 1, 2), (0, 3, 2)]

    With consistent orientation every interior edge is used once in each direction. The
    findings are the edges; one flipped face in a mesh gives its (up to) three edges.

    Source: SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``)
    aborts on two elements that traverse a shared side the same way ("Elem i and j have
    opposite orientation"): an error under ``--target schism`` and coastal. ADCIRC's
    ``initializeMesh`` (adcirc/adcirc ``src/mesh.F``, the version with IBTYPE 64) computes
    ``AREAS(I)`` and, when it is negative, swaps ``NM(I,2)`` and ``NM(I,3)`` and computes
    again ("reorder and start loop again") before it builds its neighbour tables, so an
    element whose node order alone is reversed is repaired and ADCIRC runs: a warning
    under ``--target adcirc``. (A reversed element that also folds over its neighbours
    overlaps them after the swap: G406's error. Older ADCIRC versions without the swap
    stop instead: "THE NODES AROUND ELEMENT n MUST BE SPECIFIED IN COUNTERCLOCKWISE
    ORDER".)
    """

    code, name, layer = "M203", "inconsistent-orientation", Layer.MANIFOLD
    consequence: ClassVar[dict[str, str]] = {
        "schism": "SCHISM aborts in aquire_hgrid: 'Elem i and j have opposite orientation'",
    }
    requires = _BASE

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        bad = ctx.inconsistent_edges
        return self.outcome(bad)

    @classmethod
    def outcome(cls, bad: np.ndarray) -> Outcome:
        """The outcome of edges ``bad`` (unique-edge ids)."""
        return cls.count_outcome(FindingSet("edge", bad), "interior edges with both faces "
                                 "in the same direction")


class BoundaryLoop(Check):
    """A boundary vertex on more than one boundary loop, or a boundary loop that does not
    close.

    Invalid example: the boundary passes twice through vertex 0 (a bowtie)::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
        faces = [(0, 1, 2), (0, 3, 4)]

    Boundary edges (one face) are chained into loops through the vertex fans. A vertex
    with more than two boundary edges is pinched: two loops (or one loop twice) touch
    there; its value is the number of boundary edges. A loop that runs into a
    non-manifold edge does not close; it is reported as a ``loop`` finding.

    Source: as for M202, a node on two boundary loops has two boundary fans, and SCHISM's
    ball walk in ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``) aborts
    on it ("Illegal bnd node" where a segment lists it, "Incomplete ball" where none
    does).

    Source: not checked by ADCIRC's reader (adcirc/adcirc ``src/mesh.F`` ``read14``,
    ``initializeMesh``); consequence reasoned from ``initializeBoundaries``: the node is
    on two boundary loops, so each segment through it gives it a boundary entry with its
    own normal (``CSII``/``SIII`` from that segment's neighbours), and the momentum
    boundary array ``ME2GW`` keeps both (its overlap test compares only consecutive
    entries): two normal-flow conditions on one velocity. A loop that does not close
    runs into a non-manifold edge (M201's consequences). An error for both.
    """

    code, name, layer = "M204", "boundary-loop", Layer.MANIFOLD
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC gives the node where the boundary loops touch two boundary normals",
        "schism": "SCHISM aborts in aquire_hgrid: 'Illegal bnd node' or 'Incomplete ball'",
    }
    requires = _BASE

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        b = ctx.boundary_summary
        pinched = b.pinched
        open_loops = np.flatnonzero(~b.closed)
        findings = []
        if len(pinched):
            findings.append(FindingSet("vertex", pinched, b.pinched_degree,
                                       note=["pinched boundary vertex"] * len(pinched)))
        if len(open_loops):
            findings.append(FindingSet("loop", open_loops,
                                       note=["boundary loop does not close"] * len(open_loops)))
        n = len(pinched) + len(open_loops)
        pin = units.count(len(pinched), "pinched boundary vertex", "pinched boundary vertices")
        msg = (f"{units.count(b.n_loops, 'boundary loop')}, all closed and simple" if n == 0
               else f"{pin}, {units.count(len(open_loops), 'open loop')}")
        return Outcome(n == 0, msg, {"loops": b.n_loops, "pinched_vertices": len(pinched),
                                     "open_loops": len(open_loops)}, {"max_count": 0},
                       findings)


CHECKS = [NonManifoldEdge, NonManifoldVertex, InconsistentOrientation, BoundaryLoop]
