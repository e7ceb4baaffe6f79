"""Every S/M/T check on hand-made meshes whose answers are worked out by hand."""

from __future__ import annotations

import handmade as hm
import numpy as np
import pytest

from tinvalidate import TriMesh, validate


def run(mesh: TriMesh, **kw):
    return validate(mesh, rules={"select": ["S", "M", "T"]}, **kw)


def codes_failed(report) -> set[str]:
    return {c.code for c in report.all_checks() if c.status == "fail"}


def test_square_passes_everything_with_exact_counts():
    r = run(hm.square())
    assert r.ok and codes_failed(r) == set()
    m = r.mesh
    assert (m.vertices, m.edges, m.faces, m.boundary_edges, m.boundary_loops, m.components,
            m.holes, m.chi, m.sum_k) == (4, 5, 2, 4, 1, 1, 0, 1, "1")
    t = r.check("T301")
    assert t.measured["residual"] == "0" and t.measured["sum_k"] == "1"


def test_fan_interior_vertex_has_zero_curvature():
    from tinvalidate.context import MeshContext

    ctx = MeshContext(hm.fan(6))
    assert ctx.degree[0] == 6 and ctx.face_count[0] == 6 and ctx.six_k[0] == 0
    # each rim vertex: d=3 (centre + 2 rim), t=2 -> 6k = 6 - 9 + 4 = 1
    assert list(ctx.six_k[1:]) == [1] * 6
    assert ctx.fans_per_vertex.tolist() == [1] * 7
    assert run(hm.fan(6)).ok


def test_annulus_is_valid_when_its_hole_is_declared():
    r = run(hm.annulus())
    assert codes_failed(r) == {"T301", "T303"}  # default expectation: a disk
    assert r.check("T301").measured["residual"] == "1"
    assert r.check("T303").measured == {"holes": 1, "boundary_loops": 2}
    r2 = run(hm.annulus(), expected={"components": 1, "holes": 1})
    assert r2.ok and r2.expected.chi == 0 and r2.mesh.chi == 0


def test_two_disks():
    r = run(hm.two_squares())
    assert codes_failed(r) == {"T301", "T302"}
    assert r.check("T302").measured["components"] == 2
    assert run(hm.two_squares(), expected={"components": 2, "holes": 0}).ok


def test_bowtie_vertex_has_two_fans_and_is_pinched():
    r = run(hm.bowtie())
    assert codes_failed(r) == {"M202", "M204", "T303", "T304"}  # two loops, one component
    f = r.check("M202").findings
    assert [(x.kind, x.index, x.value) for x in f] == [("vertex", 0, 2)]
    m204 = r.check("M204")
    assert m204.measured["pinched_vertices"] == 1 and m204.findings[0].index == 0
    assert m204.findings[0].value == 4
    t304 = r.check("T304").measured
    assert (t304["components"], t304["boundary_loops"], t304["chi"]) == (1, 2, 1)
    assert r.mesh.chi == 1 and r.check("T301").status == "pass"  # the checksum is blind here


def test_double_cone_apex_has_two_closed_fans():
    r = run(hm.double_cone())
    f = r.check("M202").findings
    assert [(x.index, x.value) for x in f] == [(0, 2)]
    assert r.check("M204").status == "pass"  # no boundary edge at the apex
    assert r.check("T304").measured["defect"] == -1


def test_fin_edge_has_three_faces():
    r = run(hm.fin())
    assert "M201" in codes_failed(r)
    f = r.check("M201").findings
    assert len(f) == 1 and f[0].kind == "edge" and sorted(f[0].vertices) == [0, 1]
    assert f[0].value == 3
    # vertices on the fin edge are M201's, not M202's (MeshLab's convention)
    assert r.check("M202").status == "pass"
    assert r.check("M204").measured["open_loops"] >= 1


def test_flipped_face_gives_its_three_interior_edges():
    mesh, k = hm.flipped_face()
    r = run(mesh)
    assert codes_failed(r) == {"M203"}
    edges = sorted(tuple(sorted(f.vertices)) for f in r.check("M203").findings)
    assert edges == sorted(tuple(sorted((int(a), int(b)))) for a, b in
                           [(mesh.faces[k][0], mesh.faces[k][1]),
                            (mesh.faces[k][1], mesh.faces[k][2]),
                            (mesh.faces[k][2], mesh.faces[k][0])])
    assert r.check("T301").status == "pass" and r.check("T304").status == "pass"


def test_moebius_strip_one_inconsistent_edge_and_not_planar():
    n = 6
    r = run(hm.moebius(n))
    assert codes_failed(r) == {"M203", "T301", "T304"}
    f = r.check("M203").findings
    assert [sorted(x.vertices) for x in f] == [[0, n]]  # edge (t_0, b_0)
    assert r.mesh.chi == 0 and r.mesh.boundary_loops == 1
    assert r.check("T304").measured["defect"] == 1


def test_index_out_of_range_skips_later_layers_with_reason():
    m = TriMesh(hm.square().vertices, [(0, 1, 2), (0, 2, 7), (-1, 0, 1)])
    r = run(m)
    s101 = r.check("S101")
    assert s101.status == "fail" and [f.index for f in s101.findings] == [1, 2]
    for code in ("M201", "M202", "M203", "M204", "T301", "T302", "T303", "T304"):
        c = r.check(code)
        assert c.status == "skipped" and "S101" in c.reason
    assert r.mesh.edges is None and not r.ok


def test_degenerate_face_blocks_manifold_layer_but_euler_still_measures():
    m = TriMesh(hm.square().vertices, [(0, 1, 2), (0, 2, 3), (1, 1, 2)])
    r = run(m)
    assert [f.index for f in r.check("S102").findings] == [2]
    assert r.check("M201").status == "skipped"
    assert r.check("T301").status in ("pass", "fail")  # T301 needs only S101


def test_duplicate_faces_counted_once_per_copy_and_residual_equals_k():
    g = hm.grid(5, 5)
    f = np.vstack([g.faces, g.faces[[3, 10, 10]][:, ::-1]])  # 3 copies, reversed winding
    r = run(TriMesh(g.vertices, f))
    s103 = r.check("S103")
    assert s103.finding_count == 3 and [x.index for x in s103.findings] == [32, 33, 34]
    assert r.check("T301").measured["residual"] == "3"


def test_orphans_named_and_counted_in_chi():
    g = hm.grid(4, 4)
    v = np.vstack([g.vertices, [[10, 10, 0], [11, 10, 0]]])
    r = run(TriMesh(v, g.faces))
    assert [x.index for x in r.check("S104").findings] == [16, 17]
    assert r.check("T301").measured["residual"] == "2"
    assert r.check("T304").measured["defect"] == -2


def test_coincident_vertices_point_at_the_earlier_vertex():
    g = hm.grid(3, 3)
    v = np.vstack([g.vertices, g.vertices[[4]], g.vertices[[0]] * -0.0])
    r = run(TriMesh(v, g.faces))
    f = r.check("S105").findings
    assert [(x.index, x.value) for x in f] == [(9, 4), (10, 6)]  # -0.0 == 0.0: vertex 6 is (0, 0)


def test_non_finite_coordinate_skips_coincidence_check():
    g = hm.grid(3, 3)
    v = g.vertices.copy()
    v[5, 2] = np.nan
    v[7, 0] = np.inf
    r = run(TriMesh(v, g.faces))
    assert [x.index for x in r.check("S106").findings] == [5, 7]
    assert r.check("S105").status == "skipped"
    assert r.check("T301").status == "pass"


def test_findings_use_file_labels_and_are_all_counted():
    g = hm.grid(6, 6)
    labels = np.arange(100, 136)
    v = np.vstack([g.vertices, np.zeros((70, 3)) + np.arange(70)[:, None]])
    m = TriMesh(v, g.faces, vertex_labels=np.arange(1000, 1000 + len(v)))
    r = validate(m, rules={"select": ["S104"], "max_findings": 5})
    c = r.check("S104")
    assert c.finding_count == 70 and len(c.findings) == 5 and c.findings_truncated
    assert [f.label for f in c.findings] == [1036, 1037, 1038, 1039, 1040]
    assert c.findings[1].location == [1.0, 1.0]
    del labels


def test_unselected_prerequisite_still_gates():
    m = TriMesh(hm.square().vertices, [(0, 1, 9)])
    r = validate(m, rules={"select": ["T301"]})
    assert [c.code for c in r.all_checks()] == ["T301"]
    c = r.check("T301")
    assert c.status == "skipped" and "not selected" in c.reason


def test_a_raising_check_is_reported_as_error_and_others_run(monkeypatch):
    from tinvalidate.checks import topology

    def boom(self, ctx, params):
        raise RuntimeError("kaput")

    monkeypatch.setattr(topology.ComponentCount, "run", boom)
    r = run(hm.square())
    assert r.check("T302").status == "error" and "kaput" in r.check("T302").message
    assert r.check("T303").status == "pass" and not r.ok


def test_expected_chi_only_leaves_counts_unjudged():
    r = run(hm.annulus(), expected={"chi": 0})
    assert r.ok and r.check("T303").thresholds == {}


@pytest.mark.parametrize("n_missing", [1, 2, 5])
def test_missing_interior_facets_each_open_a_hole(n_missing):
    g = hm.grid(12, 12)
    # vertex-disjoint interior faces: cells (2+3i, 2+3j), first triangle
    cells = [(2 + 3 * (i // 3), 2 + 3 * (i % 3)) for i in range(n_missing)]
    drop = [2 * (r * 11 + c) for r, c in cells]
    f = np.delete(g.faces, drop, axis=0)
    r = run(TriMesh(g.vertices, f))
    assert r.check("T301").measured["residual"] == str(n_missing)
    assert r.check("T303").measured["holes"] == n_missing
    assert r.check("T304").status == "pass"  # the honest limit of the intrinsic identity
