"""JUnit XML: one testsuite per layer, one testcase per check, so CI test reporters (GitLab,
Jenkins, GitHub test-report actions) show a failing gate as failing tests with the reason.

Mapping: a failed check of severity ``error`` is a ``<failure>`` (it fails the gate); a
check that raised is an ``<error>``; a skipped check is ``<skipped>`` with the reason. A
failed ``warning``/``info`` check does not fail the gate, so it stays a passing testcase and
carries its message and findings in ``<system-out>`` — the test view then agrees with the
exit code.

The document validates against the project's schema (tests/schemas/junit.xsd) and the
Jenkins xunit plugin's ``junit-10.xsd`` (tests/schemas/jenkins-junit-10.xsd), which CI
reporters follow: times to the millisecond (its ``SUREFIRE_TIME``), ``file`` on the
testsuite only and ``skipped`` counted per testsuite (neither is allowed elsewhere there).

Where the mesh file goes: GitLab reads a testcase's ``file`` attribute, ``classname``
(shown as the suite name), ``name``, ``time``, the outcome's text and ``system-out``, and
not the testsuite's name or ``file`` (gitlab-org/gitlab ``lib/gitlab/ci/parsers/test/
junit.rb``; docs/ci/testing/unit_test_reports.md). Jenkins' schema forbids ``file`` on a
testcase, so the file goes where both accept it: ``classname`` is ``<mesh path>.<layer>``
(Jenkins splits it at the last dot into package = the mesh path and class = the layer).
GitLab then shows each check under its mesh, and the testcases of several meshes stay
distinct (GitLab keeps only the first of two testcases with the same classname and name).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any

from .. import units
from ..escape import xml_text
from ..report import CheckResult, Report
from .describe import number, where, words

__all__ = ["details", "render", "render_many", "where"]

MAX_LISTED = 20
_clean = xml_text


def details(c: CheckResult, max_listed: int = MAX_LISTED, report: Report | None = None,
            mesh: Any = None) -> str:
    """Message, thresholds and the first findings of a check, as plain text lines."""
    lines = [f"{c.code} {c.name} [{c.severity.value}]: {words(c.message, report)}"]
    if c.thresholds:
        lines.append("thresholds: " + ", ".join(f"{k}={number(v)}"
                                                for k, v in c.thresholds.items()))
    if c.measured:
        lines.append("measured: " + ", ".join(f"{k}={number(v)}"
                                              for k, v in c.measured.items()))
    if c.findings:
        n = min(max_listed, len(c.findings))
        lines.append(f"first {n} of {units.count(c.finding_count, 'finding')}:")
        lines.extend(f"  - {where(f, report, mesh, c.code)}" for f in c.findings[:n])
    return "\n".join(lines)


def _counts(checks: Sequence[CheckResult]) -> dict[str, int]:
    return {"tests": len(checks),
            "failures": sum(c.failed_error for c in checks),
            "errors": sum(c.status == "error" for c in checks),
            "skipped": sum(c.status == "skipped" for c in checks)}


def _suites(report: Report, root: ET.Element, mesh: Any = None) -> None:
    path = _clean(report.input.path or "mesh")
    for layer in report.layers:
        t = sum(report.timings.get(c.code, 0.0) for c in layer.checks)
        suite = ET.SubElement(root, "testsuite", {
            "name": f"{path}: {layer.layer}",
            **{k: str(v) for k, v in _counts(layer.checks).items()},
            "time": f"{t:.3f}", "file": path})
        props = ET.SubElement(suite, "properties")
        for name, value in (("rules", report.rules.name), ("verdict", report.verdict),
                            ("input.sha256", report.input.sha256 or ""),
                            ("input.coordinates", f"{report.input.coordinates} "
                             f"({report.input.coordinates_source}: "
                             f"{report.input.coordinates_evidence})"),
                            ("tinvalidate.version", report.tool.version)):
            ET.SubElement(props, "property", {"name": name, "value": _clean(value)})
        for c in layer.checks:
            case = ET.SubElement(suite, "testcase", {
                "name": _clean(f"{c.code} {c.name}"), "classname": f"{path}.{layer.layer}",
                "time": f"{report.timings.get(c.code, 0.0):.3f}"})
            if c.status == "skipped":
                ET.SubElement(case, "skipped", {"message": _clean(c.reason or c.message)})
            elif c.status == "error":
                e = ET.SubElement(case, "error", {"message": _clean(c.message),
                                                  "type": "check-error"})
                e.text = _clean(c.message)
            elif c.failed_error:
                msg = words(c.message, report)
                e = ET.SubElement(case, "failure", {
                    "message": _clean(f"{msg} ({units.count(c.finding_count, 'finding')})"
                                      if c.finding_count else msg),
                    "type": c.severity.value})
                e.text = _clean(details(c, report=report, mesh=mesh))
            elif c.status == "fail":
                out = ET.SubElement(case, "system-out")
                out.text = _clean(f"{c.severity.value.upper()} (does not fail the gate)\n"
                                  + details(c, report=report, mesh=mesh))


def render_many(items: Sequence[tuple[Report, Any]]) -> str:
    """One ``<testsuites>`` document for several reports (suites named ``file: layer``)."""
    reports = [r for r, _ in items]
    allc = [c for r in reports for c in r.all_checks()]
    root = ET.Element("testsuites", {
        "name": "tinvalidate",
        **{k: str(v) for k, v in _counts(allc).items() if k != "skipped"},
        "time": f"{sum(r.timings.get('total', 0.0) for r in reports):.3f}"})
    for r, m in items:
        _suites(r, root, m)
    ET.indent(root)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            + ET.tostring(root, encoding="unicode") + "\n")


def render(report: Report, *, mesh: Any = None) -> str:
    return render_many([(report, mesh)])
