"""GitHub Actions workflow commands: ``::error file=…,title=…::message`` lines, so a run
annotates the mesh file in the job summary and the pull request.

One annotation per failed check (GitHub shows at most 10 errors and 10 warnings per step,
so one per finding would drop most of them): severity picks the command (error, warning,
notice), the title names the check, the message gives the count and the first findings.
When the reader recorded file lines (every text mesh format), the annotation carries
``line=`` of the check's first listed node or element finding (and ``file=`` of the file
that line is in: a Triangle mesh's elements are in its ``.ele``), and each listed finding
names its line.
A check that raised is an error; the summary line closes the stream as a notice. When the
run has ``GITHUB_STEP_SUMMARY`` set, the CLI also appends ``step_summary`` (a Markdown
table) to the job's summary page.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .. import units
from ..escape import log_line
from ..report import Report
from .describe import line_of, summary_line, where, words

MAX_LISTED = 5
_COMMAND = {"error": "error", "warning": "warning", "info": "notice"}


def escape_data(s: str) -> str:
    """Escape a workflow-command message (GitHub's toolkit ``escapeData``)."""
    return s.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(s: str) -> str:
    """Escape a workflow-command property value (GitHub's toolkit ``escapeProperty``)."""
    return escape_data(s).replace(":", "%3A").replace(",", "%2C")


def _command(cmd: str, message: str, **props: str | None) -> str:
    """Data from the mesh or rule file is made inert first (no ESC, no bare ``\r``), then
    escaped the toolkit's way; the message keeps its line breaks (as ``%0A``)."""
    ps = ",".join(f"{k}={escape_property(log_line(v))}" for k, v in props.items() if v)
    msg = "\n".join(log_line(part) for part in message.split("\n"))
    return f"::{cmd}{' ' + ps if ps else ''}::{escape_data(msg)}"


def _file(report: Report) -> str | None:
    """Only a real path can be annotated (``sample:`` names are not files)."""
    p = report.input.path
    return None if p is None or report.input.sha256 is None else p


def _first_line(report: Report, findings: list, mesh: Any) -> tuple[str | None, str | None]:
    """(file, line) for a check's annotation: the first listed finding with a file line."""
    path = _file(report)
    if path is None:
        return None, None
    for f in findings:
        at = line_of(f, mesh)
        if at is not None:
            return at[0] or path, str(at[1])
    return path, None


def _lines(report: Report, mesh: Any = None) -> list[str]:
    out: list[str] = []
    path = _file(report)
    for c in report.all_checks():
        if c.status == "error":
            out.append(_command("error", c.message, file=path,
                                title=f"{c.code} {c.name}: check error"))
        elif c.status == "fail":
            msg = words(c.message, report)
            shown = c.findings[:MAX_LISTED]
            if c.finding_count:
                msg += f" ({units.count(c.finding_count, 'finding')})"
                msg += "\n" + "\n".join(f"- {where(f, report, mesh, c.code)}" for f in shown)
                if c.finding_count > len(shown):
                    msg += f"\n- … {c.finding_count - len(shown)} more"
            file, line = _first_line(report, shown, mesh)
            out.append(_command(_COMMAND[c.severity.value], msg, file=file, line=line,
                                title=f"{c.code} {c.name}"))
    out.append(_command("notice" if report.ok else "error", summary_line(report), file=path,
                        title=f"tinvalidate {report.verdict}"))
    return out


def _md(s: str) -> str:
    return log_line(s.replace("\n", " ")).replace("|", "\\|")


def step_summary(items: Sequence[tuple[Report, Any]]) -> str:
    """Markdown for the job summary page (``$GITHUB_STEP_SUMMARY``): one row per mesh,
    then each failing check of each mesh."""
    rows = ["## tinvalidate", "", "| mesh | verdict | errors | warnings | rules |",
            "| --- | --- | ---: | ---: | --- |"]
    for r, _ in items:
        rows.append(f"| {_md(r.input.path or 'mesh')} | {r.verdict} | {r.summary.errors} | "
                    f"{r.summary.warnings} | {_md(r.rules.name)} |")
    fails = [(r, c) for r, _ in items for c in r.all_checks()
             if c.status in ("fail", "error")]
    if fails:
        rows += ["", "| mesh | check | severity | findings | message |",
                 "| --- | --- | --- | ---: | --- |"]
        for r, c in fails:
            sev = "check error" if c.status == "error" else c.severity.value
            rows.append(f"| {_md(r.input.path or 'mesh')} | {c.code} {c.name} | {sev} | "
                        f"{c.finding_count} | {_md(words(c.message, r))} |")
    return "\n".join(rows) + "\n"


def render_many(items: Sequence[tuple[Report, Any]]) -> str:
    return "".join("\n".join(_lines(r, m)) + "\n" for r, m in items)


def render(report: Report, *, mesh: Any = None) -> str:
    return render_many([(report, mesh)])
