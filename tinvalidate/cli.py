"""Command line: ``tinvalidate run | checks | rules | schema`` (exit 0 pass, 1 fail, 2 bad
input or usage)."""

from __future__ import annotations

import inspect
import json
import os
import sys
import time
from importlib import import_module
from pathlib import Path
from typing import Any

import click

from . import __version__
from .errors import InputError
from .io.formats import NAMES as FORMAT_NAMES
from .render import FORMATS

DEFAULT_SAMPLE = "sample:jacksboro"

# Subcommands living in their own modules (tinvalidate/commands/NAME.py, each exposing a
# click command ``command``), imported only when run (they import numpy and more); the
# listing of ``--help`` shows this summary, which a test keeps equal to the command's own.
LAZY_COMMANDS = {
    "ecc": "Elevation-filtration curves of MESH (a mesh file, sample:NAME, .npz, .asc, "
           "GeoTIFF).",
    "fixtures": "CI fixtures: one file per corruption family, with a manifest of expected "
                "results.",
    "reproduce": "Regenerate the paper's experiments into OUTDIR: table1.csv ... table4.csv, "
                 "results.json, Figures 2-8 (PNG and SVG) and report.md (computed beside "
                 "printed values).",
    "convert": "Write MESH to a chunked zarr store OUT.zarr for --engine dask (a fort.14 "
               "streamed chunk by chunk, never whole in memory).",
    "fix": "Repair MESH into a new file -o FIXED and report every change (exit 0 when the "
           "output passes the rules, 1 when it still fails, 2 on bad input).",
}


class LazyGroup(click.Group):
    """A click group whose LAZY_COMMANDS are imported on first use (so ``--help`` and the
    light commands start in tens of milliseconds)."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*self.commands, *LAZY_COMMANDS})

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in self.commands and name in LAZY_COMMANDS:
            mod = import_module(f"tinvalidate.commands.{name}")
            self.add_command(mod.command, name)
        return self.commands.get(name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        names = self.list_commands(ctx)
        if not names:
            return
        limit = formatter.width - 6 - max(len(n) for n in names)
        rows = [(n, self.commands[n].get_short_help_str(limit) if n in self.commands
                 else click.Command(n, help=LAZY_COMMANDS[n]).get_short_help_str(limit))
                for n in names]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


def _split(values: tuple[str, ...]) -> list[str] | None:
    if not values:
        return None
    return [v.strip() for item in values for v in item.split(",") if v.strip()]


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tinvalidate")
def cli() -> None:
    """Topology-aware quality gate for triangulated terrain and bathymetry meshes."""
    from ._memory import keep_freed_memory

    keep_freed_memory()  # this process ends with the run: reuse freed memory (see _memory)


# --- inputs: files, folders, glob patterns -------------------------------------------------
_GLOB_CHARS = set("*?[")


def _folder_suffixes() -> frozenset[str]:
    """Suffixes a folder search picks up: the registry's (:mod:`tinvalidate.io.formats`):
    every mesh format except rasters (a folder's GeoTIFFs are not necessarily meshes: name
    them explicitly) and ``.ele`` (the ``.node`` of the same Triangle pair stands for both)."""
    from .io.formats import folder_suffixes

    return folder_suffixes()


def _is_mesh_file(p: Path, suffixes: frozenset[str]) -> bool:
    from .io.formats import folder_prefixes

    name = p.name.lower()
    return p.is_file() and (p.suffix.lower() in suffixes or name.startswith(folder_prefixes()))


def expand_inputs(specs: tuple[str, ...] | list[str]) -> list[str]:
    """Mesh specs to validate, in order: a folder becomes its mesh files (recursively, by
    suffix or ``fort.14`` name, sorted), a glob pattern its matches; ``sample:`` names and
    plain paths pass through (a missing file is reported when it is read)."""
    import glob

    out: list[str] = []
    suffixes = _folder_suffixes()
    for spec in specs:
        p = Path(spec)
        if spec.startswith("sample:") or p.is_file() or (p.suffix == ".zarr" and p.is_dir()):
            out.append(spec)  # a .zarr folder is one mesh store (--engine dask)
        elif "?" in spec and Path(spec.split("?", 1)[0]).is_file():
            out.append(spec)  # a raster with options: dem.asc?rule=adaptive&stride=2
        elif p.is_dir():
            found = sorted(str(q) for q in p.rglob("*") if _is_mesh_file(q, suffixes))
            if not found:
                raise InputError("no mesh files in this folder", spec)
            out.extend(found)
        elif _GLOB_CHARS & set(spec):
            hits = sorted(glob.glob(spec, recursive=True))
            files = [h for h in hits if Path(h).is_file()]
            files += [str(q) for h in hits if Path(h).is_dir()
                      for q in sorted(Path(h).rglob("*")) if _is_mesh_file(q, suffixes)]
            if not files:
                raise InputError("no file matches this pattern", spec)
            out.extend(files)
        else:
            out.append(spec)
    return list(dict.fromkeys(out))


def report_names(specs: list[str]) -> dict[str, str]:
    """A file-name-safe, unique name per input for ``-o DIR/``: the path relative to the
    inputs' common folder with separators as ``__`` (two ``fort.14`` in different folders
    stay apart); ``sample:`` specs keep their name and options."""
    import re

    files = [s for s in specs if not s.startswith("sample:")]
    base: Path | None = None
    if files:
        base = Path(os.path.commonpath([str(Path(os.path.realpath(f)).parent) for f in files]))
    names: dict[str, str] = {}
    used: set[str] = set()
    for s in specs:
        if s.startswith("sample:") or base is None:
            raw = s
        else:
            raw = str(Path(os.path.realpath(s)).relative_to(base)).replace(os.sep, "__")
        name = re.sub(r"[^A-Za-z0-9._+-]+", "-", raw).strip("-") or "mesh"
        stem, k = name, 2
        while name in used:
            name, k = f"{stem}-{k}", k + 1
        used.add(name)
        names[s] = name
    return names


# --- outputs --------------------------------------------------------------------------------
class Output:
    """One ``-o`` target: a single file for all meshes, or a per-mesh ``{name}`` template
    (``-o DIR/`` is ``DIR/{name}.json``)."""

    def __init__(self, value: str):
        from .render import SUFFIX_FORMAT

        self.value = value
        if value.endswith(("/", os.sep)) or Path(value).is_dir():
            value = str(Path(value) / "{name}.json")
        self.template = "{name}" in value
        self.path = value
        suffix = Path(value).suffix.lower()
        if suffix not in SUFFIX_FORMAT:
            raise InputError(f"-o {self.value}: cannot tell the format from the suffix "
                             f"{suffix or '(none)'!r}; use one of "
                             f"{', '.join(sorted(SUFFIX_FORMAT))}, or a folder ending in /")
        self.fmt = SUFFIX_FORMAT[suffix]

    def target(self, name: str | None = None) -> Path:
        return Path(self.path.replace("{name}", name or "mesh"))


def _input_files(specs: list[str], *extra: str | None) -> list[str]:
    """The files a run reads (a raster's ``?options`` stripped, a Triangle pair's companion
    included), which no output may replace."""
    out: list[str] = []
    for s in [*specs, *(e for e in extra if e)]:
        if s.startswith("sample:"):
            continue
        if "?" in s and not Path(s).exists():
            s = s.split("?", 1)[0]
        out.append(s)
        if Path(s).suffix.lower() in (".node", ".ele"):
            out += [str(Path(s).with_suffix(".node")), str(Path(s).with_suffix(".ele"))]
    return out


# --- progress ---------------------------------------------------------------------------------
class StageProgress:
    """A rich progress bar on stderr for one mesh's stages (reading, each check).

    It appears only once a mesh has taken longer than ``delay`` seconds (so small meshes
    print nothing) and only when enabled (stderr is a terminal and not ``--quiet``); it is
    transient, so the terminal keeps only the summary lines.
    """

    def __init__(self, enabled: bool, delay: float = 1.0, console: Any = None):
        self.enabled = enabled
        self.console = console
        self.delay = delay
        self._progress: Any = None
        self._task: Any = None
        self._timer: Any = None
        self._shown = False

    def start(self, name: str, total: int) -> None:
        if not self.enabled:
            return
        import threading

        import rich.progress as rp
        from rich.console import Console

        self._progress = rp.Progress(
            rp.SpinnerColumn(), rp.TextColumn("[bold]{task.fields[mesh]}"), rp.BarColumn(),
            rp.MofNCompleteColumn(), rp.TextColumn("{task.description}"),
            rp.TimeElapsedColumn(), console=self.console or Console(stderr=True),
            transient=True)
        self._task = self._progress.add_task("starting", total=total, mesh=name)
        self._shown = False
        self._timer = threading.Timer(self.delay, self._show)
        self._timer.daemon = True
        self._timer.start()

    def _show(self) -> None:
        if self._progress is not None and not self._shown:
            self._shown = True
            self._progress.start()

    def __call__(self, stage: str) -> None:
        """The engine's hook: called before each stage with its name."""
        if self._progress is None:
            return
        task = self._progress.tasks[0]
        done = min(task.completed + (1 if task.description != "starting" else 0),
                   task.total or 0)
        self._progress.update(self._task, description=stage, completed=done)

    def stop(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
        if self._progress is not None and self._shown:
            self._progress.stop()
        self._progress = self._timer = None
        self._shown = False


def _timed_render(report: Any, mesh: Any, fmt: str, color: bool = False) -> str:
    """Render one output and add its seconds to ``timings["render"]`` and ``"total"``: each
    document's timings cover the run up to its own rendering (the outputs before it too)."""
    from .render import render

    t0 = time.perf_counter()
    text = render(fmt, report, mesh=mesh, color=color)
    dt = time.perf_counter() - t0
    report.timings["render"] = round(report.timings.get("render", 0.0) + dt, 6)
    report.timings["total"] = round(report.timings["total"] + dt, 6)
    return text


def _use_color(stream: Any) -> bool:
    return stream.isatty() and "NO_COLOR" not in os.environ and \
        os.environ.get("TERM") != "dumb"


def _read(spec: str, format_in: str | None, split_quads: bool) -> Any:
    from .io import read_mesh

    if spec.endswith(".zarr") and Path(spec).is_dir():  # a mesh store, read whole
        from .dask_engine.partitioned import load_trimesh

        return load_trimesh(spec)
    if not split_quads:
        return read_mesh(spec, format_in)
    if "split_quads" not in inspect.signature(read_mesh).parameters:
        raise InputError("--split-quads: the readers of this version cannot split quads")
    return read_mesh(spec, format_in, split_quads=True)


@cli.command()
@click.argument("meshes", nargs=-1)
@click.option("-r", "--rules", default=None,
              help="Built-in rule set name (default, strict, lenient, …) or a YAML path "
                   "[default: default].")
@click.option("--target", type=click.Choice(["adcirc", "schism"]), default=None,
              help="The model the mesh is for: its own rule set (rules/adcirc.yaml, "
                   "rules/schism.yaml: coastal with the severities that model warrants).")
@click.option("-f", "--format", "fmt", type=click.Choice(list(FORMATS)), default=None,
              help="Report format on standard output (default: text, or only the summary "
                   "lines when -o is given).")
@click.option("-o", "--output", "outputs", multiple=True,
              help="Write a report file; repeatable; format from the suffix (.json, .xml = "
                   "JUnit, .geojson, .gpkg, .html, .txt). DIR/ or a path with {name} writes one "
                   "report per mesh (DIR/ = DIR/{name}.json).")
@click.option("--select", multiple=True, help="Codes/prefixes to run (replaces the file's).")
@click.option("--ignore", multiple=True, help="Codes/prefixes to skip (replaces the file's).")
@click.option("--expect-chi", type=int, default=None, help="Expected Euler characteristic.")
@click.option("--expect-components", type=click.IntRange(min=0), default=None,
              help="Expected components.")
@click.option("--expect-holes", type=click.IntRange(min=0), default=None,
              help="Expected holes.")
@click.option("--reference", default=None, help="Reference mesh on the same vertices (T305).")
@click.option("--max-findings", type=click.IntRange(min=0), default=None,
              help="Findings listed per check (all are counted).")
@click.option("--format-in", default=None,
              help=f"Force the input reader ({', '.join(FORMAT_NAMES)}).")
@click.option("--split-quads", is_flag=True,
              help="Split quadrilateral elements into two triangles when reading.")
@click.option("--coordinates", type=click.Choice(["auto", "projected", "geographic"]),
              default=None, help="How to read x, y (overrides the rule file).")
@click.option("--frame", type=click.Choice(["sphere", "per-face", "mean-latitude"]),
              default=None, help="How geographic coordinates are measured: on the sphere "
              "(default) or a local plane frame (overrides the rule file).")
@click.option("--crs", default=None, help="CRS of x, y (EPSG:32633, WKT, PROJ; needs "
              "pyproj): recorded in the report; a geographic CRS means lon/lat.")
@click.option("--geometry", "geometry_mode", type=click.Choice(["plan", "3d"]), default=None,
              help="Measure shapes in plan view or in 3-D (overrides the rule file).")
@click.option("--dt", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Model time step in seconds for the Courant check R801 (turns it on).")
@click.option("-q", "--quiet", is_flag=True,
              help="Text output: print only the summary lines. A machine format (-f json, "
                   "junit, github, geojson, html) is always written in full.")
@click.option("--engine", type=click.Choice(["memory", "dask"]), default="memory",
              help="memory (default): in this process; dask: each mesh a task on a Dask "
                   "cluster (needs tinvalidate[dask]).")
@click.option("--scheduler", default=None,
              help="--engine dask: address of a running Dask scheduler (tcp://host:8786).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="--engine dask: workers of the LocalCluster started for this run [1].")
@click.option("--memory-limit", default=None,
              help="--engine dask: memory limit per LocalCluster worker (4GB, 1.5GiB).")
@click.option("--scratch", type=click.Path(file_okay=False), default=None,
              help="--engine dask: a directory every worker can read and write; a .zarr "
                   "store's faces are shuffled through it instead of the workers' memory.")
def run(meshes: tuple[str, ...], rules: str | None, target: str | None, fmt: str | None,
        outputs: tuple[str, ...],
        select: tuple[str, ...], ignore: tuple[str, ...], expect_chi: int | None,
        expect_components: int | None, expect_holes: int | None, reference: str | None,
        max_findings: int | None, format_in: str | None, split_quads: bool,
        coordinates: str | None, frame: str | None, crs: str | None,
        geometry_mode: str | None, dt: float | None, quiet: bool, engine: str,
        scheduler: str | None, workers: int | None, memory_limit: str | None,
        scratch: str | None) -> None:
    """Validate MESHES — files, folders (searched recursively) or glob patterns; default:
    the built-in Jacksboro sample TIN.

    One summary line per mesh; exit status is the worst over all meshes: 0 pass, 1 fail,
    2 bad input (a file that cannot be read is reported and the others still run).
    """
    from .engine import validate
    from .expected import ExpectedTopology
    from .outputs import check_outputs, remove_stale, write_atomic
    from .render import can_combine, render_many
    from .render.text import summary_line
    from .rules import load_rules

    if target is not None and rules is not None:
        raise InputError(f"--target {target} is the rule set {target!r}: give --target or "
                         f"--rules, not both (a rule file can 'extends: {target}')")
    rules = target or rules or "default"
    if not meshes:
        click.echo(f"no mesh given: validating the built-in sample {DEFAULT_SAMPLE} "
                   "(matplotlib's Jacksboro fault DEM as a grid TIN)", err=True)
        meshes = (DEFAULT_SAMPLE,)
    outs = [Output(v) for v in outputs]
    stdout_fmt = fmt or (None if outs else "text")
    if quiet and stdout_fmt == "text":  # -q quiets the text renderer; a machine format is data
        stdout_fmt = None
    specs = expand_inputs(meshes)
    several = len(specs) > 1
    if several:
        for o in outs:
            if not o.template and not can_combine(o.fmt):
                raise InputError(f"-o {o.value}: a {o.fmt} file holds one report; with "
                                 f"{len(specs)} meshes use -o DIR/ or a path with {{name}}")
        if stdout_fmt == "html":
            raise InputError("--format html: one page per mesh; use -o DIR/ or "
                             "-o 'DIR/{name}.html' for several meshes")
    names = report_names(specs)
    targets = [o.target(names[s]) for o in outs if o.template for s in specs]
    targets += [o.target() for o in outs if not o.template]
    check_outputs(targets, _input_files(specs, reference, rules))
    remove_stale(targets)  # a run that fails leaves no report from an earlier run
    ruleset = load_rules(rules, select=_split(select), ignore=_split(ignore))
    n_stages = len(ruleset.enabled_checks()) + 1 + sum(o.template for o in outs)
    expected = ExpectedTopology(chi=expect_chi, components=expect_components,
                                holes=expect_holes)
    geometry = {"coordinates": coordinates, "frame": frame, "mode": geometry_mode, "crs": crs}
    try:  # seconds before the bar appears (tests set 0)
        delay = float(os.environ.get("TINVALIDATE_PROGRESS_DELAY", "1.0"))
    except ValueError:
        delay = 1.0
    progress = StageProgress(enabled=not quiet and sys.stderr.isatty(), delay=delay)
    combined = [o for o in outs if not o.template]
    # junit, geojson: one document for all meshes; text, json, github stream per mesh
    combined_stdout = stdout_fmt not in (None, "text", "json", "github")
    # (junit: for the file lines of the listed findings)
    keep_mesh = any(o.fmt in ("geojson", "gpkg", "html", "junit") for o in combined) or (
        combined_stdout and stdout_fmt in ("geojson", "gpkg", "html", "junit"))
    items: list[tuple[Any, Any]] = []
    # summary lines share stdout only with text (which ends with its own summary line)
    summary_err = stdout_fmt not in (None, "text")
    color = _use_color(sys.stdout)
    worst = 0
    on_dask = _dask_results(engine, scheduler, workers, memory_limit, scratch, specs,
                            {"format_in": format_in, "split_quads": split_quads},
                            {"rules": rules, "reference": reference, "expected": expected,
                             "select": _split(select), "ignore": _split(ignore),
                             "max_findings": max_findings, "geometry": geometry, "dt": dt},
                            keep_mesh or any(o.fmt in ("geojson", "html") for o in outs)
                            or stdout_fmt in ("geojson", "html"))
    if on_dask is not None:
        progress = StageProgress(enabled=False)
    for spec in specs:
        progress.start(Path(spec).name if not spec.startswith("sample:") else spec, n_stages)
        try:
            if on_dask is not None:  # the tasks run in the order given; results come so
                got = next(on_dask)[1]
                if isinstance(got, InputError):
                    raise got
                report, mesh = got
            else:
                progress(f"reading {spec}")
                t_read = time.perf_counter()
                mesh = _read(spec, format_in, split_quads)
                report = validate(mesh, rules, reference=reference, expected=expected,
                                  select=_split(select), ignore=_split(ignore),
                                  max_findings=max_findings, geometry=geometry,
                                  progress=progress, read_seconds=time.perf_counter() - t_read,
                                  dt=dt)
        except InputError as exc:
            progress.stop()
            click.echo(f"tinvalidate: error: {exc.one_line()}", err=True)
            worst = 2
            continue
        for o in outs:
            if o.template:
                target = o.target(names[spec])
                progress(f"writing {target}")
                write_atomic(target, _timed_render(report, mesh, o.fmt))
        progress.stop()
        items.append((report, mesh if keep_mesh else None))
        if stdout_fmt and not combined_stdout:
            click.echo(_timed_render(report, mesh, stdout_fmt, color), nl=False)
        if stdout_fmt != "text":
            click.echo(summary_line(report), err=summary_err)
        worst = max(worst, 0 if report.ok else 1)
    if items:
        def many(fmt: str) -> str:  # one mesh: its own document, timed in its report
            return (_timed_render(*items[0], fmt) if len(items) == 1
                    else render_many(fmt, items))

        for o in combined:
            write_atomic(o.target(), many(o.fmt))
        if stdout_fmt and combined_stdout:
            click.echo(many(stdout_fmt), nl=False)
        if stdout_fmt == "github" and os.environ.get("GITHUB_STEP_SUMMARY"):
            from .render.github import step_summary

            with open(os.environ["GITHUB_STEP_SUMMARY"], "a", encoding="utf-8") as fh:
                fh.write(step_summary(items))
    sys.exit(worst)


def _dask_results(engine: str, scheduler: str | None, workers: int | None,
                  memory_limit: str | None, scratch: str | None, specs: list[str],
                  read_options: dict[str, Any],
                  validate_kwargs: dict[str, Any], keep_mesh: bool) -> Any:
    """``--engine dask``: every mesh submitted to the cluster (closed when the command ends),
    as an iterator of ``(spec, (report, mesh) or InputError)`` in ``specs`` order; None for
    the in-memory engine (dask options without it are a usage error)."""
    if engine != "dask":
        if scheduler is not None or workers is not None or memory_limit is not None or \
                scratch is not None:
            raise InputError("--scheduler, --workers, --memory-limit and --scratch need "
                             "--engine dask")
        return None
    import contextlib

    from .dask_engine.cluster import client_for
    from .dask_engine.many import validate_specs

    stack = contextlib.ExitStack()
    click.get_current_context().call_on_close(stack.close)
    client = stack.enter_context(client_for(scheduler, workers, memory_limit))
    if scratch is not None and not Path(scratch).is_dir():
        raise InputError(f"{scratch}: --scratch is not a directory")
    return validate_specs(client, specs, read_options, validate_kwargs, keep_mesh, scratch)


@cli.command("checks")
@click.option("--doc", is_flag=True, help="Print each check's full reference text.")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable list.")
@click.option("--markdown", is_flag=True, help="The generated reference (docs/checks.md).")
def checks_cmd(doc: bool, as_json: bool, markdown: bool) -> None:
    """List every check: code, name, layer, default severity, stability, summary."""
    from .checks.registry import all_checks
    from .rules import check_info

    if markdown:
        from .docs import check_reference_markdown

        click.echo(check_reference_markdown(), nl=False)
        return

    infos = [check_info(c) for c in all_checks().values()]
    if as_json:
        click.echo(json.dumps(infos, indent=2))
        return
    for cls, info in zip(all_checks().values(), infos, strict=True):
        click.echo(f"{info['code']}  {info['name']:<28} {info['layer']:<12} "
                   f"{info['severity']:<8} {info['stability']:<10} {info['summary']}")
        if doc:
            click.echo("\n".join("      " + ln for ln in cls.doc().splitlines()) + "\n")


@cli.command("formats")
@click.option("--markdown", is_flag=True, help="The generated table (docs/formats.md).")
def formats_cmd(markdown: bool) -> None:
    """List the input formats: --format-in name, suffixes, what each carries."""
    from .io.formats import FORMATS, formats_markdown

    if markdown:
        click.echo(formats_markdown(), nl=False)
        return
    for f in FORMATS:
        names = [f"{p}*" for p in f.prefixes] + list(f.suffixes)
        click.echo(f"{f.name:<9} {' '.join(names):<34} {f.title}")


@cli.group("rules")
def rules_grp() -> None:
    """Built-in rule files and the rule-file schema."""


@rules_grp.command("list")
def rules_list() -> None:
    """Names of the built-in rule sets."""
    from .rules import builtin_names, load_rules

    for n in builtin_names():
        rs = load_rules(n)
        click.echo(f"{n:<10} {len(rs.enabled_checks()):>3} checks  {rs.description or ''}")


@rules_grp.command("show")
@click.argument("name")
@click.option("--resolved", is_flag=True, help="Show every check's resolved setting.")
def rules_show(name: str, resolved: bool) -> None:
    """Print a rule file (or, with --resolved, what it resolves to)."""
    from .rules import _find_rule_file, load_rules

    if resolved:
        click.echo(load_rules(name).model_dump_json(indent=2))
    else:
        click.echo(_find_rule_file(name).read_text(encoding="utf-8"), nl=False)


@rules_grp.command("schema")
def rules_schema() -> None:
    """JSON Schema of rule files."""
    from .rules import rule_file_schema

    click.echo(json.dumps(rule_file_schema(), indent=2))


@cli.command("schema")
@click.argument("what", type=click.Choice(["report", "rules", "fix"]))
def schema_cmd(what: str) -> None:
    """JSON Schema of the report, of rule files or of the fix report."""
    from .report import report_schema
    from .rules import rule_file_schema

    if what == "fix":
        from .fix_report import fix_schema

        click.echo(json.dumps(fix_schema(), indent=2))
        return
    click.echo(json.dumps(report_schema() if what == "report" else rule_file_schema(),
                          indent=2))


def main(argv: list[str] | None = None) -> int:
    """Entry point: input and usage errors become one line on stderr and exit code 2."""
    try:
        cli.main(args=argv, prog_name="tinvalidate", standalone_mode=False)
    except InputError as exc:
        click.echo(f"tinvalidate: error: {exc.one_line()}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("tinvalidate: aborted", err=True)
        return 2
    except click.ClickException as exc:
        click.echo(f"tinvalidate: error: {exc.format_message()}", err=True)
        return 2
    except SystemExit as exc:
        return int(exc.code or 0) if isinstance(exc.code, int) else 2
    except KeyboardInterrupt:
        return 130
    except MemoryError:
        click.echo("tinvalidate: error: out of memory", err=True)
        return 2
    except Exception as exc:
        if os.environ.get("TINVALIDATE_DEBUG"):
            raise
        from .escape import log_line

        click.echo(f"tinvalidate: internal error: {type(exc).__name__}: "
                   f"{log_line(str(exc))}. This is a bug in tinvalidate, not a problem with "
                   "your input: please report it on the tinvalidate issue tracker with this "
                   "command line and the input file (TINVALIDATE_DEBUG=1 prints the "
                   "traceback).", err=True)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
