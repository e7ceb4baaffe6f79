"""JUnit renderer: schema-valid, one suite per layer, outcomes mapped so the test view agrees
with the gate (error-severity failures fail, warnings pass with their message, skipped and
check errors as such)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import xmlschema

from tinvalidate import TriMesh, validate
from tinvalidate.render import render, render_many

SCHEMAS = Path(__file__).parent / "schemas"
XSD = SCHEMAS / "junit.xsd"
# the Jenkins xunit plugin's JUnit schema (see tests/schemas/README.md for its source)
JENKINS_XSD = SCHEMAS / "jenkins-junit-10.xsd"


@pytest.fixture(scope="module", params=[XSD, JENKINS_XSD], ids=["own", "jenkins"])
def schema(request) -> xmlschema.XMLSchema:
    """Every output test runs against both schemas."""
    return xmlschema.XMLSchema(str(request.param))


@pytest.fixture(scope="module")
def own_schema() -> xmlschema.XMLSchema:
    return xmlschema.XMLSchema(str(XSD))


def orphan_mesh(source: str = "orphan.14") -> TriMesh:
    """Unit square (two faces) plus one unused vertex at (5, 5), labelled 17."""
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [5, 5, 0]], float)
    return TriMesh(v, [[0, 1, 2], [0, 2, 3]], vertex_labels=[11, 12, 13, 14, 17],
                   source=source)


def cases(doc: ET.Element) -> dict[str, ET.Element]:
    return {c.get("name").split()[0]: c for c in doc.iter("testcase")}


def test_failing_report_is_schema_valid_with_exact_outcomes(schema):
    report = validate(orphan_mesh(), select=["S", "M", "T"])
    xml = render("junit", report)
    schema.validate(xml)
    doc = ET.fromstring(xml)
    by = cases(doc)
    # S104 orphan-vertex: vertex 17 at (5, 5); the orphan also makes chi = 5 - 5 + 2 = 2
    # against the expected 1, so the Euler checks T301 and T304 fail too
    fails = [code for code, c in by.items() if c.find("failure") is not None]
    assert fails == ["S104", "T301", "T304"]
    f = by["S104"].find("failure")
    assert f.get("type") == "error"
    assert f.get("message") == "1 orphan vertex (1 finding)"
    assert "vertex 17 at (5, 5)" in f.text  # no format given: the generic words
    # T305 needs --reference: skipped with the reason
    sk = by["T305"].find("skipped")
    assert sk is not None and "--reference" in sk.get("message")
    assert by["S101"].find("failure") is None and by["S101"].find("skipped") is None
    # one suite per layer, counts add up
    suites = doc.findall("testsuite")
    assert [s.get("name") for s in suites] == ["orphan.14: structure", "orphan.14: manifold",
                                               "orphan.14: topology"]
    assert [int(s.get("tests")) for s in suites] == [6, 4, 5]
    assert doc.get("tests") == "15" and doc.get("failures") == "3"
    assert doc.get("skipped") is None and doc.get("errors") == "0"  # Jenkins: per suite
    assert [s.get("skipped") for s in suites] == ["0", "0", "1"]
    assert [s.get("failures") for s in suites] == ["1", "0", "2"]


def test_warning_failure_passes_with_system_out(schema, tmp_path):
    rules = tmp_path / "warn.yaml"
    rules.write_text("extends: default\nchecks:\n  orphan-vertex: {severity: warning}\n")
    report = validate(orphan_mesh(), str(rules), select=["S"])
    assert report.ok  # a warning does not fail the gate ...
    xml = render("junit", report)
    schema.validate(xml)
    case = cases(ET.fromstring(xml))["S104"]
    assert case.find("failure") is None  # ... so the testcase does not fail either
    out = case.find("system-out").text
    assert out.startswith("WARNING (does not fail the gate)")
    assert "vertex 17 at (5, 5)" in out


def test_check_error_becomes_error_element(schema):
    report = validate(orphan_mesh(), select=["S"])
    c = report.layers[0].checks[0]
    report.layers[0].checks[0] = c.model_copy(update={
        "status": "error", "message": "check raised ValueError: boom <&>\x01"})
    xml = render("junit", report)
    schema.validate(xml)
    doc = ET.fromstring(xml)
    err = cases(doc)[c.code].find("error")
    assert err.get("message") == "check raised ValueError: boom <&>\\x01"
    assert doc.get("errors") == "1"


def test_several_reports_in_one_document(schema):
    a = validate(orphan_mesh("a.14"), select=["S"])
    b = validate(TriMesh(orphan_mesh().vertices[:4], [[0, 1, 2], [0, 2, 3]], source="b.14"),
                 select=["S"])
    xml = render_many("junit", [(a, None), (b, None)])
    schema.validate(xml)
    doc = ET.fromstring(xml)
    assert [s.get("name") for s in doc.findall("testsuite")] == ["a.14: structure",
                                                                 "b.14: structure"]
    assert doc.get("tests") == "12" and doc.get("failures") == "1"


def test_schema_rejects_what_readers_reject(own_schema):
    """The shipped XSD is not a rubber stamp: a testcase without a name, a non-integer count
    and two outcomes in one testcase are all refused."""
    bad = ['<testsuites><testsuite name="s" tests="1" failures="0" errors="0">'
           '<testcase classname="c"/></testsuite></testsuites>',
           '<testsuites><testsuite name="s" tests="one" failures="0" errors="0"/>'
           '</testsuites>',
           '<testsuites><testsuite name="s" tests="1" failures="1" errors="0">'
           '<testcase name="t" classname="c"><failure/><skipped/></testcase>'
           '</testsuite></testsuites>']
    for doc in bad:
        assert not own_schema.is_valid(doc)


def test_jenkins_schema_is_strict_where_our_output_had_to_change():
    """What the Jenkins schema refuses and the renderer therefore avoids: a testcase without
    a name, microsecond testsuite times, ``file`` on a testcase, ``skipped`` on testsuites."""
    jenkins = xmlschema.XMLSchema(str(JENKINS_XSD))
    ok = ('<testsuites><testsuite name="s" tests="1" failures="0" errors="0" time="0.001">'
          '<testcase name="t" classname="c" time="0.001"/></testsuite></testsuites>')
    assert jenkins.is_valid(ok)
    for bad in (ok.replace('name="t" ', ""),
                ok.replace('errors="0" time="0.001"', 'errors="0" time="0.000030"'),
                ok.replace('classname="c"', 'classname="c" file="x.14"'),
                ok.replace("<testsuites>", '<testsuites skipped="0">')):
        assert not jenkins.is_valid(bad), bad


def gitlab_cases(xml: str) -> list[dict]:
    """The test cases GitLab's parser makes of a JUnit document, as
    gitlab-org/gitlab lib/gitlab/ci/parsers/test/junit.rb does: every ``testcase`` under
    ``testsuites``/``testsuite`` (nested suites too), read as one hash of its attributes and
    child elements (``classname``, ``name``, ``file``, ``time``; the outcome's text, with
    ``system-out``), status from the child element present; a second case with the same
    classname and name is dropped (docs/ci/testing/unit_test_reports.md)."""
    out, seen = [], set()

    def walk(node: ET.Element) -> None:
        for child in node:
            if child.tag == "testsuite":
                for tc in child.findall("testcase"):
                    data = dict(tc.attrib)
                    kids = {k.tag.replace("-", "_"): (k.text or "") for k in tc}
                    status = next((s for s in ("failure", "error", "skipped") if s in kids),
                                  "success")
                    key = (data.get("classname"), data.get("name"))
                    if key not in seen:
                        seen.add(key)
                        out.append({"classname": data.get("classname"), "name": data["name"],
                                    "file": data.get("file", kids.get("file")),
                                    "status": status,
                                    "system_output": kids.get(status, "") + kids.get(
                                        "system_out", "")})
                walk(child)

    walk(ET.fromstring(xml))  # the top-level testsuites
    return out


def test_gitlab_shows_each_check_under_its_mesh_file(schema, tmp_path):
    """GitLab shows a testcase's classname as its suite and drops a repeated
    (classname, name): the mesh path is in the classname (Jenkins' schema forbids ``file``
    on a testcase), so two meshes give two sets of testcases, each under its file, and the
    failing one's text names the element by its file line."""
    from tinvalidate import read_mesh

    good = tmp_path / "meshes" / "good.14"
    bad = tmp_path / "meshes" / "inlet" / "fort.14"
    for p in (good, bad):
        p.parent.mkdir(parents=True, exist_ok=True)
    good.write_text("good\n2 4\n1 0 0 1\n2 1 0 1\n3 1 1 1\n4 0 1 1\n1 3 1 2 3\n2 3 1 3 4\n")
    # node 5 is in no element: S104 fails on line 7
    bad.write_text("bad\n2 5\n1 0 0 1\n2 1 0 1\n3 1 1 1\n4 0 1 1\n5 5 5 1\n"
                   "1 3 1 2 3\n2 3 1 3 4\n")
    items = [(validate(m, select=["S"]), m) for m in (read_mesh(good), read_mesh(bad))]
    xml = render_many("junit", items)
    schema.validate(xml)
    cases = gitlab_cases(xml)
    assert len(cases) == 12  # 6 structure checks per mesh, none dropped as a duplicate
    assert {c["classname"] for c in cases} == {f"{good}.structure", f"{bad}.structure"}
    failed = [c for c in cases if c["status"] == "failure"]
    assert [(c["classname"], c["name"]) for c in failed] == [(f"{bad}.structure",
                                                              "S104 orphan-vertex")]
    assert "node 5 (line 7) at (5, 5)" in failed[0]["system_output"]
    assert failed[0]["system_output"].startswith("S104 orphan-vertex [error]: 1 orphan node\n")
    assert "first 1 of 1 finding:\n" in failed[0]["system_output"]
