"""Runs the enabled checks layer by layer and assembles the Report."""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .checks.base import (
    CannotRun,
    Check,
    FindingSet,
    Layer,
    Outcome,
    Severity,
    SkipCheck,
)
from .checks.registry import all_checks
from .context import MeshContext
from .coordinates import coordinates_of
from .expected import ExpectedTopology, ResolvedExpectation
from .mesh import TriMesh
from .report import (
    CheckResult,
    Finding,
    InputInfo,
    LayerResult,
    MeshSummary,
    Report,
    RulesInfo,
    Summary,
    ToolInfo,
)
from .rules import RuleSet, load_rules

ProgressHook = Callable[[str], None]


def file_sha256(path: str | Path | None) -> str | None:
    """SHA-256 of a file read in 1 MiB blocks (None for no path or not a file)."""
    if not path or not Path(path).is_file():
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _py(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    return x


class _FindingBuilder:
    """Turns the first N positions of a FindingSet into labelled, located findings."""

    def __init__(self, ctx: MeshContext):
        self.ctx = ctx
        self.mesh = ctx.mesh

    def _xy(self, vids: np.ndarray) -> list[list[float | None]]:
        v = self.mesh.vertices
        ok = (vids >= 0) & (vids < len(v))
        out: list[list[float | None]] = []
        for i, good in zip(vids.tolist(), ok.tolist(), strict=True):
            out.append([float(v[i, 0]), float(v[i, 1])] if good else [None, None])
        return [[None if (c is not None and not np.isfinite(c)) else c for c in p]
                for p in out]

    def _vlabels(self, vids: np.ndarray) -> list[int | str]:
        n = self.mesh.n_vertices
        return [(_py(self.mesh.vertex_label(np.array([i]))[0]) if 0 <= i < n else int(i))
                for i in vids.tolist()]

    def _centre(self, pts: list[list[float]]) -> list[float]:
        """The mean of a finding's points; on lon/lat across the antimeridian (a spread over
        180 degrees) the mean of the longitudes taken on the far side of it, wrapped back
        to -180..180, so an element across the seam is located at the seam, not half a
        world away."""
        xs = [p[0] for p in pts]
        if max(xs) - min(xs) > 180.0:
            from .coordinates import coordinates_of

            if coordinates_of(self.ctx).system == "geographic":
                x = float(np.mean([v + 360.0 if v < 0 else v for v in xs]))
                return [x - 360.0 if x >= 180.0 else x, float(np.mean([p[1] for p in pts]))]
        return [float(np.mean(xs)), float(np.mean([p[1] for p in pts]))]

    def build(self, fs: FindingSet, n: int) -> list[Finding]:
        out: list[Finding] = []
        for j in range(min(n, len(fs))):
            i = int(fs.index[j])
            label: Any = None
            if fs.kind == "vertex":
                vids = np.array([i])
                label = _py(self.mesh.vertex_label(vids)[0])
            elif fs.kind == "edge":
                vids = self.ctx.edge_vertices(np.array([i]))[0]
            elif fs.kind == "face":
                vids = self.mesh.faces[i]
                label = _py(self.mesh.face_label(np.array([i]))[0])
            elif fs.kind == "loop":  # its edges' ends, without the file-order edge table
                b = self.ctx.boundary_sides
                on = b.loop_of_edge == i
                vids = np.unique(np.concatenate([b.start[on], b.end[on]]))
            else:
                vids = np.zeros(0, np.int64)
            coords = self._xy(np.asarray(vids))
            pts = [p for p in coords if None not in p]
            loc = self._centre(pts) if pts else None
            value = None if fs.value is None else _py(fs.value[j])
            if isinstance(value, float) and not np.isfinite(value):
                value = str(value)
            note = fs.note[j] if fs.note is not None and j < len(fs.note) else None
            extra = {k: _py(v[j]) for k, v in fs.extra.items()}
            out.append(Finding(kind=fs.kind, index=i, label=label,
                               vertices=self._vlabels(np.asarray(vids)) if fs.kind != "vertex"
                               else [], location=loc, coordinates=coords, value=value,
                               note=note, extra=extra))
        return out


class Engine:
    """Runs one RuleSet on one mesh. A check whose prerequisite did not pass is skipped with
    the reason; a check that raises becomes that check's ``error`` and the rest still run.
    Prerequisites that are not selected still run (unreported) as gates."""

    def __init__(self, rules: RuleSet, progress: ProgressHook | None = None):
        self.rules = rules
        self.progress = progress
        self.checks = all_checks()
        self.not_run: set[str] = set()  # codes that raised CannotRun

    def _run_one(self, cls: type[Check], ctx: MeshContext, results: dict[str, CheckResult],
                 timings: dict[str, float], builder: _FindingBuilder) -> CheckResult:
        setting = self.rules.checks[cls.code]
        base = {"code": cls.code, "name": cls.name, "layer": cls.layer.value,
                "severity": setting.severity, "params": setting.params}
        for req in cls.requires:
            if req not in results:
                results[req] = self._run_one(self.checks[req], ctx, results, timings, builder)
            r = results[req]
            if r.status != "pass":
                why = f"prerequisite {req} ({self.checks[req].name}) {r.status}"
                if not self.rules.checks[req].enabled:
                    why += " (run as a gate; not selected)"
                return CheckResult(**base, status="skipped", message=why, reason=why)
        if self.progress:
            self.progress(f"{cls.code} {cls.name}")
        t0 = time.perf_counter()
        try:
            out: Outcome = cls().run(ctx, self.rules.params_for(cls.code))
        except SkipCheck as exc:
            timings[cls.code] = time.perf_counter() - t0
            if isinstance(exc, CannotRun):
                self.not_run.add(cls.code)
            return CheckResult(**base, status="skipped", message=str(exc), reason=str(exc))
        except Exception as exc:
            timings[cls.code] = time.perf_counter() - t0
            msg = f"check raised {type(exc).__name__}: {exc}"
            return CheckResult(**base, status="error", message=msg, reason=msg)
        for part, seconds in out.timings.items():
            timings[f"{cls.code}.{part}"] = seconds
        n_total = sum(len(f) for f in out.findings)
        listed: list[Finding] = []
        budget = self.rules.max_findings
        for fs in out.findings:
            listed.extend(builder.build(fs, budget - len(listed)))
        timings[cls.code] = time.perf_counter() - t0  # the check and the listing of its findings
        message = out.message
        if not out.passed and setting.severity == Severity.ERROR and self.rules.target:
            cons = cls.consequence if out.consequence is None else out.consequence
            said = [cons[t] for t in self.rules.target if t in cons]
            if said:
                message = "; ".join([*said, message])
            else:  # an error under a target rule set is what the target model minds
                base["severity"] = Severity.WARNING
                names = " and ".join(t.upper() for t in self.rules.target)
                verb = "do" if len(self.rules.target) > 1 else "does"
                message += f" ({names} {verb} not abort on this or compute it wrongly: a warning)"
        return CheckResult(**base, status="pass" if out.passed else "fail",
                           message=message, measured=out.measured,
                           thresholds=out.thresholds, finding_count=n_total, findings=listed,
                           findings_truncated=len(listed) < n_total, data=out.data)

    def _start_early(self, waiting: list[type[Check]], ctx: MeshContext,
                     results: dict[str, CheckResult]) -> list[type[Check]]:
        """Give each waiting check's ``start_early(ctx, params)`` hook (a library call started
        in a child process, collected by the check's own run) its turn once every
        prerequisite has passed; the hook returns False to be asked again after the next
        check. A hook that raises is dropped: the check then runs as without it. Returns
        the checks still waiting."""
        left = []
        for cls in waiting:
            if cls.code in results:  # it ran already (its hook's turn never came)
                continue
            if any(r not in results for r in cls.requires):
                left.append(cls)
                continue
            if any(results[r].status != "pass" for r in cls.requires):
                continue
            try:
                if not cls.start_early(ctx, self.rules.params_for(cls.code)):
                    left.append(cls)
            except Exception:
                continue
        return left

    def run(self, ctx: MeshContext, started: float | None = None,
            timings: dict[str, float] | None = None) -> Report:
        """``started`` (a ``time.perf_counter()``) and ``timings`` carry the stages before
        this one (reading, setup), so ``timings["total"]`` is the whole run's wall time."""
        t_start = time.perf_counter() if started is None else started
        results: dict[str, CheckResult] = {}
        reported: dict[str, CheckResult] = {}
        timings = dict(timings or {})
        builder = _FindingBuilder(ctx)
        enabled = set(self.rules.enabled_checks())
        early: list[type[Check]] = []
        if hasattr(ctx, "cached"):  # checks that overlap work with a later one see the plan
            ctx.cached("engine.plan", lambda: (frozenset(enabled), self.rules.params_for))
            early = [c for k, c in self.checks.items() if k in enabled
                     and hasattr(c, "start_early")]
        for code, cls in self.checks.items():
            if early:
                t_early = time.perf_counter()
                early = self._start_early(early, ctx, results)
                timings["early_starts"] = (timings.get("early_starts", 0.0)
                                           + time.perf_counter() - t_early)
            if code not in enabled:
                continue
            if code not in results:
                results[code] = self._run_one(cls, ctx, results, timings, builder)
            reported[code] = results[code]
        t_report = time.perf_counter()
        layers = []
        for layer in Layer:
            cs = [r for r in reported.values() if r.layer == layer.value]
            if not cs:
                continue
            st = ("error" if any(c.status == "error" for c in cs) else
                  "fail" if any(c.status == "fail" for c in cs) else
                  "pass" if any(c.status == "pass" for c in cs) else "skipped")
            layers.append(LayerResult(layer=layer.value, status=st, checks=cs))
        allc = list(reported.values())
        summary = Summary(
            errors=sum(c.status == "fail" and c.severity == Severity.ERROR for c in allc),
            warnings=sum(c.status == "fail" and c.severity == Severity.WARNING for c in allc),
            infos=sum(c.status == "fail" and c.severity == Severity.INFO for c in allc),
            passed=sum(c.status == "pass" for c in allc),
            skipped=sum(c.status == "skipped" for c in allc),
            check_errors=sum(c.status == "error" for c in allc),
            not_run=[c.code for c in allc if c.code in self.not_run])
        ok = summary.errors == 0 and summary.check_errors == 0
        mesh = ctx.mesh
        coords = coordinates_of(ctx)
        info = InputInfo(path=mesh.source, format=mesh.format, sha256=file_sha256(mesh.source),
                         coordinates=coords.system, coordinates_source=coords.source,
                         coordinates_evidence=coords.evidence, crs=coords.crs,
                         z=mesh.elevation, vertices=mesh.n_vertices, faces=mesh.n_faces)
        mesh_summary = ctx.summary() if hasattr(ctx, "summary") else _summary(ctx)
        end = time.perf_counter()
        timings["report"] = end - t_report
        timings["total"] = end - t_start
        return Report(
            tool=ToolInfo(version=__version__), input=info,
            rules=RulesInfo(name=self.rules.name, path=self.rules.path,
                            sha256=self.rules.sha256, select=self.rules.select,
                            ignore=self.rules.ignore),
            expected=ctx.expected, mesh=mesh_summary, ok=ok,
            verdict="PASS" if ok else "FAIL", summary=summary, layers=layers,
            timings={k: round(v, 6) for k, v in timings.items()})


def _summary(ctx: MeshContext) -> MeshSummary:
    """The counts the checks already derived (a geometry-only run derives no edges); the
    others stay None, so writing the report never costs a topology pass."""
    s = MeshSummary(vertices=ctx.n_vertices, faces=ctx.n_faces)
    if not ctx.computed("incidence") or not ctx.index_valid:
        return s
    s.edges, s.chi = ctx.n_edges, ctx.chi
    if ctx.computed("six_k"):
        k = ctx.sum_k
        s.sum_k = str(k.numerator) if k.denominator == 1 else f"{k.numerator}/{k.denominator}"
    if ctx.repeated_index.any():
        return s
    traced = ctx.computed("boundary") or ctx.computed("boundary_summary")
    if traced:
        s.boundary_edges = ctx.boundary_summary.n_edges
        s.boundary_loops = ctx.boundary_summary.n_loops
    if ctx.computed("_components"):
        s.components = ctx.n_components
        if traced:
            s.holes = ctx.n_holes
    return s


def resolve_expectation(rules: RuleSet, mesh: TriMesh,
                        cli: ExpectedTopology | None) -> ResolvedExpectation:
    """Command line beats the rule file's counts beat what the file declares (``from-file``,
    alias ``from-boundaries``: boundary sections, boundary line elements, a raster's nodata
    mask) beats the default disk."""
    if cli is not None and cli != ExpectedTopology():
        return ResolvedExpectation.resolve(cli, "cli")
    if rules.expected in ("from-file", "from-boundaries"):
        from .boundaries import expectation_from_boundaries
        return expectation_from_boundaries(mesh)
    if isinstance(rules.expected, ExpectedTopology):
        return ResolvedExpectation.resolve(rules.expected, "rules")
    return ResolvedExpectation.resolve(None, "default")


def _with_dt(rs: RuleSet, dt: float) -> RuleSet:
    """The rule set with ``readiness.dt = dt``; a time step asks for the Courant check, so
    R801 is switched on unless the selection ignores it."""
    from .errors import InputError
    from .rules import ReadinessOptions

    if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
        raise InputError(f"--dt: the time step must be a positive number of seconds, got {dt}")
    checks = dict(rs.checks)
    r801 = checks.get("R801")
    ignored = any("R801".startswith(s.upper()) or s == "courant" for s in rs.ignore)
    if r801 is not None and not r801.enabled and not ignored:
        checks["R801"] = r801.model_copy(update={"enabled": True})
    readiness = ReadinessOptions(**{**rs.readiness.model_dump(), "dt": dt})
    return rs.model_copy(update={"readiness": readiness, "checks": checks})


def resolved_rules(rules: str | Path | RuleSet | dict | None, select: list[str] | None,
                   ignore: list[str] | None, max_findings: int | None,
                   geometry: dict[str, Any] | None, dt: float | None) -> RuleSet:
    """The rule set with :func:`validate`'s overrides applied (both engines use this)."""
    rs = load_rules(rules, select=select, ignore=ignore)
    if max_findings is not None:
        rs = rs.model_copy(update={"max_findings": max_findings})
    if geometry:
        from .rules import GeometryOptions

        merged_geo = {**rs.geometry.model_dump(), **{k: v for k, v in geometry.items()
                                                     if v is not None}}
        rs = rs.model_copy(update={"geometry": GeometryOptions(**merged_geo)})
    if dt is not None:
        rs = _with_dt(rs, dt)
    return rs


def validate(mesh: TriMesh | str | Path, rules: str | Path | RuleSet | dict | None = "default",
             *, reference: TriMesh | str | Path | None = None,
             expected: ExpectedTopology | dict | None = None, select: list[str] | None = None,
             ignore: list[str] | None = None, max_findings: int | None = None,
             geometry: dict[str, Any] | None = None,
             progress: ProgressHook | None = None,
             read_seconds: float | None = None, dt: float | None = None,
             engine: str = "memory", client: Any = None) -> Report:
    """Validate a mesh (or a path / ``sample:`` name) against a rule set; the same Report
    the CLI writes.

    ``geometry`` overrides the rule file's geometry options (``coordinates``, ``frame``,
    ``mode``, ``crs``), as the command line's ``--coordinates/--frame/--geometry/--crs`` do.
    ``dt`` (seconds, ``--dt``) overrides the rule file's ``readiness.dt`` and turns R801 on
    when the rule set does not select it (unless it is ignored).
    ``read_seconds``: time the caller spent reading ``mesh``, counted in ``timings``.
    ``engine="dask"`` runs the validation on the Dask cluster of ``client`` (a
    ``distributed.Client``; None: a one-worker LocalCluster for this call), a ``.zarr``
    store partition by partition (tinvalidate.dask_engine); the report is the same.
    """
    from .io import read_mesh

    if engine != "memory":
        if engine != "dask":
            from .errors import InputError
            raise InputError(f"engine={engine!r}: use 'memory' or 'dask'")
        from .dask_engine.api import validate_on_dask

        return validate_on_dask(client, mesh, rules, reference=reference, expected=expected,
                                select=select, ignore=ignore, max_findings=max_findings,
                                geometry=geometry, dt=dt)

    t0 = time.perf_counter()
    started = t0 - (read_seconds or 0.0)
    if not isinstance(mesh, TriMesh):
        mesh = read_mesh(str(mesh))
    if reference is not None and not isinstance(reference, TriMesh):
        reference = read_mesh(str(reference))
    t1 = time.perf_counter()
    timings = {"read": (read_seconds or 0.0) + (t1 - t0)}
    rs = resolved_rules(rules, select, ignore, max_findings, geometry, dt)
    if isinstance(expected, dict):
        expected = ExpectedTopology(**expected)
    ctx = MeshContext(mesh, reference, expected=resolve_expectation(rs, mesh, expected),
                      geometry=rs.geometry, readiness=rs.readiness)
    coordinates_of(ctx)  # a bad --crs is an input error before any check runs
    engine = Engine(rs, progress)
    timings["setup"] = time.perf_counter() - t1
    return engine.run(ctx, started, timings)
