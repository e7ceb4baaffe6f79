"""Filtration layer (F5xx): how do sublevel topologies behave, and how much do they depend on
connectivity?

All three checks sample the exact lower-star ECC (``tinvalidate.filtration``) on ``thresholds``
evenly spaced values over the mesh's own elevation range (401, as in the paper), sublevel sets
inclusive (``z <= h``). Their limits are in Euler units, ``max(min_units, per_10k * V /
10,000)``: the paper's valid benchmarks had envelope maxima of 7.20 (Jacksboro stride 2) and
18.32 (topobathy) per 10,000 vertices, while small meshes have small absolute widths whose
per-10k value explodes (topobathy at stride 8: 6 units = 333 per 10k), hence the floor.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from .. import filtration as fl
from .. import units
from ..context import MeshContext
from .base import CannotRun, Check, CheckParams, FindingSet, Layer, Outcome, SkipCheck

# S105: with coincident vertices "other triangulations of the same points" is ill-defined
# (a triangulation of the points has one vertex per place; the points ensemble refuses it).
_REQ = ("S101", "S102", "S106", "S105")
Ensemble = Literal["auto", "raster", "points"]


def _h(z: float | None) -> str:
    """A threshold elevation as messages write it (to a millimetre)."""
    return "n/a" if z is None else units.elevation(z)


def _limit(min_units: float, per_10k: float, n_vertices: int) -> float:
    return max(float(min_units), float(per_10k) * n_vertices / 1e4)


def _grid(ctx: MeshContext, n: int) -> np.ndarray:
    if ctx.n_faces == 0:
        raise SkipCheck("the mesh has no faces")
    return ctx.cached(f"filtration.thresholds.{n}", lambda: fl.threshold_grid(ctx, n))


def _alternatives(ctx: MeshContext, mode: Ensemble, n: int, max_points: int) -> tuple[
        dict[str, np.ndarray], str, str, dict[str, str]]:
    """ECCs of the alternative triangulations (not the mesh itself): (curves, kind, note,
    refused alternatives with their reasons)."""

    def compute() -> tuple[dict[str, np.ndarray], str, str, dict[str, str]]:
        th = _grid(ctx, n)
        src = fl.raster_source(ctx.mesh) if mode in ("auto", "raster") else None
        if src is not None:
            z, x, y, stride, rule = src
            env = fl.grid_ensemble(z, x, y, stride, th)
            return (env.members, "raster", f"the four diagonal rules on the source raster "
                    f"(stride {stride}; the mesh was built with rule {rule!r})", {})
        if mode == "raster":
            raise SkipCheck("ensemble: raster asked for, but the mesh carries no source "
                            "raster (a grid TIN built from sample:, .npz, .asc)")
        if ctx.n_vertices > max_points:
            raise CannotRun(f"points ensemble not built for {ctx.n_vertices:,} vertices "
                            f"(max_points_vertices={max_points:,})")
        from .. import alternatives as alt
        from .._memory import heap_free
        from .geometry import setup

        need, avail = alt.memory_needed(ctx.n_vertices), alt.memory_available()
        if avail is not None:  # the ensemble runs here: what this process freed counts too
            held = heap_free()
            if need > avail + held:
                raise CannotRun(
                    f"points ensemble for {ctx.n_vertices:,} vertices needs about "
                    f"{need / 2**30:.1f} GiB, {(avail + held) / 2**30:.1f} GiB available "
                    f"({held / 2**30:.1f} GiB of it freed inside this process)")
        try:
            ens = alt.point_alternatives(ctx, setup(ctx).system,
                                         measure=lambda c: fl.ecc(c, th))
        except alt.NoPlanViewError as exc:
            raise CannotRun(f"points ensemble: {exc}") from None
        refused = {a.name: a.refused or "" for a in ens.refused}
        if not ens.members:
            raise CannotRun("points ensemble: every alternative refused: " + "; ".join(
                f"{k} ({v})" for k, v in refused.items()))
        return ({a.name: a.value for a in ens.members}, "points", ens.note(),
                refused)

    return ctx.cached(f"filtration.alternatives.{mode}.{n}", compute)


def _curves(ctx: MeshContext, n: int) -> fl.Curves:
    return ctx.cached(f"filtration.curves.{n}", lambda: fl.betti_curves(ctx, _grid(ctx, n)))


class _Params(CheckParams):
    thresholds: int = Field(401, ge=2, description="Evenly spaced thresholds over min..max z.")
    ensemble: Ensemble = Field(
        "auto", description="raster: the four diagonal rules on the source raster; points: "
        "triangulations of the mesh's own points with its boundary (constrained Delaunay, "
        "Lawson-flipped mesh, adaptive diagonals); auto: raster when the mesh has "
        "one, else points.")
    max_points_vertices: int = Field(
        100_000_000, ge=0, description="Skip the points ensemble above this size (it is "
        "also skipped when its memory estimate exceeds the memory available).")


class EccEnvelope(Check["EccEnvelope.Params"]):
    """The ECC envelope width ``U(h) = max_r chi_r - min_r chi_r`` across plausible
    triangulations of the mesh's vertices is larger than ``max(min_units, per_10k * V /
    10,000)``.

    Invalid example: the long diagonal 0-2 joins the two low corners; Delaunay picks 1-3 and splits
    them (tightened limits: a 4-vertex mesh stays under the default floor)::

        vertices = [(0, 0, 0), (2, -1, 1), (4, 0, 0), (2, 1, 1)]
        faces = [(0, 1, 2), (0, 2, 3)]
        rules = {"min_units": 0, "per_10k": 0}

    Why it matters: the topology descriptors (ECC, Betti curves, which depressions connect at which
    water level) are only evidence about the terrain where they do not hinge on arbitrary diagonal
    choices; a wide envelope says that a pit, a channel connection or a ridge is an artefact of how
    the points were triangulated, so a hydrological conclusion drawn from it is not supported by the
    data.

    The ensemble is the four diagonal rules of the source raster for a grid TIN, else the
    mesh and the triangulations of its points that have its boundary
    (``tinvalidate.alternatives``): the constrained Delaunay triangulation with the boundary
    edges as segments (Shewchuk's Triangle, no Steiner points), the Lawson-flipped mesh,
    and the constrained Delaunay triangulation with each near-co-circular quad given the
    diagonal of smaller elevation difference (the raster ``adaptive`` rule). An
    alternative whose chi or boundary edges differ from the mesh's is refused and listed in
    ``refused``, never counted; a mesh that covers every longitude (no plan view) or for
    which every alternative is refused skips the check, as does one whose ensemble would
    not fit in the memory available (MemAvailable plus what the run has freed inside its
    own heap; estimate 256 MiB + 640 B per vertex, measured up to 562 at 40M faces).
    Geographic meshes are triangulated in raw
    longitude/latitude from a meridian no face crosses (the geometry layer's plan map). A
    wide envelope means that sublevel topology (and anything derived
    from it) depends on diagonal choices more than the data support. Defaults (25 units, 25
    per 10,000 vertices) pass the paper's valid benchmarks with margin (Jacksboro stride 1:
    21; stride 2: 25 of a limit of 86.9; topobathy: 20 of 27.3). The result's data carries
    the curves: thresholds, the mesh's chi, beta0 and beta1 (beta1 refused when a sublevel
    complex could hold a 2-cycle: an edge on more than two faces or a closed component), and
    the envelope (lower, upper, width, each member's curve).
    """

    code, name, layer = "F501", "ecc-envelope", Layer.FILTRATION
    requires = _REQ

    class Params(_Params):
        min_units: float = Field(25.0, ge=0)
        per_10k: float = Field(25.0, ge=0, description="Allowed width per 10,000 vertices.")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        alts, kind, note, refused = _alternatives(ctx, p.ensemble, p.thresholds,
                                                  p.max_points_vertices)
        cur = _curves(ctx, p.thresholds)
        members = dict(alts) if kind == "raster" else {"mesh": cur.chi, **alts}
        env = fl.Envelope(cur.thresholds, members)
        limit = _limit(p.min_units, p.per_10k, ctx.n_vertices)
        ok = env.max <= limit
        measured: dict[str, Any] = {
            "ensemble": kind, "alternatives": note, "refused": refused,
            "mean_width": round(env.mean, 6),
            "max_width": env.max, "argmax": env.argmax,
            "max_width_per_10k": round(env.max / max(ctx.n_vertices, 1) * 1e4, 6),
            "pairwise_mad": {k: round(v, 6) for k, v in env.pairwise_mad().items()},
            "beta1_refused": cur.beta1_refused}
        msg = (f"envelope width max {env.max} at h = {_h(env.argmax)} "
               f"(mean {units.fixed(env.mean, 2)}, {kind} ensemble)"
               + ("" if ok else f" exceeds the limit {limit:g}"))
        findings = [] if ok else [FindingSet("mesh", np.array([0]), np.array([env.max]),
                                             note=[f"U(h) = {env.max} at h = "
                                                   f"{_h(env.argmax)}"])]
        return Outcome(ok, msg, measured, {"max_width": limit}, findings,
                       data={"curves": cur.as_dict(), "envelope": env.as_dict()})


class EccOutsideEnvelope(Check["EccOutsideEnvelope.Params"]):
    """The mesh's own ECC leaves the envelope of plausible triangulations of its points by
    more than a tolerance (Euler units) at some threshold.

    Invalid example: the diagonal 0-2 joins two low corners across the high ones; every alternative
    splits them (tightened limits, as for F501)::

        vertices = [(0, 0, 0), (2, -1, 1), (4, 0, 0), (2, 1, 1)]
        faces = [(0, 1, 2), (0, 2, 3)]
        rules = {"points_min_units": 0, "points_per_10k": 0}

    Why it matters: connectivity that no standard triangulation of the same points produces (an edge
    bridging two basins across a ridge, a channel cut through a sill) changes what floods at which
    water level, and no manifold or geometry check sees it.

    The envelope is spanned by the alternatives only, not by the mesh itself: connectivity
    that no standard triangulation of the same points produces (bridging edges, fans of
    slivers, a scrambled patch) shows here even when chi and every manifold check pass.
    With a source raster the alternatives are its four diagonal rules; a mesh built by one
    of them lies inside by construction, so the tolerance is tight, ``max(min_units,
    per_10k * V / 10,000)`` with 2 and 2 (a grid whose every diagonal goes against the
    terrain leaves it by 8 on Jacksboro stride 4). Without one they are the points
    ensemble of F501 (same boundary and chi as the mesh): on generic points its Delaunay
    members nearly coincide, so a legitimate triangulation that resolves
    near-co-circular quads differently (any jittered grid TIN) leaves that thin envelope
    by as much as the paper's inter-rule spread (12-21 units measured on jittered
    Jacksboro grids with the main, checkerboard or adaptive rule),
    hence ``max(points_min_units, points_per_10k * V / 10,000)`` with 25 and 25; the real
    ADCIRC meshes of the test suite leave it by at most 1. Finding: the mesh, with the
    worst threshold.
    """

    code, name, layer = "F502", "ecc-outside-envelope", Layer.FILTRATION
    requires = _REQ

    class Params(_Params):
        min_units: float = Field(2.0, ge=0, description="Raster ensemble: floor (units).")
        per_10k: float = Field(2.0, ge=0, description="Raster ensemble: per 10,000 vertices.")
        points_min_units: float = Field(25.0, ge=0, description="Points ensemble: floor.")
        points_per_10k: float = Field(25.0, ge=0,
                                      description="Points ensemble: per 10,000 vertices.")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        alts, kind, note, refused = _alternatives(ctx, p.ensemble, p.thresholds,
                                                  p.max_points_vertices)
        cur = _curves(ctx, p.thresholds)
        env = fl.Envelope(cur.thresholds, dict(alts))
        out = env.outside(cur.chi)
        worst = int(out.max(initial=0))
        at = float(cur.thresholds[int(np.argmax(out))]) if len(out) else None
        limit = (_limit(p.min_units, p.per_10k, ctx.n_vertices) if kind == "raster" else
                 _limit(p.points_min_units, p.points_per_10k, ctx.n_vertices))
        ok = worst <= limit
        n_out = int(np.count_nonzero(out))
        measured = {"ensemble": kind, "alternatives": note, "refused": refused,
                    "max_outside": worst,
                    "argmax": at, "thresholds_outside": n_out,
                    "mean_outside": round(float(out.mean()) if len(out) else 0.0, 6)}
        msg = (f"ECC outside the {kind} envelope by at most {worst} "
               f"({n_out} of {units.count(len(out), 'threshold')} outside)"
               + ("" if ok else f" at h = {_h(at)}, over the limit {limit:g}"))
        findings = [] if ok else [FindingSet("mesh", np.array([0]), np.array([worst]),
                                             note=[f"chi leaves the envelope by {worst} at "
                                                   f"h = {_h(at)}"])]
        return Outcome(ok, msg, measured, {"max_outside": limit}, findings,
                       data={"thresholds": cur.thresholds.tolist(), "chi": cur.chi.tolist(),
                             "lower": env.lower.tolist(), "upper": env.upper.tolist(),
                             "outside": out.tolist()})


class EccReference(Check["EccReference.Params"]):
    """The ECC differs from a reference mesh's (``--reference``) by more than ``max_abs``
    Euler units at some threshold.

    Invalid example: diagonal 1-3 where the accepted mesh has 0-2, which joined the low corners 0
    and 2::

        vertices = [(0, 0, 0), (1, 0, 2), (1, 1, 0), (0, 1, 2)]
        faces = [(0, 1, 3), (1, 2, 3)]
        reference_vertices = [(0, 0, 0), (1, 0, 2), (1, 1, 0), (0, 1, 2)]
        reference_faces = [(0, 1, 2), (0, 2, 3)]

    Why it matters: a regression gate: after a mesh is regenerated or cleaned, any change of its
    sublevel topology against the accepted mesh (a channel closed, a depression opened) is flagged
    before it changes a model's results.

    Both curves are sampled on ``thresholds`` values spanning the union of the two elevation
    ranges; the result reports the maximum and mean absolute difference and where the
    maximum occurs. This is a regression comparison against a known-good mesh, so the
    default tolerates no change (0); set ``max_abs`` to the expected triangulation envelope
    (25 on the paper's Jacksboro stride-2 ensemble) to accept diagonal choices. Skipped
    without a reference.
    """

    code, name, layer = "F503", "ecc-reference", Layer.FILTRATION
    requires = _REQ

    class Params(CheckParams):
        thresholds: int = Field(401, ge=2)
        max_abs: float = Field(0.0, ge=0)

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        ref = ctx.reference
        if ref is None:
            raise SkipCheck("no reference mesh given (--reference)")
        rctx = MeshContext(ref)
        if not rctx.index_valid:
            return Outcome(False, "reference mesh has face indices out of range")
        z = np.concatenate([ctx.mesh.vertices[:, 2], ref.vertices[:, 2]])
        th = fl.threshold_grid(z, p.thresholds)
        a, b = fl.ecc(ctx, th), fl.ecc(rctx, th)
        d = np.abs(a - b)
        worst = int(d.max(initial=0))
        at = float(th[int(np.argmax(d))]) if len(d) else None
        ok = worst <= p.max_abs
        measured = {"max_abs_difference": worst, "argmax": at,
                    "mean_abs_difference": round(float(d.mean()) if len(d) else 0.0, 6),
                    "reference_vertices": ref.n_vertices}
        msg = (f"ECC differs from the reference by at most {worst}"
               + (f" (at h = {_h(at)})" if worst else "") + ("" if ok else
                                                          f", over the limit {p.max_abs:g}"))
        findings = [] if ok else [FindingSet("mesh", np.array([0]), np.array([worst]),
                                             note=[f"|chi - chi_ref| = {worst} at h = "
                                                   f"{_h(at)}"])]
        return Outcome(ok, msg, measured, {"max_abs": p.max_abs}, findings,
                       data={"thresholds": th.tolist(), "chi": a.tolist(),
                             "chi_reference": b.tolist()})


CHECKS = [EccEnvelope, EccOutsideEnvelope, EccReference]
