"""Lower-star ECC and Betti kernels: hand-computed complexes, gudhi and brute-force oracles."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tinvalidate import TriMesh
from tinvalidate import filtration as fl
from tinvalidate.context import MeshContext
from tinvalidate.triangulate import grid_faces


def mesh(z, faces, xy=None):
    z = np.asarray(z, float)
    if xy is None:
        xy = np.column_stack([np.arange(len(z)), np.zeros(len(z))])
    return TriMesh(np.column_stack([xy, z]), np.asarray(faces).reshape(-1, 3))


# --- hand-computed -----------------------------------------------------------------------
def test_single_triangle_steps():
    m = mesh([0, 1, 2], [[0, 1, 2]])
    th = [-1, 0, 0.5, 1, 1.5, 2, 3]
    # h<0: empty; [0,1): one vertex; [1,2): two vertices and their edge; >=2: the triangle
    assert fl.ecc(m, th).tolist() == [0, 1, 1, 1, 1, 1, 1]
    values, chi = fl.ecc_exact(m)
    assert values.tolist() == [0, 1, 2] and chi.tolist() == [1, 1, 1]
    c = fl.betti_curves(m, th)
    assert c.beta0.tolist() == [0, 1, 1, 1, 1, 1, 1]
    assert c.beta1.tolist() == [0] * 7 and c.beta1_refused is None


def test_square_diagonal_decides_the_low_sublevel_set():
    # corners 0 (0,0) z=0, 1 (1,0) z=5, 2 (1,1) z=0, 3 (0,1) z=5
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    z = [0, 5, 0, 5]
    low_diag = mesh(z, [[0, 1, 2], [0, 2, 3]], xy)   # diagonal 0-2 joins the two lows
    high_diag = mesh(z, [[0, 1, 3], [1, 2, 3]], xy)  # diagonal 1-3 joins the two highs
    th = [0, 4.9, 5]
    assert fl.ecc(low_diag, th).tolist() == [1, 1, 1]
    assert fl.ecc(high_diag, th).tolist() == [2, 2, 1]
    assert fl.betti_curves(high_diag, th).beta0.tolist() == [2, 2, 1]
    assert fl.betti_curves(low_diag, th).beta0.tolist() == [1, 1, 1]


def _annulus(z_centre_ring=0.0):
    """4x4 grid, 3x3 cells, the centre cell removed: a ring (chi 0: one component, one loop)."""
    main = np.ones((3, 3), bool)
    f = grid_faces((4, 4), main)
    f = f[~np.isin(np.arange(len(f)), [8, 9])]  # the two faces of cell (1, 1)
    r, c = np.indices((4, 4))
    z = np.zeros(16)
    z[0] = 10.0  # one corner high: below 10 the ring is still a loop
    return mesh(z, f, np.column_stack([c.ravel(), -r.ravel()]).astype(float))


def test_annulus_has_a_loop_that_ecc_alone_cannot_tell_from_a_component():
    m = _annulus()
    ctx = MeshContext(m)
    assert (ctx.n_vertices, ctx.n_edges, ctx.n_faces) == (16, 32, 16)
    c = fl.betti_curves(m, [-1, 0, 10])
    assert c.chi.tolist() == [0, 0, 0]
    assert c.beta0.tolist() == [0, 1, 1]
    assert c.beta1.tolist() == [0, 1, 1]  # chi = 0 here is beta0 = 1 minus one loop


def test_orphan_vertex_is_a_component():
    m = mesh([0, 1, 2, -3], [[0, 1, 2]])
    c = fl.betti_curves(m, [-3, 0, 2])
    assert c.chi.tolist() == [1, 2, 2] and c.beta0.tolist() == [1, 2, 2]


def test_thresholds_any_order_and_inclusive():
    m = mesh([0, 1, 2], [[0, 1, 2]])
    assert fl.ecc(m, [2, -1, 0]).tolist() == [1, 0, 1]
    th = fl.threshold_grid(m, 5)
    assert th.tolist() == [0, 0.5, 1, 1.5, 2]


def test_refuses_beta1_on_duplicate_face_and_closed_surface():
    dup = mesh([0, 1, 2], [[0, 1, 2], [0, 2, 1]])  # a face and its copy: a 2-sphere
    why = fl.betti_refusal(dup)
    assert why is not None and "closed" in why
    c = fl.betti_curves(dup, [2])
    assert c.beta1 is None and c.chi.tolist() == [2] and c.beta0.tolist() == [1]
    tet = mesh([0, 1, 2, 3], [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    assert "1 face components are closed" in fl.betti_refusal(tet)
    fin = mesh([0, 1, 2, 3, 4], [[0, 1, 2], [0, 1, 3], [0, 1, 4]])  # edge 0-1 has 3 faces
    assert fl.betti_refusal(fin).startswith("1 edges have more than two faces")
    assert fl.betti_refusal(_annulus()) is None


def test_non_finite_elevation_is_never_born():
    m = mesh([0, np.nan, 2], [[0, 1, 2]])
    values, chi = fl.ecc_exact(m)
    assert values.tolist() == [0, 2] and chi.tolist() == [1, 1]  # vertices 0, 2 and edge 0-2
    assert fl.lower_star(m).counts().tolist() == [[1, 0, 0], [1, 1, 0]]


# --- oracles -------------------------------------------------------------------------------
def _random_mesh(rng, nr, nc, drop=0.2, orphans=2, levels=5):
    main = rng.random((nr - 1, nc - 1)) < 0.5
    f = grid_faces((nr, nc), main)
    f = f[rng.random(len(f)) >= drop]
    n = nr * nc + orphans
    z = rng.integers(0, levels, n).astype(float)  # ties on purpose
    r, c = np.divmod(np.arange(n), nc)
    return mesh(z, f, np.column_stack([c, -r]).astype(float))


def _brute(m, th):
    """Per-threshold counting and union-find in plain Python."""
    z = m.vertices[:, 2]
    f = m.faces.tolist()
    edges = {tuple(sorted(e)) for t in f for e in itertools.combinations(t, 2)}
    chi, b0 = [], []
    for h in th:
        vs = [v for v in range(len(z)) if z[v] <= h]
        es = [e for e in edges if max(z[e[0]], z[e[1]]) <= h]
        fs = [t for t in f if max(z[t]) <= h]
        parent = {v: v for v in vs}

        def find(a, parent=parent):
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        for a, b in es:
            parent[find(a)] = find(b)
        chi.append(len(vs) - len(es) + len(fs))
        b0.append(len({find(v) for v in vs}))
    return chi, b0


@pytest.mark.parametrize("seed", range(12))
def test_random_meshes_match_gudhi_and_brute_force(seed):
    gudhi = pytest.importorskip("gudhi")
    rng = np.random.default_rng(seed)
    m = _random_mesh(rng, int(rng.integers(2, 7)), int(rng.integers(2, 7)))
    z = m.vertices[:, 2]
    th = np.arange(-1, 6, 0.5)
    st = gudhi.SimplexTree()
    for v in range(len(z)):
        st.insert([v], float(z[v]))
    for t in m.faces.tolist():
        for e in itertools.combinations(t, 2):
            st.insert(list(e), float(max(z[list(e)])))
    for t in m.faces.tolist():
        st.insert(t, float(max(z[t])))
    st.compute_persistence(persistence_dim_max=True)
    g = [[*st.persistent_betti_numbers(h, h), 0, 0, 0][:3] for h in th]
    c = fl.betti_curves(m, th)
    chi, b0 = _brute(m, th)
    assert c.chi.tolist() == chi
    assert c.beta0.tolist() == b0 == [x[0] for x in g]
    assert c.beta1_refused is None
    assert c.beta1.tolist() == [x[1] for x in g]
    assert all(x[2] == 0 for x in g)
    values, ex = fl.ecc_exact(m)
    assert values.tolist() == sorted(set(z.tolist()))
    assert ex.tolist() == _brute(m, values)[0]


def test_ecc_reuses_context_edges(monkeypatch):
    m = _random_mesh(np.random.default_rng(5), 4, 4)
    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
    ctx = MeshContext(m)
    fl.ecc(ctx, 3)
    assert "filtration.lower_star" in ctx._cache
    assert fl.lower_star(ctx).edges is ctx.edges
    if __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA:
        # the compiled path counts births per vertex: no lower star, the same edges
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        ctx = MeshContext(m)
        edges = ctx.edges
        fl.ecc(ctx, 3)
        assert "filtration.lower_star" not in ctx._cache and ctx.edges is edges


# --- ensembles and helpers -------------------------------------------------------------------
def test_envelope_statistics_by_hand():
    env = fl.Envelope(np.array([0.0, 1.0, 2.0]),
                      {"a": np.array([1, 3, 1]), "b": np.array([1, 0, 1]),
                       "c": np.array([2, 1, 1])})
    assert env.width.tolist() == [1, 3, 0]
    assert env.max == 3 and env.argmax == 1.0 and env.mean == pytest.approx(4 / 3)
    assert env.pairwise_mad() == pytest.approx({"a-b": 1.0, "a-c": 1.0, "b-c": 2 / 3})
    assert env.outside(np.array([0, 5, 1])).tolist() == [1, 2, 0]


def test_grid_ensemble_members_are_the_four_rules():
    z = np.array([[0, 5, 0], [5, 0, 5], [0, 5, 0]], float)
    env = fl.grid_ensemble(z, np.arange(3.0), -np.arange(3.0), 1, [0, 5])
    # at h = 0 the five lows are joined only by main diagonals (main/anti/checkerboard
    # differ); at 5 every mesh is the whole disk
    assert list(env.members) == ["main", "anti", "checkerboard", "adaptive"]
    assert [int(v[-1]) for v in env.members.values()] == [1, 1, 1, 1]
    assert env.members["main"][0] == 3  # tl-br diagonals join (0,0)-(1,1)-(2,2); 2 alone
    assert env.members["anti"][0] == 3
    assert env.members["checkerboard"][0] == 1  # cells (0,0),(1,1) main; (0,1),(1,0) anti


def test_curvature_sensitivity_by_hand():
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    a = mesh([0, 0, 0, 0], [[0, 1, 2], [0, 2, 3]], xy)
    b = mesh([0, 0, 0, 0], [[0, 1, 3], [1, 2, 3]], xy)
    s = fl.curvature_sensitivity(a, b)
    # k = 1 - d/2 + t/3: a diagonal end has d=3, t=2 -> 1/6; the other corners d=2, t=1 ->
    # 1/3; swapping the diagonal moves every vertex by 1/6
    assert s["changed_percent"] == 100.0
    assert s["max_abs"] == pytest.approx(1 / 6) and s["rmse"] == pytest.approx(1 / 6)


def test_beta0_matches_per_threshold_components_on_a_real_sample():
    """The spanning forest runs on basins contracted to their minima; per-threshold
    connected components of the *full* sublevel graph must agree."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from tinvalidate.samples import load_sample

    ctx = MeshContext(load_sample("sample:topobathy?stride=2"))
    z, e = ctx.mesh.vertices[:, 2], ctx.edges
    root = fl._basin_roots(fl.lower_star(ctx), ctx.n_vertices)
    assert np.all(z[root] <= z) and 1 < len(np.unique(root)) < len(z) // 10
    th = np.linspace(z.min(), z.max(), 41)
    ref = []
    for h in th:
        vin = z <= h
        ein = vin[e[:, 0]] & vin[e[:, 1]]
        g = coo_matrix((np.ones(ein.sum()), (e[ein, 0], e[ein, 1])), shape=(len(z),) * 2)
        lab = connected_components(g, directed=False)[1]
        ref.append(len(np.unique(lab[vin])))
    assert fl.betti_curves(ctx, th).beta0.tolist() == ref


@pytest.mark.parametrize("seed", range(6))
def test_forest_weights_match_scipy_minimum_spanning_tree(seed):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import minimum_spanning_tree

    rng = np.random.default_rng(seed)
    n, m = 60, 150
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    keep = u != v
    u, v = u[keep], v[keep]
    w = rng.integers(0, 8, len(u))  # ties and parallel edges on purpose
    got = np.sort(fl._forest_weights(u, v, w, n))
    # scipy needs one entry per pair (its CSR build sums duplicates): keep the cheapest
    lo, hi = np.minimum(u, v), np.maximum(u, v)
    o = np.lexsort((w, hi, lo))
    first = np.ones(len(o), bool)
    first[1:] = (lo[o][1:] != lo[o][:-1]) | (hi[o][1:] != hi[o][:-1])
    sel = o[first]
    g = coo_matrix((w[sel] + 1.0, (lo[sel], hi[sel])), shape=(n, n)).tocsr()
    ref = np.sort(minimum_spanning_tree(g).data.astype(np.int64) - 1)
    assert got.tolist() == ref.tolist()


def test_births_by_hand():
    vb, eb, fb = fl.births(np.array([3.0, 1.0, 2.0, 0.0]), np.array([[0, 1], [1, 2], [2, 3]]),
                           np.array([[0, 1, 2], [1, 2, 3]]))
    assert vb.tolist() == [3, 1, 2, 0] and eb.tolist() == [3, 2, 2] and fb.tolist() == [3, 2]


def test_refusal_uses_cached_fans_and_components_when_present():
    """Both ways of finding closed components agree: the standalone face-component pass and
    the shortcut through M202's fans and T302's components."""
    tet = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    disk_and_sphere = mesh(np.arange(7.0), [[4, 5, 6], *tet])
    for warm in (False, True):
        ctx = MeshContext(disk_and_sphere)
        if warm:
            ctx.fans_per_vertex  # noqa: B018 - what M202 leaves in the context
            ctx.n_components  # noqa: B018 - what T302 leaves
            assert fl._closed_components_from_cache(ctx) == 1
        assert fl._closed_face_components(ctx) == 1
        assert fl.betti_refusal(ctx).startswith("1 face components are closed")
    ok = MeshContext(_annulus())
    ok.fans_per_vertex  # noqa: B018
    ok.n_components  # noqa: B018
    assert fl._closed_components_from_cache(ok) == 0 and fl.betti_refusal(ok) is None


@pytest.mark.skipif(not __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA,
                    reason="the renumbered path runs the compiled kernels")
def test_refusal_on_the_renumbered_path(monkeypatch):
    """With the compiled kernels on a renumbered copy, closed components come from its
    fans pass (no file-order edge table): a disk beside two spheres has 2 closed; a
    sphere pinched to a disk at one vertex (two fans there: one vertex component, two edge
    components) is left to the scipy pass, which finds the sphere."""
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    monkeypatch.setenv("TINVALIDATE_RENUMBER", "1")
    tet = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    two_spheres_and_disk = mesh(np.arange(11.0), [[8, 9, 10], *tet, *(tet + 4)])
    ctx = MeshContext(two_spheres_and_disk)
    assert ctx.renumbering is not None
    assert fl._closed_components_from_cache(ctx) == 2
    assert "incidence" not in ctx.__dict__  # the file-order edge table was not built
    assert fl._closed_face_components(MeshContext(two_spheres_and_disk)) == 2
    assert fl.betti_refusal(ctx).startswith("2 face components are closed")
    pinched = mesh(np.arange(7.0), [*tet, [3, 4, 5], [3, 5, 6]])  # disk fan at vertex 3
    ctx = MeshContext(pinched)
    assert ctx.renumbering is not None and ctx.nonmanifold_vertices[2] == 2
    assert fl._closed_components_from_cache(ctx) is None
    assert fl._closed_face_components(ctx) == 1  # the sphere; the disk has a boundary
    assert fl.betti_refusal(ctx).startswith("1 face components are closed")


# --- the compiled radix ranks and Euler steps (the path of large meshes) -------------------
needs_numba = pytest.mark.skipif(not __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA,
                                 reason="numba not installed (pip install tinvalidate[fast])")


@needs_numba
@pytest.mark.parametrize("kind", ["random", "ties", "signs", "one value", "integers"])
def test_radix_ranks_equal_numpy_unique(kind):
    from tinvalidate import _ranks

    rng = np.random.default_rng(len(kind))
    z = {"random": rng.normal(size=5000) * 10.0 ** rng.integers(-300, 300, 5000),
         "ties": rng.integers(-20, 20, 5000) / 4.0,
         "signs": np.array([3.0, -0.0, -1e-320, 1e-320, 5.0, -2.5, 7.0, -7.0] * 40),
         "one value": np.full(300, -1.25),
         "integers": rng.permutation(4000).astype(float) - 2000}[kind]
    values, rank = _ranks.finite_ranks(z)
    want_values, want_rank = np.unique(z, return_inverse=True)
    assert values.tobytes() == want_values.tobytes()  # no level holds both zero signs
    assert np.array_equal(rank, want_rank.reshape(-1))
    assert rank.dtype == np.int32


@needs_numba
def test_radix_ranks_one_level_for_both_zeros():
    from tinvalidate import _ranks

    values, rank = _ranks.finite_ranks(np.array([1.0, -0.0, 0.0, -1.0, 0.0]))
    assert values.tolist() == [-1.0, 0.0, 1.0] and np.signbit(values[1])  # first vertex's
    assert rank.tolist() == [2, 1, 1, 0, 1]


@needs_numba
@pytest.mark.parametrize("seed", range(8))
def test_compiled_ecc_equals_numpy_ecc(seed, monkeypatch):
    """The compiled path (radix ranks, one Euler-step pass) and numpy's (unique, three
    bincounts) give the same curve on broken meshes with tied and non-finite elevations;
    at the top, with every elevation finite, chi = V - E + F counted by brute force."""
    from test_topology_oracle import broken_mesh

    f, n = broken_mesh(seed)
    rng = np.random.default_rng(seed)
    z = rng.integers(0, 12, n).astype(float)
    if seed % 2:
        z[rng.integers(0, n, 3)] = np.nan  # non-finite: numpy's ranks either way
    m = mesh(z, f, rng.random((n, 2)))
    curves = {}
    for env in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", env)
        values, chi = fl.ecc_exact(MeshContext(m))
        curves[env] = (values.tobytes(), chi.tolist())
    assert curves["0"] == curves["1"]
    if not seed % 2:
        n_edges = len({tuple(sorted(e)) for t in f.tolist() for e in itertools.combinations(t, 2)})
        assert curves["1"][1][-1] == n - n_edges + len(f)
