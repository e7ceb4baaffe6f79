"""Structure layer (S1xx): is the face array a well-formed triangle list at all?"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .. import _fast
from ..context import MeshContext
from .base import Check, CheckParams, FindingSet, Layer, Outcome

_MIX = np.array([0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9], np.uint64)


def _duplicate_rows(keys: np.ndarray) -> np.ndarray:
    """Positions of rows equal to an earlier row (the first occurrence is not listed).

    Rows are hashed to one uint64 and sorted (a 64-bit sort is far cheaper than a
    lexsort of the rows); rows with equal hashes are then compared exactly, so a hash
    collision can never create or hide a duplicate.
    """
    if len(keys) < 2:
        return np.zeros(0, np.int64)
    u = np.ascontiguousarray(keys).view(np.uint64) if keys.dtype.itemsize == 8 else (
        keys.astype(np.int64).view(np.uint64))
    with np.errstate(over="ignore"):
        h = u[:, 0] * _MIX[0]
        for j in range(1, u.shape[1]):
            h ^= h >> np.uint64(29)
            h += u[:, j] * _MIX[j % 3]
    order, hs = _sort_hashes(h)
    cand = np.flatnonzero(hs[1:] == hs[:-1])
    if len(cand) == 0:
        return np.zeros(0, np.int64)
    # exact check only inside runs of equal hashes, small by construction
    return _exact_duplicates(keys, np.unique(np.concatenate([order[cand], order[cand + 1]])))


def _exact_duplicates(keys: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Positions among rows ``idx`` of ``keys`` (ascending, a superset of every row that
    has an equal one) of the rows equal to an earlier row."""
    if len(idx) < 2:
        return np.zeros(0, np.int64)
    sub = keys[idx]
    o = np.lexsort(sub.T[::-1])
    ss = sub[o]
    dup = np.all(ss[1:] == ss[:-1], axis=1)
    # within each run of equal rows keep the first position, list the rest
    rows_o = idx[o]
    run_start = np.flatnonzero(np.append(True, ~dup))
    run_id = np.cumsum(np.append(True, ~dup)) - 1
    first_pos = np.minimum.reduceat(rows_o, run_start)
    return np.sort(rows_o[rows_o != first_pos[run_id]])


def _sort_hashes(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(row order, sort keys) with equal hashes adjacent, through one packed uint64 sort.

    The word holds the hash's high bits above the row id; rows whose high bits tie form
    one run, a superset of every group of equal hashes, which the caller compares exactly.
    """
    n = len(h)
    ibits = max(1, (n - 1).bit_length())
    packed = (h >> np.uint64(ibits)) << np.uint64(ibits)
    packed |= np.arange(n, dtype=np.uint64)
    packed.sort()
    order = (packed & np.uint64((1 << ibits) - 1)).astype(np.int64)
    return order, packed >> np.uint64(ibits)


class IndexOutOfRange(Check):
    """A face refers to a vertex that does not exist.

    Invalid example: face 0 names vertex 3 of a three-vertex mesh::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        faces = [(0, 1, 3)]

    Every index must lie in ``0 .. V-1`` (positions, after a reader has mapped the file's
    labels). All later layers need valid indices, so they are skipped when this fails.

    Source: ADCIRC's ``read14`` (adcirc/adcirc ``src/mesh.F``) maps each element's node
    labels through its label table, ``nm(k,1) = find(node_dict, n1)``, and ``find``
    (``src/hashtable.F``) returns 0 for a label the table does not hold; nothing checks
    it, and ``initializeMesh`` then reads ``X(NM(I,1))`` outside ``1..NP``. SCHISM's
    ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``) counts
    ``nnegb(nmgb(k,iegb))`` with no range check. Neither aborts with a message; both
    address memory outside their node arrays: an error.
    """

    code, name, layer = "S101", "index-out-of-range", Layer.STRUCTURE
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC indexes its node arrays outside 1..NP (read14 maps an unknown node "
                  "label to 0 and does not check)",
        "schism": "SCHISM indexes outside its node tables in aquire_hgrid (nnegb(nmgb(k,ie)))",
    }

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        f = ctx.mesh.faces
        if ctx.index_valid:
            bad = np.zeros(0, np.int64)
        else:
            bad = np.flatnonzero(np.any((f < 0) | (f >= ctx.n_vertices), axis=1))
        worst = f[bad].max(axis=1) if len(bad) else None
        return self.outcome(bad, worst, ctx.n_vertices)

    @classmethod
    def outcome(cls, bad: np.ndarray, worst: np.ndarray | None, n_vertices: int) -> Outcome:
        """The outcome of faces ``bad`` (positions) whose largest index is ``worst``."""
        return cls.count_outcome(FindingSet("face", bad, worst), "faces with an index out of "
                                 f"range 0..{n_vertices - 1}", vertices=n_vertices)


class DegenerateFace(Check):
    """A face repeats a vertex index, e.g. ``(7, 7, 9)``.

    Invalid example: face 1 repeats vertex 0::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        faces = [(0, 1, 2), (0, 0, 2)]

    Such a face is not a triangle; it is counted here, apart from faces whose three
    distinct vertices merely lie on one line (G404).

    Source: a repeated vertex is a zero-area element. SCHISM's ``aquire_hgrid``
    (schism-dev/schism ``src/Hydro/grid_subs.F90``) tests ``area(ie)<=0``, logs
    "AQUIRE_HGRID: negative area at" and aborts ("Negative elem. areas; check
    nonfatal_*"; older versions abort with the first message). ADCIRC's
    ``initializeMesh`` (adcirc/adcirc ``src/mesh.F``) reverses an element's node order
    only when ``AREAS(I) < 0``, so a zero area passes unreported, and it divides by it at
    once (the element radius ``RMAX(I) = 1.5*(LENED1*LENED2*LENED3)/(2*AREAS(I))``); its
    linear basis gradients scale with ``1/area`` (reasoned): ADCIRC computes wrongly, an
    error.
    """

    code, name, layer = "S102", "degenerate-face", Layer.STRUCTURE
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC computes a zero element area and divides by it (initializeMesh reorders "
                  "only negative areas)",
        "schism": "SCHISM aborts in aquire_hgrid: 'negative area at' (area <= 0)",
    }
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        return self.outcome(np.flatnonzero(ctx.repeated_index))

    @classmethod
    def outcome(cls, bad: np.ndarray) -> Outcome:
        """The outcome of faces ``bad`` (positions)."""
        return cls.count_outcome(FindingSet("face", bad), "faces with a repeated vertex index")


class DuplicateFace(Check):
    """Two faces with the same vertex set, whatever their orientation.

    Invalid example: face 1 is face 0 again, its vertices rotated::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        faces = [(0, 1, 2), (1, 2, 0)]

    Each copy after the first is one finding, so duplicating k faces gives k findings (and
    an Euler residual of k, T301).

    Source: SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``)
    builds its element-side-element table ``ic3gb`` and aborts when a neighbour traverses
    the shared side the same way ("Elem i and j have opposite orientation"): a copy in the
    same node order does; a copy in reversed order is clockwise and aborts on its area
    ("negative area at"). Not checked by ADCIRC's reader (``read14``, ``initializeMesh`` in
    adcirc/adcirc ``src/mesh.F``); consequence reasoned: ``initializeMesh`` reverses a
    clockwise copy, and every element loop over ``NE`` assembles both copies, so the
    element's area and mass enter the matrices twice: an error.
    """

    code, name, layer = "S103", "duplicate-face", Layer.STRUCTURE
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC counts the element twice (its area and mass enter the matrices twice)",
        "schism": "SCHISM aborts in aquire_hgrid: 'have opposite orientation' or 'negative area "
                  "at' (the copy shares every side)",
    }
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        f = ctx.faces
        if _derives_edges(ctx):  # the fans pass finds the copies on its way
            bad = ctx.duplicate_faces
            if bad is not None:
                return self.outcome(bad)
        if _fast.use_fast(len(f)):
            r = ctx.renumbering
            bad = (_fast.duplicate_faces(f, ctx.n_vertices) if r is None else
                   _fast.duplicate_faces(r.faces, ctx.n_vertices, r.fperm))
            return self.outcome(bad)
        lo = np.minimum(np.minimum(f[:, 0], f[:, 1]), f[:, 2]).astype(np.int64)
        hi = np.maximum(np.maximum(f[:, 0], f[:, 1]), f[:, 2]).astype(np.int64)
        mid = f[:, 0].astype(np.int64) + f[:, 1] + f[:, 2] - lo - hi
        return self.outcome(_duplicate_rows(np.column_stack([lo, mid, hi])))

    @classmethod
    def outcome(cls, bad: np.ndarray) -> Outcome:
        """The outcome of faces ``bad`` (positions of the copies after the first)."""
        return cls.count_outcome(FindingSet("face", bad), "duplicate faces")


def _derives_edges(ctx: MeshContext) -> bool:
    """Whether the run computes the edge table (S104 does, on the compiled path) and the
    fans pass (M202, M204, T302, T303) anyway: only then does S103 take its copies from
    that pass, so a run without them neither pays for it nor reports edge counts."""
    plan = ctx.cached("engine.plan", lambda: None)
    return plan is not None and "S104" in plan[0] and bool(
        plan[0] & {"M202", "M204", "T302", "T303"})


class OrphanVertex(Check):
    """A vertex that no face uses.

    Invalid example: vertex 3 belongs to no face::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (5, 5, 0)]
        faces = [(0, 1, 2)]

    An orphan adds one to ``chi`` (it is a component of the complex), so it is also seen by
    T301 and T304; this check names it.

    Source: SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``)
    writes "Hanging node:" for every node with ``nnegb(ipgb)==0`` and aborts
    ("AQUIRE_HGRID: check fort.11 for hanging nodes"). Not checked by ADCIRC's reader
    (adcirc/adcirc ``src/mesh.F`` ``read14``, ``initializeMesh``, which only counts
    ``NNeigh``, the elements at each node); consequence reasoned: ADCIRC assembles its
    equations element by element, so the node's GWCE row gets no contribution (a zero
    lumped diagonal, an undefined elevation there): an error.
    """

    code, name, layer = "S104", "orphan-vertex", Layer.STRUCTURE
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC gets a node in no element: an empty row in its GWCE matrix",
        "schism": "SCHISM aborts in aquire_hgrid: 'check fort.11 for hanging nodes'",
    }
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        return self.outcome(ctx.orphan_vertices)

    @classmethod
    def outcome(cls, bad: np.ndarray) -> Outcome:
        """The outcome of vertices ``bad`` (positions)."""
        return cls.count_outcome(FindingSet("vertex", bad), "orphan vertices")


class CoincidentVertices(Check):
    """Distinct vertices at identical plan-view (x, y): an unmerged seam.

    Why it matters: an unmerged seam cuts one water body in two along a line where the elements
    share no nodes. Both models build their element neighbours from shared nodes (ADCIRC's neighbour
    tables, adcirc/adcirc ``src/mesh.F``; SCHISM's sides from shared node pairs, ``aquire_hgrid``),
    so no water crosses the seam: it is a wall nobody declared, with a boundary of its own on each
    side (B709 finds its edges undeclared; T302/T303 count a component or a hole too many).

    Invalid example: vertices 1 and 3 stand at the same point (an unmerged seam)::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0), (2, 0, 0), (2, 1, 0)]
        faces = [(0, 1, 2), (3, 4, 5)]

    Each vertex at the same (x, y) as an earlier one is a finding, with the position of
    that earlier vertex as its value. Exact equality, no tolerance: a seam written twice
    from the same source coordinates is caught; near-coincidence is geometry (G4xx). Pairs
    a fort.14 declares coincident by design, the two faces of a vertical element wall
    (IBTYPE 64, front node and IBCONN), are no finding; ``measured.declared_pairs`` counts
    them.

    Source: not checked by either reader: ADCIRC's ``read14``/``initializeMesh``
    (adcirc/adcirc ``src/mesh.F``) compare no coordinates (the only coordinate test warns
    when edges are short for the precision: "IF THE GRID COORDINATES HAVE 32 BITS"),
    SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``) tests
    areas, orientation and node balls only. Consequence reasoned: two coincident nodes in
    one element are a zero area (S102/G404's error); otherwise both models run the mesh
    with an unmerged seam (two boundaries where one water body was meant): a warning
    under every target rule set.
    """

    code, name, layer = "S105", "coincident-vertices", Layer.STRUCTURE
    requires = ("S106",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        v = ctx.mesh.vertices
        if _fast.use_fast(ctx.n_faces):  # hash and sort without (N, 2) temporaries
            idx = _fast.xy_candidates(v)
            bad = idx[_exact_duplicates(v[idx, :2] + 0.0, np.arange(len(idx)))]
        else:
            bad = _duplicate_rows(np.ascontiguousarray(v[:, :2] + 0.0))  # -0.0 is 0.0
        if len(bad) == 0:
            return self.count_outcome(FindingSet("vertex", bad), "coincident vertices")
        # the earlier vertex each duplicate coincides with
        xy = v[:, :2] + 0.0
        o = np.lexsort((np.arange(len(xy)), xy[:, 1], xy[:, 0]))
        s = xy[o]
        same = np.append(False, np.all(s[1:] == s[:-1], axis=1))
        run_first = o[np.maximum.accumulate(np.where(~same, np.arange(len(o)), 0))]
        first_of = np.empty(len(xy), np.int64)
        first_of[o] = run_first
        from ..boundaries import declared_coincident_pairs

        wall = declared_coincident_pairs(ctx.mesh)
        n_declared = 0
        if len(wall):
            n = max(ctx.n_vertices, 1)
            wk = np.sort(wall, axis=1)
            wkeys = np.unique(wk[:, 0] * n + wk[:, 1])
            pk = np.sort(np.column_stack([bad, first_of[bad]]), axis=1)
            declared = np.isin(pk[:, 0] * n + pk[:, 1], wkeys)
            n_declared = int(declared.sum())
            bad = bad[~declared]
        fs = FindingSet("vertex", bad, ctx.mesh.vertex_label(first_of[bad]))
        if n_declared:
            return self.count_outcome(fs, "coincident vertices", declared_pairs=n_declared)
        return self.count_outcome(fs, "coincident vertices")


class NonFiniteCoordinate(Check):
    """NaN or infinity in any vertex coordinate (x, y or z).

    Invalid example: vertex 2 has no elevation (nodata read as NaN)::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, "nan")]
        faces = [(0, 1, 2)]

    Geometry and filtration need finite coordinates, so they are skipped when this fails.

    Source: both read the node table with Fortran list-directed input, which takes
    "NaN" and "Inf". SCHISM's area test ``area(ie)<=0`` in ``aquire_hgrid``
    (schism-dev/schism ``src/Hydro/grid_subs.F90``) is false for NaN, so it passes; in
    ADCIRC's ``initializeMesh`` (adcirc/adcirc ``src/mesh.F``) ``AREAS(I).lt.0d0`` and the
    precision test ``DIF1R.GT.NPREC`` are false for NaN too, so nothing is reported.
    Consequence reasoned from that: both compute with NaN areas, a NaN solution: an
    error.
    """

    code, name, layer = "S106", "non-finite-coordinate", Layer.STRUCTURE
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC computes NaN element areas and a NaN solution",
        "schism": "SCHISM computes NaN areas ('area <= 0' is false for NaN) and a NaN solution",
    }

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        v = ctx.mesh.vertices
        fin = np.isfinite(v)
        if fin.all():  # one flat pass in the usual case; rows only when some value is not
            return self.outcome(np.zeros(0, np.int64))
        return self.outcome(np.flatnonzero(~fin.all(axis=1)))

    @classmethod
    def outcome(cls, bad: np.ndarray) -> Outcome:
        """The outcome of vertices ``bad`` (positions)."""
        return cls.count_outcome(FindingSet("vertex", bad), "vertices with a non-finite "
                                 "coordinate")


CHECKS = [IndexOutOfRange, DegenerateFace, DuplicateFace, OrphanVertex, CoincidentVertices,
          NonFiniteCoordinate]
