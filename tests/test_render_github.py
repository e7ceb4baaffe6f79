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
    # a fort.14 says node, and without the mesh no line is known
    assert parsed[0].group(3) == "1 orphan node (1 finding)%0A- node 17 at (5, 5)"
    assert "FAIL — 3 errors, 0 warnings (default)" in parsed[-1].group(3)
    assert all("line=" not in m.group(2) for m in parsed)


def _props(m: re.Match) -> dict[str, str]:
    return dict(kv.split("=", 1) for kv in m.group(2).split(","))


def test_annotations_point_at_the_line(tmp_path):
    # node 17 is on line 7 (title, counts, five node lines); element 102, a copy of 101, on 9
    p = tmp_path / "dup.14"
    p.write_text("dup\n3 5\n11 0 0 0\n12 1 0 0\n13 1 1 0\n14 0 1 0\n17 5 5 0\n"
                 "101 3 11 12 13\n102 3 11 13 14\n103 3 11 12 13\n")
    mesh = read_mesh(p)
    report = validate(mesh, select=["S103", "S104"])
    parsed = [LINE.match(ln) for ln in render("github", report, mesh=mesh).splitlines()]
    by = {_props(m)["title"].split()[0]: m for m in parsed}
    assert _props(by["S104"])["line"] == "7"
    assert by["S104"].group(3).endswith("- node 17 (line 7) at (5, 5)")
    assert _props(by["S103"])["line"] == "10"  # element 103 repeats 101
    assert "- element 103 (line 10) at (" in by["S103"].group(3)
    assert "line" not in _props(by["tinvalidate"])  # the summary is file-level


def test_triangle_elements_annotate_the_ele_file(tmp_path):
    (tmp_path / "m.node").write_text("# nodes\n5 2 0 0\n\n1 0 0\n2 1 0\n# a comment\n"
                                     "3 1 1\n4 0 1\n5 5 5\n")
    (tmp_path / "m.ele").write_text("3 3 0\n1 1 2 3\n# between\n\n2 1 2 3\n"
                                    "3 1 3 4\n")
    mesh = read_mesh(tmp_path / "m.node")
    report = validate(mesh, select=["S103", "S104"])
    parsed = [LINE.match(ln) for ln in render("github", report, mesh=mesh).splitlines()]
    by = {_props(m)["title"].split()[0]: m for m in parsed}
    assert _props(by["S104"])["line"] == "9" and _props(by["S104"])["file"].endswith("m.node")
    assert _props(by["S103"])["line"] == "5" and _props(by["S103"])["file"].endswith("m.ele")
    # a surface format keeps vertex/face
    assert "- vertex 5 (line 9) at (5, 5)" in by["S104"].group(3)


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
    assert f"| {p} | S104 orphan-vertex | error | 1 | 1 orphan node |" in md
    monkeypatch.delenv("GITHUB_STEP_SUMMARY")
    summary.write_text("")
    assert main(["run", str(p), "--select", "S", "--format", "github"]) == 1
    assert summary.read_text() == ""  # outside GitHub nothing is written
