"""``tinvalidate fix MESH -o FIXED``: safe, audited repairs into a new file.

The input is read, validated with the rules, repaired (:mod:`tinvalidate.fixer`), and the
result validated with the same rules. If the repairs together make any check worse (a
check that passed fails, or a failing one has more findings) they are tried one at a
time and only those that make nothing worse are kept. The output goes to a new path,
never over the input (same inode, also through a symlink or hard link), written
atomically (a temporary file in the same folder, then ``os.replace``), in the input's
format with its node and element labels (``output_format``: inputs without a writer of
their own go to the meshio format the output's name says; a name claiming another format
is refused); a label map ``FIXED.labels.csv`` is written beside it when labels vanish,
merge or are added. When nothing needs changing and the output is in the input's format,
it is a byte copy of the input (the writers do not reproduce every file's own formatting,
so "changes nothing" means exactly that).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import click

from .. import __version__
from ..engine import file_sha256
from ..errors import InputError
from ..fix_report import FixReport, Repair, Unrepaired, Verdict
from ..fixer import ORDER, FixResult, resolve_codes, run_repairs
from ..mesh import TriMesh
from ..outputs import check_outputs, write_atomic
from ..report import Report, RulesInfo, ToolInfo

#: Why a check that still fails has no repair here (by code, else by layer letter).
NO_REPAIR = {
    "S101": "an index out of range: which node was meant is not in the file",
    "S106": "a non-finite coordinate or elevation: the true value is not in the file",
    "S105": "coincident nodes left apart: declared, different elevations, or a merge that "
            "would not be manifold (see the S105 repair's refused list)",
    "M202": "splitting a pinched node makes a copy at the same place (S105) and may split "
            "the mesh (T302): not applied where that makes a check worse",
    "M203": "a non-orientable component (Moebius-like band): no orientation is consistent",
    "M204": "a pinched boundary node: resolved only by the M202 split",
    "T301": "the Euler residual follows from the defects that remain (holes, pieces, "
            "pinches)",
    "T302": "separate pieces: removed only below --min-piece-faces",
    "T303": "a hole: filling it would invent elements the modeller did not make",
    "T304": "follows from the holes and pieces that remain",
    "T305": "differences from the reference mesh are not repaired",
    "G405": "a fold (consistently connected, clockwise in plan view): untangling it moves "
            "nodes",
    "G406": "overlapping elements: which sheet is meant is not decidable",
    "G": "element shape: improving it moves nodes or changes the triangulation (a "
         "remeshing decision)",
    "B": "the boundary declarations are the modeller's; they are not inferred",
    "F": "follows from the elevations and the mesh: no repair of its own",
    "X": "a cross-check: follows from the mesh",
}
NO_REPAIR_SELECTED = "its repair was not selected (--only)"


def _write_atomic(path: Path, data: bytes, inputs: list[Path]) -> None:
    """Write ``data`` to ``path`` the way every output is written (tinvalidate.outputs:
    refused when it is one of ``inputs`` or cannot be written, then atomically)."""
    check_outputs([path], inputs)
    write_atomic(path, data)


def _verdict(r: Report) -> Verdict:
    return Verdict(verdict=r.verdict, errors=r.summary.errors, warnings=r.summary.warnings,
                   failed={c.code: c.finding_count for c in r.all_checks()
                           if c.status in ("fail", "error")},
                   skipped=[c.code for c in r.all_checks() if c.status == "skipped"])


def _residual(c: Any) -> Fraction | None:
    """A check's measured residual (T301's exact ``R_chi``, written as a fraction)."""
    r = c.measured.get("residual")
    try:
        return Fraction(str(r)) if r is not None else None
    except (ValueError, ZeroDivisionError):
        return None


def worse_checks(before: Report, after: Report) -> list[str]:
    """Checks that passed and now fail, or fail with more findings, or with a larger
    measured residual, than before (a check with no findings, such as T301, can still get
    worse)."""
    prev = {c.code: c for c in before.all_checks()}
    out = []
    for c in after.all_checks():
        b = prev.get(c.code)
        if b is None or c.status not in ("fail", "error"):
            continue
        if b.status == "pass":
            out.append(c.code)
        elif b.status == c.status:
            rb, ra = _residual(b), _residual(c)
            if c.finding_count > b.finding_count or (
                    rb is not None and ra is not None and ra > rb):
                out.append(c.code)
    return out


def _reason(code: str, selected: list[str], min_piece: int) -> str:
    from ..fixer import ALIASES

    rep = ALIASES.get(code, code)
    if rep in ORDER and rep not in selected:
        return NO_REPAIR_SELECTED
    if code == "T302" and min_piece <= 0:
        return "separate pieces: set --min-piece-faces N to remove pieces below N elements"
    return NO_REPAIR.get(code) or NO_REPAIR.get(code[:1], "no repair for this check")


def output_format(fmt: str | None, out: Path) -> str:
    """The format fix writes ``out`` in for an input of format ``fmt``: the input's own where
    tinvalidate has a writer for it (fort.14/.grd and gr3 as fort.14 text, 2dm: only these
    carry the input's labels and boundary sections); from any other input the meshio format
    ``out``'s suffix names (vertices and triangles; PLY by tinvalidate's writer; gmsh .msh
    by tinvalidate's MSH 2.2 writer with the tags and physical groups), or with a
    name of no format the input's own meshio format, else PLY. An ``out`` named for a format
    that is not written (a fort.14 to ``out.ply``) is refused."""
    from ..io.formats import BY_NAME, FORMATS, MESHIO_SUFFIXES, SUFFIX_FORMAT, name_format

    suffix = out.suffix.lower()
    claimed = name_format(out.name.lower()) or SUFFIX_FORMAT.get(suffix)
    own = BY_NAME.get(fmt or "")
    if own is not None and own.writer is not None and own.name != "meshio":
        if claimed is None or BY_NAME[claimed].writer is own.writer:
            return own.name
        same = ", ".join(s for f in FORMATS if f.writer is own.writer for s in f.suffixes)
        raise InputError(f"{out.name}: fix writes the input's format ({own.title}) with its "
                         f"labels and boundary sections; name the output {same}")
    if claimed == "meshio":
        return suffix[1:]
    if claimed is None:
        return fmt if f".{fmt}" in MESHIO_SUFFIXES else "ply"
    what = own.title if own is not None else fmt
    raise InputError(f"{out.name}: fix writes a {what} input in a meshio format (vertices "
                     f"and triangles), not {BY_NAME[claimed].title}; name the output .ply "
                     "or another meshio suffix")


def _bytes_for(mesh: TriMesh, written: str) -> bytes:
    """The fixed mesh in the format ``output_format`` chose (its registry writer)."""
    from ..io.formats import BY_NAME

    own = BY_NAME.get(written)
    if own is not None and own.writer is not None:
        return own.writer(mesh, "")
    return BY_NAME["meshio"].writer(mesh, f".{written}")  # type: ignore[misc]


def fix_file(spec: str, output: str | None, rules: str = "default",
             only: list[str] | None = None, min_piece_faces: int = 0,
             dry_run: bool = False, format_in: str | None = None,
             max_items: int = 1000, select: list[str] | None = None,
             ignore: list[str] | None = None) -> FixReport:
    """Fix one mesh file (see the module docstring); returns the report."""
    from ..engine import validate
    from ..io import read_mesh
    from ..rules import load_rules

    src = Path(spec)
    if not dry_run:
        if output is None:
            raise InputError("-o FIXED is required (or --dry-run)")
        # before any work: an input, a folder or an unwritable path is refused
        out = Path(output)
        check_outputs([out, out.with_name(out.name + ".labels.csv")], [src])
    codes = resolve_codes(only)
    mesh = read_mesh(spec, format_in)
    # the output's name checked against what is written before any validation
    written_as = None if output is None else output_format(mesh.format, Path(output))
    rs = load_rules(rules, select=select, ignore=ignore)
    geometry = rs.geometry
    before = validate(mesh, rs)
    s101 = next((c for c in before.all_checks() if c.code == "S101"), None)
    worse: list[str] = []
    if (s101 is not None and s101.status != "pass") or not _indices_ok(mesh):
        res = FixResult(mesh, [], False)
        fixed, repairs, changed = mesh, [], False
        after = before
    else:
        passed = {c.code for c in before.all_checks() if c.status == "pass"}
        res = run_repairs(mesh, codes, geometry, min_piece_faces, max_items, passed)
        fixed, repairs, changed = res.mesh, res.repairs, res.changed
        after = validate(_renamed(fixed, output), rs) if changed else before
        worse = worse_checks(before, after) if changed else []
        if worse:
            res, after = _one_by_one(mesh, codes, geometry, rs, before, min_piece_faces,
                                     max_items, output, passed)
            fixed, repairs, changed = res.mesh, res.repairs, res.changed
    unrepaired = [Unrepaired(code=c.code, name=c.name, findings=c.finding_count,
                             reason=_reason(c.code, codes, min_piece_faces))
                  for c in after.all_checks() if c.status in ("fail", "error")]
    label_map_path = None
    written = False
    fmt = mesh.format
    copy = not changed and written_as in (None, fmt)  # a byte copy only in the input's format
    if not dry_run:
        out = Path(output)  # type: ignore[arg-type]
        if not copy:
            data = _bytes_for(fixed, written_as)  # type: ignore[arg-type]
            lm = res.label_map(mesh)
        else:
            data, lm = src.read_bytes(), None
        _write_atomic(out, data, [src])
        written = True
        if lm is not None:
            lmp = out.with_name(out.name + ".labels.csv")
            _write_atomic(lmp, lm.encode("utf-8"), [src])
            label_map_path = str(lmp)
    return FixReport(
        tool=ToolInfo(version=__version__), input=spec, input_sha256=file_sha256(src),
        output=output, format=fmt, written=written, dry_run=dry_run,
        byte_copy=copy, label_map=label_map_path,
        rules=RulesInfo(name=rs.name, path=rs.path, sha256=rs.sha256, select=rs.select,
                        ignore=rs.ignore),
        selected=codes, min_piece_faces=min_piece_faces, before=_verdict(before),
        after=_verdict(after), worse=worse, repairs=repairs, unrepaired=unrepaired,
        nodes={"before": mesh.n_vertices, "after": fixed.n_vertices},
        elements={"before": mesh.n_faces, "after": fixed.n_faces})


def _indices_ok(mesh: TriMesh) -> bool:
    f = mesh.faces
    return f.size == 0 or (int(f.min()) >= 0 and int(f.max()) < mesh.n_vertices)


def _renamed(mesh: TriMesh, output: str | None) -> TriMesh:
    """The fixed mesh as the output file (the report names it, no hash of the input)."""
    return replace(mesh, source=output)


def _one_by_one(mesh: TriMesh, codes: list[str], geometry: Any, rs: Any, before: Report,
                min_piece: int, max_items: int, output: str | None,
                passed: set[str]) -> tuple[FixResult, Report]:
    """Keep, in order, each repair that makes no check worse than the input's."""
    from ..engine import validate

    kept: list[str] = []
    best = (FixResult(mesh, [], False), before)
    refused: list[Repair] = []
    for code in codes:
        trial = [*kept, code]
        res = run_repairs(mesh, trial, geometry, min_piece, max_items, passed)
        if not any(r.code == code and r.applied for r in res.repairs):
            refused += [r for r in res.repairs if r.code == code]
            continue
        rep = validate(_renamed(res.mesh, output), rs)
        w = worse_checks(before, rep)
        if w:
            refused += [r.model_copy(update={
                "applied": False, "note": f"not applied: it makes {', '.join(w)} worse"})
                for r in res.repairs if r.code == code]
            continue
        kept = trial
        best = (res, rep)
    res, rep = best
    have = {r.code for r in res.repairs}
    res.repairs = res.repairs + [r for r in refused if r.code not in have]
    return res, rep


def render_text(r: FixReport) -> str:
    b, a = r.before, r.after

    def v(x: Verdict) -> str:
        failed = ", ".join(f"{k} {n}" for k, n in x.failed.items()) or "nothing fails"
        return f"{x.verdict} ({x.errors} errors, {x.warnings} warnings: {failed})"

    lines = [f"{r.input}: before {v(b)}"]
    for rep in r.repairs:
        state = "applied" if rep.applied else "NOT applied"
        extra = f"; {len(rep.nodes_left_unused)} nodes left unused removed" \
            if rep.nodes_left_unused else ""
        ref = f"; {len(rep.refused)} left apart" if rep.refused else ""
        lines.append(f"  {rep.code} {state}: {rep.action}: {rep.count}{extra}{ref}"
                     + (f" ({rep.note})" if rep.note else ""))
    if not r.repairs:
        lines.append("  nothing to repair")
    for u in r.unrepaired:
        lines.append(f"  {u.code} {u.name} still fails ({u.findings}): {u.reason}")
    where = ("dry run: nothing written" if r.dry_run else
             f"wrote {r.output}" + (" (byte copy of the input)" if r.byte_copy else "")
             + (f", label map {r.label_map}" if r.label_map else ""))
    lines.append(f"{r.output or r.input}: after {v(a)}; {where}")
    return "\n".join(lines) + "\n"


@click.command("fix")
@click.argument("mesh")
@click.option("-o", "--output", default=None, help="The repaired mesh (a new path; never "
              "the input). Written in the input's format; a name claiming another "
              "format is refused (see README, fix).")
@click.option("-r", "--rules", default="default", show_default=True,
              help="Rules to validate with before and after (name or YAML path).")
@click.option("--only", multiple=True, help="Repairs to run, by the check code they "
              f"resolve ({', '.join(ORDER)}; G405 = M203); default all.")
@click.option("--min-piece-faces", type=click.IntRange(min=0), default=0, show_default=True,
              help="Remove disconnected pieces with fewer elements than this (T302; the "
                   "largest piece always stays); 0 removes none.")
@click.option("--dry-run", is_flag=True, help="Print the report; write nothing.")
@click.option("-f", "--format", "fmt", type=click.Choice(["text", "json"]), default="text",
              show_default=True, help="Report format on standard output.")
@click.option("--report", "report_path", default=None, help="Also write the JSON report.")
@click.option("--select", multiple=True, help="Checks to validate with (replaces the rule "
              "file's).")
@click.option("--ignore", multiple=True, help="Checks to leave out of the validation "
              "(replaces the rule file's).")
@click.option("--format-in", default=None, help="Force the input reader.")
@click.option("--max-items", type=click.IntRange(min=0), default=1000, show_default=True,
              help="Changed elements listed per repair (all are counted).")
def command(mesh: str, output: str | None, rules: str, only: tuple[str, ...],
            min_piece_faces: int, dry_run: bool, fmt: str, report_path: str | None,
            format_in: str | None, max_items: int, select: tuple[str, ...],
            ignore: tuple[str, ...]) -> None:
    """Repair MESH into a new file -o FIXED and report every change (exit 0 when the
    output passes the rules, 1 when it still fails, 2 on bad input)."""
    def split(values: tuple[str, ...]) -> list[str] | None:
        return [c.strip() for item in values for c in item.split(",") if c.strip()] or None

    rep = fix_file(mesh, output, rules, split(only), min_piece_faces, dry_run, format_in,
                   max_items, split(select), split(ignore))
    if report_path:
        _write_atomic(Path(report_path), rep.to_json().encode("utf-8"),
                      [Path(mesh)] + ([Path(output)] if output else []))
    click.echo(rep.to_json() if fmt == "json" else render_text(rep), nl=fmt == "json")
    sys.exit(0 if rep.after.verdict == "PASS" else 1)
