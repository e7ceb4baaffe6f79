"""GitHub workflow commands: one escaped line per failed check, severity picks the command,
a file property only for real files, a closing summary."""

from __future__ import annotations

import re

import numpy as np

from tinvalidate import TriMesh, read_mesh, validate
from tinvalidate.render import render, render_many
from tinvalidate.render.github import escape_data, escape_property

LINE = re.compile(r"^::(error|warning|notice)(?: ([^:]*))?::(.*)$")


def test_escaping_follows_the_actions_toolkit():
    assert escape_data("50% done\r\nnext") == "50%25 done%0D%0Anext"
    assert escape_property("a:b,c%\n") == "a%3Ab%2Cc%25%0A"


def _write_orphan(path):
    # unit square + unused node 17 at (5, 5); depth column = -z
    path.write_text("orphan\n2 5\n11 0 0 0\n12 1 0 0\n13 1 1 0\n14 0 1 0\n17 5 5 0\n"
                    "101 3 11 12 13\n102 3 11 13 14\n")
    return path


def test_failing_file_annotations(tmp_path):
    p = _write_orphan(tmp_path / "orphan.14")
    report = validate(read_mesh(p), select=["S", "T"])
    lines = render("github", report).splitlines()
    parsed = [LINE.match(ln) for ln in lines]
    assert all(parsed), lines
    file_prop = "file=" + str(p).replace(":", "%3A").replace(",", "%2C")
    # S104, T301, T304 fail (the orphan also breaks chi), then the summary
    titles = [dict(kv.split("=", 1) for kv in m.group(2).split(","))["title"]
              for m in parsed]
    assert titles == ["S104 orphan-vertex", "T301 euler-residual", "T304 intrinsic-euler",
                      "tinvalidate FAIL"]
    assert [m.group(1) for m in parsed] == ["error"] * 4
    assert all(file_prop in m.group(2) for m in parsed)
    assert parsed[0].group(3) == "1 orphan vertices (1 findings)%0A- vertex 17 at (5, 5)"
    assert "FAIL — 3 errors, 0 warnings (default)" in parsed[-1].group(3)


def test_warnings_and_samples(tmp_path):
    rules = tmp_path / "w.yaml"
    rules.write_text("extends: default\nchecks:\n  orphan-vertex: {severity: warning}\n"
                     "  euler-residual: {severity: info}\n")
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [5, 5, 0]], float)
    report = validate(TriMesh(v, [[0, 1, 2]], source="sample:made-up"), str(rules),
                      select=["S", "T"], ignore=["T304"])
    lines = render("github", report).splitlines()
    cmds = [LINE.match(ln).group(1) for ln in lines]
    assert cmds == ["warning", "notice", "notice"]  # warning, info, passing summary
    assert all(" file=" not in ln for ln in lines)  # a sample is no file to annotate


def test_many_reports_concatenate():
    a = validate(read_mesh("sample:jacksboro?stride=8"), select=["S"])
    out = render_many("github", [(a, None), (a, None)]).splitlines()
    assert len(out) == 2 and all(ln.startswith("::notice title=tinvalidate PASS::")
                                 for ln in out)


def test_step_summary_written_when_github_sets_it(tmp_path, monkeypatch, capsys):
    from tinvalidate.cli import main

    p = _write_orphan(tmp_path / "orphan.14")
    summary = tmp_path / "summary.md"
    summary.write_text("earlier step\n")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    assert main(["run", str(p), "--select", "S", "--format", "github"]) == 1
    md = summary.read_text().splitlines()
    assert md[0] == "earlier step"  # appended, not overwritten
    assert f"| {p} | FAIL | 1 | 0 | default |" in md
    assert f"| {p} | S104 orphan-vertex | error | 1 | 1 orphan vertices |" in md
    monkeypatch.delenv("GITHUB_STEP_SUMMARY")
    summary.write_text("")
    assert main(["run", str(p), "--select", "S", "--format", "github"]) == 1
    assert summary.read_text() == ""  # outside GitHub nothing is written
