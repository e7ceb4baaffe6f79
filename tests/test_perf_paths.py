"""The fast paths that keep small runs cheap and large runs compiled once give the same
answers as the reference paths (scipy's connected components; one numba variant)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tinvalidate import _fast
from tinvalidate.topology import connected_labels


def _scipy(n, a, b):
    g = coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(n, n))
    return connected_components(g, directed=False)


@pytest.mark.parametrize("seed", range(12))
def test_connected_labels_equal_scipy(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    m = int(rng.integers(0, 2 * n))
    a, b = rng.integers(0, n, m), rng.integers(0, n, m)
    count, lab = connected_labels(n, a, b)
    ref_count, ref_lab = _scipy(n, a, b)
    assert count == ref_count
    assert np.array_equal(lab, ref_lab)


def test_connected_labels_long_path_and_star():
    """A path numbered in reverse (worst case for label propagation) and a star."""
    n = 5000
    perm = np.arange(n)[::-1]
    count, lab = connected_labels(n, perm[:-1], perm[1:])
    assert count == 1 and not lab.any()
    count, lab = connected_labels(n + 3, np.full(n - 1, 7), np.delete(np.arange(n), 7))
    assert count == 4  # the star and the isolated nodes n, n+1, n+2
    assert lab[:n].max() == 0 and lab[n:].tolist() == [1, 2, 3]


@pytest.mark.skipif(not _fast.HAVE_NUMBA, reason="numba not installed")
def test_each_kernel_compiles_one_variant_whatever_the_callers_arrays():
    """int64, int32, read-only and non-contiguous faces all reach the edge-table kernels as
    one array type, so the on-disk cache holds one variant of each faces' pass and one per
    table dtype (issue 22): the int64 table of ``EdgeIncidence`` and the renumbered path's
    internal int32 one."""
    from tinvalidate.topology import edge_incidence

    rng = np.random.default_rng(1)
    base = rng.integers(0, 50, (300, 3))
    ro = base.copy()
    ro.flags.writeable = False
    wide = np.zeros((300, 6), np.int64)
    wide[:, ::2] = base
    kinds = [base, base.astype(np.int32), ro, wide[:, ::2]]
    ref = None
    for f in kinds:
        table = _fast.edge_table(f, 50)
        if ref is None:
            ref = table
        for x, y in zip(table, ref, strict=True):
            assert np.array_equal(x, y)
    for kernel in (_fast._bucket_counts, _fast._bucket_fill):  # the faces' passes
        disp = kernel.compile()
        assert len(disp.signatures) == 1, disp.signatures
    disp = _fast._emit_edges.compile()  # the table's: one variant per table dtype
    assert len({sig[:5] for sig in disp.signatures}) == 1, disp.signatures
    assert {str(sig[5].dtype) for sig in disp.signatures} <= {"int64", "int32"}
    assert len(disp.signatures) <= 2, disp.signatures
    slow = edge_incidence(base, 50)
    assert np.array_equal(ref[0], slow.edges) and np.array_equal(ref[1], slow.face_count)


@pytest.mark.skipif(not _fast.HAVE_NUMBA, reason="numba not installed")
def test_cold_numba_cache_keeps_mid_size_meshes_on_numpy(tmp_path):
    """With an empty cache a 3M-face mesh must not pay the compile (issue 22: first run
    after install at most twice a warm run); once the kernel is cached it uses numba."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    env.pop("TINVALIDATE_NUMBA", None)
    probe = ("from tinvalidate import _fast; "
             "print(_fast.use_fast(3_000_000), _fast.use_fast(6_000_000), "
             "_fast.use_fast(1_000_000))")

    def ask() -> str:
        return subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                              text=True, check=True).stdout.split()

    assert ask() == ["False", "True", "False"]
    subprocess.run([sys.executable, "-c", "import numpy as np; from tinvalidate import _fast;"
                    " _fast.edge_table(np.array([[0, 1, 2]]), 3)"], env=env, check=True)
    assert ask() == ["True", "True", "False"]


def test_a_foreign_numba_cache_entry_is_compiled_afresh(monkeypatch):
    """A cache entry written by another numba (LLVM) makes numba raise 'LLVM bitcode parsing
    error'; the kernel is then compiled without the cache and gives its answer."""
    from tinvalidate._fast import LazyKernel

    def add(a, b):
        return a + b

    k = LazyKernel(add, {"cache": True})
    calls = []

    def foreign(*args):
        calls.append(args)
        raise RuntimeError("LLVM bitcode parsing error\nOpaque pointers are only supported")

    k.dispatcher = foreign
    assert k(2, 3) == 5 and calls == [(2, 3)]
    assert k.options["cache"] is False
    other = LazyKernel(add, {"cache": True})
    other.dispatcher = lambda *a: (_ for _ in ()).throw(RuntimeError("something else"))
    with __import__("pytest").raises(RuntimeError, match="something else"):
        other(1, 2)


@pytest.mark.skipif(not _fast.HAVE_NUMBA, reason="numba not installed")
def test_compiled_repeated_index_equals_brute_force():
    rng = np.random.default_rng(4)
    for dtype in (np.int32, np.int64):
        f = rng.integers(0, 6, (500, 3)).astype(dtype)
        want = [len(set(row)) < 3 for row in f.tolist()]
        assert _fast.repeated_index(f).tolist() == want
        assert _fast.repeated_index(f[:, ::-1]).tolist() == want  # non-contiguous rows
