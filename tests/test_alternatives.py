"""The points ensemble: alternatives that share the mesh's boundary and topology.

Oracles: brute-force Python sets (V - E + F, the set of edges with one face), the
closed-form chi of hand-built grids with holes, an independent per-cell diagonal choice,
and the independent ECC of test_filtration_checks.
"""

from __future__ import annotations

import numpy as np
import pytest

from tinvalidate import TriMesh
from tinvalidate import alternatives as alt
from tinvalidate._flip import ADAPTIVE, DELAUNAY, flip
from tinvalidate.engine import validate


def _brute(faces, n_vertices):
    """(chi, boundary edge set) by brute force."""
    count: dict[tuple[int, int], int] = {}
    for t in np.asarray(faces).tolist():
        for i in range(3):
            e = tuple(sorted((t[i], t[(i + 1) % 3])))
            count[e] = count.get(e, 0) + 1
    return n_vertices - len(count) + len(faces), {e for e, c in count.items() if c == 1}


def _grid_mesh(nr, nc, holes=(), z=None, rule="main", jitter=0.0, seed=0):
    """Unit grid of nr x nc vertices with the cells in ``holes`` (row, col) removed, the
    unused vertices dropped; CCW faces; diagonal per cell by ``rule`` (main/anti/random)."""
    rng = np.random.default_rng(seed)
    r, c = np.mgrid[0:nr, 0:nc]
    xy = np.column_stack([c.ravel(), r.ravel()]).astype(float)
    if jitter:
        xy += rng.uniform(-jitter, jitter, xy.shape)
    zz = (rng.random(nr * nc) if z is None else z(xy[:, 0], xy[:, 1]))
    idx = np.arange(nr * nc).reshape(nr, nc)
    faces = []
    gone = set(holes)
    for i in range(nr - 1):
        for j in range(nc - 1):
            if (i, j) in gone:
                continue
            a, b, cc, d = idx[i, j], idx[i, j + 1], idx[i + 1, j + 1], idx[i + 1, j]
            main = rule == "main" or (rule == "random" and rng.random() < 0.5)
            faces += [[a, b, cc], [a, cc, d]] if main else [[a, b, d], [b, cc, d]]
    f = np.array(faces)
    used = np.unique(f)
    new = np.full(nr * nc, -1)
    new[used] = np.arange(len(used))
    return TriMesh(np.column_stack([xy[used], zz[used]]), new[f])


def _block(r0, r1, c0, c1):
    return [(i, j) for i in range(r0, r1) for j in range(c0, c1)]


ANNULUS = dict(nr=10, nc=10, holes=_block(3, 6, 3, 6))  # chi 0, one hole
ISLANDS = dict(nr=14, nc=14, holes=_block(2, 4, 2, 4) + _block(2, 5, 8, 11)
               + _block(8, 11, 4, 7))  # a square with 3 islands: chi -2


@pytest.mark.parametrize("shape, chi", [(ANNULUS, 0), (ISLANDS, -2)])
@pytest.mark.parametrize("rule, jitter", [("main", 0.0), ("random", 0.2)])
# scipy components / compiled flood fill / the S/M/T layers' renumbered copy and its edge
# table (vertices shuffled first, so that the copy's numbering is not the file's)
@pytest.mark.parametrize("numba, renumber", [("0", "0"), ("1", "0"), ("1", "1")])
def test_alternatives_have_the_mesh_boundary_and_chi(shape, chi, rule, jitter, numba,
                                                     renumber, monkeypatch):
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    monkeypatch.setenv("TINVALIDATE_RENUMBER", renumber)
    m = _grid_mesh(**shape, rule=rule, jitter=jitter)
    if renumber == "1":
        p = np.random.default_rng(5).permutation(m.n_vertices)
        q = np.argsort(p)
        m = TriMesh(m.vertices[p], q[m.faces])
    c0, b0 = _brute(m.faces, m.n_vertices)
    assert c0 == chi
    ctx = alt.MeshContext(m)
    assert (ctx.renumbering is not None) == (renumber == "1")
    ens = alt.point_alternatives(ctx)
    assert ("incidence" in ctx.__dict__) == (renumber == "0")  # no file-order edge table
    assert [a.name for a in ens.members] == ["delaunay", "lawson", "adaptive"]
    assert ens.refused == []
    for a in ens.members:
        c, b = _brute(a.mesh.faces, m.n_vertices)
        assert (c, b) == (c0, b0), a.name
        assert len(a.mesh.faces) == len(m.faces)
        # every face counter-clockwise in plan view: an embedding of the same domain
        p = a.mesh.vertices[a.mesh.faces][:, :, :2]
        cr = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
              - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
        assert (cr > 0).all(), a.name
    if jitter:  # generic points: Lawson from the mesh ends in the constrained Delaunay
        key = [{tuple(sorted(t)) for t in a.mesh.faces.tolist()} for a in ens.members[:2]]
        assert key[0] == key[1]


def test_adaptive_is_the_per_cell_smaller_difference_diagonal():
    # exact unit grid: every cell co-circular, so the choice is the elevations' alone
    m = _grid_mesh(**ANNULUS, rule="main", seed=4)
    z = m.vertices[:, 2]
    ens = alt.point_alternatives(m)
    got = {tuple(sorted(t)) for t in ens.members[2].mesh.faces.tolist()}
    cdt = {tuple(sorted(t)) for t in ens.members[0].mesh.faces.tolist()}
    key = {tuple(np.round(p).astype(int)): i for i, p in enumerate(m.vertices[:, :2])}
    want, cells = set(), 0
    for (x, y), a in key.items():
        if (x + 1, y) not in key or (x, y + 1) not in key or (x + 1, y + 1) not in key:
            continue
        if 3 <= x < 6 and 3 <= y < 6:
            continue  # the hole's cells
        cells += 1
        b, c, d = key[(x + 1, y)], key[(x + 1, y + 1)], key[(x, y + 1)]
        if abs(z[a] - z[c]) < abs(z[b] - z[d]):
            want |= {tuple(sorted((a, b, c))), tuple(sorted((a, c, d)))}
        else:
            want |= {tuple(sorted((a, b, d))), tuple(sorted((b, c, d)))}
    assert cells == 72 and got == want
    assert got != cdt  # Triangle's own choice on co-circular cells is another one


def test_flat_bottom_envelope_is_zero_where_every_alternative_agrees():
    # an annulus and a 3-island basin with a flat bottom rising eastward: every sublevel
    # set is a union of whole columns, the same complex whatever the diagonals, so the
    # envelope has width 0 (the old unconstrained Delaunay filled the holes: width = the
    # chi difference at every threshold)
    for shape, holes in ((ANNULUS, 1), (ISLANDS, 3)):
        m = _grid_mesh(**shape, z=lambda x, y: np.maximum(x - 3.0, 0.0), rule="random")
        rep = validate(m, "strict", select=["F501", "F502"])
        f501, f502 = (c for layer in rep.layers for c in layer.checks)
        assert f501.status == "pass" and f501.measured["ensemble"] == "points"
        assert f501.measured["max_width"] == 0 and f501.measured["refused"] == {}
        assert f502.measured["max_outside"] == 0
        assert f501.data["curves"]["chi"][-1] == 1 - holes


def test_boundary_through_a_vertex_is_refused_by_both_fills(monkeypatch):
    # a hanging node: vertex 4 lies on the boundary edge 0-1 of the other face
    v = np.array([[0, 0, 0], [2, 0, 1], [2, 2, 2], [1, 0, 3], [1, -1, 4]], float)
    f = np.array([[0, 1, 2], [0, 4, 3], [3, 4, 1]])
    for numba in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
        ens = alt.point_alternatives(TriMesh(v, f))
        assert ens.refused[0].name == "delaunay"
        assert ens.refused[0].refused.startswith("1 boundary edges pass through another "
                                                 "vertex"), numba


def test_coincident_points_are_refused_with_a_reason():
    # two unit squares side by side, the shared edge's two vertices duplicated (a seam)
    v = np.array([[0, 0, 0], [1, 0, 1], [1, 1, 2], [0, 1, 3],
                  [1, 0, 1], [2, 0, 2], [2, 1, 3], [1, 1, 2]], float)
    f = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    ens = alt.point_alternatives(TriMesh(v, f))
    refused = {a.name: a.refused for a in ens.refused}
    assert refused["delaunay"].startswith("2 points coincide")
    assert [a.name for a in ens.members] == ["lawson", "adaptive"]
    for a in ens.members:  # the seam stays: flips need a shared edge
        assert _brute(a.mesh.faces, 8) == _brute(f, 8)


def test_crossing_boundaries_are_refused_before_triangle():
    # two overlapping squares (sheets): A's edge x=2 crosses B's y=1 at (2, 1), A's y=2
    # crosses B's x=1 at (1, 2): two crossing pairs, found before Triangle is called
    v = np.array([[0, 0, 0], [2, 0, 1], [2, 2, 2], [0, 2, 3],
                  [1, 1, 1], [3, 1, 2], [3, 3, 3], [1, 3, 4]], float)
    f = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    ens = alt.point_alternatives(TriMesh(v, f))
    refused = {a.name: a.refused for a in ens.refused}
    assert refused["delaunay"].startswith("2 pairs of boundary edges cross in plan view")
    rep = validate(TriMesh(v, f), "strict", select=["F501"])
    r = next(c for layer in rep.layers for c in layer.checks)
    assert r.measured["refused"]["delaunay"].startswith("2 pairs of boundary edges cross")
    assert "refused: delaunay" in r.measured["alternatives"]


def test_crossing_segments_by_hand():
    pts = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 0], [3, 0], [4, 0]], float)
    square = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    assert alt.crossing_segments(pts, square) == 0  # neighbours touch at their ends only
    assert alt.crossing_segments(pts, np.array([[0, 2], [1, 3]])) == 1  # the diagonals
    assert alt.crossing_segments(pts, np.array([[0, 1], [4, 5]])) == 0  # overlap at points
    assert alt.crossing_segments(pts, np.array([[0, 4], [4, 1], [1, 5]])) == 0  # a chain
    assert alt.crossing_segments(pts, np.array([[5, 6], [2, 3]])) == 0  # apart


def test_nearly_coincident_boundary_points_do_not_hang_triangle(tmp_path):
    """The fuzz corpus's hang: an STL whose plan projection has three points a few ulps
    apart, with boundary edges from each to different vertices. Triangle looped forever
    splitting the crossing segments; the crossing test refuses it first."""
    import subprocess
    import sys

    code = """
import numpy as np
from tinvalidate import alternatives as alt
h = float.fromhex
pts = np.array([[h('-0x1.8fba8a1bf6f94p-4'), h('-0x1.8fba8a1bf6f98p-3')],
                [h('-0x1.8fba8a1bf6f98p-4'), h('-0x1.8fba8a1bf6f96p-3')],
                [h('-0x1.8fba8a1bf6f96p-4'), h('-0x1.8fba8a1bf6f97p-3')],
                [0, 0], [1, 0], [2, 0], [0, 1], [0, 2], [1, 1], [2, 1], [1, 2], [2, 2]])
segs = np.array([[3, 4], [1, 3], [4, 8], [4, 5], [2, 4], [8, 9], [6, 8], [0, 8], [1, 8],
                 [8, 11], [5, 9], [0, 9], [2, 9], [6, 7], [7, 10], [10, 11]])
print(alt.crossing_segments(pts, segs))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True).stdout
    assert int(out) > 0


def test_an_alternative_with_another_chi_is_refused(monkeypatch):
    # a duplicated face: same boundary, chi 2; the constrained Delaunay triangulation of
    # the points has chi 1 and is refused, the flipped meshes keep the copy and count
    g = _grid_mesh(4, 4)
    inner = next(i for i, t in enumerate(g.faces.tolist()) if 5 in t and 10 in t)
    f = np.vstack([g.faces, g.faces[inner]])  # a face of the middle cell, twice
    c0, b0 = _brute(f, 16)
    assert c0 == 2 and b0 == _brute(g.faces, 16)[1]
    ens = alt.point_alternatives(TriMesh(g.vertices, f))
    assert {a.name: a.refused for a in ens.refused} == {
        "delaunay": "its chi 1 differs from the mesh's 2"}
    assert [a.name for a in ens.members] == ["lawson", "adaptive"]
    for a in ens.members:
        assert _brute(a.mesh.faces, 16) == (c0, b0)
    # a fin folded back over its face: the boundary encloses no plan domain
    v = np.array([[0, 0, 0], [1, 0, 1], [1, 1, 2], [0, 1, 3]], float)
    fin = np.vstack([v, [[0.6, 0.3, 4]]])
    for numba in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
        ens = alt.point_alternatives(TriMesh(fin, np.array([[0, 1, 2], [0, 2, 3], [0, 4, 2]])))
        assert "does not enclose a plan domain" in ens.refused[0].refused, numba


def test_antimeridian_mesh_is_triangulated_in_one_piece():
    m = _grid_mesh(**ANNULUS, rule="random", jitter=0.2)
    v = m.vertices.copy()
    v[:, 0] = np.mod(175.0 + v[:, 0] + 180.0, 360.0) - 180.0  # 175..184 written -180..180
    v[:, 1] = -40.0 + v[:, 1]
    g = TriMesh(v, m.faces, coordinates="geographic")
    c0, b0 = _brute(g.faces, g.n_vertices)
    ens = alt.point_alternatives(g, "geographic")
    assert ens.refused == [] and "meridian" in ens.plan
    for a in ens.members:
        assert _brute(a.mesh.faces, g.n_vertices) == (c0, b0)
    # the same mesh in projected coordinates gives the same triangulations
    flat = alt.point_alternatives(m)
    assert [{tuple(sorted(t)) for t in a.mesh.faces.tolist()} for a in ens.members[:2]] == [
        {tuple(sorted(t)) for t in a.mesh.faces.tolist()} for a in flat.members[:2]]


def test_global_grid_skips_the_points_ensemble_with_the_reason():
    # a latitude band round the whole globe: faces cover every longitude
    lon = np.arange(0.0, 360.0, 30.0)
    lat = np.array([-30.0, 0.0, 30.0])
    LO, LA = np.meshgrid(lon, lat)
    v = np.column_stack([LO.ravel(), LA.ravel(), np.arange(LO.size, dtype=float)])
    n = len(lon)
    f = []
    for i in range(len(lat) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            c, d = b + n, a + n
            f += [[a, b, c], [a, c, d]]
    g = TriMesh(v, np.array(f), coordinates="geographic")
    with pytest.raises(alt.NoPlanViewError):
        alt.point_alternatives(g, "geographic")
    rep = validate(g, "strict", select=["F501", "F502"])
    for c in (c for layer in rep.layers for c in layer.checks):
        assert c.status == "skipped" and "covers every longitude" in c.reason, c.code


@pytest.mark.parametrize("mode", [DELAUNAY, ADAPTIVE])
def test_compiled_and_numpy_flips_keep_boundary_and_chi(mode):
    m = _grid_mesh(**ISLANDS, rule="random", jitter=0.0 if mode else 0.3, seed=7)
    c0, b0 = _brute(m.faces, m.n_vertices)
    res = {}
    for fast in (False, True):
        f, k, exhausted = flip(m.faces, m.n_vertices, m.vertices, mode, 1e-6, fast=fast)
        assert not exhausted and k > 0
        assert _brute(f, m.n_vertices) == (c0, b0)
        res[fast] = {tuple(sorted(t)) for t in f.tolist()}
    if mode == DELAUNAY:  # generic points: one constrained Delaunay triangulation
        assert res[False] == res[True]


def test_memory_guard_skips_with_the_estimate(monkeypatch):
    from tinvalidate import _memory

    monkeypatch.setattr(alt, "memory_available", lambda: 1000)
    monkeypatch.setattr(_memory, "heap_free", lambda: 2**29)
    m = _grid_mesh(**ANNULUS)
    rep = validate(m, "strict", select=["F501"])
    r = next(c for layer in rep.layers for c in layer.checks)
    need = alt.memory_needed(m.n_vertices)
    assert need < 2**29 and r.status == "pass"  # what this process freed counts
    monkeypatch.setattr(_memory, "heap_free", lambda: need - 1001)
    rep = validate(m, "strict", select=["F501"])
    r = next(c for layer in rep.layers for c in layer.checks)
    assert r.status == "skipped"
    assert r.reason.endswith(f"needs about {need / 2**30:.1f} GiB, "
                             f"{(need - 1) / 2**30:.1f} GiB available "
                             f"({(need - 1001) / 2**30:.1f} GiB of it freed inside this "
                             "process)")


def test_heap_free_counts_what_this_process_freed():
    """glibc's free heap grows by an array freed inside it (a fresh process that keeps
    freed memory, as the command line's does)."""
    import subprocess
    import sys

    code = ("import numpy as np; from tinvalidate._memory import heap_free, "
            "keep_freed_memory; assert keep_freed_memory(); a = np.ones(2**24); "
            "before = heap_free(); del a; print(heap_free() - before)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert abs(int(out) - 8 * 2**24) < 2**16  # the array, give or take a few small blocks


@pytest.mark.parametrize("numba", ["0", "1"])  # numpy ranks / compiled sorts, shared
def test_measure_streams_the_same_curves_and_drops_the_contexts(numba, monkeypatch):
    """Streamed curves equal each member's own ECC in the mesh's numbering, with the
    compiled path's elevation sort made once and shared by the members (on the same
    vertex array, so the second and third member never sort)."""
    from tinvalidate import _ranks
    from tinvalidate import filtration as fl

    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    m = _grid_mesh(**ISLANDS, rule="random", jitter=0.2)
    th = fl.threshold_grid(m, 41)
    kept = alt.point_alternatives(m)
    sorts = []
    real = _ranks.sorted_elevations
    monkeypatch.setattr(_ranks, "sorted_elevations", lambda z: sorts.append(1) or real(z))
    streamed = alt.point_alternatives(m, measure=lambda c: fl.ecc(c, th))
    assert len(sorts) == (1 if numba == "1" else 0)
    monkeypatch.setattr(_ranks, "sorted_elevations", real)
    assert [a.name for a in streamed.members] == [a.name for a in kept.members]
    for a, b in zip(kept.members, streamed.members, strict=True):
        own = fl.ecc(TriMesh(m.vertices, a.mesh.faces), th)  # in the mesh's numbering
        assert b.context is None and b.value.tolist() == own.tolist(), a.name
        monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
        assert own.tolist() == fl.ecc(TriMesh(m.vertices, a.mesh.faces), th).tolist()
        monkeypatch.setenv("TINVALIDATE_NUMBA", numba)


def test_non_finite_points_never_reach_triangle():
    # `tinvalidate ecc` runs no S106 prerequisite: a NaN must be refused, not triangulated
    xy = np.array([[0, 0], [1, 0], [1, 1], [np.nan, 0.5]])
    f = np.array([[0, 1, 2], [0, 2, 3]])
    d, why = alt.constrained_delaunay(xy, f, 4, np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))
    assert d is None and why == "some points have non-finite plan coordinates"


def test_c_output_is_kept_out_of_standard_output(capfd):
    """What a C library prints to file descriptors 1 and 2 (Triangle's internal errors) is
    captured, not written into a report on standard output; the descriptors come back."""
    import os

    said: list[str] = []
    with alt.c_output_to(said):
        os.write(1, b"Internal error in segmentintersection():\n  Topological inconsistency"
                    b" after splitting a segment.\nPlease report this bug to jrs@cs\n")
        os.write(2, b"")
    os.write(1, b"after\n")
    out, err = capfd.readouterr()
    assert out == "after\n" and err == ""
    assert said == ["Internal error in segmentintersection(): Topological inconsistency "
                    "after splitting a segment."]


@pytest.mark.skipif(not __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA,
                    reason="the hash pass is compiled")
@pytest.mark.parametrize("seed", range(4))
def test_repeated_points_hash_and_sort_agree_with_brute_force(seed):
    """The compiled hash pass counts exactly the points that repeat an earlier one, as the
    numpy sort does and as a Python set does; -0.0 and 0.0 are one place; a grid (every
    column one x, every row one y) has none."""
    rng = np.random.default_rng(seed)
    p = np.round(rng.random((3000, 2)) * 40) / 4  # few distinct values: many repeats
    p[:5] = [[0.0, -0.0], [-0.0, 0.0], [0.0, 0.0], [-0.0, -0.0], [1e-300, 0.0]]
    want = len(p) - len({(float(x) + 0.0, float(y) + 0.0) for x, y in p.tolist()})
    assert want > 1000
    assert alt.repeated_points(p, compiled=True) == want
    assert alt.repeated_points(p, compiled=False) == want
    r, c = np.mgrid[0:60, 0:50]
    grid = np.column_stack([c.ravel(), r.ravel()]).astype(float)
    assert alt.repeated_points(grid, compiled=True) == 0 == alt.repeated_points(grid, False)


@pytest.mark.skipif(not __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA,
                    reason="the hash pass is compiled")
@pytest.mark.parametrize("x0, step", [(0.0, 1.0), (0.0, 0.5), (500000.0, 30.0),
                                      (-75.0, 0.0001)])
def test_repeated_points_hash_spreads_a_lattice(x0, step):
    """A grid TIN's points share their coordinates' low bits (all zero for whole metres):
    the hash pass still finds each a slot in about one probe (a multiply-and-xor hash
    probed 23.4 s for the 10M-face grid, 0.2 s for an unstructured mesh), and one
    repeated point is counted."""
    r, c = np.mgrid[0:400, 0:300]
    pts = np.column_stack([x0 + c.ravel() * step, 40.0 + r.ravel() * step])
    pts = np.vstack([pts, pts[12345]])
    bits = np.ascontiguousarray(pts + 0.0).view(np.uint64)
    repeats, probes = alt._repeats_kernel(np.ascontiguousarray(bits[:, 0]),
                                          np.ascontiguousarray(bits[:, 1]))
    assert repeats == 1 == alt.repeated_points(pts, compiled=False)
    assert probes < 2 * len(pts), probes  # load factor <= 1/2: ~1.25 probes a point


def test_twins_pair_the_two_sides_of_each_two_face_edge():
    """The flips' twin table against brute force on a mesh with a boundary, a fin (an edge
    with three faces) and a reversed face: a half-edge's twin is the other side of its
    edge exactly when the edge has two sides, else -1; int32, as the index type says."""
    from tinvalidate._flip import twins
    from tinvalidate.topology import edge_incidence

    f = np.array([[0, 1, 2], [2, 1, 3], [1, 4, 3], [3, 4, 5], [1, 0, 6], [1, 6, 7],
                  [1, 7, 0], [3, 5, 2]], np.int64)  # [1, 0] has 3 sides: a fin
    f[5] = f[5, ::-1]  # reversed: its edges still pair by vertices
    sides: dict[tuple[int, int], list[int]] = {}
    for h in range(3 * len(f)):
        a, b = f[h // 3, h % 3], f[h // 3, (h % 3 + 1) % 3]
        sides.setdefault((min(a, b), max(a, b)), []).append(h)
    want = np.full(3 * len(f), -1)
    for hs in sides.values():
        if len(hs) == 2:
            want[hs[0]], want[hs[1]] = hs[1], hs[0]
    got = twins(f, edge_incidence(f, 8))
    assert got.dtype == np.int32 and got.tolist() == want.tolist()
    assert (want >= 0).sum() == 2 * 7 and (want < 0).sum() == 3 + 7  # 7 pairs, 3 fin, 7 rim
