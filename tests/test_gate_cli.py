"""The gate through its real entry point: exit codes 0/1/2, schema-valid deterministic JSON,
one-line errors for bad input."""

from __future__ import annotations

import hashlib
import json

import jsonschema
import numpy as np
import pytest
from conftest import run_cli

from tinvalidate.report import report_schema


def write_off(path, v, f):
    lines = ["OFF", f"{len(v)} {len(f)} 0"]
    lines += [" ".join(map(str, p)) for p in v]
    lines += ["3 " + " ".join(map(str, t)) for t in f]
    path.write_text("\n".join(lines) + "\n")
    return path


SQUARE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]


def test_default_run_validates_the_sample_and_says_so():
    code, out, err = run_cli("run")
    assert code == 0
    assert "sample:jacksboro" in err and "PASS" in out.splitlines()[-1]


def test_exit_1_on_error_severity_failure_and_json_validates(tmp_path):
    p = write_off(tmp_path / "m.off", SQUARE_V, [(0, 1, 2), (0, 2, 3), (0, 2, 3)])
    out = tmp_path / "r.json"
    code, _, err = run_cli("run", "--rules", "strict.yaml", "--format", "json", "-o",
                                str(out), str(p))
    assert code == 1, err
    rep = json.loads(out.read_text())
    jsonschema.validate(rep, report_schema())
    assert rep["verdict"] == "FAIL" and rep["input"]["sha256"] == hashlib.sha256(
        p.read_bytes()).hexdigest()
    s103 = next(c for lay in rep["layers"] for c in lay["checks"] if c["code"] == "S103")
    assert s103["finding_count"] == 1 and s103["findings"][0]["index"] == 2
    assert rep["mesh"]["sum_k"] == "2" and rep["expected"]["chi"] == 1


def test_json_is_deterministic_apart_from_timings(tmp_path):
    p = write_off(tmp_path / "m.off", SQUARE_V, [(0, 1, 2), (0, 2, 3)])
    outs = []
    for i in range(2):
        o = tmp_path / f"r{i}.json"
        assert run_cli("run", "-f", "json", "-o", str(o), str(p))[0] == 0
        d = json.loads(o.read_text())
        d.pop("timings")
        outs.append(json.dumps(d, sort_keys=False))
    assert outs[0] == outs[1]


def test_expect_options_override_the_rule_file(tmp_path):
    v = [(0, 0, 0), (3, 0, 0), (3, 3, 0), (0, 3, 0), (1, 1, 0), (2, 1, 0), (2, 2, 0), (1, 2, 0)]
    f = []
    for i in range(4):
        j = (i + 1) % 4
        f += [(i, j, 4 + j), (i, 4 + j, 4 + i)]
    p = write_off(tmp_path / "annulus.off", v, f)
    assert run_cli("run", str(p))[0] == 1
    code, out, _ = run_cli("run", "--expect-holes", "1", "-f", "json", str(p))
    rep = json.loads(out)
    assert code == 0 and rep["expected"] == {"chi": 0, "components": 1, "holes": 1,
                                             "source": "cli"}
    assert run_cli("run", "--expect-chi", "0", str(p))[0] == 0


@pytest.mark.parametrize("content,needle", [
    ("OFF\n4 2 0\n0 0 0\n1 0 0\n", "m.off"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2 2\n", "triangular"),
    ("not a mesh at all\n", "m.off"),
])
def test_malformed_meshes_exit_2_with_one_line(tmp_path, content, needle):
    p = tmp_path / "m.off"
    p.write_text(content)
    before = p.read_bytes()
    code, _, err = run_cli("run", str(p))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tinvalidate: error: ") and needle in lines[0]
    assert "Traceback" not in err and p.read_bytes() == before


@pytest.mark.parametrize("args,needle", [
    (["run", "--rules", "nosuch", "sample:jacksboro?stride=8"], "rule file not found"),
    (["run", "--select", "Q9", "sample:jacksboro?stride=8"], "unknown check code"),
    (["run", "missing.off"], "no such file"),
    (["run", "--expect-chi", "one"], "one"),
])
def test_usage_errors_exit_2(args, needle, tmp_path):
    code, _, err = run_cli(*args, cwd=tmp_path)
    assert code == 2 and needle in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_bad_rule_file_through_cli(tmp_path):
    r = tmp_path / "own.yaml"
    r.write_text("name: own\nchecks:\n  min-angel: {}\n")
    code, _, err = run_cli("run", "--rules", str(r), "sample:jacksboro?stride=8")
    assert code == 2 and f"{r}:3:" in err and "did you mean" in err


def test_python_api_matches_cli(tmp_path):
    import tinvalidate

    p = write_off(tmp_path / "m.off", SQUARE_V, [(0, 1, 2), (0, 2, 3)])
    rep = tinvalidate.validate(str(p), rules="strict")
    code, out, _ = run_cli("run", "--rules", "strict", "-f", "json", str(p))
    cli = json.loads(out)
    assert rep.ok and code == 0
    assert [c.code for c in rep.all_checks()] == [c["code"] for lay in cli["layers"]
                                                  for c in lay["checks"]]
    mesh = tinvalidate.TriMesh(np.array(SQUARE_V, float), np.array([(0, 1, 2), (0, 2, 3)]))
    assert tinvalidate.validate(mesh, rules={"select": ["T"]}).check("T301").status == "pass"


def test_text_output_keeps_brackets_in_messages():
    import handmade as hm

    from tinvalidate import validate
    from tinvalidate.render.text import render

    r = validate(hm.square(), rules={"select": ["S101"]})
    r.layers[0].checks[0].message = "install with pip install 'tinvalidate[geometry]'"
    assert "tinvalidate[geometry]" in render(r)
