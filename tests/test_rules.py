"""Rule files: strict schema with file:line errors and suggestions, extends, selection."""

from __future__ import annotations

import json

import handmade as hm
import jsonschema
import pytest
from conftest import run_cli

from tinvalidate import load_rules, validate
from tinvalidate.errors import InputError


def write(tmp_path, text, name="r.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("text,line,needle", [
    ("name: x\nselekt: [S]\n", 2, "did you mean 'select'"),
    ("checks:\n  T301: {severity: fatal}\n", 2, "severity"),
    ("checks:\n  euler-residal: {}\n", 2, "did you mean 'euler-residual'"),
    ("checks:\n  T399: {}\n", 2, "unknown check 'T399'"),
    ("select: [S, M]\nignore: [S1O5]\n", 2, "unknown check code"),
    ("expected: {chi: 1, holez: 2}\n", 1, "did you mean 'holes'"),
    ("max_findings: many\n", 1, "max_findings"),
    ("name: [unclosed\n", 2, "invalid YAML"),
    ("- just\n- a list\n", 1, "mapping"),
    ("checks:\n  S101:\n    enabled: yes please\n", 3, "enabled"),
])
def test_bad_rule_files_name_file_line_and_fix(tmp_path, text, line, needle):
    p = write(tmp_path, text)
    with pytest.raises(InputError) as ei:
        load_rules(str(p))
    msg = ei.value.one_line()
    assert msg.startswith(f"{p}:{line}: "), msg
    assert needle in msg and "\n" not in msg


def test_unknown_param_of_a_check_suggests_the_param(tmp_path):
    from tinvalidate.checks.base import CheckParams
    from tinvalidate.checks.registry import all_checks

    code, cls = next((c, k) for c, k in all_checks().items()
                     if k.Params is not CheckParams and k.Params.model_fields)
    field = next(iter(cls.Params.model_fields))
    p = write(tmp_path, f"checks:\n  {code}:\n    {field}x: 1\n")
    with pytest.raises(InputError) as ei:
        load_rules(str(p))
    assert f"did you mean '{field}'" in str(ei.value) and f"{p}:3:" in str(ei.value)


def test_extends_inherits_and_overrides(tmp_path):
    write(tmp_path, "extends: strict\nignore: [S105]\nchecks:\n  T301: {severity: warning}\n",
          "mine.yaml")
    rs = load_rules(str(tmp_path / "mine.yaml"))
    assert rs.name == "mine" and "X" in rs.select
    assert not rs.checks["S105"].enabled and rs.checks["S104"].enabled
    assert rs.checks["T301"].severity.value == "warning"
    assert rs.checks["T302"].severity.value == "error"


def test_circular_extends_is_an_error(tmp_path):
    write(tmp_path, "extends: b.yaml\n", "a.yaml")
    write(tmp_path, "extends: a.yaml\n", "b.yaml")
    with pytest.raises(InputError, match="circular"):
        load_rules(str(tmp_path / "a.yaml"))


def test_builtin_names_and_paths_resolve_the_same():
    a, b = load_rules("strict"), load_rules("strict.yaml")
    assert a.enabled_checks() == b.enabled_checks() and a.sha256 == b.sha256


def test_selection_by_prefix_name_and_layer():
    rs = load_rules({"select": ["S1", "non-manifold-edge", "T"], "ignore": ["S105"]})
    on = set(rs.enabled_checks())
    assert {"S101", "S104", "M201", "T301", "T304"} <= on
    assert "S105" not in on and "M202" not in on


def test_severities_by_layer_and_check_setting_wins():
    rs = load_rules({"severities": {"T": "info"}, "checks": {"T301": {"severity": "error"}}})
    assert rs.checks["T302"].severity.value == "info"
    assert rs.checks["T301"].severity.value == "error"


def test_warning_severity_failure_does_not_fail_the_gate():
    r = validate(hm.annulus(), rules={"severities": {"T": "warning"}, "select": ["S", "M", "T"]})
    assert r.ok and r.summary.warnings == 2 and r.summary.errors == 0


def test_enabled_false_in_file_but_cli_select_wins():
    rules = {"select": ["S"], "checks": {"S104": {"enabled": False}}}
    assert "S104" not in load_rules(rules).enabled_checks()
    assert "S104" in load_rules(rules, select=["S104"]).enabled_checks()


def test_rule_schema_validates_builtin_files_and_rejects_typos():
    import yaml

    from tinvalidate.rules import rule_file_schema, rules_dir

    schema = rule_file_schema()
    for p in sorted(rules_dir().glob("*.yaml")):
        jsonschema.validate(yaml.safe_load(p.read_text()), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"checks": {"T301": {"severty": "error"}}}, schema)


def test_rules_commands():
    code, out, _ = run_cli("rules", "list")
    assert code == 0 and {"default", "strict", "lenient"} <= {ln.split()[0] for ln in
                                                             out.splitlines()}
    code, out, _ = run_cli("rules", "show", "strict")
    assert code == 0 and "extends: default" in out
    code, out, _ = run_cli("rules", "schema")
    assert code == 0 and "checks" in json.loads(out)["properties"]
    code, out, _ = run_cli("checks")
    lines = out.splitlines()
    assert code == 0 and any(ln.startswith("T301  euler-residual") for ln in lines)
