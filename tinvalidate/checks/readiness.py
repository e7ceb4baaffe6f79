"""Model-readiness layer (R8xx): will the mesh run, and run well, in the model it is for?

Time-step stability, depth, bathymetric slope, wave resolution, node valence and coordinate
precision, each against the limit its model or mesh generator documents (cited in each
check). Depth is positive down (``h = -z``; fort.14/gr3 depths are read as ``z = -depth``).
Lengths are metres on ADCIRC's sphere (R = 6378206.4 m) for geographic meshes and the file's
own units for projected ones; the frame follows the rule file's ``geometry.coordinates``
option exactly as the geometry layer does. The rule file's ``readiness:`` block (or
``--dt``/``validate(dt=…)``) gives the time step and gravity.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from .. import readiness as rd
from .. import units
from .._fast import use_fast
from ..context import MeshContext
from ..geometry.summary import summarize, worst_first
from .base import Check, CheckParams, FindingSet, Layer, Outcome, Severity, SkipCheck
from .geometry import setup as geometry_setup

_BASE = ("S101", "S106")
_MAP_BINS = 64


def _options(ctx: MeshContext) -> tuple[float | None, float]:
    """(dt in seconds or None, gravity in m/s^2) from the rule file / command line."""
    opt = ctx.readiness
    return (None, rd.GRAVITY) if opt is None else (opt.dt, opt.gravity)


def _frame(ctx: MeshContext) -> tuple[bool, str, dict]:
    """(geographic?, length unit, measured description) — the geometry layer's decision."""
    s = geometry_setup(ctx)
    geographic = s.system == "geographic"
    unit = "m" if geographic else "file units"
    how = (f"great-circle lengths on a sphere of R = {rd.MODEL_EARTH_RADIUS_M} m (ADCIRC's)"
           if geographic else "projected coordinates as given (lengths in the file's units)")
    return geographic, unit, {"coordinates": s.system, "coordinates_source": s.coords.source,
                              "lengths": how, "length_unit": unit, "depth": "h = -z, positive "
                              "down (fort.14/gr3 depth as written)"}


def _pass(ctx: MeshContext) -> rd.FacePass:
    """The one pass over the faces that R801, R803, R804 and R806 share (cached)."""
    def compute() -> rd.FacePass:
        geographic, _, _ = _frame(ctx)
        r = None if geographic else ctx.renumbering  # the S/M/T layers' local copy
        local = None if r is None else rd.LocalOrder(r.perm, r.faces, r.fperm)
        return rd.face_pass(ctx.mesh.vertices, ctx.faces, ctx.edges if geographic else None,
                            geographic, _map_grid(ctx), local=local)
    return ctx.cached("readiness.pass", compute)


def _node_dx(ctx: MeshContext) -> np.ndarray:
    """Shortest edge at each node (cached; shared by R801)."""
    return _pass(ctx).node_dx


def _depth(ctx: MeshContext) -> np.ndarray:
    """Node depth, positive down (cached; R801 and R802)."""
    return ctx.cached("readiness.depth", lambda: rd.depth_of(ctx.mesh.vertices))


def _map_grid(ctx: MeshContext) -> rd.MapGrid:
    return ctx.cached("readiness.map_grid", lambda: rd.MapGrid.of(ctx.mesh.vertices,
                                                                   _MAP_BINS))


def _faces(ctx: MeshContext) -> rd.FaceField:
    return _pass(ctx).field


def _face_findings(ff: rd.FaceField, bad: np.ndarray, values: np.ndarray, unit: str,
                   key: str, own: np.ndarray) -> FindingSet:
    """R803/R804's per-face findings: the value, its own quantity, the element size (in the
    length unit of the frame) and the mean depth."""
    return FindingSet("face", bad, values[bad],
                      extra={key: own, f"dx_{unit.replace(' ', '_')}": ff.longest[bad],
                             "depth_m": ff.depth[bad]})


def _hist(values: np.ndarray, measure: str, unit: str,
          hist_range: tuple[float, float] | None = None) -> tuple[dict, dict]:
    stats, hist = summarize(values, hist_range=hist_range)
    return stats, {**hist, "measure": measure, "unit": unit}


def _fmt(x: float, fmt: Any = units.ratio) -> str:
    """``x`` as ``fmt`` writes it (a ratio by default); "n/a" for no value."""
    return fmt(x) if np.isfinite(x) else "n/a" if np.isnan(x) else str(x)


def _dt(key: str, v: float) -> str:
    """A dt bound rounded towards its safe side (a largest stable dt is never rounded up)."""
    return units.seconds(v, "down" if key.startswith("largest") else "up")


def _coincide(n: int) -> str:
    return units.count(n, "node coincides", "nodes coincide")


def _turn(n: int) -> str:
    return units.count(n, "face changes orientation", "faces change orientation")


class Courant(Check["Courant.Params"]):
    """Courant number of every node for the time step ``dt``, against the model's limits;
    reports the largest stable dt (what ``--dt`` would pass).

    Invalid example: a 10 m element in 10 m of water run at dt = 1 s has C = 0.99::

        vertices = [(0, 0, -10), (10, 0, -10), (0, 10, -10)]
        faces = [(0, 1, 2)]
        dt = 1.0

    Why it matters: above its stability limit an explicit solver is unstable: the error in
    ADCIRC's explicit (lumped-mass) solution grows from step to step until the run fails, often
    hours into a queued job, and SCHISM below CFL 0.4 diffuses the solution numerically (SCHISM
    manual, grid generation). The largest stable dt, known before the run, bounds the fort.15
    DTDP.

    ``C(v) = dt * (sqrt(g h) + |u_ref| + a sqrt(g / h)) / dx(v)`` with ``dx(v)`` the shortest
    edge at node v (great-circle metres on ADCIRC's sphere for lon/lat, the file's units for
    projected meshes) and ``h = max(depth(v), min_depth_m)``: dry and very shallow nodes are
    clipped to ``min_depth_m`` (1 m, as OceanMesh2D's CalcCFL and edgefx do). ``velocity_m_s``
    is ``|u_ref|``; ``amplitude_m`` adds the orbital velocity of a wave of that amplitude,
    ``a sqrt(g/h)`` (OceanMesh2D's CalcCFL uses a = 1 m). This is OceanMesh2D's
    ``msh.CalcCFL`` (per node, shortest connected bar, haversine lengths) and the formula of
    SCHISM's manual (``CFL = (|u| + sqrt(g h)) dt / dx``, getting-started/grid-generation).

    Limits: ``c_max`` fails nodes above it, for ADCIRC's explicit (lumped-mass) GWCE and
    momentum solvers, whose gravity-wave Courant number must stay below a stability limit.
    ADCIRC's fort.15 documentation gives no number for DTDP; the default 0.5 is the target
    of OceanMesh2D's ``msh.CheckTimestep`` and edgefx CFL limiter (``desCFL = 0.50``,
    "generally less than 0.80 for stable"), while the ADCIRC Surge Guidance System's
    checkAdcircMesh computes its maximum time steps for C = 1. ``c_min`` fails nodes below
    it: SCHISM's semi-implicit Eulerian-Lagrangian scheme wants ``CFL > 0.4`` or its
    numerical diffusion ruins the results (SCHISM manual, grid generation; SELFE/SCHISM wiki
    "Beware of CFL number"); set it in a SCHISM rule file.
    The largest stable dt is the largest float with ``max C <= c_max`` (R801 passes at it
    and fails at the next float), the smallest accurate dt the smallest with
    ``min C >= c_min``. Skipped, with the reason, when no dt is given (``--dt SECONDS`` or
    ``readiness: {dt: …}``); the dt bounds are reported either way in that reason.
    """

    code, name, layer = "R801", "courant", Layer.READINESS
    requires = _BASE

    class Params(CheckParams):
        c_max: float | None = Field(0.5, gt=0, description="fail nodes with C above this "
                                    "(explicit solvers; null: no upper limit)")
        c_min: float | None = Field(None, gt=0, description="fail nodes with C below this "
                                    "(SCHISM: 0.4; null: no lower limit)")
        min_depth_m: float = Field(1.0, gt=0, description="depth floor for the celerity")
        velocity_m_s: float = Field(0.0, ge=0, description="reference flow speed u_ref (m/s) "
                                    "added to sqrt(g h)")
        amplitude_m: float = Field(0.0, ge=0, description="wave amplitude a: adds a*sqrt(g/h)")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        dt, g = _options(ctx)
        _, unit, frame = _frame(ctx)
        used = ctx.face_count > 0
        dx = _node_dx(ctx)
        cel = rd.Celerity(g, p.min_depth_m, p.velocity_m_s, p.amplitude_m)
        grid = _map_grid(ctx)
        cf = rd.courant_field(ctx.mesh.vertices, _depth(ctx), dx, used, cel, dt, grid,
                              use_fast(len(ctx.faces)))
        r_min, r_max = cf.r_min, cf.r_max
        bounds: dict[str, Any] = {}
        if p.c_max is not None:
            bounds["largest_stable_dt_s"] = rd.largest_dt(p.c_max, r_min)
        if p.c_min is not None:
            bounds["smallest_accurate_dt_s"] = rd.smallest_dt(p.c_min, r_max)
        measured = {"gravity_m_s2": g, "formula": "C = dt*(sqrt(g*max(h,min_depth)) + |u_ref|"
                    " + a*sqrt(g/max(h,min_depth)))/dx, dx = shortest edge at the node",
                    **bounds, **frame}
        thresholds = {k: v for k, v in (("c_max", p.c_max), ("c_min", p.c_min)) if v is not None}
        if dt is None:
            hint = ", ".join(f"{k} = {_fmt(v, lambda x, k=k: _dt(k, x))}"
                             for k, v in bounds.items())
            raise SkipCheck("no time step given (--dt SECONDS or readiness: {dt: ...})"
                            + (f"; {hint}" if hint else ""))
        c = cf.c
        too_high = np.flatnonzero(c > p.c_max) if p.c_max is not None else np.zeros(0, int)
        too_low = np.flatnonzero(c < p.c_min) if p.c_min is not None else np.zeros(0, int)
        bad = np.concatenate([worst_first(too_high, c, largest=True),
                              worst_first(too_low, c, largest=False)])
        stats, hist = _hist(c, "courant number", "")
        measured.update({"dt_s": dt, **stats, "nodes_above_c_max": len(too_high),
                         "nodes_below_c_min": len(too_low)})
        data = {"histogram": hist,
                "map": {"measure": "courant number", "unit": "", "of": "nodes (max per cell)",
                        **grid.map_of(cf.cell_max, cf.map_any)}}
        h = np.maximum(-np.asarray(ctx.mesh.vertices[bad, 2], np.float64), p.min_depth_m)
        c_bad, dx_bad = c[bad], dx[bad]
        fs = FindingSet("vertex", bad, c_bad,
                        note=[f"C = {_fmt(ci)} (dt {dt:g} s, dx {_fmt(d, units.length)}, "
                              f"h {_fmt(hh, units.elevation)})" for ci, d, hh in zip(
                                  c_bad[:1000].tolist(), dx_bad[:1000].tolist(),
                                  h[:1000].tolist(), strict=True)],
                        extra={"courant": c_bad, f"dx_{unit.replace(' ', '_')}": dx_bad,
                               "depth_used_m": h})
        parts = []
        if len(too_high):
            parts.append(f"{units.count(len(too_high), 'node')} above C = {p.c_max:g}")
        if len(too_low):
            parts.append(f"{units.count(len(too_low), 'node')} below C = {p.c_min:g}")
        span = (f"C {_fmt(stats.get('min', math.nan))}..{_fmt(stats.get('max', math.nan))} "
                f"at dt = {dt:g} s")
        ranges = "; ".join(f"{k[:-2].replace('_', ' ')} = {_fmt(v, lambda x, k=k: _dt(k, x))}"
                           for k, v in bounds.items())
        msg = (f"{', '.join(parts)} ({span}; {ranges})" if parts else f"{span}; {ranges}")
        return Outcome(not parts, msg, measured, thresholds, [fs] if len(bad) else [], data)


class Depth(Check["Depth.Params"]):
    """Minimum depth and the dry-node fraction against what the run expects.

    Invalid example: node 2 is 2 m above the datum and wetting/drying is off::

        vertices = [(0, 0, -5), (100, 0, -5), (0, 100, 2)]
        faces = [(0, 1, 2)]

    Why it matters: without wetting and drying a node at or above the datum has no water column, and
    the depth-integrated equations divide fluxes by the total depth there; ADCIRC runs with NOLIFA =
    0/1 assume every node stays wet (fort.15 documentation), so the run fails or computes nonsense
    at that node (consequence reasoned). With wetting and drying on, a large dry fraction is mesh
    spent on land that rarely floods.

    Depth is positive down (fort.14 and gr3 store depth below the datum, so a node above
    it has a negative depth); a node is dry when ``depth <= dry_depth_m``. Without wetting
    and drying (``wetting_drying: false``) every node must be wet: in ADCIRC only
    NOLIFA = 2 (fort.15) lets elements wet and dry, so with NOLIFA = 0/1 a node at or above
    the datum has no water column to compute. With
    wetting and drying on, dry (land) nodes are expected and only their fraction is bounded
    by ``max_dry_fraction``. ``min_depth_m`` additionally fails wet nodes shallower than it
    (e.g. ADCIRC's H0 or SCHISM's h0 minimum depth). Findings are the offending nodes with
    their depth in metres.
    """

    code, name, layer = "R802", "depth", Layer.READINESS
    severity = Severity.WARNING
    requires = _BASE

    class Params(CheckParams):
        wetting_drying: bool = Field(False, description="dry nodes allowed")
        dry_depth_m: float = Field(0.0, description="a node is dry at or above this depth")
        max_dry_fraction: float = Field(1.0, ge=0, le=1, description="largest dry-node "
                                        "fraction (wetting/drying on)")
        min_depth_m: float | None = Field(None, description="wet nodes shallower than this "
                                          "fail (null: no minimum)")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        used = ctx.face_count > 0
        h = _depth(ctx)
        dry = used & (h <= p.dry_depth_m)
        n_used = int(used.sum())
        n_dry = int(dry.sum())
        frac = n_dry / n_used if n_used else 0.0
        shallow = np.zeros(len(h), bool)
        if p.min_depth_m is not None:
            shallow = used & ~dry & (h < p.min_depth_m)
        bad_dry = dry if (not p.wetting_drying or frac > p.max_dry_fraction) else np.zeros_like(
            dry)
        bad = np.flatnonzero(bad_dry | shallow)
        bad = bad[np.argsort(h[bad], kind="stable")]
        hu = h[used]
        stats, hist = _hist(hu, "depth (positive down)", "m")
        measured = {**stats, "dry_nodes": n_dry, "dry_fraction": frac,
                    "shallow_wet_nodes": int(shallow.sum()),
                    "wetting_drying": p.wetting_drying,
                    "depth": "h = -z, positive down (fort.14/gr3 depth as written)"}
        problems = []
        if n_dry and not p.wetting_drying:
            problems.append(f"{units.count(n_dry, 'dry node')} (depth <= {p.dry_depth_m:g} m) "
                            "but wetting/drying is off")
        elif frac > p.max_dry_fraction:
            problems.append(f"dry fraction {units.percent(frac)} above "
                            f"{units.percent(p.max_dry_fraction)}")
        if shallow.any():
            problems.append(f"{units.count(int(shallow.sum()), 'wet node')} shallower than "
                            f"{p.min_depth_m:g} m")
        head = (f"min depth {_fmt(stats.get('min', math.nan), units.elevation)}, {n_dry} of "
                f"{units.count(n_used, 'node')} dry ({units.percent(frac)})")
        msg = f"{'; '.join(problems)} ({head})" if problems else head
        fs = FindingSet("vertex", bad, h[bad], extra={"depth_m": h[bad]})
        thresholds = {"dry_depth_m": p.dry_depth_m, "max_dry_fraction": p.max_dry_fraction}
        if p.min_depth_m is not None:
            thresholds["min_depth_m"] = p.min_depth_m
        return Outcome(not problems, msg, measured, thresholds, [fs] if len(bad) else [],
                       {"histogram": hist})


class BathymetricSlope(Check["BathymetricSlope.Params"]):
    """Relative depth change across each element, ``|grad h| dx / h``, above
    ``2 pi / slope_nodes`` (OceanMesh2D's slope criterion).

    Invalid example: one element spans a drop from 60 m to 200 m over 100 m::

        vertices = [(0, 0, -60), (100, 0, -60), (0, 100, -200)]
        faces = [(0, 1, 2)]

    Why it matters: a steep slope crossed by too few elements is an under-resolved depth field: the
    model sees a smoothed or stair-stepped shelf break, its pressure gradients are wrong there, and
    such places are where ADCIRC and SCHISM runs go unstable (the reason OceanMesh2D sizes elements
    by this criterion, Roberts et al. 2019).

    OceanMesh2D's slope edge-length function (``edgefx.slpfx``; Roberts et al. 2019, GMD
    12, 1847) sizes elements as ``dx <= (2 pi / R) h / |grad h|`` so that R elements resolve
    the topographic length scale ``h / |grad h|``; an element breaking it is under-resolved,
    and steep, coarsely resolved slopes are a known source of instability in ADCIRC and
    SCHISM. Here ``grad h`` is the exact gradient of the linear depth over the element (in
    metres per metre: the plan frame is local metres on ADCIRC's sphere for lon/lat, the
    file's units for projected meshes), ``dx`` its longest edge and ``h`` the mean of its
    three depths. As in OceanMesh2D the criterion applies where the water is deeper than
    ``min_depth_m`` (its default depth range is below 50 m). ``slope_nodes`` is
    OceanMesh2D's ``slp`` parameter R. Zero-area elements (no gradient) are G404's.
    """

    code, name, layer = "R803", "bathymetric-slope", Layer.READINESS
    severity = Severity.WARNING
    requires = _BASE

    class Params(CheckParams):
        slope_nodes: float = Field(10.0, gt=0, description="R: elements per topographic "
                                   "length scale; faces fail above 2*pi/R")
        min_depth_m: float = Field(50.0, description="apply to faces deeper than this")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        ff = _faces(ctx)
        grid = _map_grid(ctx)
        _, unit, frame = _frame(ctx)
        limit = 2.0 * math.pi / p.slope_nodes
        ratio, measured_faces = rd.slope_ratio(ff, p.min_depth_m)
        bad = worst_first(np.flatnonzero(ratio > limit), ratio, largest=True)
        stats, hist = _hist(ratio, "|grad h| dx / h", "")
        measured = {**stats, "faces_above": len(bad), "faces_measured": measured_faces,
                    "limit": limit, "formula": "|grad h| * longest edge / mean depth",
                    **frame}
        fs = _face_findings(ff, bad, ratio, unit, "gradient", ff.gradient[bad])
        msg = (f"{units.count(len(bad), 'face')} with |grad h| dx / h above "
               f"2*pi/{p.slope_nodes:g} = {units.ratio(limit)} (max "
               f"{_fmt(stats.get('max', math.nan))}; faces deeper than {p.min_depth_m:g} m)"
               if len(bad) else
               f"max |grad h| dx / h {_fmt(stats.get('max', math.nan))}, none above "
               f"{units.ratio(limit)} ({units.count(measured_faces, 'face')} deeper than "
               f"{p.min_depth_m:g} m)")
        data = {"histogram": hist,
                "map": {"measure": "|grad h| dx / h", "unit": "", "of": "faces (max per cell)",
                        **grid.map_of(*grid.maxima(ff.cell, ratio, use_fast(len(ratio))))}}
        return Outcome(not len(bad), msg, measured, {"max_ratio": limit},
                       [fs] if len(bad) else [], data)


class WaveResolution(Check["WaveResolution.Params"]):
    """Wavelength-to-element-size ratio ``T sqrt(g h) / dx`` below ``min_ratio``.

    Invalid example: 20 km elements in 10 m of water resolve the M2 tide with 15.7 elements
    per wavelength::

        vertices = [(0, 0, -10), (20000, 0, -10), (0, 20000, -10)]
        faces = [(0, 1, 2)]

    Why it matters: a tide or long wave resolved by too few elements per wavelength is numerically
    damped and its phase drifts, so the amplitude and timing at the coast, what tidal models are
    validated on, come out wrong (the reason for OceanMesh2D's wavelength criterion,
    ``edgefx.wlfx``).

    A shallow-water wave of period T (default the M2 tide, 12.42 h) has wavelength
    ``T sqrt(g h)``; OceanMesh2D's wavelength edge-length function (``edgefx.wlfx``) sizes
    elements as ``dx <= T sqrt(g h) / wl``, i.e. ``wl`` elements per wavelength, and
    ``min_ratio`` is that ``wl``. ``dx`` is the element's longest edge (metres on ADCIRC's
    sphere for lon/lat, the file's units for projected meshes) and ``h`` the mean of its
    depths; faces not deeper than ``min_depth_m`` are not measured.
    """

    code, name, layer = "R804", "wave-resolution", Layer.READINESS
    severity = Severity.WARNING
    requires = _BASE

    class Params(CheckParams):
        period_s: float = Field(rd.M2_PERIOD_S, gt=0, description="wave period (M2: "
                                "12.42 h)")
        min_ratio: float = Field(30.0, gt=0, description="elements per wavelength")
        min_depth_m: float = Field(1.0, description="measure faces deeper than this")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        ff = _faces(ctx)
        _, g = _options(ctx)
        _, unit, frame = _frame(ctx)
        ratio, measured_faces = rd.wave_ratio(ff, g, p.period_s, p.min_depth_m)
        bad = worst_first(np.flatnonzero(ratio < p.min_ratio), ratio, largest=False)
        stats, hist = _hist(ratio, "wavelength / dx", "")
        measured = {**stats, "faces_below": len(bad), "faces_measured": measured_faces,
                    "period_s": p.period_s, "gravity_m_s2": g,
                    "formula": "T*sqrt(g*mean depth)/longest edge", **frame}
        fs = _face_findings(ff, bad, ratio, unit, "wavelength_m",
                            ratio[bad] * ff.longest[bad])
        msg = (f"{units.count(len(bad), 'face resolves', 'faces resolve')} the "
               f"{p.period_s:g} s wave with fewer than "
               f"{p.min_ratio:g} elements per wavelength (min "
               f"{_fmt(stats.get('min', math.nan))})" if len(bad) else
               f"min wavelength/dx {_fmt(stats.get('min', math.nan))}, none below "
               f"{p.min_ratio:g}")
        return Outcome(not len(bad), msg, measured, {"min_ratio": p.min_ratio},
                       [fs] if len(bad) else [], {"histogram": hist})


class NodeValence(Check["NodeValence.Params"]):
    """Elements per node outside ``[min_interior_elements, max_elements]``; reports the
    histogram.

    Invalid example: node 3 is interior with only three elements::

        vertices = [(0, 0, -5), (4, 0, -5), (2, 3, -5), (2, 1, -5)]
        faces = [(0, 1, 3), (1, 2, 3), (2, 0, 3)]

    Why it matters: in ADCIRC+SWAN, SWAN stops or corrupts its memory on a node with more than 10
    elements (the ADCIRC Surge Guidance System's checkAdcircMesh, cited below); an interior node
    with three elements has angles near 120 degrees round it and stretched elements beside it, and a
    node with many elements has small angles (G401) and short edges (R801).

    ADCIRC sizes its node-neighbour table (``NeiTab(MNP, MNEI)``, src/mesh.F; MNEI is set
    from the mesh, src/sizes.F) so ADCIRC alone has no fixed bound, but SWAN, which runs on
    the same mesh in ADCIRC+SWAN, does: the ADCIRC Surge Guidance System's
    checkAdcircMesh reports nodes with more than 10 connected elements as an error ("will
    cause SWAN to generate an error message and will also cause internal memory
    corruption") and fewer than 4 as a SWAN error message. OceanMesh2D's mesh cleaning
    bounds the connectivity too (``msh.clean`` option ``con``, default 9, "upper bound on
    connectivity"; ``bound_con_int`` keeps interior nodes between 5 and 7 neighbours). The
    upper bound applies to every node, the lower one to interior nodes (a boundary corner
    legitimately has one element).
    """

    code, name, layer = "R805", "node-valence", Layer.READINESS
    requires = _BASE

    class Params(CheckParams):
        max_elements: int = Field(10, ge=1, description="fail nodes with more elements")
        min_interior_elements: int = Field(4, ge=0, description="fail interior nodes with "
                                           "fewer elements")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        t = ctx.face_count
        used = t > 0
        boundary = ctx.boundary_vertices
        high = np.flatnonzero(t > p.max_elements)
        low = np.flatnonzero(used & ~boundary & (t < p.min_interior_elements))
        bad = np.concatenate([high[np.argsort(-t[high], kind="stable")],
                              low[np.argsort(t[low], kind="stable")]])
        tu = t[used]
        top = int(tu.max()) if len(tu) else 0
        counts = np.bincount(tu, minlength=top + 1)[1:].tolist() if len(tu) else []
        hist = {"counts": counts, "edges": [k + 0.5 for k in range(top + 1)],
                "measure": "elements per node", "unit": ""}
        measured = {"max": top, "min": int(tu.min()) if len(tu) else 0,
                    "mean": float(tu.mean()) if len(tu) else 0.0,
                    "nodes_above": len(high), "interior_nodes_below": len(low),
                    "histogram": {str(k + 1): c for k, c in enumerate(counts) if c}}
        fs = FindingSet("vertex", bad, t[bad],
                        note=["boundary" if b else "interior" for b in boundary[bad][:1000]])
        parts = []
        if len(high):
            parts.append(f"{units.count(len(high), 'node')} with more than "
                         f"{units.count(p.max_elements, 'element')}")
        if len(low):
            parts.append(f"{units.count(len(low), 'interior node')} with fewer than "
                         f"{units.count(p.min_interior_elements, 'element')}")
        msg = ("; ".join(parts) + f" (elements per node {measured['min']}..{top})" if parts
               else f"elements per node {measured['min']}..{top}, within "
               f"{p.min_interior_elements}..{p.max_elements}")
        return Outcome(not parts, msg, measured,
                       {"max_elements": p.max_elements,
                        "min_interior_elements": p.min_interior_elements},
                       [fs] if len(bad) else [], {"histogram": hist})


class CoordinatePrecision(Check["CoordinatePrecision.Params"]):
    """Nodes that become coincident and elements that change orientation when the
    coordinates are rounded to a stored precision.

    Invalid example: at x = 500 km, 1 cm apart, nodes 0 and 1 coincide in float32 (spacing 3.1 cm
    there)::

        vertices = [(500000, 0, -5), (500000.01, 0, -5), (500000, 1, -5)]
        faces = [(0, 1, 2)]

    Why it matters: a mesh that is right in double precision can be wrong once written or stored:
    nodes that merge give zero-length edges and zero-area elements the file never had (S102/G404
    inside the model), and faces that flip are inverted elements (G405: SCHISM aborts on their
    negative area, ADCIRC reorders them and overlaps their neighbours). ADCIRC's ``src/sizes.F``
    warns about this at 7 significant digits (NPREC).

    Two precisions are tried: ``decimals`` places (the precision a writer will use; null:
    the precision the file was written with, inferred as the fewest decimals that reproduce
    every coordinate, so rounding to it changes nothing and only the stored precision
    matters), and with ``float32: true`` IEEE single precision, what a model or format that
    stores coordinates in 32-bit reals keeps. ADCIRC's src/sizes.F warns that a grid built
    at 32-bit precision "should be accurate to about 7 digits. Thus, if the nodal spacing
    requires more than 5 digits of precision, the model results may not be trustworthy"
    (NPREC = 7). A node is reported when it lands on the same x, y as another node it was
    apart from (a zero-length edge or a pinched element for the model), a face when its
    exact plan-view orientation sign changes (it folds or degenerates). Coincident nodes of
    the input itself are S105's. Geographic longitudes are unwrapped per face first.
    """

    code, name, layer = "R806", "coordinate-precision", Layer.READINESS
    severity = Severity.WARNING
    requires = _BASE

    class Params(CheckParams):
        decimals: int | None = Field(None, ge=0, le=15, description="round to this many "
                                     "decimal places (null: as the file was written)")
        float32: bool = Field(True, description="also try single-precision storage")

    def run(self, ctx: MeshContext, p: Params) -> Outcome:
        geographic, _, frame = _frame(ctx)
        xy = ctx.mesh.vertices  # x, y in its first two columns
        written = rd.written_decimals(xy, columns=2)
        trials: list[tuple[str, rd.Rounding]] = []
        if p.decimals is not None:
            trials.append((f"{p.decimals} decimals", rd.Rounding(p.decimals)))
        if p.float32:
            trials.append(("float32", rd.Rounding()))
        measured: dict[str, Any] = {"file_decimals": written, **frame}
        if not trials:
            raise SkipCheck("nothing to try: decimals is null and float32 is false")
        known = _pass(ctx).float32_candidates if ctx.computed("readiness.pass") else None
        changes = rd.orientation_changes(xy, ctx.faces, geographic, [r for _, r in trials],
                                         candidates=[known if r.decimals is None else None
                                                     for _, r in trials])
        vert_bad = np.zeros(len(xy), bool)
        before = np.full(len(ctx.faces), 2, np.int8)
        after = np.full(len(ctx.faces), 2, np.int8)
        per: dict[str, dict] = {}
        for (label, r), (idx, o_before, o_after) in zip(trials, changes, strict=True):
            grp = rd.coincident_groups(xy, r) if r.moves(xy) else None  # else none new
            sel = np.flatnonzero(grp >= 0) if grp is not None else np.zeros(0, np.int64)
            newly = np.zeros(len(xy), bool)
            if len(sel):
                # a rounded position is new when it gathers more than one input position
                # (nodes already at one point in the input are S105's)
                rows = np.unique(np.column_stack([grp[sel].astype(np.float64),
                                                  xy[sel, :2]]), axis=0)
                distinct = np.bincount(rows[:, 0].astype(np.int64),
                                       minlength=int(grp.max()) + 1)
                newly[sel] = distinct[grp[sel]] > 1
            first = after[idx] == 2  # keep the first trial's orientation for each face
            before[idx[first]] = o_before[first]
            after[idx[first]] = o_after[first]
            vert_bad |= newly
            per[label] = {"coincident_nodes": int(newly.sum()), "faces_changed": len(idx)}
        measured["trials"] = per
        vb = np.flatnonzero(vert_bad)
        fb = np.flatnonzero(after != 2)
        findings = []
        if len(vb):
            findings.append(FindingSet("vertex", vb, note=["coincident after rounding"] *
                                       min(len(vb), 1000)))
        if len(fb):
            findings.append(FindingSet("face", fb, after[fb].astype(np.int64),
                                       extra={"orientation_before": before[fb],
                                              "orientation_after": after[fb]}))
        measured.update({"coincident_nodes": len(vb), "faces_changed": len(fb)})
        tried = ", ".join(f"{k}: {_coincide(d['coincident_nodes'])}, "
                          f"{_turn(d['faces_changed'])}" for k, d in per.items())
        wrote = f"file written with {units.count(written, 'decimal')}" if written is not None \
            else "file written at full double precision"
        ok = not len(vb) and not len(fb)
        msg = f"{wrote}; {tried}" if ok else \
            f"{_coincide(len(vb))}, {_turn(len(fb))} when rounded " \
            f"({tried}; {wrote})"
        return Outcome(ok, msg, measured, {"max_count": 0}, findings)


CHECKS = [Courant, Depth, BathymetricSlope, WaveResolution, NodeValence, CoordinatePrecision]
