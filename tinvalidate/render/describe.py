"""How every human-facing renderer names a finding and prints a number: one module, one
precision, so text, JUnit, GitHub and HTML say the same thing about the same finding.

- **Where**: the element's word and file label, its plan-view location, and its file line
  when the reader recorded one (:class:`tinvalidate.source_lines.SourceLines`).
- **Words**: the checks write their messages once, with the generic words (face, vertex);
  renderers translate them here for the model formats, whose users say element and node
  (ADCIRC fort.14, SCHISM gr3, SMS 2dm). Surface formats (OFF, PLY, STL, gmsh, …) keep face
  and vertex. The JSON report keeps the generic words: it is the machine record.
- **Numbers**: coordinates and finding values as :mod:`tinvalidate.units` writes them
  (the one place that rounds a quantity and names its unit, which the checks' messages use
  too); any other number to 6 significant digits. The JSON report keeps full precision.
"""

from __future__ import annotations

import re
from typing import Any

from .. import units
from ..escape import log_line
from ..report import Finding, Report

MODEL_FORMATS = ("adcirc", "schism", "2dm")
_MODEL_WORDS = {"face": "element", "faces": "elements", "vertex": "node",
                "vertices": "nodes", "Face": "Element", "Faces": "Elements",
                "Vertex": "Node", "Vertices": "Nodes"}
_WORD = re.compile(r"\b(" + "|".join(_MODEL_WORDS) + r")\b")


def is_model_format(report: Report) -> bool:
    return (report.input.format or "") in MODEL_FORMATS


def words(text: str, report: Report | None) -> str:
    """``text`` in the words of the input's users: element/node for model formats."""
    if report is None or not is_model_format(report):
        return text
    return _WORD.sub(lambda m: _MODEL_WORDS[m.group(1)], text)


def kind_word(kind: str, report: Report | None) -> str:
    return words(kind, report)


def number(x: Any) -> str:
    """A number for people: integers as integers, floats to 6 significant digits."""
    return units.number(x)


def is_geographic(report: Report | None) -> bool:
    return report is not None and report.input.coordinates == "geographic"


def coordinate(x: float | None, report: Report | None) -> str:
    """One coordinate: 1e-6 for lon/lat, 1e-3 for projected x, y."""
    return units.coordinate(x, is_geographic(report))


def value(code: str | None, v: Any, report: Report | None = None) -> str:
    """A finding's value rounded to what it measures, with its unit (``units.VALUES``)."""
    return units.value(code, v, is_geographic(report))


def label(f: Finding, report: Report | None = None) -> str:
    """The file's label of the element, or its vertices (a long loop by its count and ends)."""
    if f.label is not None:
        return str(f.label)
    vs = f.vertices
    if len(vs) > 4:  # a loop: its count and ends here, every node in the JSON report
        return f"{f.index} ({len(vs)} {kind_word('vertices', report)} {vs[0]}, {vs[1]}, "\
               f"..., {vs[-1]})"
    return ",".join(map(str, vs)) or str(f.index)


def line_of(f: Finding, mesh: Any = None) -> tuple[str | None, int] | None:
    """(file, 1-based line) of a vertex or face finding, when the reader recorded it."""
    lines = getattr(mesh, "lines", None)
    return None if lines is None else lines.of(f.kind, f.index)


def where(f: Finding, report: Report | None = None, mesh: Any = None,
          code: str | None = None) -> str:
    """One line naming a finding: word, label, file line, location, value, note."""
    loc = ""
    if f.location and None not in f.location:
        loc = (f" at ({coordinate(f.location[0], report)}, "
               f"{coordinate(f.location[1], report)})")
    at = line_of(f, mesh)
    ln = f" (line {at[1]})" if at else ""
    val = f" value {value(code or f.code, f.value, report)}" if f.value is not None else ""
    note = f" {words(f.note, report)}" if f.note else ""
    return log_line(f"{kind_word(f.kind, report)} {label(f, report)}{ln}{loc}{val}{note}")


def summary_line(report: Report) -> str:
    """``mesh.14: FAIL — 3 errors, 1 warning (strict)``: the last line of every run."""
    s = report.summary
    parts = [f"{s.errors} error{'s' * (s.errors != 1)}",
             f"{s.warnings} warning{'s' * (s.warnings != 1)}"]
    if s.check_errors:
        parts.append(f"{s.check_errors} check error{'s' * (s.check_errors != 1)}")
    name = report.input.path or "mesh"
    rules = report.rules.name
    if s.not_run:  # a PASS must not hide that the rule set was not run in full
        rules += f"; not run in full: {', '.join(s.not_run)} skipped (see their reasons)"
    return log_line(f"{name}: {report.verdict} — {', '.join(parts)} ({rules})")
