"""One description of a finding in every human-facing renderer: the same words, line,
coordinates and rounded value with its unit in text, JUnit and GitHub; element/node for model
formats, face/vertex for surface formats; full precision stays in the JSON report."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from tinvalidate import read_mesh, validate
from tinvalidate.render import render
from tinvalidate.render.describe import coordinate, number, value, words

# a sliver: (0, 0), (1, 0), (0.5, 0.01) has two angles of atan(0.01 / 0.5) and one of 180
# minus twice that (closed form), and a well-shaped element beside it
ANGLE = math.degrees(math.atan(0.01 / 0.5))


def _fort14(tmp_path: Path) -> Path:
    p = tmp_path / "sliver.14"
    p.write_text("sliver\n2 4\n1 0 0 1\n2 1 0 1\n3 0.5 0.01 1\n4 0.5 -1 1\n"
                 "1 3 1 2 3\n2 3 1 4 2\n")
    return p


def _off(tmp_path: Path) -> Path:
    p = tmp_path / "sliver.off"
    p.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n0.5 0.01 0\n0.5 -1 0\n3 0 1 2\n3 0 3 1\n")
    return p


def _listed(text: str) -> list[str]:
    return [ln.strip()[2:] for ln in text.splitlines() if ln.strip().startswith("- ")]


def test_same_finding_same_words_in_text_junit_and_github(tmp_path: Path):
    mesh = read_mesh(_fort14(tmp_path))
    report = validate(mesh, select=["G401", "G403"])
    want_min = f"element 1 (line 7) at (0.5, 0.003) value {ANGLE:.2f}°"
    want_max = f"element 1 (line 7) at (0.5, 0.003) value {180 - 2 * ANGLE:.2f}°"
    assert want_min == "element 1 (line 7) at (0.5, 0.003) value 1.15°"
    text = render("text", report, mesh=mesh)
    assert _listed(text) == [want_min, want_max]
    junit = render("junit", report, mesh=mesh)
    assert f"  - {want_min}" in junit and f"  - {want_max}" in junit
    gh = render("github", report, mesh=mesh)
    assert f"%0A- {want_min}" in gh and f"%0A- {want_max}" in gh
    # the message column speaks of elements too; the JSON keeps the check's own words
    assert "1 element below 10° (min 1.15°)" in text
    doc = json.loads(report.to_json())
    g401 = doc["layers"][0]["checks"][0]
    assert g401["message"] == "1 face below 10° (min 1.15°)"
    # ... and full precision: the float32 angle, not the rounded one
    v = g401["findings"][0]["value"]
    assert v != round(v, 2) and abs(v - ANGLE) < 1e-4


def test_surface_formats_keep_face_and_vertex(tmp_path: Path):
    mesh = read_mesh(_off(tmp_path))
    report = validate(mesh, select=["G401"])
    text = render("text", report, mesh=mesh)
    assert _listed(text) == [f"face 0 (line 7) at (0.5, 0.003) value {ANGLE:.2f}°"]
    assert "1 face below 10° (min 1.15°)" in text


def test_no_float_noise_in_human_renderers():
    mesh = read_mesh("sample:jacksboro?stride=8")
    report = validate(mesh, "strict", max_findings=5)
    noise = re.compile(r"\d\.\d{7,}")  # 8.619195938110352 and the like
    for fmt in ("text", "junit", "github"):
        out = render(fmt, report, mesh=mesh)
        assert not noise.search(out), (fmt, noise.search(out))


@pytest.mark.parametrize(("code", "v", "want"), [
    ("G401", 8.619195938110352, "8.62°"), ("G403", 177.1414031982422, "177.14°"),
    ("G405", -16635.2265625, "-16640 m²"), ("G407", 99.9651107788086, "×99.97"),
    ("M201", 3, "3"), ("T302", 504.0, "504"), ("R802", 0.123456, "0.123 m"),
    ("R801", 0.50213, "0.5021"), ("X999", 0.1234567891, "0.123457"), ("G401", "inf", "inf"),
    ("B708", 0.000123456, "0.0001235 m"), ("T303", 1234567.0, "1235000 m²"),
])
def test_values_round_to_what_they_mean(code, v, want):
    assert value(code, v) == want


def test_coordinates_one_precision_by_kind():
    class R:  # the two fields coordinate() reads
        class input:  # noqa: N801
            coordinates = "geographic"
    assert coordinate(-75.123456789, R) == "-75.123457"
    R.input.coordinates = "projected"
    assert coordinate(505000.123456, R) == "505000.123" and coordinate(5.0, R) == "5"
    assert number(2.0) == "2" and number(1 / 3) == "0.333333"


def test_words_only_for_model_formats():
    class R:
        class input:  # noqa: N801
            format = "adcirc"
    assert words("2 faces with a repeated vertex index; surface vertices", R) == \
        "2 elements with a repeated node index; surface nodes"
    R.input.format = "ply"
    assert words("2 faces", R) == "2 faces"
