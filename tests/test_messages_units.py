"""Numbers in check messages: rounded to what they mean, with their units, and counts in the
singular or plural (issue 18). Each mesh is built by hand with its answers known in closed
form; the messages are asserted as exact strings, once in projected metres and once in
lon/lat, and the renderers' lines for the same findings too."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from test_model_semantics import two_pieces

from tinvalidate import TriMesh, read_mesh, validate
from tinvalidate.render import render
from tinvalidate.units import count, length, seconds, sig, singular

PROJECTED = {"coordinates": "projected"}
GEOGRAPHIC = {"coordinates": "geographic"}


def messages(report) -> dict[str, str]:
    return {c.code: c.message for c in report.all_checks()}


def placed(vertices, faces, scale: float, at: tuple[float, float], **kw) -> TriMesh:
    v = np.array(vertices, float)
    v[:, :2] = v[:, :2] * scale + np.array(at)
    return TriMesh(v, faces, **kw)


# --- the formatting rules themselves ----------------------------------------------------------
@pytest.mark.parametrize(("x", "want"), [
    (1234.5678, "1235"), (0.000123456, "0.0001235"), (9.99996, "10"), (-16635.2265625, "-16640"),
    (2.0, "2"), (1e-9, "1.000e-09"), (0.010000000000000106, "0.01"), (123456789.0, "123500000"),
])
def test_four_significant_digits_without_float_noise(x, want):
    assert sig(x) == want


def test_counts_name_one_finding_in_the_singular():
    assert count(1, "boundary edge") == "1 boundary edge"
    assert count(2, "boundary edge") == "2 boundary edges"
    assert count(0, "orphan vertex", "orphan vertices") == "0 orphan vertices"
    assert singular("interior edges with both faces in the same direction") == \
        "interior edge with both faces in the same direction"
    assert singular("zero-area boundary loops (hanging nodes)") == \
        "zero-area boundary loop (hanging nodes)"
    assert length(30.0, "deg") == "30 deg"


def test_time_step_bounds_round_towards_their_safe_side():
    # 0.5 * 100 / sqrt(9.81 * 20) = 3.5696...: never written above the largest stable dt
    assert seconds(3.569607, "down") == "3.569 s" and seconds(3.569607, "up") == "3.57 s"
    assert seconds(3.569607) == "3.57 s"


# --- S, M: counts -------------------------------------------------------------------------------
def test_structure_and_manifold_counts():
    sq = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    one = TriMesh(np.array([*sq, [5, 5, 0]], float), [[0, 1, 2], [0, 2, 3]])
    two = TriMesh(np.array([*sq, [5, 5, 0], [6, 5, 0]], float), [[0, 1, 2], [0, 2, 3]])
    assert messages(validate(one, select=["S104"]))["S104"] == "1 orphan vertex"
    assert messages(validate(two, select=["S104"]))["S104"] == "2 orphan vertices"
    dup = TriMesh(np.array(sq[:3], float), [[0, 1, 2], [1, 2, 0]])
    assert messages(validate(dup, select=["S103"]))["S103"] == "1 duplicate face"
    bowtie = TriMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float),
                     [[0, 1, 2], [0, 3, 4]])
    m = messages(validate(bowtie, select=["M"]))
    assert m["M201"] == "no edges with more than two faces"
    assert m["M202"] == "1 vertex where several fans meet"
    assert m["M204"] == "1 pinched boundary vertex, 0 open loops"
    square = TriMesh(np.array(sq, float), [[0, 1, 2], [0, 2, 3]])
    assert messages(validate(square, select=["M204"]))["M204"] == \
        "1 boundary loop, all closed and simple"


# --- T: the hole's perimeter and area in the file's units ---
RING_V = [(0, 0, 0), (3, 0, 0), (3, 3, 0), (0, 3, 0), (1, 1, 0), (2, 1, 0), (2, 2, 0), (1, 2, 0)]
RING_F = [(0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]


@pytest.mark.parametrize(("scale", "at", "geometry", "note", "value"), [
    # a 100 m square hole: 4 sides of 100 m, 10 000 m²
    (100.0, (500000.0, 4100000.0), PROJECTED,
     "hole: 4 boundary vertices, perimeter 400 m, area 10000 m²", "10000 m²"),
    # a 0.1-degree square hole measured in raw lon/lat: 0.4 deg round, 0.01 deg² (the float
    # sum is 0.010000000000000106)
    (0.1, (10.0, 40.0), GEOGRAPHIC,
     "hole: 4 boundary vertices, perimeter 0.4 deg, area 0.01 deg²", "0.01 deg²"),
])
def test_t303_hole_perimeter_and_area_with_units(scale, at, geometry, note, value):
    mesh = placed(RING_V, RING_F, scale, at)
    rep = validate(mesh, select=["T303"], expected={"holes": 0}, geometry=geometry)
    c = rep.check("T303")
    assert c.message == "1 hole, expected 0 (cli)"
    (f,) = c.findings
    assert f.note == note
    assert f.value == pytest.approx(scale * scale)  # full precision in the JSON
    ctr = "(500150, 4100150)" if geometry is PROJECTED else "(10.15, 40.15)"
    line = f"loop 4,5,6,7 at {ctr} value {value} {note}"
    assert f"- {line} " in " ".join(render("text", rep, mesh=mesh).split())  # text wraps
    assert f"  - {line}" in render("junit", rep, mesh=mesh)
    assert f"%0A- {line}" in render("github", rep, mesh=mesh)


def test_t302_components_with_bounding_boxes_at_coordinate_precision():
    two = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (3, 0, 0), (4, 0, 0), (3, 1, 0)]
    faces = [(0, 1, 2), (3, 4, 5)]
    mesh = placed(two, faces, 1000.0, (500000.1234567, 4100000.0))
    c = validate(mesh, select=["T302"], expected={"components": 1},
                 geometry=PROJECTED).check("T302")
    assert c.message == "2 components, expected 1 (cli)"
    assert [f.note for f in c.findings] == [
        "component of 1 face, bbox (500000.123, 4100000)-(501000.123, 4101000), face 0",
        "component of 1 face, bbox (503000.123, 4100000)-(504000.123, 4101000), face 1"]
    geo = placed(two, faces, 0.01, (-75.123456789, 40.0))
    c = validate(geo, select=["T302"], expected={"components": 1},
                 geometry=GEOGRAPHIC).check("T302")
    assert c.findings[0].note == ("component of 1 face, bbox (-75.123457, 40)-(-75.113457, "
                                  "40.01), face 0")


# --- G: angles to 0.01°, q and ratios to 4 significant digits ---
SLIVER = [(0, 0, 0), (10, 0, 0), (5, 0.2, 0)]
MIN_DEG = math.degrees(math.atan(0.2 / 5))  # 2.2906°
Q = 4 * math.sqrt(3) * 1.0 / (100 + 2 * 25.04)  # area 1, squared sides 100, 25.04, 25.04


@pytest.mark.parametrize(("scale", "at", "geometry"), [
    (1.0, (0.0, 0.0), PROJECTED),
    # 0.001 degree at the equator: lon/lat is conformal there, the angles are the plane's
    (0.001, (0.0, 0.0), GEOGRAPHIC),
])
def test_shape_messages(scale, at, geometry):
    assert f"{MIN_DEG:.2f} {180 - 2 * MIN_DEG:.2f} {Q:.4g}" == "2.29 175.42 0.04616"
    mesh = placed(SLIVER, [(0, 1, 2)], scale, at, source="sliver.14")
    rep = validate(mesh, select=["G401", "G402", "G403"], geometry=geometry)
    m = messages(rep)
    assert m["G401"] == "1 face below 10° (min 2.29°)"
    assert m["G403"] == "1 face above 150° (max 175.42°)"
    assert m["G402"] == "1 face below 0.3 (min 0.04616)"
    assert rep.check("G401").findings[0].value != round(MIN_DEG, 2)  # JSON: full precision
    text = render("text", rep, mesh=mesh)
    assert "value 2.29°" in text and "value 175.42°" in text and "value 0.04616" in text


def test_area_ratio_message():
    # areas 0.5 and 9.5 (closed form): each face is 19 times the other or its inverse
    mesh = TriMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [10, 10, 0]], float),
                   [[0, 1, 2], [1, 3, 2]])
    c = validate(mesh, select=["G407"], geometry=PROJECTED).check("G407")
    assert c.message == "2 faces differ from a neighbour by more than ×2 in area (max ×19)"
    assert "value ×19" in render("text", validate(mesh, select=["G407"]), mesh=mesh)
    flat = TriMesh(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float),
                   [[0, 1, 2], [0, 2, 3]])
    assert messages(validate(flat, select=["G407"]))["G407"] == \
        "neighbour area ratio at most ×1"


# --- R: depths in metres to a millimetre, fractions in percent -----------------------------------
@pytest.mark.parametrize(("z", "want"), [
    ([-5, -5, -5, 0.25], "1 dry node (depth <= 0 m) but wetting/drying is off (min depth "
                         "-0.25 m, 1 of 4 nodes dry (25%))"),
    ([-5, -5, 1.5, 0.25], "2 dry nodes (depth <= 0 m) but wetting/drying is off (min depth "
                          "-1.5 m, 2 of 4 nodes dry (50%))"),
])
def test_depth_message(z, want):
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    v[:, 2] = z  # depth = -z, positive down
    mesh = TriMesh(v, [[0, 1, 2], [0, 2, 3]], source="basin.14")
    rep = validate(mesh, select=["R802"])
    assert rep.check("R802").message == want
    assert "vertex 3 at (0, 1) value -0.25 m" in render("text", rep, mesh=mesh)


# --- B: pair distances in the file's units -------------------------------------------------------
ADCIRC_SAYS = "ADCIRC computes the weir or periodic flux between the wrong nodes"


@pytest.mark.parametrize(("geometry", "unit"), [(PROJECTED, "m"), (GEOGRAPHIC, "deg")])
def test_b708_pair_distance_with_its_unit(tmp_path: Path, geometry, unit):
    # the right piece 30 units right of the left one: each weir pair spans exactly 30
    mesh = read_mesh(two_pieces(tmp_path / "far.14", gap=30.0))
    rep = validate(mesh, "adcirc", geometry=geometry)
    c = rep.check("B708")
    assert c.message == f"{ADCIRC_SAYS}; 3 of 3 barrier/periodic pairs are wrong"
    assert c.findings[0].note == (f"land boundary 4 (IBTYPE 24): pair 3-10 spans 30 {unit}, "
                                  "more than max_span times the boundary spacing there")
    # node 3 is on line 5 (title, counts, nodes 1 and 2 before it)
    assert f"node 3 (line 5) at (2, 0) value 30 {unit}" in render("text", rep, mesh=mesh)


def test_b708_one_wrong_pair_in_the_singular(tmp_path: Path):
    selfp = ["3 10 1.5 1.0 1.0", "6 6 1.5 1.0 1.0", "9 16 1.5 1.0 1.0"]
    mesh = read_mesh(two_pieces(tmp_path / "self.14", weir=selfp))
    assert validate(mesh, "adcirc").check("B708").message == \
        f"{ADCIRC_SAYS}; 1 of 3 barrier/periodic pairs is wrong"


def test_overlap_certificate_names_one_loop_in_the_singular():
    square = TriMesh(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float),
                     [[0, 1, 2], [0, 2, 3]])
    assert messages(validate(square, select=["G406"], geometry=PROJECTED))["G406"] == (
        "plan view is an embedding: consistently oriented faces inside 1 simple boundary "
        "loop: every plan point is covered at most once")
    ring = placed(RING_V, RING_F, 100.0, (500000.0, 4100000.0))
    assert messages(validate(ring, select=["G406"], geometry=PROJECTED))["G406"] == (
        "plan view is an embedding: consistently oriented faces inside 2 simple, disjoint "
        "boundary loops: every plan point is covered at most once")
    assert messages(validate(square, select=["G406"], geometry=GEOGRAPHIC))["G406"] == (
        "no two faces overlap: consistently oriented faces on the sphere, inside 1 simple "
        "boundary loop: every point of the sphere is covered at most once")
