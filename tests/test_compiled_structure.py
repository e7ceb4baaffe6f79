"""S103 (duplicate faces, found in the compiled fans pass) and S105 (coincident points, one
compiled hashing pass and a uint64 sort) give numpy's findings on the compiled and the
renumbered paths: random broken meshes with copies in any corner order, degenerate copies,
fins, and points with signed zeros and Fortran-ordered arrays."""

from __future__ import annotations

import numpy as np
import pytest
from test_topology_oracle import broken_mesh

from tinvalidate import TriMesh, validate

pytestmark = pytest.mark.skipif(not __import__("tinvalidate._fast", fromlist=["x"]).HAVE_NUMBA,
                                reason="numba not installed (pip install tinvalidate[fast])")


def _findings(monkeypatch, mesh, code, select, numba, renumber="0"):
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    monkeypatch.setenv("TINVALIDATE_RENUMBER", renumber)
    r = validate(mesh, rules={"select": select, "max_findings": 10**6})
    return [(x.index, x.value) for x in r.check(code).findings]


@pytest.mark.parametrize("seed", range(0, 60, 3))
def test_duplicate_faces_on_every_path(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    f, n = broken_mesh(seed)
    extra = f[rng.choice(len(f), max(1, len(f) // 5))]
    extra = extra[:, rng.permutation(3)] if seed % 2 else extra[:, ::-1]
    f = np.vstack([f, extra, f[:3], [[0, 0, 1], [0, 1, 0], [1, 1, 0], [1, 0, 1]]])
    f = f[rng.permutation(len(f))]
    mesh = TriMesh(rng.random((n, 3)), f)
    want = _findings(monkeypatch, mesh, "S103", ["S", "M", "T"], "0")
    assert len(want) >= len(extra)  # the copies are there to be found
    assert _findings(monkeypatch, mesh, "S103", ["S", "M", "T"], "1") == want
    assert _findings(monkeypatch, mesh, "S103", ["S", "M", "T"], "1", "1") == want


@pytest.mark.parametrize("trial", range(40))
def test_coincident_points_on_both_paths(monkeypatch, trial):
    rng = np.random.default_rng(trial)
    n = int(rng.integers(3, 300))
    v = rng.integers(0, 6, size=(n, 3)).astype(np.float64)
    if trial % 3 == 0:
        v[rng.random(n) < 0.3, 0] *= -1  # -0.0 beside 0.0: the same point
    if trial % 5 == 0:
        v = np.asfortranarray(v)
    mesh = TriMesh(v, rng.integers(0, n, size=(2 * n, 3)))
    want = _findings(monkeypatch, mesh, "S105", ["S105", "S106"], "0")
    # brute force: each vertex after the first at its plan-view (x, y), -0.0 equal to 0.0,
    # named with that first vertex
    first: dict[tuple, int] = {}
    later = []
    for i, p in enumerate((v[:, :2] + 0.0).tolist()):
        if tuple(p) in first:
            later.append((i, first[tuple(p)]))
        else:
            first[tuple(p)] = i
    assert sorted(want) == later
    assert _findings(monkeypatch, mesh, "S105", ["S105", "S106"], "1") == want
