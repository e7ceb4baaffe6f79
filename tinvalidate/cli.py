"""Command line: ``tinvalidate run | checks | rules | schema`` (exit 0 pass, 1 fail, 2 bad
input or usage)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import click

from . import __version__
from .errors import InputError
from .expected import ExpectedTopology

DEFAULT_SAMPLE = "sample:jacksboro"


def _split(values: tuple[str, ...]) -> list[str] | None:
    if not values:
        return None
    return [v.strip() for item in values for v in item.split(",") if v.strip()]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tinvalidate")
def cli() -> None:
    """Topology-aware quality gate for triangulated terrain and bathymetry meshes."""


@cli.command()
@click.argument("meshes", nargs=-1)
@click.option("-r", "--rules", default="default", show_default=True,
              help="Built-in rule set name (default, strict, lenient, …) or a YAML path.")
@click.option("-f", "--format", "fmt", default=None,
              help="Output format: text or json (default: from -o suffix, else text).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Write the report to this file instead of standard output.")
@click.option("--select", multiple=True, help="Codes/prefixes to run (replaces the file's).")
@click.option("--ignore", multiple=True, help="Codes/prefixes to skip (replaces the file's).")
@click.option("--expect-chi", type=int, default=None, help="Expected Euler characteristic.")
@click.option("--expect-components", type=int, default=None, help="Expected components.")
@click.option("--expect-holes", type=int, default=None, help="Expected holes.")
@click.option("--reference", default=None, help="Reference mesh on the same vertices (T305).")
@click.option("--max-findings", type=click.IntRange(min=0), default=None,
              help="Findings listed per check (all are counted).")
@click.option("--format-in", default=None, help="Force the input reader (adcirc, meshio).")
@click.option("-q", "--quiet", is_flag=True, help="Print only the summary line.")
def run(meshes: tuple[str, ...], rules: str, fmt: str | None, output: str | None,
        select: tuple[str, ...], ignore: tuple[str, ...], expect_chi: int | None,
        expect_components: int | None, expect_holes: int | None, reference: str | None,
        max_findings: int | None, format_in: str | None, quiet: bool) -> None:
    """Validate MESH (default: the built-in Jacksboro sample TIN)."""
    from .engine import validate
    from .io import read_mesh
    from .render import SUFFIX_FORMAT, renderers
    from .render.text import render as render_text
    from .render.text import summary_line

    if not meshes:
        click.echo(f"no mesh given: validating the built-in sample {DEFAULT_SAMPLE} "
                   "(matplotlib's Jacksboro fault DEM as a grid TIN)", err=True)
        meshes = (DEFAULT_SAMPLE,)
    fmt = fmt or (SUFFIX_FORMAT.get(Path(output).suffix.lower()) if output else None) or "text"
    rmap = renderers()
    if fmt not in rmap:
        raise InputError(f"--format: unknown format {fmt!r}; use one of {', '.join(rmap)}")
    expected = ExpectedTopology(chi=expect_chi, components=expect_components,
                                holes=expect_holes)
    worst = 0
    for spec in meshes:
        mesh = read_mesh(spec, format_in)
        report = validate(mesh, rules, reference=reference, expected=expected,
                          select=_split(select), ignore=_split(ignore),
                          max_findings=max_findings)
        if fmt == "text":
            color = output is None and sys.stdout.isatty() and "NO_COLOR" not in os.environ
            text = render_text(report, color=color)
        else:
            text = rmap[fmt](report)
        if output:
            Path(output).write_text(text, encoding="utf-8")
        if quiet:
            click.echo(summary_line(report))
        elif not output:
            click.echo(text, nl=False)
        else:
            click.echo(summary_line(report))
        worst = max(worst, 0 if report.ok else 1)
    sys.exit(worst)


@cli.command("checks")
@click.option("--doc", is_flag=True, help="Print each check's full reference text.")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable list.")
def checks_cmd(doc: bool, as_json: bool) -> None:
    """List every check: code, name, layer, default severity, summary."""
    from .checks.registry import all_checks
    from .rules import check_info

    infos = [check_info(c) for c in all_checks().values()]
    if as_json:
        click.echo(json.dumps(infos, indent=2))
        return
    for cls, info in zip(all_checks().values(), infos):
        click.echo(f"{info['code']}  {info['name']:<28} {info['layer']:<12} "
                   f"{info['severity']:<8} {info['summary']}")
        if doc:
            click.echo("\n".join("      " + ln for ln in cls.doc().splitlines()) + "\n")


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
@click.argument("what", type=click.Choice(["report", "rules"]))
def schema_cmd(what: str) -> None:
    """JSON Schema of the report or of rule files."""
    from .report import report_schema
    from .rules import rule_file_schema

    click.echo(json.dumps(report_schema() if what == "report" else rule_file_schema(),
                          indent=2))


# Subcommands living in their own modules (tinvalidate/commands/NAME.py, each exposing a
# click command ``command``); a module not there yet is simply not offered.
COMMAND_MODULES = ("ecc", "fixtures", "reproduce")


def _add_plugin_commands() -> None:
    from importlib import import_module

    for name in COMMAND_MODULES:
        try:
            mod = import_module(f"tinvalidate.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name in (f"tinvalidate.commands.{name}", "tinvalidate.commands"):
                continue
            raise
        cli.add_command(mod.command)


_add_plugin_commands()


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
    except Exception as exc:  # noqa: BLE001
        if os.environ.get("TINVALIDATE_DEBUG"):
            raise
        click.echo(f"tinvalidate: internal error: {type(exc).__name__}: {exc} "
                   "(set TINVALIDATE_DEBUG=1 for a traceback)", err=True)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
