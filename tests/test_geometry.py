"""Geometry layer (G4xx): kernels against independent oracles and hand-made meshes with
known answers."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from tinvalidate import TriMesh, validate
from tinvalidate.geometry import measures
from tinvalidate.geometry.embedding import overlapping_face_pairs, triangles_overlap
from tinvalidate.geometry.frames import Frame
from tinvalidate.geometry.measures import face_geometry
from tinvalidate.geometry.neighbours import neighbour_area_ratio
from tinvalidate.geometry.summary import PERCENTILES, summarize


def _results(report) -> dict:
    return {c.code: c for layer in report.layers for c in layer.checks}


def run(mesh: TriMesh, **kw) -> dict:
    kw.setdefault("select", ["S", "M", "T", "G"])
    return _results(validate(mesh, rules={"extends": "default", "expected": None}, **kw))


def law_of_cosines(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Independent oracle: (M, 3) interior angles in degrees, and q by Heron's formula."""
    a = np.linalg.norm(p[:, 1] - p[:, 2], axis=1)
    b = np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
    c = np.linalg.norm(p[:, 0] - p[:, 1], axis=1)
    al = np.arccos(np.clip((b * b + c * c - a * a) / (2 * b * c), -1, 1))
    be = np.arccos(np.clip((a * a + c * c - b * b) / (2 * a * c), -1, 1))
    ang = np.degrees(np.column_stack([al, be, np.pi - al - be]))
    s = (a + b + c) / 2
    area = np.sqrt(np.maximum(s * (s - a) * (s - b) * (s - c), 0))
    return ang, 4 * np.sqrt(3) * area / (a * a + b * b + c * c)


def tri(points, faces=((0, 1, 2),)) -> TriMesh:
    return TriMesh(np.asarray(points, float), np.asarray(faces), coordinates="projected")


# --- kernels against oracles --------------------------------------------------------------
def test_angles_q_and_radius_ratio_match_trimesh_and_law_of_cosines_on_random_triangles():
    import trimesh

    rng = np.random.default_rng(7)
    p = rng.normal(size=(3000, 3, 2)) * rng.uniform(0.01, 100, size=(3000, 1, 1))
    v = p.reshape(-1, 2)
    f = np.arange(len(v)).reshape(-1, 3)
    g = face_geometry(np.column_stack([v, np.zeros(len(v))]), f, dtype=np.float64)
    ang, q = law_of_cosines(p)
    tm = np.degrees(trimesh.triangles.angles(np.concatenate([p, np.zeros((3000, 3, 1))], 2)))
    np.testing.assert_allclose(g.min_angle, tm.min(axis=1), atol=1e-7)
    np.testing.assert_allclose(g.max_angle, tm.max(axis=1), atol=1e-7)
    np.testing.assert_allclose(g.min_angle, ang.min(axis=1), atol=1e-6)
    np.testing.assert_allclose(g.q, q, rtol=1e-6)  # Heron loses digits on needles
    a = np.linalg.norm(p[:, 1] - p[:, 2], axis=1)
    b = np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
    c = np.linalg.norm(p[:, 0] - p[:, 1], axis=1)
    s = (a + b + c) / 2
    area = np.sqrt(s * (s - a) * (s - b) * (s - c))
    r_in, r_circ = area / s, a * b * c / (4 * area)
    np.testing.assert_allclose(g.radius_ratio, 2 * r_in / r_circ, rtol=1e-7)
    cross = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
             - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    np.testing.assert_allclose(g.area, cross / 2, rtol=1e-12)
    assert (g.orient == np.sign(cross)).all()


def test_orientation_is_exact_on_near_collinear_triples():
    """Kettner et al.'s classroom construction: points one ulp off a line through
    (12, 12), (24, 24). Every sign must equal the exact rational determinant."""
    rng = np.random.default_rng(3)
    n = 2000
    ulp = 2.0 ** -53
    base = np.array([0.5, 0.5])
    k = rng.integers(-64, 64, size=(n, 2))
    a = base + k * ulp
    b = np.tile([12.0, 12.0], (n, 1))
    c = np.tile([24.0, 24.0], (n, 1))
    v = np.concatenate([a, b, c])
    faces = np.column_stack([np.arange(n), n + np.arange(n), 2 * n + np.arange(n)])
    g = face_geometry(np.column_stack([v, np.zeros(len(v))]), faces)

    def exact(p, q, r):
        d = ((Fraction(q[0]) - Fraction(p[0])) * (Fraction(r[1]) - Fraction(p[1]))
             - (Fraction(q[1]) - Fraction(p[1])) * (Fraction(r[0]) - Fraction(p[0])))
        return (d > 0) - (d < 0)

    want = np.array([exact(a[i], b[i], c[i]) for i in range(n)])
    assert (g.orient == want).all()
    assert (want == 0).sum() > 10 and (want > 0).sum() > 10 and (want < 0).sum() > 10
    float_sign = np.sign((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
                         - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    assert (float_sign != want).any(), "the construction must defeat plain floating point"
    assert g.exact_evaluations > 0
    assert ((g.area == 0) == (want == 0)).all()


@pytest.mark.parametrize("kind", ["uniform", "lumpy", "constant-with-outliers", "small"])
def test_summarize_percentiles_equal_numpy(kind):
    rng = np.random.default_rng(11)
    if kind == "uniform":
        x = rng.random(300_001)
    elif kind == "lumpy":
        x = np.concatenate([rng.normal(45, 1e-9, 200_000), rng.random(1000) * 60])
    elif kind == "constant-with-outliers":
        x = np.full(250_000, 45.0)
        x[:3] = [0.28, 1.0, 59.0]
    else:
        x = rng.random(17)
    st, hist = summarize(x, hist_range=(0.0, 60.0))
    want = np.percentile(x, PERCENTILES)
    got = [st[f"p{p}"] for p in PERCENTILES]
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=0)
    assert st["min"] == x.min() and st["max"] == x.max() and st["count"] == len(x)
    assert st["mean"] == pytest.approx(x.mean(), rel=1e-12)
    assert sum(hist["counts"]) == len(x) and len(hist["edges"]) == 65
    np.testing.assert_array_equal(hist["counts"], np.histogram(np.clip(x, 0, 60), 64,
                                                               (0, 60))[0])


def test_overlap_pairs_match_shapely_on_random_triangles():
    import shapely

    rng = np.random.default_rng(5)
    for trial in range(5):
        p = rng.random((40, 3, 2)) * 10
        p[:, 1:] = p[:, :1] + rng.normal(size=(40, 2, 2)) * 1.5
        pa, pb = overlapping_face_pairs(p)
        got = set(zip(pa.tolist(), pb.tolist(), strict=True))
        polys = shapely.polygons(p)
        want = {(i, j) for i in range(40) for j in range(i + 1, 40)
                if shapely.intersection(polys[i], polys[j]).area > 1e-12}
        assert got == want, trial
        assert len(want) > 5


def test_triangles_sharing_an_edge_or_vertex_do_not_overlap_but_a_fold_does():
    t = np.array([[[0, 0], [1, 0], [0, 1]]], float)
    across = np.array([[[1, 0], [1, 1], [0, 1]]], float)  # shares the edge (1,0)-(0,1)
    corner = np.array([[[0, 0], [-1, 0], [0, -1]]], float)  # shares the vertex (0, 0)
    fold = np.array([[[1, 0], [0.2, 0.2], [0, 1]]], float)  # same side of the shared edge
    assert not triangles_overlap(t, across)[0]
    assert not triangles_overlap(t, corner)[0]
    assert triangles_overlap(t, fold)[0]
    inside = np.array([[[0.1, 0.1], [0.3, 0.1], [0.1, 0.3]]], float)  # strictly contained
    assert triangles_overlap(t, inside)[0] and triangles_overlap(inside, t)[0]


# --- hand-made meshes ---------------------------------------------------------------------
def test_equilateral_triangle_is_60_degrees_and_q_one():
    r = run(tri([[0, 0], [1, 0], [0.5, math.sqrt(3) / 2]]))
    assert r["G401"].measured["min"] == pytest.approx(60.0, abs=1e-5)
    assert r["G403"].measured["max"] == pytest.approx(60.0, abs=1e-5)
    assert r["G402"].measured["min"] == pytest.approx(1.0, abs=1e-6)
    assert r["G402"].measured["radius_ratio"]["min"] == pytest.approx(1.0, abs=1e-6)
    assert r["G402"].measured["formula"] == "q = 4*sqrt(3)*A/(a^2+b^2+c^2)"
    assert all(r[c].status == "pass" for c in ("G401", "G402", "G403", "G404", "G405",
                                              "G406", "G407"))
    assert r["G406"].measured["certified"] is True


def test_needle_fails_min_angle_and_q_but_not_max_angle():
    pts = [[0, 0], [10, 0.05], [10, -0.05]]  # apex angle 2 atan(0.005)
    r = run(tri(pts, [(0, 2, 1)]))
    apex = math.degrees(2 * math.atan(0.005))
    _, q = law_of_cosines(np.array([pts])[:, [0, 2, 1]])
    assert r["G401"].status == "fail" and r["G401"].finding_count == 1
    assert r["G401"].findings[0].value == pytest.approx(apex, rel=1e-6)
    assert r["G402"].status == "fail"
    assert r["G402"].findings[0].value == pytest.approx(q[0], rel=1e-6)
    assert r["G403"].status == "pass"
    assert r["G403"].measured["max"] == pytest.approx(90 - apex / 2, rel=1e-6)


def test_cap_fails_max_angle():
    pts = [[0, 0], [1, 0], [0.5, 0.01]]
    r = run(tri(pts))
    ang, _ = law_of_cosines(np.array([pts], float))
    assert r["G403"].status == "fail" and r["G403"].finding_count == 1
    assert r["G403"].findings[0].value == pytest.approx(ang.max(), rel=1e-6)
    assert ang.max() == pytest.approx(180 - 2 * math.degrees(math.atan(0.02)))
    assert r["G401"].findings[0].value == pytest.approx(math.degrees(math.atan(0.02)),
                                                        rel=1e-6)


def _hexagon_fan(centre=(0.0, 0.0)) -> TriMesh:
    ang = np.radians(np.arange(6) * 60.0)
    v = np.vstack([centre, np.column_stack([np.cos(ang), np.sin(ang)])])
    f = np.array([(0, 1 + i, 1 + (i + 1) % 6) for i in range(6)])
    return TriMesh(v, f, coordinates="projected")


def test_folded_fan_fires_g405_and_g406_while_topology_passes():
    # the centre dragged across the rim edge (1, 2) of face 0: that face flips
    mid = (np.array([1.0, 0.0]) + np.array([0.5, math.sqrt(3) / 2])) / 2
    r = run(_hexagon_fan(tuple(mid * 1.4)))
    for code in ("S101", "S102", "S103", "M201", "M202", "M203", "M204", "T301", "T303",
                 "T304"):
        assert r[code].status == "pass", code
    assert r["G405"].status == "fail" and r["G405"].finding_count == 1
    assert r["G405"].findings[0].index == 0
    assert r["G405"].measured["dominant"] == "counterclockwise"
    assert r["G405"].measured["clockwise"] == 1
    assert r["G406"].status == "fail" and r["G406"].measured["certified"] is False
    # the flipped face lies on the same side of its two spoke edges as faces 1 and 5
    overl = {f.index for f in r["G406"].findings}
    assert 0 in overl and {1, 5} <= overl


def test_fan_without_fold_is_certified():
    r = run(_hexagon_fan((0.1, -0.05)))
    assert r["G406"].status == "pass" and r["G406"].measured["certified"] is True
    assert r["G406"].measured["boundary_rings"] == 1


def test_two_overlapping_consistent_sheets_fire_g406():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    v = np.vstack([sq, sq + 0.5])
    f = np.array([(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)])
    r = run(TriMesh(v, f, coordinates="projected"))
    assert r["G405"].status == "pass"  # every face counter-clockwise
    assert r["G406"].status == "fail"
    assert r["G406"].measured["certificate"] == "two boundary loops touch or cross in plan view"
    import shapely

    polys = shapely.polygons(v[f])
    want = {(i, j) for i in range(4) for j in range(i + 1, 4)
            if shapely.intersection(polys[i], polys[j]).area > 1e-12}
    # lower with lower and upper with upper; the lower/upper pairs only touch on y = x
    assert want == {(0, 2), (1, 3)}
    assert r["G406"].measured["overlapping_pairs"] == 2
    assert {x.index for x in r["G406"].findings} == {i for p in want for i in p}


def test_clockwise_only_mesh_is_dominantly_clockwise_with_no_findings():
    from tinvalidate.triangulate import grid_tin

    v, f = grid_tin(np.zeros((4, 5)), np.arange(5.0), np.arange(4.0)[::-1])
    r = run(TriMesh(v, f[:, ::-1], coordinates="projected"))
    assert r["G405"].status == "pass" and r["G405"].finding_count == 0
    assert r["G405"].measured["dominant"] == "clockwise"
    assert r["G405"].measured["clockwise"] == len(f)
    assert r["G406"].measured["certified"] is True
    rr = _results(validate(TriMesh(v, f[:, ::-1], coordinates="projected"),
                           rules={"extends": "default",
                                  "checks": {"G405": {"expected": "counterclockwise"}}},
                           select=["G405"]))
    assert rr["G405"].status == "fail" and rr["G405"].finding_count == len(f)


def test_zero_area_is_exact_and_separate_from_repeated_indices():
    v = np.array([[0, 0], [1, 1], [2, 2], [3, 0], [0.1, 0.1], [0.2, 0.2], [0.3, 0.3001]])
    f = np.array([(0, 1, 2),  # exactly collinear: G404
                  (0, 3, 1),  # a proper triangle
                  (3, 3, 2),  # repeated index: S102, not G404
                  (4, 5, 6)])  # nearly but not exactly collinear
    r = run(TriMesh(v, f, coordinates="projected"), select=["G"])
    assert r["G404"].status == "fail" and r["G404"].finding_count == 1
    assert r["G404"].findings[0].index == 0
    assert r["G404"].measured["repeated_index_faces"] == 1
    assert r["G401"].measured["excluded_repeated_index_faces"] == 1
    assert r["G401"].measured["count"] == 3
    wide = _results(validate(TriMesh(v, f, coordinates="projected"),
                             rules={"extends": "default",
                                    "checks": {"G404": {"min_area": 1e-4}}}, select=["G404"]))
    assert [x.index for x in wide["G404"].findings] == [0, 3]


def test_area_ratio_flags_both_neighbours():
    v = np.array([[0, 0], [1, 0], [0, 1], [3, 3]], float)
    f = np.array([(0, 1, 2), (1, 3, 2)])  # areas 0.5 and 2.5
    r = run(TriMesh(v, f, coordinates="projected"), select=["G407"])
    assert r["G407"].severity == "warning"
    assert r["G407"].status == "fail" and r["G407"].finding_count == 2
    assert [x.value for x in r["G407"].findings] == pytest.approx([5.0, 5.0], rel=1e-6)
    ok = _results(validate(TriMesh(v, f, coordinates="projected"),
                           rules={"extends": "default", "checks": {"G407": {"max_ratio": 5.5}}},
                           select=["G407"]))
    assert ok["G407"].status == "pass"


def test_annulus_with_hole_is_certified_with_windings_one_and_zero():
    from tinvalidate.triangulate import grid_faces

    n = 5
    xs, ys = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float)[::-1])
    v = np.column_stack([xs.ravel(), ys.ravel()])
    f = grid_faces((n, n), np.ones((n - 1, n - 1), bool))
    f = np.delete(f, [2 * (1 * 4 + 1), 2 * (1 * 4 + 1) + 1, 2 * (2 * 4 + 2),
                      2 * (2 * 4 + 2) + 1, 2 * (1 * 4 + 2), 2 * (1 * 4 + 2) + 1,
                      2 * (2 * 4 + 1), 2 * (2 * 4 + 1) + 1], axis=0)
    r = run(TriMesh(v, f, coordinates="projected"), select=["G406"])
    assert r["G406"].status == "pass"
    assert r["G406"].measured["boundary_rings"] == 2


def test_3d_mode_measures_the_tilted_triangle():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 1]], float)
    m = TriMesh(v, np.array([(0, 1, 2)]), coordinates="projected")
    plan = run(m, select=["G401", "G403"])
    assert plan["G401"].measured["min"] == pytest.approx(45.0, abs=1e-5)
    d3 = run(m, select=["G401", "G403"], geometry={"mode": "3d"})
    assert d3["G401"].measured["min"] == pytest.approx(math.degrees(math.atan(1 / math.sqrt(
        2))), abs=1e-5)  # 35.2644 deg
    assert d3["G403"].measured["max"] == pytest.approx(90.0, abs=1e-5)
    assert d3["G401"].measured["mode"] == "3d"


def test_histogram_and_worst_faces_in_data():
    from tinvalidate.triangulate import grid_tin

    v, f = grid_tin(np.zeros((6, 7)), np.arange(7.0), np.arange(6.0)[::-1])
    v[17, :2] += [0.4, 0.3]
    r = run(TriMesh(v, f, coordinates="projected"), select=["G401"])
    d = r["G401"].data
    assert sum(d["histogram"]["counts"]) == len(f) and len(d["histogram"]["edges"]) == 65
    assert d["histogram"]["edges"][0] == 0 and d["histogram"]["edges"][-1] == 60
    ang, _ = law_of_cosines(v[f][:, :, :2])
    oracle = ang.min(axis=1)
    worst = d["worst"]
    assert len(worst) == 10
    np.testing.assert_allclose([w["value"] for w in worst], np.sort(oracle)[:10], rtol=1e-6)
    np.testing.assert_allclose([oracle[w["face"]] for w in worst], np.sort(oracle)[:10],
                               rtol=1e-6)
    assert len({w["face"] for w in worst}) == 10
    for key in ("min", "max", "mean", "p1", "p5", "p50", "p95", "p99"):
        assert key in r["G401"].measured


def test_nonfinite_coordinates_skip_geometry():
    v = np.array([[0, 0], [1, 0], [np.nan, 1]], float)
    r = run(TriMesh(v, np.array([(0, 1, 2)]), coordinates="projected"), select=["G"])
    assert all(r[c].status == "skipped" for c in r if c.startswith("G"))
    assert "S106" in r["G401"].reason


def test_g406_skips_without_shapely(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "shapely", None)
    r = run(_hexagon_fan(), select=["G406"])
    assert r["G406"].status == "skipped" and "shapely" in r["G406"].reason


def test_default_and_strict_severities():
    m = tri([[0, 0], [1, 0], [0.5, 0.01]])
    default = _results(validate(m, select=["G"]))
    strict = _results(validate(m, rules="strict", select=["G"]))
    assert default["G403"].severity == "warning" and strict["G403"].severity == "error"
    assert default["G407"].severity == "warning"


def test_numba_kernels_equal_numpy(monkeypatch):
    """The numba and numpy geometry kernels give identical values (issue 15: one result
    whichever kernel runs), also across the kernel's chunk boundary and on the Z-order
    renumbered copy (``local``: results scattered back to the file's face order)."""
    from tinvalidate._fast import HAVE_NUMBA
    from tinvalidate._renumber import Renumbering
    from tinvalidate.geometry.measures import LocalOrder

    if not HAVE_NUMBA:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(2)
    n = 4000
    v = np.column_stack([rng.uniform(-180, 180, n), rng.uniform(-80, 80, n), np.zeros(n)])
    f = rng.integers(0, n, size=(6000, 3))
    f[:50, 1] = f[:50, 0]  # repeated indices
    v[f[50:80, 2], :2] = v[f[50:80, 0], :2] * 0.5 + v[f[50:80, 1], :2] * 0.5  # collinear
    r = Renumbering(v, f, n)
    local = LocalOrder(r.perm, r.faces, r.fperm)
    assert (r.fperm != np.arange(len(f))).mean() > 0.9  # the copy's rows are reordered
    for frame in (Frame("projected"), Frame("geographic", "per-face"),
                  Frame("geographic", "mean-latitude", 12.5)):
        a = face_geometry(v, f, frame, fast=False)
        for b in (face_geometry(v, f, frame, fast=True),
                  face_geometry(v, f, frame, fast=True, local=local)):
            # one result whichever kernel runs: every measure bit for bit, angles included
            for k in ("min_angle", "max_angle", "q", "radius_ratio", "area", "orient"):
                np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
                assert getattr(a, k).dtype == getattr(b, k).dtype
            assert a.wrapped_faces == b.wrapped_faces
            assert a.exact_evaluations == b.exact_evaluations
        assert (a.wrapped_faces > 0) == (frame.system == "geographic")
        assert a.exact_evaluations > 0
    monkeypatch.setattr(measures, "_CHUNK", 1000)  # several kernel chunks, a short last one
    c = face_geometry(v, f, Frame("projected"), fast=True)
    a = face_geometry(v, f, Frame("projected"), fast=False)
    for k in ("min_angle", "max_angle", "q", "radius_ratio", "area", "orient"):
        np.testing.assert_array_equal(getattr(a, k), getattr(c, k), err_msg=k)
    he = rng.permutation(3 * 6000)[:6000].reshape(2, -1)
    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
    slow = neighbour_area_ratio(a.area, [(he[0], he[1])])
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    fast = neighbour_area_ratio(a.area, [(he[0], he[1])])
    np.testing.assert_array_equal(slow, fast)
    assert np.isinf(slow).any() and (slow > 1).sum() > 1000


def test_fold_search_is_confined_to_the_minority_faces_and_finds_every_overlap():
    """A fold in a consistently connected mesh: one interior vertex dragged 2.6 cells east.
    The boundary still certifies, so overlaps can only lie inside the clockwise faces; the
    confined search must find exactly the pairs a search over all faces finds."""
    from tinvalidate.triangulate import grid_tin

    n = 60
    v, f = grid_tin(np.zeros((n, n)), np.arange(float(n)), np.arange(float(n))[::-1])
    moved = 30 * n + 30
    v[moved, 0] += 2.6
    mesh = TriMesh(v, f, coordinates="projected")
    r = _results(validate(mesh, rules={"extends": "default",
                                       "checks": {"G406": {"max_pairwise_faces": 200}}},
                          select=["G405", "G406", "M203"]))
    assert r["M203"].status == "pass"
    assert r["G406"].status == "fail"
    assert r["G406"].measured["certificate"] == "faces have both orientations"
    assert r["G406"].measured["search"].startswith("confined to the ")
    corners = v[f][:, :, :2]
    pa, pb = overlapping_face_pairs(corners)  # every face: the unconfined oracle
    assert r["G406"].measured["overlapping_pairs"] == len(pa) > 0
    assert r["G406"].finding_count == len(set(pa.tolist()) | set(pb.tolist()))
    cw = {x.index for x in r["G405"].findings}
    assert cw and cw <= set(pa.tolist()) | set(pb.tolist())


@pytest.mark.parametrize("numba, renumber", [("0", "0"), ("1", "0"), ("1", "1")])
def test_g406_interior_test_finds_one_reversed_face(monkeypatch, numba, renumber):
    """G406's orientation test across interior edges (M201's and M203's answers, on the
    numpy, compiled and renumbered paths): a consistently oriented grid passes, the same
    grid with one face's corners swapped (three edges now run the same way) and with a
    duplicated face (its edges run the same way as the original's) does not, and a fin
    (an edge of three faces) does not."""
    from tinvalidate import _fast
    from tinvalidate.checks.geometry import PlanViewOverlap
    from tinvalidate.context import MeshContext
    from tinvalidate.triangulate import grid_tin

    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    monkeypatch.setenv("TINVALIDATE_RENUMBER", renumber)
    monkeypatch.setattr(_fast, "FAST_MIN_FACES", 0)
    monkeypatch.setattr(_fast, "COLD_COMPILE_FACES", 0)
    n = 30
    v, f = grid_tin(np.zeros((n, n)), np.arange(float(n)), np.arange(float(n)))

    def consistent(faces, verts=v):
        ctx = MeshContext(TriMesh(verts, faces))
        assert (ctx.renumbering is not None) == (renumber == "1")
        return PlanViewOverlap._boundary_half_edges(ctx)[2]

    assert consistent(f)
    flipped = f.copy()
    flipped[700] = flipped[700, ::-1]
    assert not consistent(flipped)
    assert not consistent(np.vstack([f, f[:1]]))  # a boundary face twice: edges of 2 faces
    a, b = f[700, 0], f[700, 1]  # an interior edge (two faces): a third face makes a fin
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    assert np.count_nonzero((edges == np.sort([a, b])).all(axis=1)) == 2
    fin_v = np.vstack([v, [[0.3, 0.3, 5.0]]])
    assert not consistent(np.vstack([f, [[b, a, len(v)]]]), fin_v)  # opposite to one of two
