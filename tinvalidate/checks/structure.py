"""Structure layer (S1xx): is the face array a well-formed triangle list at all?"""

from __future__ import annotations

import numpy as np

from ..context import MeshContext
from .base import Check, CheckParams, FindingSet, Layer, Outcome


def _duplicate_rows(keys: np.ndarray) -> np.ndarray:
    """Positions of rows equal to an earlier row (the first occurrence is not listed)."""
    if len(keys) < 2:
        return np.zeros(0, np.int64)
    order = np.lexsort(keys.T[::-1])
    s = keys[order]
    dup = np.all(s[1:] == s[:-1], axis=1)
    return np.sort(order[1:][dup])


class IndexOutOfRange(Check):
    """A face refers to a vertex that does not exist.

    Every index must lie in ``0 .. V-1`` (positions, after a reader has mapped the file's
    labels). All later layers need valid indices, so they are skipped when this fails.
    """

    code, name, layer = "S101", "index-out-of-range", Layer.STRUCTURE

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        f = ctx.mesh.faces
        bad = np.flatnonzero(np.any((f < 0) | (f >= ctx.n_vertices), axis=1))
        worst = f[bad].max(axis=1) if len(bad) else None
        return self.count_outcome(FindingSet("face", bad, worst), "faces with an index out of "
                                  f"range 0..{ctx.n_vertices - 1}", vertices=ctx.n_vertices)


class DegenerateFace(Check):
    """A face repeats a vertex index, e.g. ``(7, 7, 9)``.

    Such a face is not a triangle; it is counted here, apart from faces whose three
    distinct vertices merely lie on one line (G404).
    """

    code, name, layer = "S102", "degenerate-face", Layer.STRUCTURE
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        f = ctx.faces
        bad = np.flatnonzero((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2]))
        return self.count_outcome(FindingSet("face", bad), "faces with a repeated vertex index")


class DuplicateFace(Check):
    """Two faces with the same vertex set, whatever their orientation.

    Each copy after the first is one finding, so duplicating k faces gives k findings (and
    an Euler residual of k, T301).
    """

    code, name, layer = "S103", "duplicate-face", Layer.STRUCTURE
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        bad = _duplicate_rows(np.sort(ctx.faces, axis=1))
        return self.count_outcome(FindingSet("face", bad), "duplicate faces")


class OrphanVertex(Check):
    """A vertex that no face uses.

    An orphan adds one to ``chi`` (it is a component of the complex), so it is also seen by
    T301 and T304; this check names it.
    """

    code, name, layer = "S104", "orphan-vertex", Layer.STRUCTURE
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        bad = np.flatnonzero(ctx.face_count == 0)
        return self.count_outcome(FindingSet("vertex", bad), "orphan vertices")


class CoincidentVertices(Check):
    """Distinct vertices at identical plan-view (x, y): an unmerged seam.

    Each vertex at the same (x, y) as an earlier one is a finding, with the position of
    that earlier vertex as its value. Exact equality, no tolerance: a seam written twice
    from the same source coordinates is caught; near-coincidence is geometry (G4xx).
    """

    code, name, layer = "S105", "coincident-vertices", Layer.STRUCTURE
    requires = ("S106",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        xy = ctx.mesh.vertices[:, :2]
        if len(xy) < 2:
            return self.count_outcome(FindingSet("vertex", np.zeros(0, np.int64)),
                                      "coincident vertices")
        order = np.lexsort((xy[:, 1], xy[:, 0]))
        s = xy[order]
        same = np.all(s[1:] == s[:-1], axis=1)
        # first vertex of each run of equal (x, y)
        run_start = np.maximum.accumulate(np.where(np.append(True, ~same), np.arange(len(s)),
                                                   0))
        dup_pos = np.flatnonzero(np.append(False, same))
        bad = order[dup_pos]
        first = order[run_start[dup_pos]]
        o = np.argsort(bad)
        fs = FindingSet("vertex", bad[o], ctx.mesh.vertex_label(first[o]))
        return self.count_outcome(fs, "coincident vertices")


class NonFiniteCoordinate(Check):
    """NaN or infinity in any vertex coordinate (x, y or z).

    Geometry and filtration need finite coordinates, so they are skipped when this fails.
    """

    code, name, layer = "S106", "non-finite-coordinate", Layer.STRUCTURE

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        bad = np.flatnonzero(~np.all(np.isfinite(ctx.mesh.vertices), axis=1))
        return self.count_outcome(FindingSet("vertex", bad), "vertices with a non-finite "
                                  "coordinate")


CHECKS = [IndexOutOfRange, DegenerateFace, DuplicateFace, OrphanVertex, CoincidentVertices,
          NonFiniteCoordinate]
