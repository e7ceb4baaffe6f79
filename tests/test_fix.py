"""``tinvalidate fix``: every fixture family with a safe repair comes out passing strict
(read back from the written file), the others say why; hand-made meshes with known
answers for each repair; the output contract (new path, atomic, byte copy when nothing
changes, deterministic); the real grids are left byte-identical.

Expected counts and labels come from the fixtures' construction (manifest params) or
from the hand-built meshes, never from the repair code.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import grid_mesh, run_cli

from tinvalidate.boundaries import BoundaryDeclarations, BoundarySegment
from tinvalidate.commands.fix import fix_file
from tinvalidate.engine import validate
from tinvalidate.errors import InputError
from tinvalidate.fixer import run_repairs
from tinvalidate.io import read_mesh
from tinvalidate.io.writers import fort14_text
from tinvalidate.mesh import TriMesh
from tinvalidate.rules import load_rules

FIX = Path(__file__).resolve().parents[1] / "fixtures"
MANIFEST = yaml.safe_load((FIX / "manifest.yaml").read_text(encoding="utf-8"))["fixtures"]
READABLE = sorted(n for n, e in MANIFEST.items() if "read_error" not in e)
MIN_PIECE = 50  # the detached island (18) and the overlapping sheet (32) are below it

#: families with a safe repair: (repair code, elements or nodes changed, from the
#: construction's own parameters)
REPAIRABLE = {
    "corrupt/coincident-nodes-seam.14": ("S105", MANIFEST["corrupt/coincident-nodes-seam.14"]
                                         ["params"]["seam_vertices"]),
    "corrupt/detached-island.ply": ("T302", MANIFEST["corrupt/detached-island.ply"]
                                    ["params"]["island_faces"]),
    "corrupt/duplicated-facets-k10.2dm": ("S103", 10),
    "corrupt/fin-edge.ply": ("M201", 1),
    "corrupt/orphan-vertices-k10.14": ("S104", 10),
    "corrupt/overlapping-sheets.ply": ("T302", MANIFEST["corrupt/overlapping-sheets.ply"]
                                       ["params"]["sheet_faces"]),
    "corrupt/reversed-face.ply": ("M203", 1),
}
#: families without one under strict, and the check whose reason the report must give
UNREPAIRABLE = {
    "corrupt/boundary-missing-edges.14": "B709", "corrupt/bowtie-vertex.2dm": "M202",
    "corrupt/coordinate-sliver.14": "G401", "corrupt/fold-over.2dm": "G405",
    "corrupt/index-out-of-range.ply": "S101", "corrupt/looped-open-boundary.14": "B703",
    "corrupt/moebius-strip.2dm": "M203", "corrupt/nan-elevation.ply": "S106",
    "corrupt/one-based-as-zero-based.ply": "S101",
    "corrupt/pinched-boundary-node.14": "M202", "corrupt/repeated-index-face.2dm": "T303",
    "corrupt/zero-area-face.2dm": "G404",
    **{f"corrupt/missing-facets-k{k:02d}.ply": "T303" for k in (1, 2, 5, 10, 20, 40)},
}


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def test_every_readable_fixture_is_classified():
    valid = {n for n in READABLE if MANIFEST[n]["valid"]}
    assert set(READABLE) == set(REPAIRABLE) | set(UNREPAIRABLE) | valid


@pytest.mark.parametrize("name", sorted(REPAIRABLE))
def test_repairable_family_passes_strict(name, tmp_path):
    src = FIX / name
    sha = _sha(src)
    out = tmp_path / Path(name).name
    rep = fix_file(str(src), str(out), "strict", min_piece_faces=MIN_PIECE)
    code, count = REPAIRABLE[name]
    applied = {r.code: r for r in rep.repairs if r.applied}
    assert set(applied) == {code}
    assert applied[code].count == count
    assert rep.before.verdict == "FAIL" and rep.after.verdict == "PASS"
    assert rep.unrepaired == [] and rep.written and not rep.byte_copy
    # independently: the written file, read back, passes strict
    again = validate(read_mesh(str(out)), "strict")
    assert again.verdict == "PASS", [c.code for c in again.all_checks() if c.status == "fail"]
    assert _sha(src) == sha  # the input is untouched


def test_repairs_name_the_constructed_elements(tmp_path):
    # reversed-face: face 119 (PLY: positions) written in reverse; after = its reversal
    rep = fix_file(str(FIX / "corrupt/reversed-face.ply"), None, "strict", dry_run=True)
    (it,) = rep.repairs[0].items
    m = read_mesh(str(FIX / "corrupt/reversed-face.ply"))
    assert it.label == 119 and it.before == m.faces[119].tolist()
    assert it.after == m.faces[119][[0, 2, 1]].tolist()
    # duplicated facets: the copies were appended after the 17000 base faces
    rep = fix_file(str(FIX / "corrupt/duplicated-facets-k10.2dm"), None, "strict",
                   dry_run=True)
    m = read_mesh(str(FIX / "corrupt/duplicated-facets-k10.2dm"))
    labels = sorted(i.label for i in rep.repairs[0].items)
    assert labels == m.face_labels[17000:].tolist()
    # orphans: the 10 appended nodes (the last 10 labels of the file)
    rep = fix_file(str(FIX / "corrupt/orphan-vertices-k10.14"), str(tmp_path / "o.14"),
                   "strict")
    m = read_mesh(str(FIX / "corrupt/orphan-vertices-k10.14"))
    assert sorted(i.label for i in rep.repairs[0].items) == m.vertex_labels[-10:].tolist()
    lm = (tmp_path / "o.14.labels.csv").read_text().splitlines()
    assert lm == ["kind,old,new"] + [f"node,{lab}," for lab in m.vertex_labels[-10:]]
    # fin: the added face (the last, position 1008) and its apex (vertex 550) go
    rep = fix_file(str(FIX / "corrupt/fin-edge.ply"), None, "strict", dry_run=True)
    r = rep.repairs[0]
    assert [i.label for i in r.items] == [1008] and r.nodes_left_unused == [550]


@pytest.mark.parametrize("name", sorted(UNREPAIRABLE))
def test_unrepairable_family_says_why(name):
    rep = fix_file(str(FIX / name), None, "strict", min_piece_faces=MIN_PIECE, dry_run=True)
    assert rep.after.verdict == "FAIL"
    reasons = {u.code: u.reason for u in rep.unrepaired}
    assert set(reasons) == set(rep.after.failed)
    assert UNREPAIRABLE[name] in reasons and all(reasons.values())
    assert not rep.worse or not any(r.applied for r in rep.repairs if r.code == "M202")


def test_moebius_band_is_reported_not_fixed():
    rep = fix_file(str(FIX / "corrupt/moebius-strip.2dm"), None, "strict", dry_run=True)
    (r,) = [r for r in rep.repairs if r.code == "M203"]
    assert not r.applied and "1 non-orientable component" in r.note
    assert "16 elements" in r.note  # a row of 8 cells: 16 faces


def test_split_is_refused_where_it_makes_s105_worse_and_applied_otherwise(tmp_path):
    name = FIX / "corrupt/pinched-boundary-node.14"
    rep = fix_file(str(name), None, "strict", dry_run=True)
    (r,) = [r for r in rep.repairs if r.code == "M202"]
    assert not r.applied and "S105" in r.note
    out = tmp_path / "p.14"
    rep = fix_file(str(name), str(out), "strict", ignore=["S105"])
    assert rep.after.verdict == "PASS"
    m0, m1 = read_mesh(str(name)), read_mesh(str(out))
    new = int(m0.vertex_labels.max()) + 1
    assert m1.vertex_labels.tolist() == [*m0.vertex_labels.tolist(), new]
    # the construction: boundary vertex 548 (label 549) lost the middle of its 3 faces
    assert [(i.label, i.after) for i in rep.repairs[0].items] == [(549, new)]
    assert (tmp_path / "p.14.labels.csv").read_text().splitlines() == [
        "kind,old,new", f"node,549,{new}"]


def test_split_rewrites_a_boundary_list_through_the_pinched_node():
    from tinvalidate.fixtures.declarations import outer_loop

    g = grid_mesh(4, 5)
    loop = outer_loop(g.faces)
    t = np.bincount(g.faces.reshape(-1), minlength=g.n_vertices)
    v = int(next(x for x in loop if t[x] == 3))
    star = np.flatnonzero((g.faces == v).any(axis=1))
    inc = np.bincount(g.faces[star].reshape(-1), minlength=g.n_vertices)
    # the middle face shares both its other vertices with the other two faces
    mid = int(next(f for f in star if all(inc[u] == 2 for u in g.faces[f] if u != v)))
    fv = g.faces[mid].tolist()
    k = fv.index(v)
    p, q = fv[(k + 1) % 3], fv[(k + 2) % 3]
    faces = np.delete(g.faces, mid, axis=0)
    i = int(np.flatnonzero(loop == v)[0])
    for notch in ([q, p, v], [p, q, v]):  # the loop's direction decides which is right
        ring = np.concatenate([loop[:i + 1], notch, loop[i + 1:], loop[:1]])
        seg = BoundarySegment("land", 1, 0, ring, 0)
        decl = BoundaryDeclarations([], [seg], 0, len(ring), 0, 0)
        m = TriMesh(g.vertices, faces, boundaries=decl)
        before = validate(m, "coastal")
        if before.check("B701").status == "pass":
            break
    assert before.check("B704").status == "fail" and before.check("M202").status == "fail"
    res = run_repairs(m, ["M202"], load_rules("coastal").geometry)
    assert res.changed and res.mesh.n_vertices == g.n_vertices + 1
    after = validate(res.mesh, load_rules("coastal", ignore=["S105"]))
    for code in ("M202", "M204", "B701", "B702", "B704", "B705"):
        assert after.check(code).status == "pass", (code, after.check(code).message)
    nodes = res.mesh.boundaries.land[0].nodes
    assert (nodes == v).sum() == 1 and (nodes == g.n_vertices).sum() == 1
    assert len(nodes) == len(ring)


# --- hand-made meshes -------------------------------------------------------------------
def _seamed(nr: int = 5, nc: int = 6, col: float = 2.0):
    """A grid TIN whose faces east of x = col use copies of the nodes on that line."""
    g = grid_mesh(nr, nc)
    xy = g.vertices[:, :2]
    on = np.flatnonzero(xy[:, 0] == col)
    copy = np.full(g.n_vertices, -1)
    copy[on] = g.n_vertices + np.arange(len(on))
    east = g.vertices[g.faces][:, :, 0].mean(axis=1) > col
    f = g.faces.copy()
    fe = f[east]
    f[east] = np.where(copy[fe] >= 0, copy[fe], fe)
    return g, TriMesh(np.vstack([g.vertices, g.vertices[on]]), f), on, copy


def test_merge_restores_the_unseamed_grid_and_rewrites_boundaries():
    from tinvalidate.fixtures.declarations import outer_declarations

    g, seamed, on, copy = _seamed()
    decl = outer_declarations(g.faces)
    g = TriMesh(g.vertices, g.faces, boundaries=decl)
    # in the seamed file the land boundary refers to the copies where it runs east
    segs = []
    for s in decl.segments:
        nodes = s.nodes.copy()
        east_side = g.vertices[nodes, 0] > 2.0
        k = np.flatnonzero(np.isin(nodes, on))
        # a seam node between two eastern neighbours' side is referenced by its copy
        for i in k:
            nb = [j for j in (i - 1, i + 1) if 0 <= j < len(nodes)]
            if any(east_side[j] for j in nb):
                nodes[i] = copy[nodes[i]]
        segs.append(BoundarySegment(s.kind, s.number, s.ibtype, nodes, 0))
    sdecl = BoundaryDeclarations(segs[:1], segs[1:], decl.neta, decl.nvel, 0, 0)
    seamed = TriMesh(seamed.vertices, seamed.faces, boundaries=sdecl)
    rs = load_rules("coastal")
    res = run_repairs(seamed, ["S105"], rs.geometry)
    (r,) = res.repairs
    assert r.code == "S105" and r.count == len(on) == 5
    assert sorted(i.label for i in r.items) == copy[on].tolist()
    assert [i.after for i in sorted(r.items, key=lambda i: i.label)] == on.tolist()
    # the result is the grid itself, boundary section included, byte for byte
    assert fort14_text(res.mesh, title="t") == fort14_text(
        TriMesh(g.vertices, g.faces, boundaries=decl), title="t")


def test_declared_barrier_pairs_are_never_merged():
    _, seamed, on, copy = _seamed()
    wall = BoundarySegment("land", 1, 64, on, 0, copy[on],
                           {k: np.zeros(len(on)) for k in ("BARINHT", "BARINCFSB",
                                                           "BARINCFSP")})
    decl = BoundaryDeclarations([], [wall], 0, 2 * len(on), 0, 0)
    m = TriMesh(seamed.vertices, seamed.faces, boundaries=decl)
    res = run_repairs(m, ["S105"], load_rules("default").geometry)
    assert not res.changed
    (r,) = res.repairs
    assert not r.applied and len(r.refused) == len(on)
    assert {i.after for i in r.refused} == {"a declared (barrier) node"}


def test_merge_refuses_different_elevations_and_non_manifold_results():
    _, seamed, on, copy = _seamed()
    v = seamed.vertices.copy()
    v[copy[on[0]], 2] += 1.0  # one copy at another elevation
    res = run_repairs(TriMesh(v, seamed.faces), ["S105"], load_rules("default").geometry)
    (r,) = res.repairs
    assert r.count == len(on) - 1
    assert [(i.label, i.after) for i in r.refused] == [(int(copy[on[0]]), "elevations differ")]
    # two triangles whose corners coincide: merging would make a bowtie
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [-1, 0, 0], [0, -1, 0.]])
    res = run_repairs(TriMesh(v, [[0, 1, 2], [3, 4, 5]]), ["S105"],
                      load_rules("default").geometry)
    (r,) = res.repairs
    assert not r.applied and r.refused[0].after == "the merged node would not be manifold"


def test_orientation_per_component_flips_the_minority():
    a = grid_mesh(3, 3)  # 8 ccw faces
    b = TriMesh(a.vertices + np.array([10.0, 0, 0]), a.faces[:, [0, 2, 1]])  # a separate cw copy
    f = np.vstack([a.faces, b.faces + a.n_vertices])
    f[0] = f[0, [0, 2, 1]]  # one face of the ccw copy reversed too
    m = TriMesh(np.vstack([a.vertices, b.vertices]), f)
    res = run_repairs(m, ["M203"], load_rules("default").geometry)
    (r,) = res.repairs
    assert sorted(i.label for i in r.items) == [0, *range(8, 16)]
    rep = validate(res.mesh, "default", expected={"components": 2})
    assert rep.check("M203").status == "pass" and rep.check("G405").status == "pass"
    assert rep.check("G405").measured["clockwise"] == 0


def test_small_pieces_keep_the_largest():
    a = grid_mesh(4, 4)  # 18 faces
    b = grid_mesh(2, 2)  # 2 faces
    m = TriMesh(np.vstack([a.vertices, b.vertices + np.array([10.0, 0, 0])]),
                np.vstack([a.faces, b.faces + a.n_vertices]))
    g = load_rules("default").geometry
    assert not run_repairs(m, ["T302"], g, min_piece_faces=0).changed
    res = run_repairs(m, ["T302"], g, min_piece_faces=2)  # the 2-face piece is not < 2
    assert not res.changed
    res = run_repairs(m, ["T302"], g, min_piece_faces=3)
    (r,) = res.repairs
    assert r.count == 2 and sorted(r.nodes_left_unused) == list(range(16, 20))
    assert res.mesh.n_faces == 18 and res.mesh.n_vertices == 16
    res = run_repairs(m, ["T302"], g, min_piece_faces=1000)  # the largest always stays
    assert res.mesh.n_faces == 18


def test_only_selects_repairs(tmp_path):
    name = FIX / "corrupt/duplicated-facets-k10.2dm"
    rep = fix_file(str(name), None, "strict", only=["S104"], dry_run=True)
    assert rep.repairs == [] and rep.after == rep.before
    assert {u.code: u.reason for u in rep.unrepaired}["S103"] == \
        "its repair was not selected (--only)"
    code, _, err = run_cli("fix", str(name), "--only", "X999", "--dry-run")
    assert code == 2 and "no repair for this code" in err


# --- the output contract ------------------------------------------------------------------
def test_refuses_to_overwrite_the_input_by_any_name(tmp_path):
    src = tmp_path / "m.14"
    src.write_bytes((FIX / "corrupt/orphan-vertices-k10.14").read_bytes())
    sha = _sha(src)
    (tmp_path / "link.14").symlink_to(src)
    os.link(src, tmp_path / "hard.14")
    for target in (src, tmp_path / "hard.14", tmp_path / "." / "m.14"):
        with pytest.raises(InputError, match="refusing to write over the input"):
            fix_file(str(src), str(target))
    code, _, err = run_cli("fix", str(src), "-o", str(tmp_path / "link.14"))
    assert code == 2 and "refusing to write over the input" in err, err
    assert _sha(src) == sha
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hard.14", "link.14", "m.14"]


#: a 3 x 3-node grid (nodes 1-9, 8 elements) with orphan node 10, an open boundary along
#: the bottom row and a land boundary round the rest, as ADCIRC's fort.14 lays them out
GRID_14 = "\n".join([
    "hand-made grid", "8 10",
    *(f"{k + 1} {k % 3}.0 {k // 3}.0 5.0" for k in range(9)), "10 9.0 9.0 5.0",
    "1 3 1 2 5", "2 3 1 5 4", "3 3 2 3 6", "4 3 2 6 5",
    "5 3 4 5 8", "6 3 4 8 7", "7 3 5 6 9", "8 3 5 9 8",
    "1 = Number of open boundaries", "3 = Total number of open boundary nodes",
    "3 = Number of nodes for open boundary 1", "1", "2", "3",
    "1 = Number of land boundaries", "7 = Total number of land boundary nodes",
    "7 0 = Number of nodes for land boundary 1", "3", "6", "9", "8", "7", "4", "1", ""])


def test_fort14_output_stays_fort14_with_its_boundary_sections(tmp_path):
    src = tmp_path / "fort.14"
    src.write_text(GRID_14)
    out = tmp_path / "out.14"
    rep = fix_file(str(src), str(out))
    assert [r.code for r in rep.repairs if r.applied] == ["S104"] and rep.format == "adcirc"
    lines = out.read_text().splitlines()
    assert lines[1].split() == ["8", "9"] and len(lines) == 2 + 9 + 8 + 16
    assert [ln.split("=")[0].split() for ln in lines[19:]] == [
        ["1"], ["3"], ["3"], ["1"], ["2"], ["3"], ["1"], ["7"], ["7", "0"],
        ["3"], ["6"], ["9"], ["8"], ["7"], ["4"], ["1"]]
    back = read_mesh(str(out))
    assert back.format == "adcirc" and back.n_vertices == 9
    assert [s.nodes.tolist() for s in back.boundaries.open] == [[0, 1, 2]]
    assert [(s.ibtype, s.nodes.tolist()) for s in back.boundaries.land] == [
        (0, [2, 5, 8, 7, 6, 3, 0])]


@pytest.mark.parametrize(("src_name", "out_name", "says"), [
    ("fort.14", "out.ply", "fix writes the input's format (ADCIRC fort.14 / .grd) with its "
     "labels and boundary sections; name the output .14, .grd, .gr3"),
    ("fort.14", "out.2dm", "fix writes the input's format (ADCIRC fort.14"),
    ("corrupt/duplicated-facets-k10.2dm", "o.14", "fix writes the input's format (SMS .2dm)"),
    ("corrupt/reversed-face.ply", "fort.14", "fix writes a ply input in a meshio format "
     "(vertices and triangles), not ADCIRC fort.14 / .grd; name the output .ply"),
    ("corrupt/reversed-face.ply", "o.2dm", "fix writes a ply input in a meshio format "
     "(vertices and triangles), not SMS .2dm")])
def test_an_output_name_of_another_format_is_refused(tmp_path, src_name, out_name, says):
    """fix writes the input's format where it has a writer for it (its labels and boundary
    sections exist only there), so an output named for another format would be a file whose
    name lies about its content; refused before any work, nothing written."""
    src = tmp_path / "fort.14"
    if src_name == "fort.14":
        src.write_text(GRID_14)
    else:
        src = FIX / src_name
    code, _, err = run_cli("fix", str(src), "-o", str(tmp_path / out_name))
    assert code == 2 and f"{out_name}: {says}" in err, err
    assert not (tmp_path / out_name).exists()


def test_names_of_the_same_or_no_format_are_written_in_the_inputs(tmp_path):
    src = tmp_path / "fort.14"
    src.write_text(GRID_14)
    for name in ("hgrid.gr3", "fixed", "fort.14.fixed"):  # gr3 is the same text layout
        assert fix_file(str(src), str(tmp_path / name)).written
        assert (tmp_path / name).read_text().splitlines()[1].split() == ["8", "9"]
    assert fix_file(str(FIX / "corrupt/reversed-face.ply"), str(tmp_path / "m")).written
    assert (tmp_path / "m").read_bytes().startswith(b"ply\n")


def test_a_meshio_input_goes_to_the_meshio_format_its_name_says(tmp_path):
    src = FIX / "corrupt/reversed-face.ply"
    rep = fix_file(str(src), str(tmp_path / "o.vtk"))
    assert rep.after.verdict == "PASS" and not rep.byte_copy
    back = read_mesh(str(tmp_path / "o.vtk"))
    fix_file(str(src), str(tmp_path / "o.ply"))
    ply = read_mesh(str(tmp_path / "o.ply"))
    assert (tmp_path / "o.vtk").read_bytes()[:30].startswith(b"# vtk DataFile")
    assert back.faces.tolist() == ply.faces.tolist() and back.n_faces == ply.n_faces > 0
    assert np.array_equal(back.vertices, ply.vertices)


def test_an_input_without_a_writer_is_written_as_ply_even_unchanged(tmp_path):
    """A Triangle .node/.ele pair with nothing to repair: the output is a PLY of it, not a
    byte copy of the .node file (which would lose the elements)."""
    (tmp_path / "m.node").write_text("4 2 1 0\n1 0 0 1\n2 1 0 2\n3 1 1 3\n4 0 1 4\n")
    (tmp_path / "m.ele").write_text("2 3 0\n1 1 2 3\n2 1 3 4\n")
    rep = fix_file(str(tmp_path / "m.node"), str(tmp_path / "o.ply"))
    assert not any(r.applied for r in rep.repairs) and not rep.byte_copy
    back = read_mesh(str(tmp_path / "o.ply"))
    assert back.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert back.vertices[:, 2].tolist() == [1.0, 2.0, 3.0, 4.0]
    code, _, err = run_cli("fix", str(tmp_path / "m.node"), "-o", str(tmp_path / "o.14"))
    assert code == 2 and "o.14: fix writes a Triangle .node + .ele input in a meshio" in err


def test_bad_outputs_are_usage_errors(tmp_path):
    src = str(FIX / "corrupt/orphan-vertices-k10.14")
    with pytest.raises(InputError, match="-o FIXED is required"):
        fix_file(src, None)
    with pytest.raises(InputError, match="it is a folder"):
        fix_file(src, str(tmp_path))
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="cannot write"):
        fix_file(src, str(tmp_path / "file" / "out.14"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_dry_run_writes_nothing_and_json_matches_the_schema(tmp_path):
    import jsonschema

    out = tmp_path / "x.14"
    code, stdout, _ = run_cli("fix", str(FIX / "corrupt/orphan-vertices-k10.14"), "-o",
                              str(out), "--dry-run", "-f", "json")
    assert code == 0 and not out.exists() and list(tmp_path.iterdir()) == []
    doc = json.loads(stdout)
    code, schema, _ = run_cli("schema", "fix")
    assert code == 0
    jsonschema.validate(doc, json.loads(schema))
    assert doc["dry_run"] and not doc["written"]
    assert doc["before"]["failed"] == {"S104": 10, "T301": 0, "T304": 0}
    assert doc["after"]["failed"] == {}


def test_same_input_same_bytes(tmp_path):
    for name in ("corrupt/coincident-nodes-seam.14", "corrupt/reversed-face.ply"):
        a, b = tmp_path / f"a-{Path(name).name}", tmp_path / f"b-{Path(name).name}"
        code, _, err = run_cli("fix", str(FIX / name), "-o", str(a))  # another process
        assert code == 0, err
        fix_file(str(FIX / name), str(b))
        assert a.read_bytes() == b.read_bytes()
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("name", sorted(n for n in READABLE if MANIFEST[n]["valid"]))
def test_valid_fixture_is_a_byte_copy(name, tmp_path):
    out = tmp_path / Path(name).name
    rep = fix_file(str(FIX / name), str(out), "strict")
    assert rep.byte_copy and rep.repairs == [] and rep.label_map is None
    assert out.read_bytes() == (FIX / name).read_bytes()


def test_real_grids_are_left_byte_identical(realdata, tmp_path):
    files = sorted(p for p in realdata.iterdir() if p.suffix in (".14", ".msh"))
    assert files
    for p in files:
        out = tmp_path / p.name
        rep = fix_file(str(p), str(out), "coastal")
        assert rep.repairs == [] and rep.byte_copy, (p.name, rep.repairs)
        assert out.read_bytes() == p.read_bytes()
        # and the kernels themselves find nothing to change
        res = run_repairs(read_mesh(str(p)), list(rep.selected),
                          load_rules("coastal").geometry)
        assert not res.changed, p.name


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_mixed_defects_give_back_the_original_grid(seed):
    """Reversed faces, appended duplicates and appended orphans on a grid TIN: the fix is
    the grid itself, face for face and node for node (the closed-form answer)."""
    g = grid_mesh(6, 7)
    rng = np.random.default_rng(seed)
    f = g.faces.copy()
    rev = rng.choice(len(f), 5, replace=False)
    f[rev] = f[rev][:, [0, 2, 1]]
    dup = rng.choice(len(f), 4, replace=False)
    f = np.vstack([f, g.faces[dup]])
    v = np.vstack([g.vertices, rng.uniform(0.2, 0.8, (3, 3)) + np.array([1.0, 1, 0])])
    res = run_repairs(TriMesh(v, f), ["S103", "M203", "S104"], load_rules("default").geometry)
    assert {r.code: r.count for r in res.repairs} == {"S103": 4, "M203": 5, "S104": 3}
    assert sorted(i.label for i in res.repairs[1].items) == sorted(rev.tolist())
    assert np.array_equal(res.mesh.faces, g.faces)
    assert np.array_equal(res.mesh.vertices, g.vertices)


def test_gr3_and_2dm_outputs_keep_their_format_and_lists(tmp_path):
    from tinvalidate.io.writers import twodm_text

    src = tmp_path / "hgrid.gr3"
    src.write_bytes((FIX / "corrupt/orphan-vertices-k10.14").read_bytes())
    rep = fix_file(str(src), str(tmp_path / "fixed.gr3"), "strict")
    m = read_mesh(str(tmp_path / "fixed.gr3"))
    assert rep.format == "schism" and m.format == "schism" and m.n_vertices == 8686
    assert rep.after.verdict == "PASS"
    # 2dm: a node string through a seam copy and an orphan: redirected, then dropped
    _, seamed, on, copy = _seamed()
    orphan = seamed.n_vertices
    v = np.vstack([seamed.vertices, [[9.0, 9.0, 0.0]]])
    ns = [np.array([0, int(copy[on[1]]), orphan, 1])]
    m = TriMesh(v, seamed.faces, np.arange(1, len(v) + 1), nodestrings=ns)
    p = tmp_path / "m.2dm"
    p.write_text(twodm_text(m))
    out = tmp_path / "f.2dm"
    fix_file(str(p), str(out), "default")
    back = read_mesh(str(out))
    (s,) = back.nodestrings
    assert back.vertex_labels[s].tolist() == [1, int(on[1]) + 1, 2]


def test_corrupted_real_grid_with_weirs_comes_back_exactly(realdata, tmp_path):
    """timevaryingweirs.14 (IBTYPE 24 weir pairs) with appended duplicates and orphan
    nodes: the fix is the grid as our writer writes it, boundary section and all, and every
    B check has the status it had."""
    p = realdata / "timevaryingweirs.14"
    m = read_mesh(str(p))
    assert any(s.paired is not None for s in m.boundaries.land)
    rng = np.random.default_rng(7)
    dup = rng.choice(m.n_faces, 5, replace=False)
    top_v, top_f = int(m.vertex_labels.max()), int(m.face_labels.max())
    bad = TriMesh(np.vstack([m.vertices, m.vertices[:3] + np.array([1e-3, 1e-3, 0])]),
                  np.vstack([m.faces, m.faces[dup]]),
                  np.concatenate([m.vertex_labels, top_v + 1 + np.arange(3)]),
                  np.concatenate([m.face_labels, top_f + 1 + np.arange(5)]),
                  extras=dict(m.extras), boundaries=m.boundaries, title=m.title)
    src = tmp_path / "bad.14"
    src.write_text(fort14_text(bad))
    out = tmp_path / "fixed.14"
    rep = fix_file(str(src), str(out), "coastal")
    assert {r.code: r.count for r in rep.repairs} == {"S103": 5, "S104": 3}
    assert out.read_text() == fort14_text(m)
    b0, b1 = validate(m, "coastal"), validate(read_mesh(str(out)), "coastal")
    for c in b0.all_checks():
        if c.code.startswith("B"):
            assert b1.check(c.code).status == c.status, c.code


@pytest.mark.parametrize("name", ["corrupt/moebius-strip.2dm", "corrupt/reversed-face.ply",
                                  "corrupt/fin-edge.ply", "corrupt/bowtie-vertex.2dm"])
def test_orientation_union_find_equals_the_double_cover(name):
    """The numba union-find (large meshes) and the sparse double cover (small ones) give
    the same halves and the same non-orientable faces; plus random flips on a grid."""
    from tinvalidate import repair as rp
    from tinvalidate import topology as topo

    meshes = [read_mesh(str(FIX / name)).faces]
    rng = np.random.default_rng(5)
    f = grid_mesh(9, 11).faces.copy()
    flip = rng.random(len(f)) < 0.3
    f[flip] = f[flip][:, [0, 2, 1]]
    meshes.append(f)
    for faces in meshes:
        n = int(faces.max()) + 1
        inc = topo.edge_incidence(faces, n)
        _, h1, h2 = topo.twin_pairs(inc)
        flat = faces.reshape(-1)
        args = (len(faces), (h1 // 3).astype(np.int64), (h2 // 3).astype(np.int64),
                flat[h1] == flat[h2])
        c1, k1, b1 = rp._orientation_cover(*args)
        c2, k2, b2 = rp._orientation_union_find(*args)
        assert np.array_equal(b1, b2)
        assert np.array_equal(k1[~b1], k2[~b2])  # halves mean nothing on a Moebius band
        # the same partition into components
        pairs = len(np.unique(np.column_stack([c1, c2]), axis=0))
        assert pairs == len(np.unique(c1)) == len(np.unique(c2))


def test_a_larger_residual_counts_as_worse_without_more_findings():
    """T301 fails with no findings; a fix that raised its residual would make it worse."""
    from tinvalidate.commands.fix import worse_checks

    def annulus(holes: int) -> TriMesh:
        g = grid_mesh(12, 12)
        gone = [(3, 3), (7, 7)][:holes]
        keep = np.ones(len(g.faces), bool)
        for r, c in gone:  # drop the two faces of one interior grid cell: one hole each
            k = 2 * (r * 11 + c)
            keep[[k, k + 1]] = False
        return TriMesh(g.vertices, g.faces[keep])

    disk = {"components": 1, "holes": 0}
    one = validate(annulus(1), "default", expected=disk)
    two = validate(annulus(2), "default", expected=disk)
    assert one.check("T301").finding_count == two.check("T301").finding_count == 0
    assert (one.check("T301").measured["residual"], two.check("T301").measured["residual"]) \
        == ("1", "2")
    assert "T301" in worse_checks(one, two)
    assert "T301" not in worse_checks(two, one)
