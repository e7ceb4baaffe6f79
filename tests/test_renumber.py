"""The renumbered path (``_renumber``: numba kernels on a Z-order copy of a scattered mesh)
gives exactly what the plain path gives, in the file's numbering: on hand-made meshes with
every core defect (against brute-force Python), on randomly permuted copies (the same
findings mapped through the permutation), and on every fixture's stored report digest."""

from __future__ import annotations

import importlib.util
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from tinvalidate import TriMesh, _fast, validate
from tinvalidate._renumber import locality, wanted
from tinvalidate.context import MeshContext

pytestmark = pytest.mark.skipif(not _fast.HAVE_NUMBA, reason="numba not installed")


def _grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """An n x n node grid TIN, two triangles per cell (main diagonal), counter-clockwise."""
    xx, yy = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    v = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(n * n)])
    q = np.arange(n * n).reshape(n, n)[:-1, :-1].ravel()
    f = np.concatenate([np.column_stack([q, q + 1, q + n + 1]),
                        np.column_stack([q, q + n + 1, q + n])])
    return v, f


def _defect_mesh() -> tuple[np.ndarray, np.ndarray]:
    """A 7 x 7 grid TIN (72 faces) plus: face 3 again rotated, face 7 reversed and face 3 a
    third time (3 duplicates); a fin on interior edge (22, 23) (vertex 49); a bowtie at
    corner vertex 0 (vertices 50, 51); orphan vertex 52; face 20 flipped."""
    v, f = _grid(7)
    f[20] = f[20][[0, 2, 1]]
    extra_v = [(1.5, 1.5, 3.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (50.0, 50.0, 0.0)]
    extra_f = [f[3][[1, 2, 0]], f[7][[0, 2, 1]], f[3], (22, 23, 49), (0, 50, 51)]
    return np.concatenate([v, extra_v]), np.concatenate([f, extra_f]).astype(np.int64)


def _brute(f: np.ndarray, n_v: int) -> dict:
    """Edge face counts, fans per vertex, duplicate copies and orphans by plain Python."""
    edge_faces: dict[tuple[int, int], list[int]] = defaultdict(list)
    for i, (a, b, c) in enumerate(f.tolist()):
        for x, y in ((a, b), (b, c), (c, a)):
            edge_faces[(min(x, y), max(x, y))].append(i)
    parent = {}  # union-find over corners (face, vertex) glued across two-face edges

    def find(x):
        while parent.setdefault(x, x) != x:
            x = parent[x]
        return x

    for (a, b), fs in edge_faces.items():
        if len(fs) == 2:
            for w in (a, b):
                parent[find((fs[0], w))] = find((fs[1], w))
    fans = [0] * n_v
    for i, row in enumerate(f.tolist()):
        for w in row:
            if find((i, w)) == (i, w):
                fans[w] += 1
    seen, dups = set(), []
    for i, row in enumerate(f.tolist()):
        key = tuple(sorted(row))
        if key in seen:
            dups.append(i)
        seen.add(key)
    used = set(f.reshape(-1).tolist())
    directed = defaultdict(int)
    for a, b, c in f.tolist():
        for x, y in ((a, b), (b, c), (c, a)):
            directed[(x, y)] += 1
    same_way = sorted(e for e, fs in edge_faces.items()
                      if len(fs) == 2 and 2 in (directed[e], directed[e[::-1]]))
    return {"same_way": same_way, "edges": {k: len(x) for k, x in edge_faces.items()},
            "fans": fans, "dups": dups, "orphans": [i for i in range(n_v) if i not in used]}


def _products(v, f, monkeypatch, renumber: str) -> dict:
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    monkeypatch.setenv("TINVALIDATE_RENUMBER", renumber)
    ctx = MeshContext(TriMesh(v, f))
    inc, fans, b = ctx.incidence, ctx.fans, ctx.boundary
    r = ctx.renumbering
    dups = (_fast.duplicate_faces(ctx.faces, ctx.n_vertices) if r is None else
            _fast.duplicate_faces(r.faces, ctx.n_vertices, r.fperm))
    return {"renumbered": r is not None, "edges": inc.edges, "count": inc.face_count,
            "order": inc.order, "first": inc.first, "t": ctx.face_count, "d": ctx.degree,
            "fans": fans.per_vertex, "special": fans.special_corners,
            "loops": b.loop_of_edge, "n_loops": b.n_loops, "closed": b.closed,
            "components": ctx.n_components, "vertex_component": ctx.vertex_component,
            "dups": dups, "inconsistent": (r.inconsistent if r is not None else
                                           _fast.inconsistent_edges(ctx.faces, inc, len(v)))}


def test_renumbered_products_equal_plain_and_brute_force(monkeypatch):
    v, f = _defect_mesh()
    plain = _products(v, f, monkeypatch, "0")
    ren = _products(v, f, monkeypatch, "1")
    assert not plain["renumbered"] and ren["renumbered"]
    for key, value in plain.items():
        if key == "renumbered":
            continue
        other = ren[key]
        assert np.asarray(value).dtype == np.asarray(other).dtype, key
        assert np.array_equal(value, other), key
    brute = _brute(f, len(v))
    assert {tuple(e): int(c) for e, c in zip(ren["edges"].tolist(), ren["count"],
                                             strict=True)} == brute["edges"]
    assert ren["fans"].tolist() == brute["fans"]
    assert ren["dups"].tolist() == brute["dups"] == [72, 73, 74]
    assert np.flatnonzero(ren["t"] == 0).tolist() == brute["orphans"] == [52]
    assert sorted(map(tuple, ren["edges"][ren["inconsistent"]].tolist())) == brute["same_way"]
    assert len(brute["same_way"]) >= 3
    assert ren["fans"][0] == 2 and brute["edges"][(22, 23)] == 3


def test_permuted_copy_gives_the_same_findings_through_the_permutation(monkeypatch):
    v, f = _defect_mesh()
    rng = np.random.default_rng(7)
    vp = rng.permutation(len(v))  # new position -> old vertex
    inv = np.empty_like(vp)
    inv[vp] = np.arange(len(vp))
    fp = rng.permutation(len(f))  # new face row -> old face row
    v2, f2 = v[vp], inv[f][fp]
    base = _products(v, f, monkeypatch, "0")
    perm = _products(v2, f2, monkeypatch, "1")
    assert perm["renumbered"]
    assert np.array_equal(perm["fans"], base["fans"][vp])
    assert np.array_equal(perm["t"], base["t"][vp])
    assert np.array_equal(perm["d"], base["d"][vp])
    pairs = {tuple(sorted(vp[e].tolist())): c for e, c in zip(perm["edges"], perm["count"],
                                                              strict=True)}
    assert pairs == {tuple(e): c for e, c in zip(base["edges"].tolist(), base["count"],
                                                 strict=True)}
    assert perm["n_loops"] == base["n_loops"] and perm["components"] == base["components"]
    # the copies found are copies of the same vertex sets (which copy is "later" follows
    # the face order, which the permutation changed)
    assert len(perm["dups"]) == len(base["dups"]) == 3
    assert ({tuple(sorted(vp[f2[i]].tolist())) for i in perm["dups"]}
            == {tuple(sorted(f[i].tolist())) for i in base["dups"]})
    # the reports agree once mapped: M202's bowtie vertex and S104's orphan, by position
    rep = validate(TriMesh(v2, f2), rules={"select": ["S", "M", "T"]})
    assert [int(vp[x.index]) for x in rep.findings("S104")] == [52]
    assert [int(vp[x.index]) for x in rep.findings("M202")] == [0]
    fins = sorted(sorted(vp[perm["edges"][x.index]].tolist()) for x in rep.findings("M201"))
    base_rep = validate(TriMesh(v, f), rules={"select": ["S", "M", "T"]})
    assert fins == sorted(base["edges"][x.index].tolist() for x in base_rep.findings("M201"))
    assert [22, 23] in fins and len(fins) == 7


def test_invalid_indices_never_renumber_and_report_as_plain(monkeypatch):
    v, f = _defect_mesh()
    f = f.copy()
    f[5, 1] = len(v) + 3
    out = []
    for ren in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        assert MeshContext(TriMesh(v, f)).renumbering is None
        out.append(validate(TriMesh(v, f), rules={"select": ["S", "M", "T"]})
                   .to_json(timings=False))
    assert out[0] == out[1]


def test_locality_test_tells_scattered_from_spatial_order(monkeypatch):
    monkeypatch.delenv("TINVALIDATE_RENUMBER", raising=False)
    rng = np.random.default_rng(3)
    n = 20_000
    inv = rng.permutation(n)
    grid = np.arange(n - 201)
    g = np.column_stack([grid, grid + 1, grid + 200])
    assert locality(g, n) == pytest.approx(1 / n) and not wanted(g, n)
    assert locality(inv[g], n) > 0.2 and wanted(inv[g], n)


def _reports_module():
    path = Path(__file__).with_name("test_reports_unchanged.py")
    spec = importlib.util.spec_from_file_location("_reports_unchanged", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("rules", ["default", "schism"])
def test_every_fixture_report_is_the_stored_one_on_the_renumbered_path(monkeypatch, rules):
    mod = _reports_module()
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    monkeypatch.setenv("TINVALIDATE_RENUMBER", "1")
    names = mod._fixture_files()
    assert len(names) > 20
    for name in names:
        assert mod.report_digest(name, rules) == mod.STORED[f"{name} {rules}"], name


def test_morton_order_is_the_stable_order_of_the_cell_keys():
    """The radix-sorted Z-order equals a stable argsort of the cell keys computed here
    (non-finite points first, ties in vertex order), whatever the number of key bits."""
    from tinvalidate._renumber import _morton_order

    def spread(q):
        q = q & 0xFFFF
        q = (q | (q << 8)) & 0x00FF00FF
        q = (q | (q << 4)) & 0x0F0F0F0F
        q = (q | (q << 2)) & 0x33333333
        return (q | (q << 1)) & 0x55555555

    rng = np.random.default_rng(3)
    for n, bits in [(7, 1), (1000, 4), (50_000, 7), (50_000, 13)]:
        x, y = rng.random(n), rng.random(n)
        x[1::17] = np.nan
        y[5::29] = np.inf
        fin = np.isfinite(x) & np.isfinite(y)
        x0, y0 = x[fin].min(), y[fin].min()
        scale = ((1 << bits) - 1) / max(x[fin].max() - x0, y[fin].max() - y0)
        key = np.zeros(n, np.int64)
        key[fin] = (spread(((x[fin] - x0) * scale).astype(np.int64))
                    | (spread(((y[fin] - y0) * scale).astype(np.int64)) << 1))
        perm, inv = _morton_order(x, y, bits)
        assert perm.tolist() == np.argsort(key, kind="stable").tolist()
        assert inv[perm].tolist() == list(range(n))


def _holed_defect_mesh() -> tuple[np.ndarray, np.ndarray]:
    """``_defect_mesh`` with interior face 14 removed (a hole) and a second component (one
    triangle far away), shuffled: vertices and faces in random order."""
    v, f = _defect_mesh()
    f = np.delete(f, 14, axis=0)
    v = np.concatenate([v, [(90.0, 0.0, 0.0), (91.0, 0.0, 0.0), (90.0, 1.0, 0.0)]])
    f = np.concatenate([f, [(len(v) - 3, len(v) - 2, len(v) - 1)]])
    rng = np.random.default_rng(11)
    vp = rng.permutation(len(v))  # new position -> old vertex
    inv = np.empty_like(vp)
    inv[vp] = np.arange(len(vp))
    return v[vp], inv[f][rng.permutation(len(f))]


def _brute_boundary(f: np.ndarray, n_v: int) -> tuple[list[int], list[int], int, int]:
    """(pinched vertices, their boundary edges, components, chi) by plain Python."""
    edge_faces: dict[tuple[int, int], int] = defaultdict(int)
    for a, b, c in f.tolist():
        for x, y in ((a, b), (b, c), (c, a)):
            edge_faces[(min(x, y), max(x, y))] += 1
    bdeg = [0] * n_v
    for (a, b), k in edge_faces.items():
        if k == 1:
            bdeg[a] += 1
            bdeg[b] += 1
    root = _vertex_roots(f, n_v)
    used = set(f.reshape(-1).tolist())
    pinched = [i for i in range(n_v) if bdeg[i] > 2]
    return (pinched, [bdeg[i] for i in pinched], len({root[i] for i in used}),
            n_v - len(edge_faces) + len(f))


def _vertex_roots(f: np.ndarray, n_v: int) -> list[int]:
    """Each vertex's component root, by union-find over the faces' vertices."""
    parent = list(range(n_v))

    def find(x):
        while parent[x] != x:
            x = parent[x]
        return x

    for a, b, c in f.tolist():
        parent[find(b)] = find(a)
        parent[find(c)] = find(a)
    return [find(x) for x in range(n_v)]


def _reported(v, f, monkeypatch, numba: str, renumber: str) -> tuple[dict, MeshContext]:
    """What the S, M and T checks read of a fresh context, in the file's numbering."""
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    monkeypatch.setenv("TINVALIDATE_RENUMBER", renumber)
    ctx = MeshContext(TriMesh(v, f))
    bs = ctx.boundary_summary
    out = {"orphans": ctx.orphan_vertices, "M202": ctx.nonmanifold_vertices,
           "n_edges": ctx.n_edges, "sum_k": ctx.sum_k, "components": ctx.n_components,
           "with_boundary": ctx.components_with_boundary, "holes": ctx.n_holes,
           "pinched": (bs.pinched, bs.pinched_degree), "n_loops": bs.n_loops,
           "closed": bs.closed, "b_edges": bs.n_edges}
    return out, ctx


def test_reported_products_are_mapped_lazily_and_equal_numpy_and_brute_force(monkeypatch):
    v, f = _holed_defect_mesh()
    ref, _ = _reported(v, f, monkeypatch, "0", "0")  # the numpy kernels
    got, ctx = _reported(v, f, monkeypatch, "1", "1")
    r = ctx.renumbering
    assert r is not None
    # none of it needed the file-order edge table or per-vertex arrays
    assert "_file_table" not in r.__dict__ and "_per_vertex" not in r.__dict__
    for key, value in ref.items():
        a, b = (value, got[key]) if isinstance(value, tuple) else ((value,), (got[key],))
        for x, y in zip(a, b, strict=True):
            assert np.asarray(x).dtype == np.asarray(y).dtype, key
            assert np.array_equal(x, y), key
    brute = _brute(f, len(v))
    pinched, degree, n_comp, chi = _brute_boundary(f, len(v))
    assert got["orphans"].tolist() == brute["orphans"] and len(brute["orphans"]) == 1
    bad, fans, top = got["M202"]
    on_fin = {w for e, c in brute["edges"].items() if c > 2 for w in e}
    expect = [i for i, k in enumerate(brute["fans"]) if k > 1 and i not in on_fin]
    assert bad.tolist() == expect and len(expect) == 1
    assert fans.tolist() == [brute["fans"][i] for i in expect] and top == max(brute["fans"])
    assert got["pinched"][0].tolist() == pinched and got["pinched"][1].tolist() == degree
    assert got["components"] == n_comp == 2  # the grid with its wings, the far triangle
    assert got["sum_k"] == chi and got["n_edges"] == len(brute["edges"])
    assert ctx.duplicate_faces.tolist() == brute["dups"] and len(brute["dups"]) == 3
    # the file-order views, built on demand, agree with the numpy path's
    ref_ctx = _reported(v, f, monkeypatch, "0", "0")[1]
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    monkeypatch.setenv("TINVALIDATE_RENUMBER", "1")
    for name in ("loop_of_edge", "closed", "vertex_boundary_degree", "edges"):
        assert np.array_equal(getattr(ctx.boundary, name), getattr(ref_ctx.boundary, name))
    assert ctx.nonmanifold_edges[0].tolist() == ref_ctx.nonmanifold_edges[0].tolist()
    assert sorted(map(tuple, ctx.edges[ctx.inconsistent_edges].tolist())) == brute["same_way"]
    assert np.array_equal(ctx.vertex_component, ref_ctx.vertex_component)


def test_clean_scattered_mesh_never_builds_the_file_order_tables(monkeypatch):
    """A clean mesh in random vertex and face order: every check of the strict rules (S, M,
    T, G406's embedding certificate, G407, B704, B706, F501's points ensemble, X601's and
    X602's models, ...) runs without the file-order edge table or per-vertex arrays, and
    says what the plain path says."""
    v, f = _grid(12)
    rng = np.random.default_rng(5)
    vp = rng.permutation(len(v))
    inv = np.empty_like(vp)
    inv[vp] = np.arange(len(vp))
    v, f = v[vp], inv[f][rng.permutation(len(f))]
    import tinvalidate._renumber as ren_mod

    texts = []
    for ren in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        assert (MeshContext(TriMesh(v, f)).renumbering is not None) == (ren == "1")
        if ren == "1":  # the mappings to file order must not run
            for name in ("_records", "_per_vertex_back", "_edges_back"):
                monkeypatch.setattr(ren_mod, name, None)
        rep = validate(TriMesh(v, f), "strict")
        assert rep.summary.check_errors == 0 and rep.mesh.chi == 1
        x = {c.code: c for ly in rep.layers for c in ly.checks if c.code in ("X601", "X602")}
        for code, lib in (("X601", "pymeshlab"), ("X602", "manifold3d")):
            if importlib.util.find_spec(lib) is not None:
                assert x[code].status == "pass", (code, x[code].message)
        if importlib.util.find_spec("manifold3d") is not None:  # a disc: genus 0
            assert x["X602"].message.startswith("manifold3d agrees: NoError, genus 0")
        assert rep.mesh.boundary_loops == 1
        g406 = next(c for ly in rep.layers for c in ly.checks if c.code == "G406")
        assert g406.status == "pass" and "embedding" in g406.message
        f501 = next(c for ly in rep.layers for c in ly.checks if c.code == "F501")
        assert f501.status == "pass" and f501.measured["refused"] == {}
        assert f501.measured["ensemble"] == "points"
        assert rep.mesh.edges == 2 * 11 * 12 + 11 * 11 and rep.mesh.components == 1
        assert rep.mesh.boundary_edges == 4 * 11
        texts.append(rep.to_json(timings=False))
    assert texts[0] == texts[1]


@pytest.mark.parametrize("select", [["S"], ["S103", "S104", "M202"], ["T302"], ["T301"],
                                    ["M204"], ["M203"], ["T303", "T304"], ["S", "M", "T"]])
def test_report_summary_is_the_plain_paths_for_any_selection(monkeypatch, select):
    """The report's mesh summary lists what the checks derived; answers the renumbered path
    gives without the file-order tables count as those tables, exactly as the plain path
    derives them, so any selection reports the same bytes on both paths."""
    v, f = _holed_defect_mesh()
    out = []
    for ren in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        out.append(validate(TriMesh(v, f), rules={"select": select}).to_json(timings=False))
    assert out[0] == out[1]


def _root(parent: dict[int, int], x: int) -> int:
    while parent[x] != x:
        x = parent[x]
    return x


def _brute_curves(v: np.ndarray, f: np.ndarray, th: np.ndarray) -> tuple[list, list]:
    """chi and beta0 of each sublevel complex z <= h, by sets and a Python union-find."""
    z = v[:, 2]
    edges = {tuple(sorted((t[i], t[(i + 1) % 3]))) for t in f.tolist() for i in range(3)}
    chi, beta0 = [], []
    for h in th.tolist():
        born = {i for i in range(len(v)) if z[i] <= h}
        es = [e for e in edges if e[0] in born and e[1] in born]
        fs = [t for t in f.tolist() if all(c in born for c in t)]
        parent = {i: i for i in born}
        for a, b in es:
            parent[_root(parent, a)] = _root(parent, b)
        chi.append(len(born) - len(es) + len(fs))
        beta0.append(len({_root(parent, i) for i in born}))
    return chi, beta0


def test_filtration_curves_on_the_renumbered_path_equal_plain_and_brute_force(monkeypatch):
    """The mesh's own chi, beta0 and beta1 curves (F501, F502) come from the renumbered
    copy's edge table when there is one: the same curves as the numpy and plain compiled
    paths and as brute force, on a scattered mesh with three islands and random z, and no
    file-order edge table is built."""
    from tests.test_alternatives import ISLANDS, _grid_mesh
    from tinvalidate import filtration as fl

    m = _grid_mesh(**ISLANDS, rule="random", jitter=0.2)
    rng = np.random.default_rng(3)
    p = rng.permutation(m.n_vertices)
    q = np.argsort(p)
    v, f = m.vertices[p], q[m.faces][rng.permutation(m.n_faces)]
    th = fl.threshold_grid(TriMesh(v, f), 17)
    chi, beta0 = _brute_curves(v, f, th)
    assert beta0[-1] == 1 and chi[-1] == -2 and max(beta0) > 3
    for numba, ren in (("0", "0"), ("1", "0"), ("1", "1")):
        monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        ctx = MeshContext(TriMesh(v, f))
        assert (ctx.renumbering is not None) == (ren == "1")
        c = fl.betti_curves(ctx, th)
        assert c.chi.tolist() == chi and c.beta0.tolist() == beta0, (numba, ren)
        assert c.beta1.tolist() == [b - x for b, x in zip(beta0, chi, strict=True)]
        assert ("incidence" in ctx.__dict__) == (ren == "0")


def _on_every_path(mesh: tuple[np.ndarray, np.ndarray], monkeypatch, fn) -> tuple[
        list, MeshContext]:
    """``fn(context)`` on the numpy, plain compiled and renumbered paths; the last context."""
    got = []
    for numba, ren in (("0", "0"), ("1", "0"), ("1", "1")):
        monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        ctx = MeshContext(TriMesh(*mesh))
        assert (ctx.renumbering is not None) == (ren == "1")
        got.append(fn(ctx))
    return got, ctx


def test_x601_model_on_the_renumbered_path_is_the_plain_paths(monkeypatch):
    """X601's model of MeshLab's measures comes from what S/M/T report: the same dict on
    the renumbered path as on the numpy and plain compiled paths, on the defect meshes
    (fins, bowtie, duplicates, holes) and on a clean scattered grid, where it needs no
    file-order edge table; the clean grid's values by hand."""
    from tinvalidate.crosscheck.meshlab import meshlab_model

    v, f = _grid(12)
    rng = np.random.default_rng(7)
    p = rng.permutation(len(v))
    clean = (v[p], np.argsort(p)[f][rng.permutation(len(f))])
    for mesh in (_defect_mesh(), _holed_defect_mesh(), clean):
        got, ctx = _on_every_path(mesh, monkeypatch, meshlab_model)
        assert got[0] == got[1] == got[2]
    assert "_file_table" not in ctx.renumbering.__dict__
    assert got[2]["boundary_edges"] == 44 and got[2]["number_holes"] == 1
    assert got[2]["genus"] == 0 and got[2]["connected_components_number"] == 1


def test_x602_skirt_on_the_renumbered_path_is_the_plain_paths(monkeypatch):
    """The skirted proxy X602 sends manifold3d is closed from ``boundary_sides``: on the
    renumbered path the same walls, caps and base vertices as on the plain and numpy
    paths (the same boundary half-edges, in file edge order), with no file-order edge
    table on a clean scattered grid; a 12 x 12 grid closes into one sphere (chi 2)."""
    from tinvalidate.crosscheck.proxy import skirt_of
    from tinvalidate.topology import edge_incidence

    v, f = _grid(12)
    v[:, 2] = np.hypot(v[:, 0] - 4, v[:, 1] - 7)
    rng = np.random.default_rng(11)
    p = rng.permutation(len(v))
    clean = (v[p], np.argsort(p)[f][rng.permutation(len(f))])
    for mesh in (_holed_defect_mesh(), clean):
        got, ctx = _on_every_path(mesh, monkeypatch, skirt_of)
        for s in got[1:]:
            for k in ("offset", "base_vertices", "skirt_faces", "used"):
                a, b = getattr(got[0], k), getattr(s, k)
                assert (a is None and b is None) or np.array_equal(a, b), k
            assert (s.n_boundary_edges, s.n_loops, s.unresolved_ends) == (
                got[0].n_boundary_edges, got[0].n_loops, got[0].unresolved_ends)
    assert "_file_table" not in ctx.renumbering.__dict__
    proxy = got[2].close(clean[0], clean[1])
    inc = edge_incidence(proxy.faces.astype(np.int64), len(proxy.vertices))
    assert len(proxy.vertices) - len(inc.edges) + len(proxy.faces) == 2
    assert (inc.face_count == 2).all()


def _defects_at_scale(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """An n x n grid TIN with random copies, reversed faces, fins, bowties and orphans, its
    vertices and faces in random order: ranges of vertices cut through every defect."""
    rng = np.random.default_rng(seed)
    v, f = _grid(n)
    flip = rng.choice(len(f), n, replace=False)
    f[flip] = f[flip][:, [0, 2, 1]]
    k = len(v)
    apex = rng.choice(len(f), n // 2, replace=False)
    fins = np.column_stack([f[apex, 0], f[apex, 1], k + np.arange(len(apex))])
    corners = rng.choice(k, n // 2, replace=False)
    m = k + len(apex)
    bows = np.column_stack([corners, m + 2 * np.arange(len(corners)),
                            m + 2 * np.arange(len(corners)) + 1])
    copies = f[rng.choice(len(f), n, replace=False)][:, [1, 2, 0]]
    f = np.concatenate([f, fins, bows, copies])
    extra = m + 2 * len(corners) + 3 - k  # the last three vertices are orphans
    v = np.concatenate([v, rng.random((extra, 3)) * n])
    vp = rng.permutation(len(v))
    inv = np.empty_like(vp)
    inv[vp] = np.arange(len(vp))
    return v[vp], inv[f][rng.permutation(len(f))]


@pytest.mark.parametrize("renumber", ["0", "1"])
def test_any_number_of_threads_gives_the_one_answer(monkeypatch, renumber):
    """The edge table, links and face renumbering split into vertex and face ranges, one
    thread each (``_threads``): 2, 3 and 7 ranges give what one gives, array for array and
    dtype for dtype, on meshes where the ranges cut through fins, bowties and copies; and the
    one-range answer is the brute-force one."""
    from tinvalidate import topology

    for v, f in (_defect_mesh(), _defects_at_scale(30, 1), _defects_at_scale(41, 2)):
        out = {}
        for threads in ("1", "2", "3", "7"):
            monkeypatch.setenv("TINVALIDATE_THREADS", threads)
            p = _products(v, f, monkeypatch, renumber)
            ctx = MeshContext(TriMesh(v, f))
            r = ctx.renumbering
            if r is None:
                p["links"] = topology.kernel_links(ctx.faces, ctx.incidence, len(v))
            else:
                p["links"] = r.kernel_links
                p["renumbered faces"] = (r.faces, r.fperm)
            out[threads] = p
        for threads in ("2", "3", "7"):
            for key, value in out["1"].items():
                got = out[threads][key]
                pairs = zip(value, got, strict=True) if isinstance(value, tuple) else \
                    [(value, got)]
                for a, b in pairs:
                    assert np.asarray(a).dtype == np.asarray(b).dtype, (threads, key)
                    assert np.array_equal(a, b), (threads, key)
        brute = _brute(np.asarray(f), len(v))
        one = out["1"]
        assert {tuple(e): int(c) for e, c in zip(one["edges"].tolist(), one["count"],
                                                 strict=True)} == brute["edges"]
        assert one["fans"].tolist() == brute["fans"]
        assert np.flatnonzero(one["t"] == 0).tolist() == brute["orphans"]
        assert sorted(map(tuple, one["edges"][one["inconsistent"]].tolist())) == \
            brute["same_way"]
        assert max(brute["fans"]) >= 2 and max(brute["edges"].values()) >= 3


def test_threads_setting_and_errors(monkeypatch):
    from tinvalidate import _threads

    monkeypatch.setenv("TINVALIDATE_THREADS", "3")
    assert _threads.count(10) == 3
    monkeypatch.delenv("TINVALIDATE_THREADS")
    assert _threads.count(_threads.PARALLEL_MIN_FACES - 1) == 1
    assert 1 <= _threads.count(10**8) <= _threads.MAX_THREADS
    assert _threads.ranges(10, 3) == [(0, 3), (3, 6), (6, 10)]
    assert _threads.ranges(2, 7) == [(0, 1), (1, 2)]

    def boom(i):
        if i == 0:
            raise ValueError("range 0")
        return i

    with pytest.raises(ValueError, match="range 0"):
        _threads.run(boom, [(0,), (1,)])
    assert _threads.run(lambda i: i * i, [(1,), (2,), (3,)]) == [1, 4, 9]


def test_row_range_kernels_on_threads_give_the_numpy_answer(monkeypatch):
    """S101's index range, S102's repeated-index mask and S105's coincident candidates run
    on ranges of rows one thread each: any number gives numpy's answer."""
    rng = np.random.default_rng(5)
    f = rng.integers(-3, 400, (1001, 3))
    f[rng.choice(1001, 40, replace=False), 1] = f[rng.choice(1001, 40, replace=False), 0]
    v = rng.integers(0, 30, (997, 3)).astype(float)  # many coincident (x, y) pairs
    v[::7, 0] = -0.0
    _, inverse, counts = np.unique(v[:, :2] + 0.0, axis=0, return_inverse=True,
                                   return_counts=True)
    shared = np.flatnonzero(counts[inverse.reshape(-1)] > 1)
    for threads in ("1", "2", "3", "8"):
        monkeypatch.setenv("TINVALIDATE_THREADS", threads)
        for dt in (np.int32, np.int64):
            assert _fast.index_range(f.astype(dt)) == (int(f.min()), int(f.max()))
            mask = _fast.repeated_index(f.astype(dt))
            assert mask.tolist() == ((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2])
                                     | (f[:, 0] == f[:, 2])).tolist()
        cand = _fast.xy_candidates(v)
        assert set(shared.tolist()) <= set(cand.tolist()), threads
        assert len(cand) - len(shared) <= 2, threads  # hash ties beyond equal points: rare


def test_components_and_holes_found_without_the_file_order_tables(monkeypatch):
    """T302's components and T303's holes on a scattered mesh of three grids, two holes
    in one (vertices and faces shuffled, so the components' faces interleave): the
    renumbered path lists them without the file-order edge table (T303's findings built it:
    21 s on a 39.5M-face mesh), as the plain path does,
    and both give brute force's face counts, first faces, bounding boxes and hole rings."""
    parts, off = [], 0
    for n, dx in ((6, 0.0), (3, 20.0), (4, 40.0)):
        v, f = _grid(n)
        v[:, 0] += dx
        if n == 6:  # two holes: one cell (2 faces) each, far from the rim and each other
            cells = [1 * 5 + 1, 3 * 5 + 3]
            f = np.delete(f, cells + [25 + c for c in cells], axis=0)
        parts.append((v, f + off))
        off += len(v)
    v = np.concatenate([p[0] for p in parts])
    f = np.concatenate([p[1] for p in parts])
    rng = np.random.default_rng(8)
    vp = rng.permutation(len(v))
    inv = np.empty_like(vp)
    inv[vp] = np.arange(len(vp))
    v, f = v[vp], inv[f][rng.permutation(len(f))]
    # brute force: components by union-find over faces' vertices, holes as vertex rings
    root = _vertex_roots(f, len(v))
    comp: dict[int, list[int]] = defaultdict(list)
    for i, row in enumerate(f.tolist()):
        comp[root[row[0]]].append(i)
    want_notes = []
    for fs in sorted(comp.values(), key=len):
        pts = v[np.unique(f[fs])]
        lo, hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
        want_notes.append(f"component of {len(fs)} faces, bbox ({lo[0]:g}, {lo[1]:g})-"
                          f"({hi[0]:g}, {hi[1]:g}), face {min(fs)}")
    holes = []
    for cx, cy in ((1, 1), (3, 3)):  # each hole's four corners, in the shuffled numbering
        ring = [y * 6 + x for x, y in ((cx, cy), (cx + 1, cy), (cx + 1, cy + 1),
                                         (cx, cy + 1))]
        holes.append(sorted(inv[ring].tolist()))
    import tinvalidate._renumber as ren_mod

    texts = []
    for ren in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        assert (MeshContext(TriMesh(v, f)).renumbering is not None) == (ren == "1")
        if ren == "1":  # no file-order edge table (the vertices' components map back)
            for name in ("_records", "_edges_back"):
                monkeypatch.setattr(ren_mod, name, None)
        rep = validate(TriMesh(v, f), "strict", select=["S", "M", "T"],
                       expected={"components": 1, "holes": 0})
        r = {c.code: c for ly in rep.layers for c in ly.checks}
        assert rep.summary.check_errors == 0, [(c.code, c.message) for c in r.values()
                                               if c.status == "error"]
        assert [x.note for x in r["T302"].findings] == want_notes
        assert r["T303"].finding_count == 2 and r["T303"].measured["holes"] == 2
        assert [sorted(x.vertices) for x in r["T303"].findings] == holes
        assert [x.note.split(",")[0] for x in r["T303"].findings] == [
            "hole: 4 boundary vertices"] * 2
        texts.append(rep.to_json(timings=False))
    assert texts[0] == texts[1]
