"""Model-readiness layer (R8xx): hand-made meshes with closed-form answers, real ADCIRC grids
checked against formulas written out here (own fort.14 parsing, plain-Python edge sets and
math.* distances), and the rule-file / command-line plumbing."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest
from conftest import run_cli

from tinvalidate import TriMesh, validate
from tinvalidate.errors import InputError
from tinvalidate.triangulate import grid_tin

G = 9.81
R_ADCIRC = 6378206.4


def _rules(**checks) -> dict:
    return {"extends": "default", "select": ["R"], "checks": checks}


def basin(nr: int = 5, nc: int = 6, spacing: float = 100.0, depth=20.0,
          labels: bool = True) -> TriMesh:
    """A uniform grid of ``spacing`` (projected metres), main diagonals, depth ``depth``
    (a constant or an (nr, nc) array; fort.14 sign: positive down, so z = -depth)."""
    d = np.broadcast_to(np.asarray(depth, float), (nr, nc))
    v, f = grid_tin(-d, np.arange(nc) * spacing, (np.arange(nr) * spacing)[::-1], "main")
    vl = np.arange(len(v)) + 101 if labels else None
    fl = np.arange(len(f)) + 7 if labels else None
    return TriMesh(v, f, vertex_labels=vl, face_labels=fl, coordinates="projected")


# --- R801 courant ---------------------------------------------------------------------------
def test_courant_uniform_basin_closed_form():
    # every node has an axis-parallel edge of length L, so dx = L and C = dt sqrt(gH) / L
    L, H, dt = 100.0, 20.0, 10.0
    mesh = basin(spacing=L, depth=H)
    rep = validate(mesh, _rules(), dt=dt)
    c = rep.check("R801")
    expected = dt * math.sqrt(G * H) / L  # 1.40071...
    assert c.status == "fail"
    assert c.finding_count == mesh.n_vertices == 30
    assert {f.label for f in c.findings} == set(range(101, 131))
    for f in c.findings:
        assert f.value == pytest.approx(expected, rel=1e-15)
        assert f.extra["dx_file_units"] == L
        assert f.extra["depth_used_m"] == H
    assert c.measured["max"] == pytest.approx(expected, rel=1e-15)
    assert c.measured["largest_stable_dt_s"] == pytest.approx(0.5 * L / math.sqrt(G * H),
                                                              rel=1e-15)
    # 0.5 * 100 / sqrt(9.81 * 20) = 3.569607...: written to 4 digits, rounded down (a dt
    # written above the largest stable one would fail)
    assert "largest stable dt = 3.569 s" in c.message
    assert c.message == ("30 nodes above C = 0.5 (C 1.401..1.401 at dt = 10 s; largest "
                         "stable dt = 3.569 s)")


def test_courant_largest_dt_is_where_it_just_passes():
    mesh = basin(spacing=37.0, depth=13.7)
    r0 = validate(mesh, _rules(), dt=1.0).check("R801")
    dt_max = r0.measured["largest_stable_dt_s"]
    assert dt_max == pytest.approx(0.5 * 37.0 / math.sqrt(G * 13.7), rel=1e-15)
    at = validate(mesh, _rules(), dt=dt_max).check("R801")
    above = validate(mesh, _rules(), dt=math.nextafter(dt_max, math.inf)).check("R801")
    assert at.status == "pass" and at.finding_count == 0
    assert above.status == "fail" and above.finding_count == mesh.n_vertices


def test_courant_velocity_amplitude_and_clipped_dry_nodes():
    L, dt, u, a, h0 = 50.0, 2.0, 1.5, 1.0, 2.0
    depth = np.full((4, 4), 30.0)
    depth[0, 0] = -3.0  # a dry node: clipped to h0
    mesh = basin(4, 4, L, depth)
    rep = validate(mesh, _rules(R801={"c_max": 0.01, "velocity_m_s": u, "amplitude_m": a,
                                      "min_depth_m": h0}), dt=dt)
    c = rep.check("R801")
    by_label = {f.label: f.value for f in c.findings}
    assert len(by_label) == 16
    def closed(h):
        return dt * (math.sqrt(G * h) + u + a * math.sqrt(G / h)) / L
    assert by_label[101] == pytest.approx(closed(h0), rel=1e-14)
    assert by_label[102] == pytest.approx(closed(30.0), rel=1e-14)


def test_courant_schism_lower_bound_and_smallest_dt():
    mesh = basin(spacing=200.0, depth=5.0)
    rules = _rules(R801={"c_max": None, "c_min": 0.4})
    low = validate(mesh, rules, dt=1.0).check("R801")
    assert low.status == "fail" and low.finding_count == mesh.n_vertices
    dt_min = low.measured["smallest_accurate_dt_s"]
    assert dt_min == pytest.approx(0.4 * 200.0 / math.sqrt(G * 5.0), rel=1e-15)
    assert validate(mesh, rules, dt=dt_min).check("R801").status == "pass"
    assert validate(mesh, rules, dt=math.nextafter(dt_min, 0)).check("R801").status == "fail"


def test_courant_skipped_without_dt_with_the_bound_in_the_reason():
    rep = validate(basin(), _rules())
    c = rep.check("R801")
    assert c.status == "skipped"
    assert c.reason.startswith("no time step given")
    assert "largest_stable_dt_s = 3.569 s" in c.reason


def test_courant_geographic_uses_great_circle_on_adcirc_sphere():
    # lon/lat grid, spacing d degrees: the north-south edge is R*d (radians) long, the
    # east-west edge at latitude phi is 2R asin(cos(phi) sin(d/2)); dx = the shorter
    d = 0.01
    lons = -72.0 + d * np.arange(5)
    lats = 40.0 + d * np.arange(4)[::-1]
    lo, la = np.meshgrid(lons, lats)
    v = np.column_stack([lo.ravel(), la.ravel(), np.full(lo.size, -10.0)])
    from tinvalidate.triangulate import grid_faces
    f = grid_faces((4, 5), np.ones((3, 4), bool))
    mesh = TriMesh(v, f, coordinates="geographic")
    dt = 5.0
    c = validate(mesh, _rules(R801={"c_max": 0.01}), dt=dt).check("R801")
    assert c.finding_count == 20
    rad = math.radians(d)
    for fd in c.findings:
        phi = math.radians(fd.coordinates[0][1])
        dx = min(R_ADCIRC * rad, 2 * R_ADCIRC * math.asin(math.cos(phi) * math.sin(rad / 2)))
        assert fd.extra["dx_m"] == pytest.approx(dx, rel=1e-9)
        assert fd.value == pytest.approx(dt * math.sqrt(G * 10.0) / dx, rel=1e-9)
    assert c.measured["length_unit"] == "m"


# --- R802 depth ------------------------------------------------------------------------------
def test_depth_dry_nodes_with_and_without_wetting_drying():
    depth = np.full((4, 5), 8.0)
    depth[0, :2] = [-1.5, 0.0]  # two dry nodes: above and at the datum
    depth[3, 4] = 0.5
    mesh = basin(4, 5, 10.0, depth)
    off = validate(mesh, _rules()).check("R802")
    assert off.status == "fail"
    assert [f.label for f in off.findings] == [101, 102]  # shallowest first
    assert [f.value for f in off.findings] == [-1.5, 0.0]
    assert off.measured["dry_nodes"] == 2 and off.measured["dry_fraction"] == 2 / 20
    assert off.measured["min"] == -1.5
    on = validate(mesh, _rules(R802={"wetting_drying": True})).check("R802")
    assert on.status == "pass" and on.finding_count == 0
    capped = validate(mesh, _rules(R802={"wetting_drying": True, "max_dry_fraction": 0.05,
                                         "min_depth_m": 1.0})).check("R802")
    assert capped.status == "fail" and [f.label for f in capped.findings] == [101, 102, 120]


# --- R803 bathymetric slope --------------------------------------------------------------------
def test_slope_linear_ramp_closed_form():
    # h = a + b x on a grid of spacing L: |grad h| = b on every face, longest edge L sqrt(2),
    # mean depth = a + b * x_centroid, so ratio = b L sqrt(2) / (a + b x_c)
    L, a, b = 100.0, 60.0, 0.5
    nr, nc = 4, 8
    x = np.arange(nc) * L
    mesh = basin(nr, nc, L, np.tile(a + b * x, (nr, 1)))
    R = 30.0
    limit = 2 * math.pi / R
    rep = validate(mesh, _rules(R803={"slope_nodes": R, "min_depth_m": 0.0}))
    c = rep.check("R803")
    v, f = mesh.vertices, mesh.faces
    xc = v[f, 0].mean(axis=1)
    ratio = b * L * math.sqrt(2) / (a + b * xc)
    want = set((np.flatnonzero(ratio > limit) + 7).tolist())
    assert 0 < len(want) < len(f)
    assert {fd.label for fd in c.findings} == want and c.finding_count == len(want)
    for fd in c.findings:
        assert fd.value == pytest.approx(ratio[fd.index], rel=1e-12)
        assert fd.extra["gradient"] == pytest.approx(b, rel=1e-12)
    deep = validate(mesh, _rules(R803={"slope_nodes": R, "min_depth_m": 200.0})).check("R803")
    assert deep.measured["faces_measured"] == int(np.sum(v[f, 2].mean(axis=1) < -200.0))


def test_slope_constant_depth_is_zero():
    c = validate(basin(depth=80.0), _rules()).check("R803")
    assert c.status == "pass" and c.measured["max"] == 0.0 and c.measured["count"] == 40


# --- R804 wave resolution ----------------------------------------------------------------------
def test_wave_resolution_closed_form():
    L, H = 500.0, 3.0
    mesh = basin(spacing=L, depth=H)
    T = 12.42 * 3600
    ratio = T * math.sqrt(G * H) / (L * math.sqrt(2))  # 484.6...
    below = validate(mesh, _rules(R804={"min_ratio": ratio * (1 + 1e-9)})).check("R804")
    above = validate(mesh, _rules(R804={"min_ratio": ratio * (1 - 1e-9)})).check("R804")
    assert below.finding_count == mesh.n_faces and above.finding_count == 0
    assert below.findings[0].value == pytest.approx(ratio, rel=1e-13)
    assert below.findings[0].extra["wavelength_m"] == pytest.approx(T * math.sqrt(G * H),
                                                                   rel=1e-13)


# --- R805 node valence -------------------------------------------------------------------------
def test_valence_fan_and_centroid_split():
    n = 12  # a closed fan: the centre is interior with 12 elements, rim nodes have 2
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = np.vstack([[0, 0, -5], np.column_stack([np.cos(ang), np.sin(ang), np.full(n, -5)])])
    # and a triangle split at its centroid (interior node with 3 elements), off to the side
    v = np.vstack([v, [[5, 0, -5], [7, 0, -5], [6, 2, -5], [6, 2 / 3, -5]]])
    f = [(0, 1 + i, 1 + (i + 1) % n) for i in range(n)]
    f += [(13, 14, 16), (14, 15, 16), (15, 13, 16)]
    mesh = TriMesh(v, f, vertex_labels=np.arange(len(v)) * 10, coordinates="projected")
    c = validate(mesh, _rules()).check("R805")
    assert [(fd.label, fd.value, fd.note) for fd in c.findings] == [
        (0, 12, "interior"), (160, 3, "interior")]
    assert c.data["histogram"]["counts"][:4] == [0, 15, 1, 0]  # 12 rim + 3 corners have 2
    assert c.measured["histogram"] == {"2": 15, "3": 1, "12": 1}


# --- R806 coordinate precision -----------------------------------------------------------------
def _orient(p, q, r) -> int:
    d = (Fraction(q[0]) - Fraction(p[0])) * (Fraction(r[1]) - Fraction(p[1])) - \
        (Fraction(q[1]) - Fraction(p[1])) * (Fraction(r[0]) - Fraction(p[0]))
    return (d > 0) - (d < 0)


def test_precision_rounding_brute_force():
    x0 = 500000.0
    v = np.array([[x0, 0, -1], [x0 + 1, 0, -1], [x0 + 0.5, 0.04, -1],  # flattens at 1 decimal
                  [x0 + 0.01, 1, -1], [x0, 1, -1], [x0 + 1, 1, -1]])  # 3, 4 coincide in f32
    f = [(0, 1, 2), (0, 3, 4), (1, 5, 3), (0, 2, 3)]
    mesh = TriMesh(v, f, vertex_labels=np.arange(6) + 1, face_labels=np.arange(4) + 1,
                   coordinates="projected")
    c = validate(mesh, _rules(R806={"decimals": 1})).check("R806")
    # brute force: round each way, compare orientations exactly and positions
    want_faces, want_nodes = set(), set()
    for rounder in (lambda t: round(t, 1), lambda t: float(np.float32(t))):
        pts = [(rounder(a), rounder(b)) for a, b, _ in v.tolist()]
        for k, (i, j, m) in enumerate(f):
            if _orient(pts[i], pts[j], pts[m]) != _orient(v[i], v[j], v[m]):
                want_faces.add(k + 1)
        for i in range(6):
            for j in range(6):
                if i != j and pts[i] == pts[j] and tuple(v[i, :2]) != tuple(v[j, :2]):
                    want_nodes.add(i + 1)
    assert want_nodes == {4, 5} and 1 in want_faces
    assert {fd.label for fd in c.findings if fd.kind == "face"} == want_faces
    assert {fd.label for fd in c.findings if fd.kind == "vertex"} == want_nodes
    assert c.status == "fail"


# --- real ADCIRC grids: independent formulas -------------------------------------------------
def _read14(path):
    """Nodes {label: (x, y, depth)} and elements [(n1, n2, n3)] by plain line splitting."""
    lines = path.read_text().splitlines()
    ne, nn = (int(t) for t in lines[1].split()[:2])
    nodes = {}
    for ln in lines[2:2 + nn]:
        t = ln.split()
        nodes[int(t[0])] = (float(t[1]), float(t[2]), float(t[3]))
    elems = [tuple(int(t) for t in ln.split()[2:5]) for ln in lines[2 + nn:2 + nn + ne]]
    return nodes, elems, lines[2:2 + nn]


def _node_min_edge(nodes, elems, geographic):
    edges = {tuple(sorted(p)) for e in elems for p in ((e[0], e[1]), (e[1], e[2]),
                                                        (e[2], e[0]))}
    best: dict[int, float] = {}
    for a, b in edges:
        (x1, y1, _), (x2, y2, _) = nodes[a], nodes[b]
        if geographic:  # 3-D chord on the sphere, then the arc: not the haversine
            p = [(math.cos(math.radians(yy)) * math.cos(math.radians(xx)),
                  math.cos(math.radians(yy)) * math.sin(math.radians(xx)),
                  math.sin(math.radians(yy))) for xx, yy in ((x1, y1), (x2, y2))]
            d = 2 * R_ADCIRC * math.asin(min(1.0, math.dist(p[0], p[1]) / 2))
        else:
            d = math.dist((x1, y1), (x2, y2))
        for n in (a, b):
            best[n] = min(best.get(n, math.inf), d)
    return best


@pytest.mark.parametrize("name, geographic, dt", [("shinnecock_inlet.14", True, 2.0),
                                                  ("quarterannular.14", False, 20.0)])
def test_courant_real_grids_against_independent_formula(realdata, name, geographic, dt):
    path = realdata / name
    nodes, elems, _ = _read14(path)
    dx = _node_min_edge(nodes, elems, geographic)
    c_of = {n: dt * math.sqrt(G * max(nodes[n][2], 1.0)) / d for n, d in dx.items()}
    r_min = min(d / math.sqrt(G * max(nodes[n][2], 1.0)) for n, d in dx.items())
    rep = validate(str(path), _rules(R801={"c_max": 0.5}), dt=dt)
    c = rep.check("R801")
    tol = 1e-9 if geographic else 1e-12  # the chord of an 18 m arc keeps ~10 digits
    assert c.measured["max"] == pytest.approx(max(c_of.values()), rel=tol)
    assert c.measured["largest_stable_dt_s"] == pytest.approx(0.5 * r_min, rel=tol)
    above = {n for n, v in c_of.items() if v > 0.5}
    assert {f.label for f in c.findings} == above
    dt_max = c.measured["largest_stable_dt_s"]
    assert validate(str(path), _rules(), dt=dt_max).check("R801").status == "pass"
    assert validate(str(path), _rules(),
                    dt=math.nextafter(dt_max, math.inf)).check("R801").status == "fail"


def test_depth_valence_decimals_real_grid(realdata):
    path = realdata / "shinnecock_inlet.14"
    nodes, elems, node_lines = _read14(path)
    rep = validate(str(path), _rules())
    d = rep.check("R802")
    dry = sorted((n for n, (_, _, h) in nodes.items() if h <= 0), key=lambda n: nodes[n][2])
    assert d.measured["dry_nodes"] == len(dry) == d.finding_count
    assert [f.label for f in d.findings] == dry
    assert d.measured["min"] == min(h for _, _, h in nodes.values())
    per_node: dict[int, int] = {}
    for e in elems:
        for n in e:
            per_node[n] = per_node.get(n, 0) + 1
    hist: dict[str, int] = {}
    for k in per_node.values():
        hist[str(k)] = hist.get(str(k), 0) + 1
    assert rep.check("R805").measured["histogram"] == hist
    decimals = max(len(tok.split(".")[1]) for ln in node_lines for tok in ln.split()[1:3])
    assert rep.check("R806").measured["file_decimals"] == decimals


def test_slope_real_grid_against_independent_formula(realdata):
    path = realdata / "quarterannular.14"
    nodes, elems, _ = _read14(path)
    rep = validate(str(path), _rules(R803={"slope_nodes": 1.0, "min_depth_m": 0.0}))
    c = rep.check("R803")
    ratios = []
    for a, b, m in elems:
        (x1, y1, h1), (x2, y2, h2), (x3, y3, h3) = nodes[a], nodes[b], nodes[m]
        # the plane h = p x + q y + r through the three corners, by Cramer's rule
        det = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
        p = ((h2 - h1) * (y3 - y1) - (h3 - h1) * (y2 - y1)) / det
        q = ((x2 - x1) * (h3 - h1) - (x3 - x1) * (h2 - h1)) / det
        longest = max(math.dist((x1, y1), (x2, y2)), math.dist((x2, y2), (x3, y3)),
                      math.dist((x3, y3), (x1, y1)))
        ratios.append(math.hypot(p, q) * longest / ((h1 + h2 + h3) / 3))
    assert c.measured["max"] == pytest.approx(max(ratios), rel=1e-12)
    assert c.measured["count"] == len(elems)


# --- rule files, command line, renderers -------------------------------------------------------
def test_readiness_block_in_rule_file_and_schema_errors(tmp_path):
    rep = validate(basin(), {"extends": "default", "select": ["R801"],
                             "readiness": {"dt": 10.0, "gravity": 9.81}})
    assert rep.check("R801").status == "fail"
    parent = tmp_path / "parent.yaml"
    parent.write_text("extends: default\nselect: [R801]\nreadiness: {dt: 10.0}\n")
    child = tmp_path / "child.yaml"
    child.write_text(f"extends: {parent}\nreadiness: {{gravity: 9.80665}}\n")
    c = validate(basin(), str(child)).check("R801")
    assert c.measured["dt_s"] == 10.0 and c.measured["gravity_m_s2"] == 9.80665
    assert c.findings[0].value == pytest.approx(10.0 * math.sqrt(9.80665 * 20.0) / 100.0,
                                                rel=1e-15)
    with pytest.raises(InputError, match=r"readiness\.dtt"):
        validate(basin(), {"extends": "default", "readiness": {"dtt": 1}})
    p = tmp_path / "r.yaml"
    p.write_text("extends: default\nreadiness:\n  dt: -1\n")
    with pytest.raises(InputError, match=r"r\.yaml:3"):
        validate(basin(), str(p))


def test_default_rules_keep_r8xx_off_unless_dt_given():
    rep = validate(basin(), "default")
    assert not any(c.code.startswith("R") for c in rep.all_checks())
    rep = validate(basin(), "strict", dt=1.0)
    assert [c.code for c in rep.all_checks() if c.code.startswith("R")] == ["R801"]
    rep = validate(basin(), "default", dt=1.0, ignore=["R801"])
    assert not any(c.code.startswith("R") for c in rep.all_checks())


def test_cli_dt_and_bad_dt(tmp_path):
    mesh = tmp_path / "m.14"
    b = basin(3, 3, 10.0, 4.0, labels=False)
    lines = ["basin", f"{b.n_faces} {b.n_vertices}"]
    lines += [f"{i + 1} {x + 5e5} {y + 4e6} {-z}" for i, (x, y, z) in enumerate(
        b.vertices.tolist())]
    lines += [f"{k + 1} 3 {a + 1} {c + 1} {d + 1}" for k, (a, c, d) in enumerate(
        b.faces.tolist())]
    lines += ["0", "0", "0", "0"]
    mesh.write_text("\n".join(lines) + "\n")
    code, out, err = run_cli("run", str(mesh), "--dt", "100", "-f", "json")
    assert code == 1
    r801 = next(c for layer in json.loads(out)["layers"] for c in layer["checks"]
                if c["code"] == "R801")
    assert r801["status"] == "fail" and r801["measured"]["dt_s"] == 100.0
    for bad in ("0", "nan", "inf", "-1"):
        code, _, err = run_cli("run", str(mesh), "--dt", bad)
        assert code == 2 and "--dt" in err and "Traceback" not in err
    code, out, _ = run_cli("run", str(mesh), "--dt", "0.01", "-q")
    assert code == 0


def test_geojson_and_html_carry_the_values():
    from tinvalidate.render import render

    mesh = basin(spacing=100.0, depth=np.tile(60 + 0.5 * np.arange(6) * 100, (5, 1)))
    rules = _rules(R803={"slope_nodes": 30.0, "min_depth_m": 0.0})
    rep = validate(mesh, rules, dt=10.0, geometry={"crs": "EPSG:32618"})
    gj = json.loads(render("geojson", rep, mesh=mesh))
    r801 = [f for f in gj["features"] if f["properties"]["code"] == "R801"]
    assert len(r801) == 30 and r801[0]["geometry"]["type"] == "Point"
    assert r801[0]["properties"]["extra.courant"] == r801[0]["properties"]["value"] > 0.5
    assert r801[0]["properties"]["extra.dx_file_units"] == 100.0
    r803 = [f for f in gj["features"] if f["properties"]["code"] == "R803"]
    assert r803 and r803[0]["geometry"]["type"] == "Polygon"
    page = render("html", rep, mesh=mesh)
    for fig in ("fig-map-R801", "fig-map-R803", "fig-R801-histogram", "fig-R803-histogram"):
        assert f'id="{fig}"' in page


def test_precision_kernels_match_brute_force_on_random_triangles():
    from tinvalidate import readiness as rd

    rng = np.random.default_rng(1)
    for _ in range(12):
        n = 40
        xy = rng.uniform(0, 1, (n, 2)) * rng.choice([1, 1e-3, 1e5]) + rng.choice([0, 5e5])
        xy[rng.integers(0, n, 8)] = xy[rng.integers(0, n, 8)] + rng.normal(0, 1e-9, (8, 2))
        f = rng.integers(0, n, (120, 3))
        roundings = [rd.Rounding(int(rng.integers(0, 8))), rd.Rounding()]
        rounded = [np.round(xy, roundings[0].decimals), xy.astype(np.float32).astype(float)]
        changes = rd.orientation_changes(xy, f, False, roundings)
        for r, (idx, before, after) in zip(rounded, changes, strict=True):
            want = {k: (_orient(xy[a], xy[b], xy[c]), _orient(r[a], r[b], r[c]))
                    for k, (a, b, c) in enumerate(f)}
            want = {k: ba for k, ba in want.items() if ba[0] != ba[1]}
            got = {int(k): (int(b), int(a)) for k, b, a in zip(idx, before, after, strict=True)}
            assert got == want
        for rnd, r in zip(roundings, rounded, strict=True):
            g = rd.coincident_groups(r)
            for fast in (False, True):  # rounding on the fly gives the same groups
                assert np.array_equal(rd.coincident_groups(xy, rnd, fast=fast), g)
            for i in range(n):
                same = [j for j in range(n) if j != i and tuple(r[j]) == tuple(r[i])]
                assert (g[i] >= 0) == bool(same)
                assert all(g[j] == g[i] for j in same)


def _random_tin(rng, geographic: bool, n: int = 300, m: int = 900):
    """Random triangles over clustered, partly repeated points with depths of both signs
    (lon/lat ones straddle the antimeridian, so some faces wrap)."""
    if geographic:
        xy = np.column_stack([rng.uniform(170, 190, n), rng.uniform(-60, 60, n)])
        xy[:, 0] = (xy[:, 0] + 180) % 360 - 180
    else:
        xy = rng.uniform(0, 1, (n, 2)) * rng.choice([1e-3, 1, 1e5]) + rng.choice([0, 5e5])
    xy[rng.integers(0, n, 20)] = xy[rng.integers(0, n, 20)]  # exact repeats: zero areas
    xy[rng.integers(0, n, 20)] += rng.normal(0, 1e-9, (20, 2))
    # ten nearly collinear triples (third corner just off the midpoint): rounding flips them
    a, b = xy[:10], xy[10:20]
    off = (b - a)[:, ::-1] * np.array([1.0, -1.0]) * rng.choice([1e-7, -1e-7, 0.0], (10, 1))
    xy[20:30] = (a + b) / 2 + off
    z = rng.normal(-20, 30, n)
    f = rng.integers(0, n, (m, 3))
    f[:50, 2] = f[:50, 1]  # repeated corners
    f[50:60] = np.column_stack([np.arange(10), np.arange(10, 20), np.arange(20, 30)])
    return np.column_stack([xy, z]), f


@pytest.mark.parametrize("geographic", [False, True])
def test_readiness_numba_and_numpy_kernels_agree_exactly(geographic):
    """The fused loops used on large meshes give bit-for-bit the numpy answers (without
    numba installed the same loops run as plain Python, so this still compares them)."""
    from tinvalidate import readiness as rd

    rng = np.random.default_rng(7 + geographic)
    for _ in range(6):
        v, f = _random_tin(rng, geographic)
        edges = np.unique(np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]),
                                  axis=1), axis=0)
        lengths = rd.edge_lengths(v, edges, geographic)
        lengths[::97] = np.nan  # NaN propagates through the minimum in both
        with np.errstate(invalid="ignore"):  # three nodes on no edge: inf
            want = rd.min_incident_length(len(v) + 3, edges, lengths, fast=False)
        got = rd.min_incident_length(len(v) + 3, edges, lengths, fast=True)
        assert np.array_equal(want, got, equal_nan=True)
        assert np.isinf(want).sum() > 0 and np.isnan(want).sum() > 0
        vv = np.concatenate([v, np.zeros((3, 3))])
        assert np.array_equal(rd.node_dx(vv, edges, geographic, fast=True),
                              rd.node_dx(vv, edges, geographic, fast=False))
        grid = rd.MapGrid.of(v)
        a = rd.face_field(v, f, geographic, grid, fast=False)
        b = rd.face_field(v, f, geographic, grid, fast=True)
        for name in ("depth", "gradient", "longest", "cell"):
            assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
        assert np.isnan(a.gradient).sum() >= 50
        a.depth[:5] = 0.0  # zero depths with a negative bound: x / 0 as numpy does it
        for lo in (-1.0, 0.0, 25.0):
            with np.errstate(divide="ignore", invalid="ignore"):
                want = [rd.slope_ratio(a, lo, fast=False), rd.wave_ratio(a, 9.81, 3e4, lo,
                                                                         fast=False)]
                got = [rd.slope_ratio(a, lo, fast=True), rd.wave_ratio(a, 9.81, 3e4, lo,
                                                                       fast=True)]
            for (rw, nw), (rg, ng) in zip(want, got, strict=True):
                assert nw == ng and 0 < nw < len(f)
                assert np.array_equal(rw, rg, equal_nan=True)
        px, py = v[:, 0] + rng.normal(0, 1, len(v)), v[:, 1]  # some outside: clipped
        assert np.array_equal(grid.cells(px, py, fast=True), grid.cells(px, py))
        vals = rng.normal(0, 1, len(v))
        vals[::7] = np.nan
        vals[3] = np.inf
        cells = grid.cells(px, py)
        want = grid.maxima(cells, vals)
        got = grid.maxima(cells, vals, fast=True)
        assert np.array_equal(want[0], got[0]) and want[1] == got[1] is True
        assert grid.maxima(cells, vals * np.nan, fast=True)[1] is False
        xy = np.ascontiguousarray(v[:, :2])
        roundings = [rd.Rounding(int(rng.integers(0, 4))), rd.Rounding()]
        rounded = [r.apply(xy) for r in roundings]
        assert np.array_equal(rounded[0], np.round(xy, roundings[0].decimals))
        assert np.array_equal(rounded[1], xy.astype(np.float32).astype(float))
        ca = rd._candidates_numpy(xy[:, 0], xy[:, 1], f, geographic,
                                  [np.maximum(abs(r[:, 0] - xy[:, 0]), abs(r[:, 1] - xy[:, 1]))
                                   for r in rounded])
        assert sum(len(c) for c in ca) > 0
        slow = rd.orientation_changes(xy, f, geographic, roundings, fast=False)
        quick = rd.orientation_changes(v, f, geographic, roundings, fast=True)
        for (i1, b1, a1), (i2, b2, a2) in zip(slow, quick, strict=True):
            assert np.array_equal(i1, i2) and np.array_equal(b1, b2) and np.array_equal(a1, a2)
        assert sum(len(c[0]) for c in slow) > 0
        # the one face pass: the same field, shortest edges and float32 candidates
        a = rd.face_field(v, f, geographic, grid, fast=False)
        for fast in (False, True):
            fp = rd.face_pass(v, f, edges, geographic, grid, fast=fast)
            for name in ("depth", "gradient", "longest", "cell"):
                assert np.array_equal(getattr(fp.field, name), getattr(a, name),
                                      equal_nan=True), name
            assert np.array_equal(fp.node_dx, rd.node_dx(v, edges, geographic, fast=False))
            if not geographic:
                assert np.array_equal(fp.float32_candidates, ca[1])
                given = rd.orientation_changes(v, f, geographic, roundings, fast=fast,
                                               candidates=[None, fp.float32_candidates])
                for (i1, b1, a1), (i2, b2, a2) in zip(slow, given, strict=True):
                    assert np.array_equal(i1, i2) and np.array_equal(a1, a2)
                    assert np.array_equal(b1, b2)
        for d in range(5):  # the file precision, with and without the early-exit loop
            w = np.round(xy, d)
            w[3, 1] = np.nan
            assert rd.written_decimals(w, fast=True) == rd.written_decimals(w, fast=False)
            assert rd.written_decimals(np.column_stack([w, v[:, 2]]), fast=True,
                                       columns=2) == rd.written_decimals(w, fast=False) <= d


def _scattered_mesh(seed: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """A 30 x 40 grid TIN with vertices and faces shuffled (random file order), a NaN depth,
    a face with a repeated index, an exactly collinear face and duplicate coordinates."""
    rng = np.random.default_rng(seed)
    v, f = grid_tin(-rng.uniform(1, 80, (30, 40)), np.arange(40) * 10.0,
                    np.arange(30) * 10.0, "main")
    v[17, 2] = np.nan
    p = rng.permutation(len(v))
    inv = np.empty_like(p)
    inv[p] = np.arange(len(p))
    v, f = v[p], inv[f][rng.permutation(len(f))]
    f = np.vstack([f, [[f[0, 0], f[0, 0], f[0, 1]]]])  # repeated index
    v = np.vstack([v, [[1.0, 1.0, -3.0], [2.0, 2.0, -3.0], [3.0, 3.0, -3.0]]])
    f = np.vstack([f, [[len(v) - 3, len(v) - 2, len(v) - 1]]])  # exactly collinear
    v = np.vstack([v, v[:1]])  # an orphan coinciding with node 0
    return v, f.astype(np.int32)


@pytest.mark.parametrize("seed", [4, 5])
def test_face_pass_on_the_local_copy_is_the_file_order_pass(monkeypatch, seed):
    """The compiled face pass run on the renumbered copy (``local``) gives the plain pass's
    arrays bit for bit, its shortest edges per node and its float32 candidates; and both
    equal the numpy path's."""
    from tinvalidate import readiness as rd
    from tinvalidate._renumber import Renumbering

    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    v, f = _scattered_mesh(seed)
    r = Renumbering(v, f, len(v))
    local = rd.LocalOrder(r.perm, r.faces, r.fperm)
    grid = rd.MapGrid.of(v)
    want = rd.face_pass(v, f, None, False, grid, fast=False)
    plain = rd.face_pass(v, f, None, False, grid, fast=True)
    got = rd.face_pass(v, f, None, False, grid, fast=True, local=local)
    for name in ("depth", "gradient", "longest", "cell"):
        a, b = getattr(plain.field, name), getattr(got.field, name)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name  # bit for bit
        assert np.array_equal(getattr(want.field, name), b, equal_nan=True), name
    assert np.isnan(got.field.depth).sum() == np.isnan(v[f, 2]).any(axis=1).sum() == 3
    for fp in (plain, got):
        assert want.node_dx.tobytes() == fp.node_dx.tobytes()
        assert fp.float32_candidates.dtype == np.int64
        assert fp.float32_candidates.tolist() == want.float32_candidates.tolist()
    assert np.isinf(got.node_dx[-1])  # the orphan: no edge
    # the shortest edge at a node, brute force over the faces' sides
    dx = np.full(len(v), np.inf)
    for a, b, c in f.tolist():
        for i, j in ((a, b), (b, c), (c, a)):
            d = math.hypot(v[i, 0] - v[j, 0], v[i, 1] - v[j, 1])
            dx[i], dx[j] = min(dx[i], d), min(dx[j], d)
    assert got.node_dx.tolist() == dx.tolist()


@pytest.mark.parametrize("numba", ["0", "1"])
def test_map_grid_and_float32_bound_extremes_match_numpy(monkeypatch, numba):
    """MapGrid.of's and float32_error_bound's compiled extremes (meshes of 100000+ nodes)
    against numpy's: NaN and inf nodes, signed zero extremes, all non-finite."""
    from tinvalidate import readiness as rd

    rng = np.random.default_rng(1)
    base = rng.normal(size=(150_000, 3)) * 1000
    cases = [base, np.vstack([base, [[np.nan, 1, 0], [5, np.inf, 0], [-np.inf, 3, 0]]]),
             np.full((150_000, 3), np.nan),
             np.vstack([np.zeros((80_000, 3)), -np.ones((80_000, 3))]),
             np.vstack([-np.zeros((80_000, 3)), np.ones((80_000, 3))])]
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    for v in cases:
        got = rd.MapGrid.of(v), rd.float32_error_bound(v)
        x, y = v[:, 0], v[:, 1]
        fin = np.isfinite(x) & np.isfinite(y)
        if fin.any():
            x0, y0 = float(x[fin].min()), float(y[fin].min())
            want = rd.MapGrid(x0, y0, (float(x[fin].max()) - x0) or 1.0,
                              (float(y[fin].max()) - y0) or 1.0)
        else:
            want = rd.MapGrid(0.0, 0.0, 1.0, 1.0)
        assert repr(got[0]) == repr(want)
        big = max(float(np.abs(x).max()), float(np.abs(y).max()))
        bound = math.inf if not big < float(np.finfo(np.float32).max) else \
            math.ldexp(1.0, math.frexp(big)[1] - 25)
        assert got[1] == bound


def test_float32_error_bound_covers_every_rounding_error():
    """The bound that lets the face pass skip the exact float32 test is never below a
    node's actual float32 rounding error (brute force over scales, subnormals included)."""
    from tinvalidate import readiness as rd

    rng = np.random.default_rng(3)
    for scale in (0.0, 1e-44, 1e-30, 1e-3, 1.0, 179.9, 5e5, 1e7, 3e38):
        v = rng.uniform(-1, 1, (500, 3)) * scale
        bound = rd.float32_error_bound(v)
        err = np.abs(v[:, :2].astype(np.float32).astype(np.float64) - v[:, :2]).max()
        assert err <= bound < max(4 * err, 2.0 ** -148), scale
    v[0, 1] = np.nan
    assert rd.float32_error_bound(v) == np.inf
    v[0, 1] = 3.5e38  # beyond float32: no bound
    assert rd.float32_error_bound(v) == np.inf


@pytest.mark.parametrize("dt", [None, 0.7])
def test_courant_field_loop_matches_numpy(dt):
    """R801's node loop gives the numpy numbers bit for bit: NaN and dry depths, nodes of
    no face, zero-length shortest edges (C = inf) and the optional speed terms."""
    from tinvalidate import readiness as rd

    rng = np.random.default_rng(11)
    n = 400
    v = np.column_stack([rng.uniform(0, 1e4, n), rng.uniform(0, 5e3, n), rng.normal(-30, 40, n)])
    depth = rd.depth_of(v)
    depth[:5] = np.nan
    dx = rng.uniform(0, 200, n)
    dx[5:10] = 0.0
    dx[10:12] = np.nan
    used = rng.random(n) < 0.9
    grid = rd.MapGrid.of(v, 16)
    for cel in (rd.Celerity(9.81, 1.0), rd.Celerity(9.80665, 2.5, 0.8, 1.0)):
        with np.errstate(invalid="ignore"):
            a = rd.courant_field(v, depth, dx, used, cel, dt, grid, fast=False)
        b = rd.courant_field(v, depth, dx, used, cel, dt, grid, fast=True)
        assert np.isnan(a.r_min) and np.isnan(b.r_min)  # NaN depths: as np.min has it
        keep = ~np.isnan(dx) & ~np.isnan(depth)
        a2 = rd.courant_field(v, depth, dx, used & keep, cel, dt, grid, fast=False)
        b2 = rd.courant_field(v, depth, dx, used & keep, cel, dt, grid, fast=True)
        assert (a2.r_min, a2.r_max) == (b2.r_min, b2.r_max) and a2.r_min == 0.0
        for x, y in ((a, b), (a2, b2)):
            if dt is None:
                assert x.c is None and y.c is None
                continue
            assert np.array_equal(x.c, y.c, equal_nan=True)
            assert np.array_equal(x.cell_max, y.cell_max) and x.map_any == y.map_any
            assert grid.map_of(x.cell_max, x.map_any) == grid.value_map(
                grid.cells(v[:, 0], v[:, 1]), x.c)
        none = rd.courant_field(v, depth, dx, np.zeros(n, bool), cel, dt, grid, fast=True)
        assert none.r_min == none.r_max == np.inf


def test_rounding_moves_only_when_a_coordinate_changes():
    from tinvalidate import readiness as rd

    xy = np.column_stack([np.arange(50) * 30.0 + 5e5, np.arange(50) * 0.25, np.ones(50)])
    for fast in (False, True):
        assert not rd.Rounding().moves(xy, fast) and not rd.Rounding(2).moves(xy, fast)
        assert rd.Rounding(1).moves(xy, fast)  # 0.25 -> 0.2
        moved = xy.copy()
        moved[49, 0] += 1e-3  # not a float32, the last value: no early exit before it
        assert rd.Rounding().moves(moved, fast) and rd.Rounding(2).moves(moved, fast)
        moved[49, 0] = np.nan
        assert rd.Rounding().moves(moved, fast)
