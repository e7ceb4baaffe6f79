"""The built-in samples: the paper's Table 1 counts, and the four diagonal rules."""

from __future__ import annotations

import numpy as np
import pytest

from tinvalidate import read_mesh, validate
from tinvalidate.errors import InputError


def test_jacksboro_full_resolution_counts_match_table1():
    r = validate("sample:jacksboro", rules={"select": ["S", "M", "T"]})
    m = r.mesh
    assert (m.vertices, m.edges, m.faces, m.boundary_edges) == (138_632, 414_403, 275_772, 1490)
    assert m.chi == 1 and m.sum_k == "1" and m.boundary_loops == 1
    assert r.check("T301").measured["residual"] == "0" and r.ok


def test_topobathy_counts_match_table1_and_faces_are_counter_clockwise():
    mesh = read_mesh("sample:topobathy")
    r = validate(mesh, rules={"select": ["S", "M", "T"]})
    assert (r.mesh.vertices, r.mesh.edges, r.mesh.faces, r.mesh.boundary_edges) == (
        10_920, 32_339, 21_420, 418)
    p = mesh.vertices[mesh.faces][:, :, :2]
    cross = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
             - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    assert np.all(cross > 0)


@pytest.mark.parametrize("rule", ["main", "anti", "checkerboard", "adaptive"])
def test_sample_rules_and_stride(rule):
    mesh = read_mesh(f"sample:jacksboro?rule={rule}&stride=4")
    assert mesh.n_vertices == 86 * 101 and mesh.n_faces == 2 * 85 * 100
    assert validate(mesh, rules={"select": ["S", "M", "T"]}).ok


def test_rules_pick_the_documented_diagonals():
    from tinvalidate.triangulate import grid_diagonals

    z = np.array([[0, 5, 0], [1, 0, 9], [0, 0, 0]], float)
    assert grid_diagonals(z, "checkerboard").tolist() == [[True, False], [False, True]]
    # cell (0,0): |z_tl - z_br| = 0 vs |z_tr - z_bl| = 4 -> main; cell (0,1): 9 vs 0 -> anti
    assert grid_diagonals(z, "adaptive")[0].tolist() == [True, False]
    tie = np.array([[0, 1], [1, 0]], float) * 0
    assert grid_diagonals(tie, "adaptive").tolist() == [[True]]  # ties go to main


@pytest.mark.parametrize("spec", ["sample:nowhere", "sample:jacksboro?rule=best",
                                  "sample:jacksboro?stride=0", "sample:jacksboro?zoom=2"])
def test_bad_sample_specs_are_input_errors(spec):
    with pytest.raises(InputError):
        read_mesh(spec)
