"""Kernels against a brute-force pure-Python oracle on random, deliberately broken meshes."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from tinvalidate.context import MeshContext
from tinvalidate.mesh import TriMesh
from tinvalidate.triangulate import grid_faces


class UF:
    def __init__(self):
        self.p: dict = {}

    def find(self, x):
        self.p.setdefault(x, x)
        while self.p[x] != x:
            self.p[x] = self.p[self.p[x]]
            x = self.p[x]
        return x

    def union(self, a, b):
        self.p[self.find(a)] = self.find(b)


def brute(faces: list[tuple[int, int, int]], n: int) -> dict:
    edge_faces: dict = defaultdict(list)
    for fi, f in enumerate(faces):
        for s in range(3):
            a, b = f[s], f[(s + 1) % 3]
            edge_faces[frozenset((a, b))].append((fi, a, b))
    d = [0] * n
    for e in edge_faces:
        for v in e:
            d[v] += 1
    t = [0] * n
    for f in faces:
        for v in f:
            t[v] += 1
    # fans: faces at v glued across edges at v with exactly two faces
    fans = [0] * n
    fan_of = {}
    for v in range(n):
        uf = UF()
        inc = [fi for fi, f in enumerate(faces) if v in f]
        for fi in inc:
            uf.find(fi)
        for e, lst in edge_faces.items():
            if v in e and len(lst) == 2:
                uf.union(lst[0][0], lst[1][0])
        roots = {uf.find(fi) for fi in inc}
        fans[v] = len(roots)
        for fi in inc:
            fan_of[(v, fi)] = (v, uf.find(fi))
    # boundary loops through fans
    bedges = [e for e, lst in edge_faces.items() if len(lst) == 1]
    ends: dict = defaultdict(list)
    for i, e in enumerate(bedges):
        fi = edge_faces[e][0][0]
        for v in e:
            ends[fan_of[(v, fi)]].append(i)
    uf = UF()
    for i in range(len(bedges)):
        uf.find(i)
    for lst in ends.values():
        if len(lst) == 2:
            uf.union(lst[0], lst[1])
    loops = len({uf.find(i) for i in range(len(bedges))})
    comp = UF()
    for f in faces:
        comp.union(f[0], f[1])
        comp.union(f[1], f[2])
    components = len({comp.find(v) for f in faces for v in f})
    inconsistent = sum(1 for lst in edge_faces.values()
                       if len(lst) == 2 and lst[0][1] == lst[1][1])
    return {"E": len(edge_faces), "d": d, "t": t, "fans": fans, "loops": loops,
            "components": components, "inconsistent": inconsistent,
            "counts": sorted(len(x) for x in edge_faces.values())}


def broken_mesh(seed: int) -> tuple[np.ndarray, int]:
    rng = np.random.default_rng(seed)
    nr, nc = rng.integers(3, 8, size=2)
    main = rng.random((nr - 1, nc - 1)) < 0.5
    f = grid_faces((nr, nc), main)
    n = nr * nc
    f = f[rng.random(len(f)) > 0.15]  # holes
    if len(f) > 3 and rng.random() < 0.5:  # flip some faces
        k = rng.integers(0, len(f), size=rng.integers(1, 3))
        f[k] = f[k][:, ::-1]
    if rng.random() < 0.5:  # glue vertices: bowties, fins, handles
        for _ in range(rng.integers(1, 4)):
            a, b = rng.integers(0, n, size=2)
            f[f == a] = b
    if rng.random() < 0.3 and len(f):  # duplicate a face
        f = np.vstack([f, f[[rng.integers(0, len(f))]]])
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    return f[keep], n


@pytest.mark.parametrize("seed", range(120))
def test_kernels_match_brute_force(seed):
    f, n = broken_mesh(seed)
    ctx = MeshContext(TriMesh(np.zeros((n, 3)), f))
    b = brute([tuple(map(int, x)) for x in f], n)
    assert ctx.n_edges == b["E"]
    assert ctx.degree.tolist() == b["d"]
    assert ctx.face_count.tolist() == b["t"]
    assert ctx.fans_per_vertex.tolist() == b["fans"]
    assert ctx.boundary.n_loops == b["loops"]
    assert ctx.n_components == b["components"]
    assert sorted(ctx.edge_face_count.tolist()) == b["counts"]
    e2 = ctx.edge_face_count == 2
    from tinvalidate.topology import twin_pairs

    _, h1, h2 = twin_pairs(ctx.incidence)
    flat = ctx.faces.reshape(-1)
    assert int(np.sum(flat[h1] == flat[h2])) == b["inconsistent"]
    assert int(e2.sum()) == len(h1)
    # the Euler identity, exactly
    assert ctx.sum_k == ctx.chi == n - b["E"] + len(f)


def test_argsort_fallback_matches_packed_sort(monkeypatch):
    """Huge vertex ids with a wide span force the argsort path; same answer. (numpy's path
    only: the compiled edge table counts t(v), d(v) in arrays of n_vertices, 10^9 here with
    no vertex array behind it, which is not a mesh a reader can produce.)"""
    from tinvalidate.topology import edge_incidence

    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")

    f, n = broken_mesh(7)
    big = f.astype(np.int64) * 10**8  # spans of ~10^9: the packed key no longer fits
    a = edge_incidence(f.astype(np.int64), n)
    b = edge_incidence(big, int(big.max()) + 1)
    assert np.array_equal(a.face_count, b.face_count)
    assert np.array_equal(a.edges * 10**8, b.edges)


def test_middle_path_argsort_when_halfedge_bits_do_not_fit():
    """Key fits in 63 bits but not with the half-edge id: the stable argsort path."""
    from tinvalidate.topology import edge_incidence

    f, n = broken_mesh(11)
    big = f.astype(np.int64) * 2**26
    nb = int(big.max()) + 1
    span = np.abs(big - np.roll(big, -1, axis=1)).max()
    vbits, sbits, hbits = nb.bit_length(), int(span).bit_length(), (3 * len(f) - 1).bit_length()
    assert vbits + sbits <= 63 < vbits + sbits + hbits  # really the middle path
    a = edge_incidence(f.astype(np.int64), n)
    b = edge_incidence(big, nb)
    assert np.array_equal(a.face_count, b.face_count)
    assert np.array_equal(a.edges * 2**26, b.edges)


@pytest.mark.skipif(not __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA,
                    reason="numba not installed (pip install tinvalidate[fast])")
@pytest.mark.parametrize("seed", range(0, 120, 3))
def test_numba_kernels_equal_numpy_kernels(seed, monkeypatch):
    f, n = broken_mesh(seed)
    mesh = TriMesh(np.zeros((n, 3)), f)
    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
    slow = MeshContext(mesh)
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    fast = MeshContext(mesh)
    for name in ("edges", "face_count", "order", "first"):
        assert np.array_equal(getattr(fast.incidence, name), getattr(slow.incidence, name))
    assert np.array_equal(fast.fans_per_vertex, slow.fans_per_vertex)
    assert fast.boundary.n_loops == slow.boundary.n_loops
    assert np.array_equal(fast.boundary.closed, slow.boundary.closed)
    assert fast.n_components == slow.n_components
    assert np.array_equal(fast.vertex_component, slow.vertex_component)
    from tinvalidate import _fast
    from tinvalidate.topology import twin_pairs

    e2, h1, h2 = twin_pairs(slow.incidence)
    flat = slow.faces.reshape(-1)
    assert np.array_equal(_fast.inconsistent_edges(fast.faces, fast.incidence, n),
                          np.sort(e2[flat[h1] == flat[h2]]))


@pytest.mark.skipif(not __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA,
                    reason="numba not installed (pip install tinvalidate[fast])")
def test_numba_duplicate_faces_equal_numpy_including_big_fans(monkeypatch):
    from tinvalidate import validate

    n = 100
    fan = np.array([(0, 1 + i, 1 + (i + 1) % n) for i in range(n)])
    rng = np.random.default_rng(5)
    extra = fan[rng.choice(n, 30)][:, ::-1]  # 30 copies (some repeated), reversed
    f = np.vstack([fan, extra, fan[[7, 7, 8]]])
    mesh = TriMesh(np.zeros((n + 1, 3)), f)
    got = {}
    for mode in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", mode)
        got[mode] = [x.index for x in validate(mesh, rules={"select": ["S103"],
                                                             "max_findings": 1000})
                     .check("S103").findings]
    assert got["0"] == got["1"] and len(got["0"]) == 33
    for seed in range(0, 60, 7):
        bf, bn = broken_mesh(seed)
        bf = np.vstack([bf, bf[: len(bf) // 5][:, [1, 2, 0]]])
        m = TriMesh(np.zeros((bn, 3)), bf)
        res = []
        for mode in ("0", "1"):
            monkeypatch.setenv("TINVALIDATE_NUMBA", mode)
            res.append([x.index for x in validate(m, rules={"select": ["S103"],
                                                            "max_findings": 10**6})
                        .check("S103").findings])
        assert res[0] == res[1]
