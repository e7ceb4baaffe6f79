"""T305: localisation of missing facets against a reference mesh (paper 3.7 / 4.7)."""

from __future__ import annotations

import numpy as np

from tinvalidate import TriMesh, read_mesh, validate


def test_ten_missing_facets_change_thirty_vertices_by_minus_a_third():
    base = read_mesh("sample:jacksboro?stride=4")
    nc = 101
    rng = np.random.default_rng(3)
    cells = [(r, c) for r in range(2, 84, 3) for c in range(2, 99, 3)]
    pick = rng.choice(len(cells), 10, replace=False)
    drop = [2 * (cells[i][0] * (nc - 1) + cells[i][1]) for i in pick]
    bad = TriMesh(base.vertices, np.delete(base.faces, drop, axis=0))
    r = validate(bad, rules={"select": ["T301", "T305"], "max_findings": 100},
                 reference=base)
    c = r.check("T305")
    assert c.status == "fail"
    assert c.measured == {"changed_vertices": 30, "sum_delta_k": "-10", "chi_difference": -10}
    assert {f.note for f in c.findings} == {"-1/3"} and len(c.findings) == 30
    expect = sorted(int(v) for v in base.faces[drop].reshape(-1))
    assert sorted(f.index for f in c.findings) == expect
    assert r.check("T301").measured["residual"] == "10"


def test_without_reference_it_is_skipped_with_reason():
    r = validate(read_mesh("sample:jacksboro?stride=8"), rules={"select": ["T305"]})
    c = r.check("T305")
    assert c.status == "skipped" and "--reference" in c.reason and r.ok


def test_reference_on_other_vertices_fails_clearly():
    a = read_mesh("sample:jacksboro?stride=8")
    b = read_mesh("sample:jacksboro?stride=4")
    c = validate(a, rules={"select": ["T305"]}, reference=b).check("T305")
    assert c.status == "fail" and "same vertices" in c.message
