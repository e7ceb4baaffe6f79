"""Model-faithful verdicts (issue 14): ADCIRC barrier pairs, generic boundaries, SCHISM's
one-number land headers, severities per target model. Every mesh here is built by hand to
the ADCIRC fort.14 manual / ADCIRC's ``read14`` and SCHISM's ``aquire_hgrid``, with its
answer known by construction."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from tinvalidate.boundaries import expectation_from_boundaries
from tinvalidate.engine import validate
from tinvalidate.io import read_mesh

RULE_SETS = ("default", "strict", "lenient", "coastal", "adcirc", "schism")


def grid(x0: float, first: int) -> tuple[list[str], list[tuple[int, int, int]]]:
    """3 x 3 nodes at x0 + (0, 1, 2), y = (0, 1, 2), labels first + i + 3 j; 8 triangles."""
    nodes = [f"{first + i + 3 * j} {x0 + i} {float(j)} 5.0" for j in range(3) for i in range(3)]
    tris = []
    for j in range(2):
        for i in range(2):
            a = first + i + 3 * j
            tris += [(a, a + 1, a + 4), (a, a + 4, a + 3)]
    return nodes, tris


def two_pieces(path: Path, gap: float = 0.5, weir: list[str] | None = None, ibtype: int = 24,
               nvel: int | None = None) -> Path:
    """Two 2 x 2-cell pieces of mesh, the right one ``gap`` to the right of the left one: a
    weir whose front face is the left piece's right side (3, 6, 9) and whose back face is
    the right piece's left side (10, 13, 16), as in ADCIRC's timevaryingweirs test grid.
    Open boundary: the left side of the left piece; the rest is mainland (IBTYPE 20)."""
    n1, t1 = grid(0.0, 1)
    n2, t2 = grid(2.0 + gap, 10)
    tris = t1 + t2
    weir = weir if weir is not None else ["3 10 1.5 1.0 1.0", "6 13 1.5 1.0 1.0",
                                          "9 16 1.5 1.0 1.0"]
    land = [("3 20", ["1", "2", "3"]), ("3 20", ["9", "8", "7"]),
            ("7 20", ["10", "11", "12", "15", "18", "17", "16"]),
            (f"{len(weir)} {ibtype}", weir)]
    total = sum(len(n) for _, n in land) + len(weir)
    lines = ["two pieces and a weir", f"{len(tris)} 18", *n1, *n2,
             *(f"{k + 1} 3 {a} {b} {c}" for k, (a, b, c) in enumerate(tris)),
             "1 = NOPE", "3 = NETA", "3", "7", "4", "1",
             f"{len(land)} = NBOU", f"{nvel if nvel is not None else total} = NVEL"]
    for head, ns in land:
        lines += [head, *ns]
    path.write_text("\n".join(lines) + "\n")
    return path


def checks(mesh, rules: str, **kw) -> dict:
    rep = validate(mesh, rules, **kw)
    return {c.code: c for layer in rep.layers for c in layer.checks}


def failing(res: dict) -> set[str]:
    return {c for c, r in res.items() if r.status == "fail"}


# --- class 1: barriers ----------------------------------------------------------------------
def test_weir_between_two_pieces_is_the_declared_topology(tmp_path: Path) -> None:
    m = read_mesh(two_pieces(tmp_path / "weir.14"))
    exp = expectation_from_boundaries(m)
    assert (exp.components, exp.holes, exp.chi, exp.source) == (2, 0, 2, "boundaries")
    assert exp.detail == "2 mesh pieces, joined by barrier/periodic pairs into 1 model domain"
    for rules in RULE_SETS:
        r = checks(m, rules)
        # SCHISM counts the weir's 3 pairs once in NVEL and stops on ADCIRC's total (B702)
        want = {"B702"} if rules == "schism" else set()
        assert failing(r) == want, (rules, {c: r[c].message for c in failing(r)})
    r = checks(m, "adcirc")
    assert r["T302"].measured == {"components": 2}
    assert r["B708"].status == "pass" and r["B708"].measured["pairs"] == 3
    # the weir's end pairs (3, 10) and (9, 16) are steps across it, not missing edges
    assert r["B701"].measured["non_adjacent_pairs"] == 0
    assert r["B705"].measured["declared_outer"] == 2


def test_weir_partner_off_the_boundary_is_b701(tmp_path: Path) -> None:
    bad = ["3 10 1.5 1.0 1.0", "6 14 1.5 1.0 1.0", "9 16 1.5 1.0 1.0"]  # 14: interior
    m = read_mesh(two_pieces(tmp_path / "off.14", weir=bad))
    r = checks(m, "adcirc")
    assert "B701" in failing(r) and r["B701"].severity == "error"
    assert r["B701"].measured["off_boundary_nodes"] == 1
    notes = [f.note for f in r["B701"].findings if f.kind == "vertex"]
    assert "land boundary 4: node is not on the mesh boundary (SCHISM: Illegal bnd node)" \
        in notes
    assert {f.label for f in r["B701"].findings if "not on the mesh" in (f.note or "")} == {14}


def test_pair_with_itself_and_far_pairs_are_b708(tmp_path: Path) -> None:
    selfp = ["3 10 1.5 1.0 1.0", "6 6 1.5 1.0 1.0", "9 16 1.5 1.0 1.0"]
    m = read_mesh(two_pieces(tmp_path / "self.14", weir=selfp))
    r = checks(m, "adcirc")["B708"]
    assert r.status == "fail" and r.finding_count == 1 and r.severity == "error"
    assert r.findings[0].label == 6
    assert r.findings[0].note == "land boundary 4 (IBTYPE 24): pairs node 6 with itself"
    # the right piece 30 units away: the pairs span 30 > 10 x the spacing of 1
    m = read_mesh(two_pieces(tmp_path / "far.14", gap=30.0))
    r = checks(m, "adcirc")["B708"]
    assert r.status == "fail" and r.measured["too_far"] == 3 and r.finding_count == 3


def test_vertical_element_wall_coincident_pairs(tmp_path: Path) -> None:
    """IBTYPE 64: the two faces of a wall are distinct nodes at the same place (gap 0):
    coincident by design, no S105; as IBTYPE 24 they are 3 coincident nodes (S105)."""
    vew = ["3 10 1.5 1.0 1.0", "6 13 1.5 1.0 1.0", "9 16 1.5 1.0 1.0"]
    m = read_mesh(two_pieces(tmp_path / "vew.14", gap=0.0, weir=vew, ibtype=64))
    for rules in ("coastal", "adcirc"):
        r = checks(m, rules)
        assert r["S105"].status == "pass" and r["S105"].measured["declared_pairs"] == 3
        assert r["B708"].status == "pass"
        assert failing(r) == set(), (rules, {c: r[c].message for c in failing(r)})
    m24 = read_mesh(two_pieces(tmp_path / "w24.14", gap=0.0, weir=vew, ibtype=24))
    r = checks(m24, "coastal")["S105"]
    assert r.status == "fail" and r.finding_count == 3
    assert sorted(f.label for f in r.findings) == [10, 13, 16]
    # a wall whose faces are apart is no vertical element wall
    m = read_mesh(two_pieces(tmp_path / "apart.14", gap=0.5, weir=vew, ibtype=64))
    r = checks(m, "adcirc")["B708"]
    assert r.status == "fail" and r.measured["vew_pairs_apart"] == 3


def test_ibtype_adcirc_rejects_is_b707(tmp_path: Path) -> None:
    p = two_pieces(tmp_path / "t7.14", weir=["3", "6", "9"], ibtype=7)
    m = read_mesh(p)
    r = checks(m, "adcirc")["B707"]
    assert r.status == "fail" and r.severity == "error" and r.finding_count == 1
    assert r.findings[0].note == ("land boundary 4: IBTYPE 7 is not allowed (ADCIRC stops "
                                  "reading the mesh)")
    assert r.findings[0].extra["line"] == 2 + 18 + 16 + 6 + 2 + 4 + 4 + 8 + 1


def test_periodic_pairs_are_read_with_their_partner(tmp_path: Path) -> None:
    p = two_pieces(tmp_path / "p94.14", weir=["3 10", "6 13", "9 16"], ibtype=94)
    m = read_mesh(p)
    s = m.boundaries.land[3]
    assert s.ibtype == 94 and m.vertex_label(s.paired).tolist() == [10, 13, 16]
    r = checks(m, "adcirc")
    assert r["B708"].status == "pass" and r["B707"].status == "pass"
    # 94 declares only its own nodes: the right piece's left side is undeclared (B709)
    assert r["B709"].measured["count"] == 2 and r["B709"].severity == "warning"


# --- class 2: generic boundaries, trailing data ------------------------------------------
def _ring_body() -> tuple[list[str], list[tuple[int, int, int]]]:
    """The ring grid's node lines and element corners (labels 1 + i + 4 j, centre cell out)."""
    nodes = [f"{1 + i + 4 * j} {i}.0 {j}.0 5.0" for j in range(4) for i in range(4)]
    tris = []
    for j in range(3):
        for i in range(3):
            if (i, j) != (1, 1):
                a = 1 + i + 4 * j
                tris += [(a, a + 1, a + 5), (a, a + 5, a + 4)]
    return nodes, tris


def ring_grid(path: Path, tail: list[str]) -> Path:
    """4 x 4 nodes with the centre cell removed (labels 1 + i + 4 j); no open or land
    boundaries; ``tail`` after the (empty) land section."""
    nodes, tris = _ring_body()
    lines = ["ring", f"{len(tris)} 16", *nodes,
             *(f"{k + 1} 3 {a} {b} {c}" for k, (a, b, c) in enumerate(tris)),
             "0 = NOPE", "0 = NETA", "0 = NBOU", "0 = NVEL", *tail]
    path.write_text("\n".join(lines) + "\n")
    return path


OUTER = [1, 2, 3, 4, 8, 12, 16, 15, 14, 13, 9, 5, 1]
ISLAND = [6, 7, 11, 10, 6]
GENERIC = ["2 = generic boundaries", "18 = generic nodes", f"{len(OUTER)}",
           *map(str, OUTER), f"{len(ISLAND)}", *map(str, ISLAND)]


def test_generic_boundaries_declare_the_topology(tmp_path: Path) -> None:
    m = read_mesh(ring_grid(tmp_path / "g.14", GENERIC))
    d = m.boundaries
    assert [s.kind for s in d.segments] == ["generic", "generic"]
    exp = expectation_from_boundaries(m)
    assert (exp.components, exp.holes, exp.source) == (1, 1, "boundaries")
    for rules in RULE_SETS:
        r = checks(m, rules)
        assert failing(r) == set(), (rules, {c: r[c].message for c in failing(r)})
    r = checks(m, "coastal")
    assert r["B701"].measured["declared_pairs"] == 12 + 4
    assert r["B709"].status == "pass"


def test_data_after_the_last_section_is_a_b702_warning(tmp_path: Path) -> None:
    m = read_mesh(ring_grid(tmp_path / "t.14", [*GENERIC, "stray data here", "x"]))
    r = checks(m, "coastal")["B702"]
    assert r.status == "fail" and r.severity == "warning"
    assert r.measured["ignored_lines"] == 2
    line = 2 + 16 + 16 + 4 + len(GENERIC) + 1
    assert r.findings[0].note == (f"2 lines from line {line} after the generic boundaries are "
                                  "ignored (ADCIRC and SCHISM stop reading there); the first "
                                  "reads 'stray data here'")
    assert r.findings[0].extra["line"] == line
    rc, out, _ = run_cli("run", "--rules", "coastal", str(tmp_path / "t.14"))
    assert rc == 0 and "B702" in out
    # lines that do not make a generic section (its one boundary claims 6 nodes, 2 follow)
    # are trailing data after the land boundaries, even when nothing else is declared
    m = read_mesh(ring_grid(tmp_path / "v.14", ["1", "3", "6", "7", "11"]))
    d = m.boundaries
    assert d.generic == [] and d.segments == [] and d.last_section == "land boundaries"
    r = checks(m, "coastal")
    assert r["B702"].status == "fail" and r["B702"].measured["ignored_lines"] == 5
    assert r["B702"].findings[0].note.startswith(
        f"5 lines from line {2 + 16 + 16 + 4 + 1} after the land boundaries are ignored")
    assert r["B701"].status == "skipped"  # nothing is declared
    assert expectation_from_boundaries(m).source == "default"


# --- class 3: SCHISM ----------------------------------------------------------------------
def gr3(path: Path, nvel: int | None = None, flag: bool = False) -> Path:
    """The ring grid as a SCHISM hgrid.gr3: one open boundary (the right side), the rest of
    the outer ring as land with a one-number header, the island with its flag 1."""
    nodes, tris = _ring_body()
    land = [16, 15, 14, 13, 9, 5, 1, 2, 3, 4]
    lines = ["hgrid", f"{len(tris)} 16", *nodes,
             *(f"{k + 1} 3 {a} {b} {c}" for k, (a, b, c) in enumerate(tris)),
             "1 = Number of open boundaries", "4 = Total number of open boundary nodes",
             "4 = Number of nodes for open boundary 1", "4", "8", "12", "16",
             "2 = number of land boundaries",
             f"{nvel if nvel is not None else 14} = Total number of land boundary nodes",
             f"{len(land)}" + (" 0" if flag else ""), *map(str, land),
             "4 1 = Number of nodes for island boundary", "6", "7", "11", "10"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_schism_land_header_with_the_node_count_only(tmp_path: Path) -> None:
    m = read_mesh(gr3(tmp_path / "hgrid.gr3"))
    d = m.boundaries
    assert d.dialect == "schism" and [s.ibtype for s in d.land] == [None, 1]
    assert expectation_from_boundaries(m).holes == 1
    for rules in RULE_SETS:
        r = checks(m, rules)
        assert failing(r) == set(), (rules, {c: r[c].message for c in failing(r)})
    assert checks(m, "schism")["B707"].status == "pass"
    rc, _, err = run_cli("run", "--target", "schism", "-q", str(tmp_path / "hgrid.gr3"))
    assert rc == 0, err


# --- class 9: severities per target -------------------------------------------------------
def test_nvel_mismatch_warns_for_adcirc_and_is_an_error_for_schism(tmp_path: Path) -> None:
    p = gr3(tmp_path / "n.gr3", nvel=13)
    m = read_mesh(p)
    sev = {rules: checks(m, rules)["B702"] for rules in ("coastal", "adcirc", "schism")}
    assert all(r.status == "fail" for r in sev.values())
    assert {k: r.severity for k, r in sev.items()} == {
        "coastal": "warning", "adcirc": "warning", "schism": "error"}
    assert run_cli("run", "--target", "adcirc", "-q", str(p))[0] == 0
    assert run_cli("run", "--target", "schism", "-q", str(p))[0] == 1
    rc, _, err = run_cli("run", "--target", "schism", "--rules", "strict", str(p))
    assert rc == 2 and "give --target or --rules, not both" in err


def test_rule_sets_for_targets_extend_coastal() -> None:
    from tinvalidate.rules import load_rules

    for t in ("adcirc", "schism"):
        rs = load_rules(t)
        assert rs.name == t and rs.expected == "from-file"
    # counter-clockwise elements: SCHISM aborts on a clockwise one, ADCIRC reorders it
    assert load_rules("schism").checks["G405"].severity == "error"
    assert load_rules("adcirc").checks["G405"].severity == "warning"
    assert load_rules("adcirc").checks["B702"].severity == "warning"
    assert load_rules("schism").checks["B702"].severity == "error"


# --- the real grids under every rule set ------------------------------------------------
ALL_REAL = ("timevaryingweirs.14", "katrina.14", "shinnecock_inlet.14", "quarterannular.14",
            "north_sea.msh")


@pytest.mark.parametrize("name", ALL_REAL)
@pytest.mark.parametrize("rules", RULE_SETS)
def test_real_grid_verdicts(realdata: Path, name: str, rules: str) -> None:
    """S, M, T and B verdicts of the real grids (G is element shape, F the ensemble: other
    questions). The expected topology is the file's own everywhere; the only errors are the
    genuine edge 9868-9895 of timevaryingweirs that open boundary 2 and land boundary 2 both
    declare, and katrina's undeclared edge 4479-4480 (a warning except under strict)."""
    m = read_mesh(realdata / name)
    r = checks(m, rules)
    smtb = {c for c in failing(r) if c[0] in "SMTB"}
    want = set()
    if name == "timevaryingweirs.14" and any(c.startswith("B") for c in r):
        # NVEL = 1535 counts the 29 weir pairs twice, as ADCIRC does; SCHISM counts 1506
        # node lines and stops ('nvel_global /= total # of land bnd nodes')
        want = {"B701", "B702"} if rules == "schism" else {"B701"}
    if name == "katrina.14" and "B709" in r:
        want = {"B709"}
    assert smtb == want, {c: r[c].message for c in smtb}
    exp = validate(m, rules).expected
    assert exp.source == ("boundary-lines" if name.endswith(".msh") else "boundaries")
    for code in ("T301", "T302", "T303"):
        assert r[code].status == "pass", (code, r[code].message)
    if name == "timevaryingweirs.14":
        assert (exp.components, exp.holes) == (2, 0)
        assert exp.detail == ("2 mesh pieces, joined by barrier/periodic pairs into 1 model "
                              "domain")
    if "B701" in want:
        # SCHISM keeps a node both segments declare open (aquire_hgrid): no SCHISM error
        assert r["B701"].severity == ("warning" if rules == "schism" else "error")
        assert r["B701"].finding_count == 1
        f = r["B701"].findings[0]
        assert sorted(f.vertices) == [9868, 9895]
        assert f.note == "covered 2 times: open boundary 2, land boundary 2"
        for code in ("B705", "B708", "S105"):
            assert r[code].status == "pass", (code, r[code].message)
        assert r["B708"].measured["pairs"] == 29
    if "B709" in want:
        assert r["B709"].finding_count == 1
        assert r["B709"].severity == ("error" if rules == "strict" else "warning")
    if name == "north_sea.msh":
        assert (exp.components, exp.holes) == (1, 36)


# --- class 7: the expected topology from whatever the file declares -------------------------
def ring_mesh() -> tuple[np.ndarray, np.ndarray]:
    """The 4 x 4-node grid with its centre cell removed: one hole, 16 nodes, 16 faces."""
    xy = np.array([[i, j] for j in range(4) for i in range(4)], float)
    tris = []
    for j in range(3):
        for i in range(3):
            if (i, j) != (1, 1):
                a = i + 4 * j
                tris += [(a, a + 1, a + 5), (a, a + 5, a + 4)]
    return xy, np.array(tris)


OUTER0 = [0, 1, 2, 3, 7, 11, 15, 14, 13, 12, 8, 4]  # 0-based, counter-clockwise
ISLAND0 = [5, 9, 10, 6]


def msh(path: Path, curves: dict[int, list[int]]) -> Path:
    """A gmsh 2.2 ASCII file (gmsh's file-format page): $Nodes, then $Elements with type 1
    (2-node line) for each closed curve, physical tag = the dict key, and type 2 triangles
    (physical tag 1). Node and element tags are 1-based."""
    xy, tris = ring_mesh()
    lines = []
    for tag, ring in curves.items():
        lines += [(tag, a, b) for a, b in zip(ring, ring[1:] + ring[:1], strict=True)]
    out = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", str(len(xy)),
           *(f"{k + 1} {x} {y} 0" for k, (x, y) in enumerate(xy)), "$EndNodes",
           "$Elements", str(len(lines) + len(tris))]
    k = 0
    for tag, a, b in lines:
        k += 1
        out.append(f"{k} 1 2 {tag} {tag} {a + 1} {b + 1}")
    for a, b, c in tris:
        k += 1
        out.append(f"{k} 2 2 1 1 {a + 1} {b + 1} {c + 1}")
    out.append("$EndElements")
    path.write_text("\n".join(out) + "\n")
    return path


def test_gmsh_boundary_lines_declare_the_holes(tmp_path: Path) -> None:
    m = read_mesh(msh(tmp_path / "ok.msh", {100: OUTER0, 300: ISLAND0}))
    exp = expectation_from_boundaries(m)
    assert (exp.components, exp.holes, exp.chi, exp.source) == (1, 1, 0, "boundary-lines")
    assert exp.detail == "16 gmsh line elements (physical tags 100, 300) close into 2 rings"
    for rules in RULE_SETS:
        r = checks(m, rules)
        assert {"T301", "T302", "T303"} & failing(r) == set(), rules
    rc, out, _ = run_cli("run", str(tmp_path / "ok.msh"))
    assert rc == 0 and "expected chi 0 (boundary-lines: 16 gmsh line elements" in out
    # only the outer curve declared: the hole is not the modeller's
    m = read_mesh(msh(tmp_path / "outer.msh", {100: OUTER0}))
    r = checks(m, "default")
    assert r["T303"].status == "fail" and r["T303"].message.startswith(
        "1 hole, expected 0 (boundary-lines: 12 gmsh line elements (physical tags 100) close "
        "into 1 ring)")


def test_nothing_declared_is_the_default_disk_and_says_how_to_declare(tmp_path: Path) -> None:
    m = read_mesh(msh(tmp_path / "none.msh", {}))
    assert expectation_from_boundaries(m).source == "default"
    r = checks(m, "default")
    assert r["T301"].status == "fail" and r["T303"].status == "fail"
    for code in ("T301", "T303"):
        assert "the default disk: nothing declares this mesh's topology; declare it with " \
               "--expect-holes N" in r[code].message, r[code].message
    assert checks(m, "default", expected={"holes": 1})["T303"].status == "pass"


def test_ugrid_boundary_node_connectivity_declares_the_holes(tmp_path: Path) -> None:
    from handmade import write_ugrid

    xy, tris = ring_mesh()
    bnd = [(a, b) for ring in (OUTER0, ISLAND0) for a, b in zip(ring, ring[1:] + ring[:1],
                                                                 strict=True)]
    p = tmp_path / "m.nc"
    write_ugrid(p, xy * 1000.0, tris, bnd)
    mesh = read_mesh(p)
    exp = expectation_from_boundaries(mesh)
    assert (exp.components, exp.holes, exp.source) == (1, 1, "boundary-lines")
    assert exp.detail == "16 UGRID bnd close into 2 rings"
    assert failing(checks(mesh, "strict", select=["T"])) == set()


# --- also: where the components and holes are --------------------------------------------
def test_components_and_holes_are_listed_smallest_first(tmp_path: Path) -> None:
    import json

    from tinvalidate import TriMesh
    from tinvalidate.render import render

    # a 1 x 1 square (2 faces) and, 10 to the right, the 3 x 3 ring with its centre hole
    xy, tris = ring_mesh()
    sq = np.array([[20.0, 0], [21, 0], [21, 1], [20, 1]])
    v = np.vstack([xy, sq])
    f = np.vstack([tris, np.array([[16, 17, 18], [16, 18, 19]])])
    m = TriMesh(np.column_stack([v, np.zeros(len(v))]), f)
    rep = validate(m, "default", expected={"components": 1, "holes": 0},
                   geometry={"crs": "EPSG:32618"})  # GeoJSON needs a CRS for projected x, y
    r = {c.code: c for c in rep.all_checks()}
    t302 = r["T302"]
    assert t302.finding_count == 2
    assert [x.value for x in t302.findings] == [2.0, 16.0]
    # the JSON keeps the generic words (face); renderers say element for model formats
    assert t302.findings[0].note == "component of 2 faces, bbox (20, 0)-(21, 1), face 16"
    assert t302.findings[1].note == "component of 16 faces, bbox (0, 0)-(3, 3), face 0"
    t303 = r["T303"]
    assert t303.finding_count == 1 and t303.findings[0].kind == "loop"
    # projected (EPSG:32618) x, y in metres
    assert t303.findings[0].note == "hole: 4 boundary vertices, perimeter 4 m, area 1 m²"
    assert sorted(t303.findings[0].vertices) == [5, 6, 9, 10]
    gj = json.loads(render("geojson", rep, mesh=m))
    kinds = {(ft["properties"]["code"], ft["geometry"]["type"]) for ft in gj["features"]}
    assert ("T302", "LineString") in kinds and ("T303", "LineString") in kinds
    line = next(ln for ln in render("text", rep, mesh=m).splitlines() if "hole:" in ln)
    assert line.startswith("  - loop ") and "at (1.5, 1.5)" in line  # 4 nodes: all listed


def test_b705_text_finding_gives_a_count_and_a_location(tmp_path: Path) -> None:
    from tinvalidate.render import render

    # the ring grid declaring only the island: the outer loop (12 nodes) is undeclared
    m = read_mesh(ring_grid(tmp_path / "isl.14", ["1 = generic", "5", "5", *map(str, ISLAND)]))
    rep = validate(m, "coastal")
    b705 = {c.code: c for c in rep.all_checks()}["B705"]
    assert b705.status == "fail"
    loop = next(f for f in b705.findings if f.kind == "loop")
    assert len(loop.vertices) == 12 and loop.location == [1.5, 1.5]
    text = render("text", rep)
    line = next(ln for ln in text.splitlines() if "boundary loop not declared" in ln)
    assert "(12 nodes " in line and "at (1.5, 1.5)" in line
    assert len(line) < 200
