"""G406 on meshes with reversed faces, duplicates and fins: the argument on the faces turned
counter-clockwise (``reoriented_suspects``) confines the pairwise search to the faces near
the suspect ones where it proves every overlap lies inside those; else the search runs over
every face as before. Each hand-made mesh is checked against shapely's brute force over
every pair of faces (intersection area > 0) and against the search over every face."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely

from tinvalidate import TriMesh, validate
from tinvalidate.checks import geometry as cg
from tinvalidate.geometry import embedding
from tinvalidate.geometry.embedding import overlapping_face_pairs
from tinvalidate.triangulate import grid_tin


def _grid(n: int = 8, x0: float = 0.0, y0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """An n x n vertex grid TIN of unit cells, 2 (n - 1)^2 counter-clockwise faces."""
    v, f = grid_tin(np.zeros((n, n)), x0 + np.arange(float(n)), y0 + np.arange(float(n))[::-1])
    return v, f.astype(np.int64)


def _reverse(f: np.ndarray, rows) -> np.ndarray:
    f = f.copy()
    f[rows] = f[rows][:, [0, 2, 1]]
    return f


def _brute_pairs(v: np.ndarray, f: np.ndarray) -> set[tuple[int, int]]:
    """Pairs (i < j) of faces whose plan-view interiors intersect, by shapely."""
    polys = [shapely.Polygon(v[t, :2]) for t in f]
    return {(i, j) for i, j in itertools.combinations(range(len(f)), 2)
            if polys[i].area > 0 and polys[j].area > 0
            and polys[i].intersection(polys[j]).area > 1e-12}


def _g406(v: np.ndarray, f: np.ndarray):
    mesh = TriMesh(v, f, coordinates="projected")
    report = validate(mesh, rules={"extends": "default", "expected": None}, select=["G406"])
    return next(c for layer in report.layers for c in layer.checks if c.code == "G406")


def _run_both(monkeypatch, v, f):
    """(G406 as shipped, G406 with the reoriented argument turned off, what the argument
    returned: the suspect faces, or None)."""
    calls = []
    real = embedding.reoriented_suspects

    def spy(*a, **k):
        calls.append(real(*a, **k))
        return calls[-1]

    monkeypatch.setattr(cg, "reoriented_suspects", spy)
    shipped = _g406(v, f)
    monkeypatch.setattr(cg, "reoriented_suspects", lambda *a, **k: None)
    full = _g406(v, f)
    monkeypatch.undo()
    return shipped, full, calls


def _same_outcome(a, b) -> None:
    assert a.status == b.status and a.message == b.message
    assert a.measured == b.measured
    assert [(x.index, x.value) for x in a.findings] == [(x.index, x.value) for x in b.findings]


def test_reversed_faces_are_proven_disjoint_without_the_search(monkeypatch):
    v, f = _grid()
    f = _reverse(f, [3, 17, 18, 40, 97])  # 18 is 17's neighbour: two reversed side by side
    assert _brute_pairs(v, f) == set()
    shipped, full, calls = _run_both(monkeypatch, v, f)
    assert len(calls) == 1 and calls[0] is not None and len(calls[0]) == 0  # no suspects
    _same_outcome(shipped, full)
    assert shipped.status == "pass" and shipped.measured["pairwise_search"] == "done"
    assert shipped.measured["certificate"] == "the mesh is not a consistently oriented manifold"
    sizes = []
    real = cg.overlapping_face_pairs

    def counted(corners, *a, **k):
        sizes.append(len(corners))
        return real(corners, *a, **k)

    monkeypatch.setattr(cg, "overlapping_face_pairs", counted)
    assert _g406(v, f).status == "pass" and sizes == [0]  # the search looked at no face


def test_reversed_faces_on_a_1_percent_grid_match_the_full_search(monkeypatch):
    v, f = _grid(30)
    rows = np.random.default_rng(4).choice(len(f), len(f) // 100, replace=False)
    f = _reverse(f, rows)
    shipped, full, calls = _run_both(monkeypatch, v, f)
    assert len(calls) == 1 and calls[0] is not None and len(calls[0]) == 0
    _same_outcome(shipped, full)
    assert len(overlapping_face_pairs(v[f][:, :, :2])[0]) == 0


def _cases():
    """(name, vertices, faces, whether the argument confines the search): meshes with
    reversed faces and overlaps, fins, duplicates or zero-area faces."""
    v, f = _grid(6)  # 50 faces; vertex (r, c) is r * 6 + c, row 0 at the top (y = 5)
    rev = [7, 30]
    # a fold: interior vertex 14 (x 2, y 3) dragged 1.6 east, over its eastern neighbours;
    # counter-clockwise faces round it then overlap other counter-clockwise faces, outside
    # every suspect face: the argument must decline (its ring test sees winding 2)
    vf = v.copy()
    vf[14, 0] += 1.6
    yield "fold", vf, _reverse(f, rev), False
    # a face folded over its neighbour: boundary vertex 0's corner face (0, 1, 7)'s vertex
    # 0 moved across the diagonal (1, 7)... as a fresh vertex so the rest stays intact
    vb = np.concatenate([v, [[1.8, 3.8, 0.0]]])
    fb = f.copy()
    corner = int(np.flatnonzero((f == 0).any(axis=1))[0])
    fb[corner] = np.where(fb[corner] == 0, 36, fb[corner])
    yield "folded-over-neighbour", vb, _reverse(fb, rev), True
    # a bowtie: a triangle hung on corner vertex 5 (x 5, y 5), folded back over the grid
    vt = np.concatenate([v, [[3.5, 4.5, 0.0], [4.5, 3.2, 0.0]]])
    ft = np.concatenate([f, [[5, 36, 37]]])
    yield "bowtie-fold", vt, _reverse(ft, rev), True
    # overlapping islands: a second grid shifted by (2.5, 2.5)
    v2, f2 = _grid(4, 2.5, 2.5)
    vi = np.concatenate([v, v2])
    fi = np.concatenate([f, f2 + len(v)])
    yield "overlapping-islands", vi, _reverse(fi, [*rev, len(f) + 1]), False
    # a nested island, wholly inside the first (boundaries disjoint, covered twice)
    v3, f3 = _grid(3, 1.25, 1.25)
    vn = np.concatenate([v, v3 * [0.5, 0.5, 1] + [0.6, 0.6, 0]])
    fn = np.concatenate([f, f3 + len(v)])
    yield "nested-island", vn, _reverse(fn, rev), False
    # a fin: a third face on interior edge (14, 15), standing off to the north
    vq = np.concatenate([v, [[2.5, 3.6, 0.0]]])
    fq = np.concatenate([f, [[14, 15, 36]]])
    yield "fin", vq, _reverse(fq, rev), True
    # a duplicated face (corner order rotated) and a duplicated, reversed one
    yield "duplicates", v, _reverse(np.concatenate([f, f[[12]][:, [1, 2, 0]], f[[33]]]),
                                    [*rev, len(f) + 1]), True
    # a zero-area face beside the reversed ones (three collinear vertices on a fresh edge)
    vz = np.concatenate([v, [[6.0, 0.0, 0.0], [7.0, 0.0, 0.0]]])
    fz = np.concatenate([f, [[35, 36, 37]]])
    yield "zero-area", vz, _reverse(fz, rev), True


@pytest.mark.parametrize("numba", ["0", "1"])
@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: c[0])
def test_confined_search_finds_the_pairs_of_the_full_search(monkeypatch, case, numba):
    """Each case on the numpy passes and on the compiled ``_suspects_kernel``."""
    if numba == "1":
        pytest.importorskip("numba")
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    name, v, f, confined = case
    brute = _brute_pairs(v, f)
    assert bool(brute) == (name != "zero-area"), name
    shipped, full, calls = _run_both(monkeypatch, v, f)
    assert len(calls) == 1 and (calls[0] is not None) == confined, name
    if confined:
        assert 0 < len(calls[0]) < len(f) or name == "zero-area"
    _same_outcome(shipped, full)
    assert shipped.measured["overlapping_pairs"] == len(brute)
    assert {x.index for x in shipped.findings} == {i for p in brute for i in p}
    pa, pb = overlapping_face_pairs(v[f][:, :, :2])
    assert {(int(a), int(b)) for a, b in zip(pa, pb, strict=True)} == brute


def _brute_edge_ids(f: np.ndarray) -> tuple[list[int], list[int], list[tuple[int, int]]]:
    """(ids of the edges with more than two faces; of the two-face edges both faces traverse
    the same way; the sorted unique edges whose positions those are), by plain Python."""
    faces_of: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for a, b, c in f.tolist():
        for x, y in ((a, b), (b, c), (c, a)):
            faces_of.setdefault((min(x, y), max(x, y)), []).append((x, y))
    edges = sorted(faces_of)
    fins = [i for i, e in enumerate(edges) if len(faces_of[e]) > 2]
    same = [i for i, e in enumerate(edges)
            if len(faces_of[e]) == 2 and faces_of[e][0] == faces_of[e][1]]
    return fins, same, edges


@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: c[0])
def test_scattered_copy_finds_the_same_without_the_file_order_table(monkeypatch, case):
    """The cases in random vertex and face order: on the renumbered path (numba's Z-order
    copy) with the mappings to the file-order edge table disabled, M201's and M203's edge
    findings (ids and vertices) and G406's pairs are brute force's and the report is the
    plain path's, byte for byte."""
    pytest.importorskip("numba")
    import tinvalidate._renumber as ren_mod
    from tinvalidate.context import MeshContext

    name, v, f, _ = case
    rng = np.random.default_rng(11)
    vp = rng.permutation(len(v))
    inv = np.empty_like(vp)
    inv[vp] = np.arange(len(vp))
    fp = rng.permutation(len(f))
    v, f = v[vp], inv[f][fp]
    brute = _brute_pairs(v, f)
    fins, same, edges = _brute_edge_ids(f)
    rules = {"extends": "default", "expected": None}
    texts = []
    for ren in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        mesh = TriMesh(v, f, coordinates="projected")
        assert (MeshContext(mesh).renumbering is not None) == (ren == "1")
        if ren == "1":
            for fn in ("_records", "_edges_back", "_per_vertex_back"):
                monkeypatch.setattr(ren_mod, fn, None)
        rep = validate(mesh, rules=rules, select=["S", "M", "G406"])
        got = {c.code: c for layer in rep.layers for c in layer.checks}
        assert not [c.code for c in got.values() if c.status == "error"], name
        g = got["G406"]
        assert g.measured["overlapping_pairs"] == len(brute), name
        assert {x.index for x in g.findings} == {i for p in brute for i in p}, name
        for code, want in (("M201", fins), ("M203", same)):
            found = got[code].findings
            assert [x.index for x in found] == want, (name, code)
            assert [tuple(sorted(x.vertices)) for x in found] == [edges[i] for i in want]
        texts.append(rep.to_json(timings=False))
    assert texts[0] == texts[1], name
    assert fins or same, name
