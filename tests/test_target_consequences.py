"""Class 9 of issue 14: under coastal, adcirc and schism an error is something the target model
aborts on or computes wrongly, and its message says which. Each error-severity check gets a
hand-built failing fort.14 (a 3 x 3-node square, 8 counter-clockwise triangles, open
boundary on its left side, mainland IBTYPE 20 on the rest) and its message must lead with
what each target model does (``Check.consequence``, cited in the check's docstring)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_model_semantics import two_pieces

from tinvalidate.checks.registry import all_checks
from tinvalidate.engine import validate
from tinvalidate.io import read_mesh
from tinvalidate.mesh import TriMesh
from tinvalidate.rules import load_rules

TARGET_RULES = {"coastal": ["adcirc", "schism"], "adcirc": ["adcirc"], "schism": ["schism"]}
SQUARE = [(1, 2, 5), (1, 5, 4), (2, 3, 6), (2, 6, 5), (4, 5, 8), (4, 8, 7), (5, 6, 9),
          (5, 9, 8)]


def fort14(path: Path, *, xy: dict[int, tuple[str, str]] | None = None,
           tris: list[tuple[int, ...]] | None = None, open_: list[list[int]] | None = None,
           land: list[tuple[int, list[int]]] | None = None, nvel: int | None = None) -> Path:
    """The square with changes: ``xy`` moves or adds nodes (label -> (x, y) text)."""
    nodes = {1 + i + 3 * j: (str(float(i)), str(float(j))) for j in range(3) for i in range(3)}
    nodes.update(xy or {})
    tris = SQUARE if tris is None else tris
    open_ = [[7, 4, 1]] if open_ is None else open_
    land = [(20, [1, 2, 3, 6, 9, 8, 7])] if land is None else land
    lines = ["square", f"{len(tris)} {len(nodes)}",
             *(f"{k} {x} {y} 5.0" for k, (x, y) in sorted(nodes.items())),
             *(f"{k + 1} 3 {a} {b} {c}" for k, (a, b, c) in enumerate(tris)),
             f"{len(open_)} = NOPE", f"{sum(map(len, open_))} = NETA"]
    for seg in open_:
        lines += [str(len(seg)), *map(str, seg)]
    lines += [f"{len(land)} = NBOU",
              f"{nvel if nvel is not None else sum(len(n) for _, n in land)} = NVEL"]
    for ibtype, seg in land:
        lines += [f"{len(seg)} {ibtype}", *map(str, seg)]
    path.write_text("\n".join(lines) + "\n")
    return path


def _triangle_meshes() -> dict[str, TriMesh]:
    """Defects the fort.14 reader refuses as input (exit 2), and a T-junction that needs
    no declarations, built as arrays."""
    v = np.array([[0, 0, 5], [1, 0, 5], [0, 1, 5]], float)
    bad_v = v.copy()
    bad_v[2, 0] = np.nan
    # B706: edge a-b has node m on it; below a-b one face, above two (a T-junction)
    a, b, m, c, d, e, f = range(7)
    t_xy = np.array([[0, 0], [2, 0], [1, 0], [1, -1], [1, 1], [-1, 0], [3, 0]], float)
    t_faces = np.array([[a, c, b], [a, m, d], [m, b, d], [a, e, c], [a, d, e], [b, c, f],
                        [b, f, d]])
    return {"S101": TriMesh(v, np.array([[0, 1, 7]])),
            "S106": TriMesh(bad_v, np.array([[0, 1, 2]])),
            "B706": TriMesh(np.c_[t_xy, np.full(7, 5.0)], t_faces)}


BOWTIE = {"xy": {10: ("3.0", "2.0"), 11: ("3.0", "3.0")}, "tris": [*SQUARE, (9, 10, 11)]}
CONSTRUCTIONS: dict[str, dict] = {
    "S102": {"tris": [*SQUARE, (1, 1, 5)]},
    "S103": {"tris": [*SQUARE, (1, 2, 5)]},
    "S104": {"xy": {10: ("5.0", "5.0")}},
    "M201": {"xy": {10: ("3.0", "-1.0")}, "tris": [*SQUARE, (2, 10, 5)]},
    "M202": BOWTIE,
    "M203": {"tris": [(1, 5, 2), *SQUARE[1:]]},
    "M204": BOWTIE,
    "G404": {"xy": {10: ("3.0", "0.0"), 11: ("4.0", "0.0")}, "tris": [*SQUARE, (3, 10, 11)],
             "land": [(20, [1, 2, 3, 10, 11, 10, 3, 6, 9, 8, 7])]},
    "G405": {"tris": [(1, 5, 2), *SQUARE[1:]]},
    "G406": {"xy": {5: ("2.5", "2.5")}},
    "B701": {"land": [(20, [1, 2, 3, 6, 5, 9, 8, 7])]},
    "B702": {"nvel": 99},
    "B703": {"open_": [[1, 2, 3, 6, 9, 8, 7, 4, 1]], "land": []},
    "B704": BOWTIE,
    "B707": {"land": [(7, [1, 2, 3, 6, 9, 8, 7])]},
    # nodes 9 and 8 in no segment: the first element with 9, (5, 6, 9), steps from 9 to the
    # interior node 5, so SCHISM's ball walk meets the boundary early (Incomplete ball)
    "B709": {"land": [(20, [1, 2, 3, 6])]},
}


def _error_checks(rules: str) -> list[str]:
    rs = load_rules(rules)
    return [c for c, s in rs.checks.items() if s.enabled and s.severity == "error"]


def _mesh_failing(code: str, tmp_path: Path) -> TriMesh:
    if code in ("S101", "S106", "B706"):
        return _triangle_meshes()[code]
    if code == "B708":  # a weir pair that joins node 6 with itself (ADCIRC's IBCONN)
        selfp = ["3 10 1.5 1.0 1.0", "6 6 1.5 1.0 1.0", "9 16 1.5 1.0 1.0"]
        return read_mesh(str(two_pieces(tmp_path / "self.14", weir=selfp)))
    return read_mesh(str(fort14(tmp_path / f"{code}.14", **CONSTRUCTIONS[code])))


CASES = [(rules, code) for rules in TARGET_RULES for code in _error_checks(rules)]


def test_the_valid_square_passes_every_target(tmp_path: Path) -> None:
    m = read_mesh(str(fort14(tmp_path / "ok.14")))
    for rules in TARGET_RULES:
        rep = validate(m, rules)
        bad = [c.code for layer in rep.layers for c in layer.checks if c.status == "fail"]
        assert rep.ok and bad == [], (rules, bad)


def test_every_error_check_says_what_its_target_model_does() -> None:
    """An error under a target rule set has a consequence for that model (coastal: for at
    least one of ADCIRC and SCHISM); the docstring cites the reader source."""
    checks = all_checks()
    for rules, targets in TARGET_RULES.items():
        assert load_rules(rules).target == targets
        for code in _error_checks(rules):
            said = [t for t in targets if t in checks[code].consequence]
            assert said if rules == "coastal" else said == targets, (rules, code)
            doc = checks[code].doc()
            if "schism" in said and code not in ("B707", "B708"):
                assert "aquire_hgrid" in doc, code
    # the demoted ones: the models run such meshes
    for rules in TARGET_RULES:
        sev = {c: s.severity for c, s in load_rules(rules).checks.items()}
        assert {sev[c] for c in ("S105", "T301", "T302", "T303", "T304", "B705")} == {
            "warning"}, rules
    assert load_rules("coastal").checks["B703"].severity == "warning"
    assert load_rules("schism").checks["B703"].severity == "error"
    assert load_rules("schism").checks["B707"].severity == "warning"


@pytest.mark.parametrize(("rules", "code"), CASES)
def test_failing_error_message_leads_with_the_model_consequence(rules: str, code: str,
                                                                tmp_path: Path) -> None:
    rep = validate(_mesh_failing(code, tmp_path), rules)
    res = {c.code: c for layer in rep.layers for c in layer.checks}[code]
    assert res.status == "fail" and res.severity == "error", (code, res.status, res.message)
    cons = all_checks()[code].consequence
    lead = "; ".join(cons[t] for t in TARGET_RULES[rules] if t in cons)
    assert res.message.startswith(lead + "; "), res.message
    # the first words name the model and what it does
    assert res.message.startswith(("ADCIRC", "SCHISM"))
    assert not rep.ok


def test_default_rules_carry_no_model_sentence(tmp_path: Path) -> None:
    m = read_mesh(str(fort14(tmp_path / "g405.14", **CONSTRUCTIONS["G405"])))
    res = {c.code: c for layer in validate(m, "strict").layers for c in layer.checks}
    assert res["G405"].status == "fail"
    assert not res["G405"].message.startswith(("ADCIRC", "SCHISM"))


def test_b701_says_per_finding_what_each_model_does(tmp_path: Path) -> None:
    """An edge declared by an open and a land segment (ADCIRC imposes both conditions;
    SCHISM keeps the node open) is an ADCIRC error and, under --target schism, a warning;
    a declared node off the mesh boundary is SCHISM's 'Illegal bnd node' abort."""
    from tinvalidate.checks.boundary import B701_CONSEQUENCE, B701_TWICE

    # the land segment runs on over the open boundary's edge 4-7
    twice = read_mesh(str(fort14(tmp_path / "twice.14", land=[(20, [1, 2, 3, 6, 9, 8, 7, 4])])))
    got = {r: {c.code: c for layer in validate(twice, r).layers for c in layer.checks}["B701"]
           for r in TARGET_RULES}
    assert got["adcirc"].severity == "error" and got["adcirc"].message == (
        B701_TWICE + "; 1 boundary edge covered more than once")
    assert got["coastal"].severity == "error" and got["coastal"].message.startswith(B701_TWICE)
    assert got["schism"].status == "fail" and got["schism"].severity == "warning"
    assert got["schism"].message == ("1 boundary edge covered more than once (SCHISM does not "
                                     "abort on this or compute it wrongly: a warning)")
    assert validate(twice, "schism").ok and not validate(twice, "adcirc").ok
    off = read_mesh(str(fort14(tmp_path / "off.14", **CONSTRUCTIONS["B701"])))
    r = {c.code: c for layer in validate(off, "schism").layers for c in layer.checks}["B701"]
    assert r.severity == "error" and r.message.startswith(B701_CONSEQUENCE["schism"] + "; ")
    assert r.measured["off_boundary_nodes"] == 1


# --- B706 and IBTYPE 64: a vertical element wall cut into the mesh as a slit ---------------
def vew_slit(path: Path, *, declare: bool = True, hang: bool = False) -> Path:
    """5 x 4 nodes (labels 1 + i + 5 j at (i, j)), 24 triangles. Node 21 duplicates node 8
    at (2, 1): the faces of row 1 use 21, those of row 0 use 8, so the mesh is cut along
    y = 1 from node 7 to node 9, a slit 7-8-9-21 of zero area whose ends 7 and 9 are
    shared. ``declare``: the fort.14 declares the pair (8, 21) an IBTYPE 64 wall (ADCIRC's
    NBVV IBCONN BARINHT BARINCFSB BARINCFSP line). ``hang``: besides, face (12, 13, 18) is
    split at node 22, the midpoint of its edge 12-13, and its neighbour (7, 13, 12) is not:
    a T-junction (12-22-13 against 12-13) no wall declares."""
    nodes = {1 + i + 5 * j: (float(i), float(j)) for j in range(4) for i in range(5)}
    nodes[21] = (2.0, 1.0)
    tris = []
    for j in range(3):
        for i in range(4):
            a = 1 + i + 5 * j
            for t in ((a, a + 1, a + 6), (a, a + 6, a + 5)):
                tris.append(tuple(21 if (j == 1 and k == 8) else k for k in t))
    if hang:
        nodes[22] = (1.5, 2.0)
        tris.remove((12, 13, 18))
        tris += [(12, 22, 18), (22, 13, 18)]
    land = [("12 20", [str(k) for k in (1, 2, 3, 4, 5, 10, 15, 20, 19, 18, 17, 16)])]
    if declare:
        land.append(("1 64", ["8 21 1.0 1.0 1.0"]))
    lines = ["vew slit", f"{len(tris)} {len(nodes)}",
             *(f"{k} {x} {y} 5.0" for k, (x, y) in sorted(nodes.items())),
             *(f"{k + 1} 3 {a} {b} {c}" for k, (a, b, c) in enumerate(tris)),
             "1 = NOPE", "4 = NETA", "4", "16", "11", "6", "1",
             f"{len(land)} = NBOU", f"{12 + 2 * declare} = NVEL"]
    for head, ns in land:
        lines += [head, *ns]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_vertical_element_wall_slit_is_no_hanging_node(tmp_path: Path) -> None:
    """ADCIRC joins a wall's front and back node only through the IBTYPE 64 pair, so the
    slit the wall cuts is by design; the same slit undeclared, or a T-junction beside a
    declared wall, is B706."""
    from tinvalidate.checks.boundary import HangingNode

    wall = read_mesh(str(vew_slit(tmp_path / "vew.14")))
    for rules in TARGET_RULES:
        r = {c.code: c for layer in validate(wall, rules).layers for c in layer.checks}
        assert r["B706"].status == "pass" and r["B706"].measured["vew_slits"] == 1, rules
        assert r["B706"].message.endswith("other than 1 vertical element wall slit "
                                          "(IBTYPE 64, by design)")
        assert r["S105"].status == "pass" and r["B708"].status == "pass"
    assert validate(wall, "adcirc").ok
    bare = read_mesh(str(vew_slit(tmp_path / "slit.14", declare=False)))
    r = {c.code: c for layer in validate(bare, "adcirc").layers for c in layer.checks}
    assert r["B706"].status == "fail" and r["B706"].finding_count == 1
    assert sorted(r["B706"].findings[0].vertices) == [7, 8, 9, 21]
    assert r["B706"].message.startswith(HangingNode.consequence["adcirc"] + "; ")
    both = read_mesh(str(vew_slit(tmp_path / "hang.14", hang=True)))
    r = {c.code: c for layer in validate(both, "adcirc").layers for c in layer.checks}
    assert r["B706"].finding_count == 1 and r["B706"].measured["vew_slits"] == 1
    assert sorted(r["B706"].findings[0].vertices) == [12, 13, 22]


# --- B710: gmsh physical curves and UGRID boundary edges against the mesh -------------------
def _b710(mesh, rules: str = "coastal"):
    return {c.code: c for layer in validate(mesh, rules).layers for c in layer.checks}["B710"]


def test_gmsh_boundary_lines_are_checked_against_the_mesh(tmp_path: Path) -> None:
    """The 4 x 4-node ring mesh (one hole) of test_model_semantics, written as gmsh 2.2:
    both curves declared pass; the island curve left out leaves its 4 edges undeclared; a
    line on the interior diagonal 0-5 and one from node 0 to node 10 (no shared edge) are
    lines off the mesh boundary. Labels are gmsh's 1-based node tags."""
    from test_model_semantics import ISLAND0, OUTER0, msh

    ok = _b710(read_mesh(msh(tmp_path / "ok.msh", {100: OUTER0, 300: ISLAND0})))
    assert ok.status == "pass" and ok.measured["lines"] == 16
    assert ok.message == "the 16 gmsh line elements run along all 16 boundary edges"
    r = _b710(read_mesh(msh(tmp_path / "outer.msh", {100: OUTER0})))
    assert r.status == "fail" and r.severity == "warning" and r.finding_count == 4
    assert r.measured["undeclared_boundary_edges"] == 4
    assert sorted(tuple(sorted(f.vertices)) for f in r.findings) == [
        (6, 7), (6, 10), (7, 11), (10, 11)]
    r = _b710(read_mesh(msh(tmp_path / "extra.msh",
                            {100: OUTER0, 300: ISLAND0, 200: [0, 5], 201: [0, 10]})), "strict")
    assert r.status == "fail" and r.severity == "error"
    assert (r.measured["interior_lines"], r.measured["non_adjacent_lines"],
            r.measured["undeclared_boundary_edges"]) == (1, 1, 0)
    assert sorted(f.vertices for f in r.findings if f.kind == "edge") == [[1, 6]]
    [apart] = [f for f in r.findings if f.kind == "vertex"]
    assert apart.label == 1
    assert apart.note == "gmsh line elements: line from node 1 to node 11, which share no mesh edge"


def test_ugrid_boundary_edges_are_checked_against_the_mesh(tmp_path: Path) -> None:
    from handmade import write_ugrid
    from test_model_semantics import OUTER0, ring_mesh

    xy, tris = ring_mesh()
    bnd = [(a, b) for a, b in zip(OUTER0, OUTER0[1:] + OUTER0[:1], strict=True)]
    p = tmp_path / "m.nc"
    write_ugrid(p, xy * 1000.0, tris, bnd)
    r = _b710(read_mesh(str(p)))
    assert r.status == "fail" and r.finding_count == 4
    assert r.message == "UGRID bnd: 4 boundary edges no line declares"


def test_north_sea_boundary_lines_match_the_mesh(realdata: Path) -> None:
    m = read_mesh(str(realdata / "north_sea.msh"))
    r = _b710(m)
    assert r.status == "pass" and r.measured["lines"] == r.measured["boundary_edges"] == 2280
    for rules in ("default", "coastal"):
        assert validate(m, rules).summary.errors == 0
