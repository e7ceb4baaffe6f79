"""Geometry layer (G4xx): are the elements well shaped, and is the plan view an embedding?

All checks share one pass of per-face measures (``geometry.face_geometry``), cached on the
context, in the frame the rule file's ``geometry:`` options choose (coordinates
auto/projected/geographic, frame sphere/per-face/mean-latitude, mode plan/3d).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from .. import units
from ..context import MeshContext
from ..coordinates import Coordinates, coordinates_of
from ..geometry.embedding import (
    EmbeddingCertificate,
    certify_embedding,
    faces_near,
    overlapping_face_pairs,
    reoriented_suspects,
)
from ..geometry.frames import (
    CoordinateSystem,
    Frame,
    corner_plan_coordinates,
    longitude_cut,
    mean_latitude,
)
from ..geometry.measures import FaceGeometry, LocalOrder, sphere_face_geometry
from ..geometry.measures import face_geometry as face_measures
from ..geometry.neighbours import neighbour_area_ratio, twin_chunks
from ..geometry.summary import smallest, summarize, worst_first
from ..topology import cached_twin_pairs
from .base import (
    CannotRun,
    Check,
    CheckParams,
    FindingSet,
    Layer,
    Outcome,
    P,
    Severity,
)

_BASE = ("S101", "S106")
_WORST = 10


@dataclass
class _Setup:
    system: CoordinateSystem
    coords: Coordinates
    frame: Frame
    mode: str

    def measured(self) -> dict:
        return {"coordinates": self.system, "coordinates_source": self.coords.source,
                "coordinates_evidence": self.coords.evidence,
                "frame": self.frame.describe(), "mode": self.mode}


def _options(ctx: MeshContext) -> tuple[str, str]:
    opt = ctx.geometry
    return ("sphere", "plan") if opt is None else (opt.frame, opt.mode)


def setup(ctx: MeshContext) -> _Setup:
    """The resolved coordinate system and frame (cached)."""
    def compute() -> _Setup:
        kind, mode = _options(ctx)
        mesh = ctx.mesh
        coords = coordinates_of(ctx)
        system = coords.system
        lat0 = None
        if system == "geographic" and kind == "mean-latitude":
            lat0 = mean_latitude(mesh.vertices, ctx.face_count > 0)
        return _Setup(system, coords, Frame(system, kind, lat0), mode)  # type: ignore[arg-type]
    return ctx.cached("geometry.setup", compute)


def face_geometry(ctx: MeshContext) -> FaceGeometry:
    """Per-face measures of the mesh, computed once for all G4xx checks."""
    def compute() -> FaceGeometry:
        s = setup(ctx)
        if on_sphere(ctx):
            return sphere_face_geometry(ctx.mesh.vertices, ctx.faces, unit_vectors(ctx))
        r = ctx.renumbering if s.mode == "plan" else None  # the S/M/T layers' local copy
        local = None if r is None else LocalOrder(r.perm, r.faces, r.fperm)
        return face_measures(ctx.mesh.vertices, ctx.faces, s.frame, s.mode,  # type: ignore[arg-type]
                             local=local)
    return ctx.cached("geometry.faces", compute)


def on_sphere(ctx: MeshContext) -> bool:
    """Whether plan-view geometry is measured on the sphere (geographic, frame sphere)."""
    s = setup(ctx)
    return s.system == "geographic" and s.frame.kind == "sphere" and s.mode == "plan"


def unit_vectors(ctx: MeshContext) -> np.ndarray:
    """The vertices as unit vectors (cached), for the sphere."""
    from ..sphere import unit_vectors as uv

    v = ctx.mesh.vertices
    return ctx.cached("geometry.unit_vectors", lambda: uv(v[:, 0], v[:, 1]))


def repeated_index(ctx: MeshContext) -> np.ndarray | None:
    """Faces with a repeated vertex index (S102's), or None when there are none."""
    bad = ctx.repeated_index
    return bad if bad.any() else None


def _twins(ctx: MeshContext):
    """Interior half-edge pairs: the ones M203 already cached on the incidence, else
    computed a chunk at a time (no 15 M-entry arrays kept)."""
    inc = ctx.incidence
    cached = cached_twin_pairs(inc)
    if cached is not None:
        return [cached[1:]]
    return twin_chunks(inc.face_count, inc.first, inc.order)


def _worst(ctx: MeshContext, measure: np.ndarray, largest: bool,
           exclude: np.ndarray | None, bound: float | None = None) -> list[dict]:
    """The ``_WORST`` worst faces (ties by position). ``bound`` (the 1st or 99th
    percentile) narrows the search to the faces beyond it when they are few."""
    m = measure
    if exclude is not None:
        m = np.where(exclude, -np.inf if largest else np.inf, measure)
    n = min(_WORST, len(m))
    if n == 0:
        return []
    idx = None
    if bound is not None:
        cand = np.flatnonzero(m >= bound if largest else m <= bound)
        if n <= len(cand) <= 200_000:
            idx = cand
    if idx is None:
        idx = smallest(-m if largest else m, n)
    vals = m[idx]
    idx = idx[np.lexsort((idx, -vals if largest else vals))][:n]
    return worst_entries(ctx, idx, m[idx])


def worst_entries(ctx: MeshContext, idx: np.ndarray, values: np.ndarray) -> list[dict]:
    """The report's ``worst`` list: faces ``idx`` (worst first) with their labels and
    ``values``, non-finite ones left out."""
    labels = ctx.mesh.face_label(idx)
    return [{"face": int(i), "label": lab.item() if hasattr(lab, "item") else lab,
             "value": float(v)} for i, lab, v in zip(idx.tolist(), labels, values, strict=True)
            if np.isfinite(v)]


class _ShapeCheck(Check[P]):
    """Shared run of G401-G403: threshold one per-face measure, report its distribution."""

    layer = Layer.GEOMETRY
    requires = _BASE
    measure: str = ""
    unit: str = ""
    largest_is_worse: bool = False
    hist_range: tuple[float, float] = (0.0, 1.0)
    #: the Params field holding the threshold (its name is the report's threshold key)
    limit_param: str = ""

    def threshold(self, p: P) -> tuple[str, float]:
        return self.limit_param, getattr(p, self.limit_param)

    #: further per-face measures summarised in ``measured`` (their statistics only)
    also: tuple[str, ...] = ()

    def extra_measured(self, also: dict[str, dict]) -> dict:
        return {}

    def run(self, ctx: MeshContext, params: P) -> Outcome:
        g = face_geometry(ctx)
        values = getattr(g, self.measure)
        rep = repeated_index(ctx)
        vals = values if rep is None else values[~rep]
        stats, hist = summarize(vals, hist_range=self.hist_range)
        also = {m: summarize(getattr(g, m) if rep is None else getattr(g, m)[~rep],
                             hist_range=(0.0, 1.0))[0] for m in self.also}
        _, limit = self.threshold(params)
        bad_mask = values > limit if self.largest_is_worse else values < limit
        if rep is not None:
            bad_mask &= ~rep
        bad = worst_first(np.flatnonzero(bad_mask), values, self.largest_is_worse)
        worst = _worst(ctx, values, self.largest_is_worse, rep,
                       stats.get("p99" if self.largest_is_worse else "p1"))
        return self.outcome(params, stats, hist, also, bad, values[bad], worst,
                            None if rep is None else int(rep.sum()), setup(ctx).measured())

    def outcome(self, params: P, stats: dict, hist: dict, also: dict[str, dict],
                bad: np.ndarray, bad_values: np.ndarray, worst: list[dict],
                n_repeated: int | None, frame: dict) -> Outcome:
        """The outcome from the summaries (``summarize``'s statistics and histogram, those
        of the ``also`` measures), the failing faces worst first with their values, the
        ``worst`` list and the number of repeated-index faces left out (None: none)."""
        name, limit = self.threshold(params)
        measured = {**stats, **self.extra_measured(also),
                    "faces_below" if not self.largest_is_worse else "faces_above": len(bad),
                    **frame}
        if n_repeated is not None:
            measured["excluded_repeated_index_faces"] = n_repeated
        data = {"histogram": {**hist, "measure": self.measure, "unit": self.unit},
                "worst": worst}
        word = "above" if self.largest_is_worse else "below"
        extreme = stats.get("max" if self.largest_is_worse else "min")
        angle = self.unit.strip() == "deg"
        ext = "n/a" if extreme is None else units.angle(extreme) if angle else units.ratio(
            extreme)
        lim = units.limit(limit, units.DEG if angle else "")
        msg = (f"{units.count(len(bad), 'face')} {word} {lim} "
               f"({'max' if self.largest_is_worse else 'min'} {ext})" if len(bad) else
               f"{'max' if self.largest_is_worse else 'min'} {self.label} {ext}, "
               f"none {word} {lim}")
        fs = FindingSet("face", bad, bad_values)
        return Outcome(len(bad) == 0, msg, measured, {name: limit}, [fs] if len(bad) else [],
                       data)

    label = ""


class MinAngle(_ShapeCheck["MinAngle.Params"]):
    """Smallest interior angle of each face, in plan view (degrees); faces below
    ``min_deg`` fail.

    Why it matters: small angles make a linear element's stiffness matrix ill-conditioned (Shewchuk
    2002, "What is a good linear finite element?"), and a sliver's short edge is the shortest edge
    at its nodes, which sets their Courant number (R801): one sliver can force a smaller time step
    on the whole run.

    Invalid example: a sliver whose smallest angle is 2.3 degrees::

        vertices = [(0, 0, 0), (10, 0, 0), (5, 0.2, 0)]
        faces = [(0, 1, 2)]

    Slivers pass every topology check (paper, section 4.6); this is the layer that sees
    them. Angles come from ``atan2(4A, b^2 + c^2 - a^2)`` (no arccos, exact at 0 and 180
    degrees) in the frame chosen by the ``geometry:`` options: projected coordinates as
    they are; geographic ones on the sphere (default, ``frame: sphere``: the angle between
    the great circles at each corner, ``atan2(|det[a,b,c]|, u.w - |u|^2 |w|^2 / 4)`` on unit
    vectors, right at the poles), or in a local equirectangular plane per face
    (``frame: per-face``) or at the mean latitude (``frame: mean-latitude``, the paper's
    convention); ``mode: 3d`` measures the 3-D triangles instead (geographic x, y in the
    per-face frame). Faces with a repeated vertex index are left to S102.
    """

    code, name = "G401", "min-angle"
    measure, unit, label, limit_param = "min_angle", " deg", "angle", "min_deg"
    hist_range = (0.0, 60.0)

    class Params(CheckParams):
        min_deg: float = Field(10.0, ge=0, le=60, description="fail below this angle")


class ShapeQuality(_ShapeCheck["ShapeQuality.Params"]):
    """Shape quality ``q = 4*sqrt(3)*A / (a^2 + b^2 + c^2)`` of each face (1 equilateral,
    0 degenerate), plan view; faces below ``q_min`` fail.

    Why it matters: q is small for both failures of G401 and G403 (small angles: ill-conditioned
    equations; angles near 180 degrees: large gradient errors, Shewchuk 2002), in the one number
    mesh generators and their users compare (OceanMesh2D and ADMESH report element quality
    distributions); the short edges of low-q elements also lower the stable time step (R801).

    Invalid example: a sliver with q = 0.046::

        vertices = [(0, 0, 0), (10, 0, 0), (5, 0.2, 0)]
        faces = [(0, 1, 2)]

    This is the paper's Equation (13); other tools call other formulas "q", so the
    radius ratio ``2r/R`` (inscribed over circumscribed radius, the oceanmesh/ADMESH
    quality) is reported beside it in ``measured.radius_ratio`` for comparison with their
    thresholds. Same frame and mode as G401; on the sphere both are those of the chord
    triangle (the flat triangle on the three unit vectors).
    """

    code, name = "G402", "shape-quality"
    measure, unit, label, limit_param = "q", "", "q", "q_min"
    hist_range = (0.0, 1.0)

    class Params(CheckParams):
        q_min: float = Field(0.3, ge=0, le=1, description="fail below this q")

    also = ("radius_ratio",)

    def extra_measured(self, also: dict[str, dict]) -> dict:
        return {"formula": "q = 4*sqrt(3)*A/(a^2+b^2+c^2)",
                "radius_ratio": {"formula": "2r/R", **also["radius_ratio"]}}


class MaxAngle(_ShapeCheck["MaxAngle.Params"]):
    """Largest interior angle of each face, in plan view (degrees); faces above
    ``max_deg`` fail.

    Why it matters: as an angle approaches 180 degrees the error of the linearly interpolated
    gradient inside the element grows without bound (Babuska and Aziz 1976; Shewchuk 2002), and
    gradients are what the shallow-water equations act on: the surface slope that drives the flow,
    the velocity derivatives of the advection and viscous terms.

    Invalid example: a sliver whose largest angle is 175.4 degrees::

        vertices = [(0, 0, 0), (10, 0, 0), (5, 0.2, 0)]
        faces = [(0, 1, 2)]

    A cap (one angle near 180 degrees) can have no small angle worth noticing yet still
    wreck a finite-element solution; SMS guidance keeps angles within 10 to 150 degrees.
    Same frame and mode as G401.
    """

    code, name = "G403", "max-angle"
    measure, unit, label, limit_param = "max_angle", " deg", "angle", "max_deg"
    largest_is_worse = True
    hist_range = (60.0, 180.0)

    class Params(CheckParams):
        max_deg: float = Field(150.0, ge=60, le=180, description="fail above this angle")


class ZeroArea(Check["ZeroArea.Params"]):
    """Faces with zero plan-view area: three distinct vertices on one line.

    Invalid example: three distinct vertices on one line::

        vertices = [(0, 0, 0), (1, 0, 0), (2, 0, 0)]
        faces = [(0, 1, 2)]

    Decided exactly (Shewchuk's orient2d filter, exact rational arithmetic for the
    uncertain few), so a finding means the input coordinates are collinear, not merely
    close. On the sphere: the three unit vectors on one great circle (triple product
    exactly 0), or the three corners exactly on one straight line of the file's lon/lat
    with a spherical smallest angle below 0.01 deg (degenerate in the plane ADCIRC's CPP
    projection computes in; on the sphere a sliver that only reflects how a lon/lat line
    bows against the great circle). Faces that repeat a vertex index are S102's and are
    not counted here. ``min_area`` (square frame units; square metres, spherical area, for
    geographic input) widens the test to faces whose area is at most that.

    Source: SCHISM's ``aquire_hgrid`` (schism-dev/schism ``src/Hydro/grid_subs.F90``)
    tests ``area(ie)<=0``, logs "AQUIRE_HGRID: negative area at" and aborts ("Negative
    elem. areas; check nonfatal_*"). ADCIRC's ``initializeMesh`` (adcirc/adcirc
    ``src/mesh.F``) reverses an element only when ``AREAS(I) < 0``: a zero area passes
    unreported and is divided by at once (``RMAX(I) = 1.5*(LENED1*LENED2*LENED3)/
    (2*AREAS(I))``; its basis gradients scale with ``1/area``, reasoned). ADCIRC computes
    wrongly, SCHISM aborts: an error for both.
    """

    code, name, layer = "G404", "zero-area", Layer.GEOMETRY
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC computes a zero element area and divides by it (initializeMesh reorders "
                  "only negative areas)",
        "schism": "SCHISM aborts in aquire_hgrid: 'negative area at' (area <= 0)",
    }
    requires = _BASE

    class Params(CheckParams):
        min_area: float = Field(0.0, ge=0, description="faces with |area| <= this fail "
                                "(0: exactly collinear only)")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        g = face_geometry(ctx)
        zero = g.orient == 0
        if p.min_area > 0:
            zero |= np.abs(g.area) <= p.min_area
        rep = repeated_index(ctx)
        if rep is not None:
            zero &= ~rep
        bad = np.flatnonzero(zero)
        return self.outcome(bad, np.abs(g.area[bad]), g.exact_evaluations,
                            0 if rep is None else int(rep.sum()), setup(ctx).measured())

    @staticmethod
    def outcome(bad: np.ndarray, area: np.ndarray, exact_evaluations: int,
                repeated: int, frame: dict) -> Outcome:
        """The outcome of faces ``bad`` with plan areas ``area`` (absolute)."""
        fs = FindingSet("face", bad, area)
        return Check.count_outcome(fs, "faces with zero plan-view area",
                                   exact_evaluations=exact_evaluations,
                                   repeated_index_faces=repeated,
                                   **frame)


class InvertedFace(Check["InvertedFace.Params"]):
    """Faces whose plan-view orientation disagrees with the mesh's dominant orientation.

    Invalid example: face 2 runs clockwise among counter-clockwise faces::

        vertices = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0)]
        faces = [(0, 1, 2), (1, 4, 2), (0, 3, 2)]

    SCHISM aborts on clockwise elements (ADCIRC reorders them, see Source); a face dragged
    across its opposite edge (a fold) shows up here even though its connectivity is
    consistent. The dominant
    orientation (the one most faces have; counter-clockwise on a tie) is reported;
    ``expected: counterclockwise`` or ``clockwise`` makes every face of the other
    orientation a finding instead. Orientation is exact. Geographic meshes are oriented on
    the sphere: the sign of the triple product ``det[a, b, c]`` of the corners' unit
    vectors (counter-clockwise seen from outside the globe), exact in rational arithmetic
    when the float filter is unsure, so faces round a pole or across the antimeridian are
    what they are on the globe (in a plane frame, longitudes are unwrapped per face).
    Zero-area faces are G404's.

    Source: SCHISM computes the signed area ``signa`` of each element in ``aquire_hgrid``
    (schism-dev/schism ``src/Hydro/grid_subs.F90``) and aborts on ``area(ie)<=0``
    ("AQUIRE_HGRID: negative area at"): an error under ``--target schism`` and coastal.
    ADCIRC's ``initializeMesh`` (adcirc/adcirc ``src/mesh.F``, the version with IBTYPE 64)
    swaps ``NM(I,2)`` and ``NM(I,3)`` of every element with ``AREAS(I) < 0`` and computes
    again ("reorder and start loop again"), so its later test ("THE NODES AROUND ELEMENT n
    MUST BE SPECIFIED IN COUNTERCLOCKWISE ORDER ... EXECUTION WILL NOW BE TERMINATED")
    never fires: a clockwise mesh runs, a warning under ``--target adcirc``; a clockwise
    element that folds over its neighbours overlaps them after the swap, which is G406's
    error. Older ADCIRC versions (without the swap) stop with that message instead.
    """

    code, name, layer = "G405", "inverted-face", Layer.GEOMETRY
    consequence: ClassVar[dict[str, str]] = {
        "schism": "SCHISM aborts in aquire_hgrid: 'negative area at' (clockwise element)",
    }
    requires = _BASE

    class Params(CheckParams):
        expected: Literal["dominant", "counterclockwise", "clockwise"] = "dominant"

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        g = face_geometry(ctx)
        ccw = int(np.count_nonzero(g.orient > 0))
        cw = int(np.count_nonzero(g.orient < 0))
        dominant, want, wrong = self.wanted(ccw, cw, p.expected)
        bad = np.flatnonzero(g.orient == wrong)
        return self.outcome(bad, g.area[bad], ccw, cw, len(g.orient), dominant, want,
                            g.wrapped_faces, setup(ctx).measured())

    @staticmethod
    def wanted(ccw: int, cw: int, expected: str) -> tuple[str, str, int]:
        """(dominant orientation, the one wanted, the orient sign of a finding)."""
        dominant = "counterclockwise" if ccw >= cw else "clockwise"
        want = dominant if expected == "dominant" else expected
        return dominant, want, -1 if want == "counterclockwise" else 1

    @staticmethod
    def outcome(bad: np.ndarray, area: np.ndarray, ccw: int, cw: int, n_faces: int,
                dominant: str, want: str, wrapped: int, frame: dict) -> Outcome:
        """The outcome of faces ``bad`` (signed plan areas ``area``) not ``want``, of
        ``ccw`` counterclockwise and ``cw`` clockwise faces among ``n_faces``."""
        fs = FindingSet("face", bad, area)
        measured = {"count": len(bad), "counterclockwise": ccw, "clockwise": cw,
                    "zero": int(n_faces - ccw - cw), "dominant": dominant,
                    "expected": want, "antimeridian_unwrapped_faces": wrapped,
                    **frame}
        msg = (f"all {units.count(ccw + cw, 'oriented face')} {want} (dominant: {dominant})"
               if not len(bad) else f"{units.count(len(bad), 'face')} not {want} (dominant: "
               f"{dominant}; {ccw} counterclockwise, {cw} clockwise)")
        return Outcome(len(bad) == 0, msg, measured, {"max_count": 0},
                       [fs] if len(bad) else [])


class PlanViewOverlap(Check["PlanViewOverlap.Params"]):
    """The plan view is an embedding: no two faces overlap when seen from above.

    Invalid example: two triangles over the same ground::

        vertices = [(0, 0, 0), (2, 0, 0), (0, 2, 0), (0.5, 0.5, 0), (2.5, 0.5, 0), (0.5, 2.5, 0)]
        faces = [(0, 1, 2), (3, 4, 5)]

    Certified exactly, not by sampling: on a consistently oriented manifold whose faces
    all have the same nonzero orientation, the number of faces over a plan point equals
    the winding number of the boundary around it, so when the boundary loops are simple,
    disjoint rings (checked with shapely) and the winding just inside each ring is 0 or 1,
    no point is covered twice. When the certificate does not apply (mixed orientation, a
    fold, crossing boundaries, non-manifold input), every pair of faces with intersecting
    bounding boxes (a shapely STRtree) is tested with an exact-zero separating-line test
    and the overlapping faces are reported, each with one face it overlaps. That search is
    skipped, and the check fails uncertified, above ``max_pairwise_faces``. Reversed faces
    (corner order swapped), duplicates and fins break the consistent orientation but need
    not void the argument: on the faces all turned counter-clockwise it proves that every
    overlap lies inside a face on a fin, a duplicated or a folded edge, so the search runs
    over the faces near those (none when faces are only reversed) and finds the same pairs
    as a search over every face (``geometry.embedding.reoriented_suspects``).

    Geographic meshes are tested on the sphere (no plan view is valid round a pole). The
    certificate: with consistently oriented faces of one orientation and simple, pairwise
    disjoint boundary loops, the number of faces over a point plus the number of loops it
    lies beyond is one constant ``c``, and ``4 pi c`` = the faces' solid angles + the areas
    beyond the loops; ``c = 1`` certifies that no point is covered twice (a closed globe:
    solid angles summing to 4 pi). ``c`` is an integer, so rounding its float value is
    exact. The loops and the pairwise search are tested in the six gnomonic charts of a
    cube, where great-circle edges are straight (faces spanning more than 34.9 degrees of
    arc are declined, not guessed).

    Source: not checked by either reader: SCHISM's ``aquire_hgrid`` (schism-dev/schism
    ``src/Hydro/grid_subs.F90``) tests the sign of each element's own area and the
    orientation across shared sides only, ADCIRC's ``initializeMesh`` (adcirc/adcirc
    ``src/mesh.F``) the sign of each area (which it repairs by reordering). Consequence
    reasoned: overlapping counter-clockwise elements are all assembled, so the water over
    the overlap is counted twice in mass and volume: an error for both.
    """

    code, name, layer = "G406", "plan-view-overlap", Layer.GEOMETRY
    consequence: ClassVar[dict[str, str]] = {
        "adcirc": "ADCIRC computes the overlapping water twice (mass and volume)",
        "schism": "SCHISM computes the overlapping water twice (mass and volume)",
    }
    requires = _BASE

    class Params(CheckParams):
        max_pairwise_faces: int = Field(2_000_000, ge=0, description="largest mesh on "
                                        "which the pairwise overlap search runs")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        try:
            import shapely  # noqa: F401
        except ImportError:
            raise CannotRun("shapely is not installed (pip install shapely)"
                            ) from None
        g = face_geometry(ctx)
        s = setup(ctx)
        mesh = ctx.mesh
        measured: dict = {**s.measured()}
        faces = ctx.faces
        rep = repeated_index(ctx)
        if on_sphere(ctx):
            return self._run_sphere(ctx, p, g, measured)
        cut = None
        xy = mesh.vertices[:, :2]
        if s.system == "geographic":
            cut = longitude_cut(mesh.vertices[:, 0], faces, g.wrapped_faces)
            if cut is not None:
                xy = np.column_stack([np.mod(xy[:, 0] - cut, 360.0), xy[:, 1]])
        suspects = None  # faces every overlap lies in (``reoriented_suspects``), if proven
        if rep is not None:
            cert = EmbeddingCertificate(False, "faces with a repeated vertex index")
        elif s.system == "geographic" and cut is None:
            cert = EmbeddingCertificate(False, "the mesh wraps all longitudes")
        else:
            hs, he, interior_ok = self._boundary_half_edges(ctx)
            cert = certify_embedding(xy, g.orient, hs, he, interior_ok)
            if not interior_ok:  # reversed faces, fins, duplicates: turned around
                suspects = self._suspects(ctx, xy, g.orient)
        self._record_certificate(cert, measured)
        if cert.certified:
            return Outcome(True, f"plan view is an embedding: {cert.reason}",
                           {"count": 0, **measured}, {"max_count": 0})
        keep = self._searchable(g, rep)
        if suspects is not None:  # the same pairs as a search over every face (proof there)
            targets = suspects[keep[suspects]]
            near = faces_near(xy, faces, targets)
            candidates = near[keep[near]]
        elif cert.localizable:
            dominant = 1 if np.count_nonzero(g.orient > 0) >= np.count_nonzero(g.orient < 0) \
                else -1
            minority = np.flatnonzero(g.orient == -dominant)
            near = faces_near(xy, faces, minority) if len(minority) else minority
            candidates = near[keep[near]]
            measured["search"] = (f"confined to the {len(candidates)} faces around the "
                                  f"{len(minority)} minority-orientation faces")
        else:
            candidates = np.flatnonzero(keep)
        if len(candidates) > p.max_pairwise_faces:
            measured["pairwise_search"] = "skipped"
            return Outcome(False, f"plan view not certified ({cert.reason}); the pairwise "
                           f"overlap search is skipped above {p.max_pairwise_faces} faces",
                           {"count": None, **measured},
                           {"max_pairwise_faces": p.max_pairwise_faces})
        corners = corner_plan_coordinates(mesh.vertices, faces[candidates], s.system, cut)
        pa, pb = overlapping_face_pairs(
            corners, period=360.0 if s.system == "geographic" and cut is None else None)
        pa, pb = candidates[pa], candidates[pb]
        return self._pairs_outcome(ctx, pa, pb, cert, measured)

    @staticmethod
    def _record_certificate(cert: EmbeddingCertificate, measured: dict) -> None:
        measured.update({"certified": cert.certified, "certificate": cert.reason,
                         "boundary_rings": cert.rings})

    @staticmethod
    def _searchable(g: FaceGeometry, rep: np.ndarray | None) -> np.ndarray:
        """Faces the pairwise search looks at: oriented, without a repeated index."""
        keep = g.orient != 0
        if rep is not None:
            keep &= ~rep
        return keep

    @staticmethod
    def _suspects(ctx: MeshContext, xy: np.ndarray, orient: np.ndarray) -> np.ndarray | None:
        """``reoriented_suspects`` (file face rows, ascending), on the renumbered copy and its
        edge table when the context has one: the same faces (the proof is about faces and
        vertices, not their numbers), without the file-order edge table."""
        r = ctx.renumbering
        if r is None or "incidence" in ctx.__dict__:
            inc = ctx.incidence
            return reoriented_suspects(xy, orient, ctx.faces, inc.face_count, inc.first,
                                       inc.order)
        _, counts, order, first = r.table[:4]
        got = reoriented_suspects(xy, orient[r.fperm], r.faces, counts, first, order,
                                  vertex_of=r.perm)
        return None if got is None else np.sort(r.fperm[got].astype(np.int64))

    @staticmethod
    def _boundary_half_edges(ctx: MeshContext) -> tuple[np.ndarray, np.ndarray, bool]:
        """(start and end vertices of the boundary half-edges, in the order of the file's
        edge ids; whether every interior edge has two faces of opposite direction)."""
        sides = ctx.boundary_sides
        # M201's and M203's answers (on the renumbered path without the file-order table)
        interior_ok = ctx.nonmanifold_edges[2] <= 2 and not len(ctx.inconsistent_edges)
        return sides.start, sides.end, interior_ok

    def _run_sphere(self, ctx: MeshContext, p: Params, g: FaceGeometry,
                    measured: dict) -> Outcome:
        """G406 on the sphere: the covering certificate, else the pairwise search in the
        cube's gnomonic charts (``tinvalidate.sphere``)."""
        from .. import sphere

        pts = unit_vectors(ctx)
        faces = ctx.faces
        rep = repeated_index(ctx)
        if rep is not None:
            cert = EmbeddingCertificate(False, "faces with a repeated vertex index")
        else:
            hs, he, interior_ok = self._boundary_half_edges(ctx)
            cert = sphere.sphere_certificate(pts, g.solid_angle_sum, g.orient, hs, he,
                                             interior_ok)
        self._record_certificate(cert, measured)
        if cert.certified:
            return Outcome(True, f"no two faces overlap: {cert.reason}",
                           {"count": 0, **measured}, {"max_count": 0})
        keep = self._searchable(g, rep)
        candidates = np.flatnonzero(keep)
        minority = None
        if cert.localizable:
            dominant = 1 if np.count_nonzero(g.orient > 0) >= np.count_nonzero(g.orient < 0) \
                else -1
            minority = np.flatnonzero(g.orient == -dominant)
            measured["search"] = (f"confined to the faces around the {len(minority)} "
                                  "minority-orientation faces")
        if len(candidates) > p.max_pairwise_faces and minority is None:
            measured["pairwise_search"] = "skipped"
            return Outcome(False, f"not certified ({cert.reason}); the pairwise overlap "
                           f"search is skipped above {p.max_pairwise_faces} faces",
                           {"count": None, **measured},
                           {"max_pairwise_faces": p.max_pairwise_faces})
        found = sphere.overlapping_face_pairs_sphere(pts, faces, candidates, minority)
        if isinstance(found, str):
            measured["pairwise_search"] = f"not applicable: {found}"
            return Outcome(False, f"not certified ({cert.reason}); the pairwise overlap "
                           f"search does not apply ({found})", {"count": None, **measured},
                           {"max_count": 0})
        return self._pairs_outcome(ctx, *found, cert, measured)

    @staticmethod
    def _pairs_outcome(ctx: MeshContext, pa: np.ndarray, pb: np.ndarray,
                       cert: EmbeddingCertificate, measured: dict) -> Outcome:
        mesh = ctx.mesh
        both = np.concatenate([pa, pb])
        partner = np.concatenate([pb, pa])
        bad, first, n_over = np.unique(both, return_index=True, return_counts=True)
        fs = FindingSet("face", bad, n_over,
                        extra={"overlaps_face": mesh.face_label(partner[first])})
        measured.update({"pairwise_search": "done", "overlapping_pairs": len(pa)})
        n = len(bad)
        msg = (f"{units.count(n, 'face overlaps', 'faces overlap')} another in plan view "
               f"({units.count(len(pa), 'pair')})" if n else
               f"no two faces overlap in plan view (pairwise search; not certified by the "
               f"boundary: {cert.reason})")
        return Outcome(n == 0, msg, {"count": n, **measured}, {"max_count": 0},
                       [fs] if n else [])


class AreaRatio(Check["AreaRatio.Params"]):
    """Neighbouring faces whose areas differ by more than ``max_ratio`` (SMS guidance: 2).

    Why it matters: an abrupt change of element size reflects and scatters waves numerically and
    lowers the local accuracy of the finite-element solution; mesh generators bound the grading for
    this reason (OceanMesh2D's edge-length gradation limit, SMS's guidance of a ratio of 2 between
    neighbours).

    Invalid example: face 1 has 19 times the area of its neighbour::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (10, 10, 0)]
        faces = [(0, 1, 2), (1, 3, 2)]

    For each face, the largest ratio (>= 1) between its plan-view area and that of a face
    across one of its interior edges; abrupt size changes hurt the accuracy of
    finite-element solutions. A warning by default. Zero-area neighbours (G404) give an
    infinite ratio and are counted, not summarised.
    """

    code, name, layer = "G407", "area-ratio", Layer.GEOMETRY
    severity = Severity.WARNING
    requires = _BASE

    class Params(CheckParams):
        max_ratio: float = Field(2.0, ge=1, description="fail above this neighbour ratio")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        g = face_geometry(ctx)
        r = ctx.renumbering
        if r is not None:  # over the Z-order copy's edge table: neighbours in nearby memory
            _, counts, order, first = r.table[:4]
            ratio = np.empty(len(g.area), np.float32)
            ratio[r.fperm] = neighbour_area_ratio(g.area[r.fperm],
                                                  twin_chunks(counts, first, order))
        else:
            ratio = neighbour_area_ratio(g.area, _twins(ctx))
        rep = repeated_index(ctx)
        if rep is not None:
            ratio[rep] = 1.0
        stats, hist = summarize(ratio)
        bad = worst_first(np.flatnonzero(ratio > p.max_ratio), ratio, largest=True)
        return self.outcome(p, stats, hist, bad, ratio[bad],
                            int(np.count_nonzero(np.isinf(ratio))),
                            _worst(ctx, ratio, True, None, stats.get("p99")),
                            setup(ctx).measured())

    @staticmethod
    def outcome(p: Params, stats: dict, hist: dict, bad: np.ndarray, bad_ratio: np.ndarray,
                n_infinite: int, worst: list[dict], frame: dict) -> Outcome:
        """The outcome from the ratios' summary, the faces above ``max_ratio`` worst first
        with their ratios, the count of infinite ratios and the ``worst`` list."""
        measured = {**stats, "faces_above": len(bad), "infinite_ratio_faces": n_infinite,
                    **frame}
        fs = FindingSet("face", bad, bad_ratio)
        top = units.times(stats.get("max", 1.0))
        msg = (f"{units.count(len(bad), 'face differs', 'faces differ')} from a neighbour by "
               f"more than {units.limit(p.max_ratio, '×')} in area (max {top})" if len(bad)
               else f"neighbour area ratio at most {top}")
        return Outcome(len(bad) == 0, msg, measured, {"max_ratio": p.max_ratio},
                       [fs] if len(bad) else [],
                       {"histogram": {**hist, "measure": "neighbour_area_ratio", "unit": ""},
                        "worst": worst})


CHECKS = [MinAngle, ShapeQuality, MaxAngle, ZeroArea, InvertedFace, PlanViewOverlap,
          AreaRatio]
