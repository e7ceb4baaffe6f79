"""The paper's section 4.5 as properties: exact residuals on grid TINs of any size/rule."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tinvalidate import TriMesh, validate
from tinvalidate.context import MeshContext
from tinvalidate.triangulate import RULES, grid_tin

SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def grid(nr, nc, rule, seed=0):
    z = np.random.default_rng(seed).normal(size=(nr, nc))
    return grid_tin(z, np.arange(nc, dtype=float), np.arange(nr, dtype=float)[::-1], rule)


def residual(v, f) -> str:
    r = validate(TriMesh(v, f), rules={"select": ["T301"]})
    return r.check("T301").measured["residual"]


def disjoint_interior_faces(nr, nc, k, rng):
    """k faces whose vertices are pairwise disjoint and interior (no boundary vertex)."""
    cells = [(r, c) for r in range(1, nr - 2, 2) for c in range(1, nc - 2, 2)]
    pick = rng.choice(len(cells), size=min(k, len(cells)), replace=False)
    return [2 * (cells[i][0] * (nc - 1) + cells[i][1]) for i in pick]


@SETTINGS
@given(nr=st.integers(2, 30), nc=st.integers(2, 30), rule=st.sampled_from(RULES),
       seed=st.integers(0, 10**6))
def test_valid_grid_tins_have_chi_one_and_zero_residual(nr, nc, rule, seed):
    v, f = grid(nr, nc, rule, seed)
    ctx = MeshContext(TriMesh(v, f))
    assert ctx.chi == 1 and ctx.sum_k == 1
    assert residual(v, f) == "0"


@SETTINGS
@given(n=st.integers(6, 30), k=st.integers(1, 6), seed=st.integers(0, 10**6))
def test_corruptions_give_residual_k(n, k, seed):
    rng = np.random.default_rng(seed)
    v, f = grid(n, n, "adaptive", seed)
    cells = disjoint_interior_faces(n, n, k, rng)
    kk = len(cells)
    assert residual(v, np.delete(f, cells, axis=0)) == str(kk)
    assert residual(v, np.vstack([f, f[rng.choice(len(f), kk, replace=False)]])) == str(kk)
    orphans = rng.normal(size=(kk, 3)) + 1000
    assert residual(np.vstack([v, orphans]), f) == str(kk)


@SETTINGS
@given(nr=st.integers(2, 25), nc=st.integers(2, 25), seed=st.integers(0, 10**6))
def test_flipping_every_diagonal_keeps_residual_zero(nr, nc, seed):
    v, f_main = grid(nr, nc, "main", seed)
    _, f_anti = grid(nr, nc, "anti", seed)
    assert not np.array_equal(np.sort(f_main, 1), np.sort(f_anti, 1))
    assert residual(v, f_main) == residual(v, f_anti) == "0"
