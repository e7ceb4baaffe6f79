"""What the fresh library children are sent: the mesh once in shared memory
(``SharedArrays``) and, for X602, a ``Skirt`` the child closes the patch with. A child must
see exactly the arrays this process shared, and the proxy it closes must be the proxy
``skirted_proxy`` builds here, array for array."""

from __future__ import annotations

import numpy as np
import pytest
from handmade import holed_grid

from tinvalidate import TriMesh
from tinvalidate.context import MeshContext
from tinvalidate.crosscheck import common
from tinvalidate.crosscheck.proxy import skirt_of, skirted_proxy

if not common.fresh_children(common.FRESH_CHILD_MIN_FACES):  # pragma: no cover
    pytest.skip("no forkserver start method here", allow_module_level=True)


def _bytes_of(shared: common.SharedArrays, names: tuple[str, ...]) -> dict:
    """Run in a fresh child: what it sees under each name."""
    return {k: (shared[k].dtype.str, shared[k].shape, shared[k].tobytes()) for k in names}


def test_a_fresh_child_sees_the_shared_arrays_exactly():
    rng = np.random.default_rng(3)
    arrays = {"v": rng.random((1001, 3)), "f": rng.integers(0, 1000, (37, 3), np.int32),
              "b": rng.random(5) > 0.5, "empty": np.zeros((0, 3), np.uint64)}
    shared = common.SharedArrays(**arrays)
    call = common.ChildCall(_bytes_of, (shared, tuple(arrays)), "reader", fresh=True)
    got = call.result()
    for k, a in arrays.items():
        assert got[k] == (a.dtype.str, a.shape, a.tobytes()), k
    assert call.child_peak_rss_bytes > 0  # the child's own figure, whoever its parent is
    assert call._args == ()  # let go once the child answered


def test_shared_mesh_faces_are_int32_and_vertices_float64():
    m = holed_grid()
    s = common.shared_mesh(m.vertices.astype(np.float32), m.faces.astype(np.int64))
    assert s["faces"].dtype == np.int32 and s["vertices"].dtype == np.float64
    assert np.array_equal(s["faces"], m.faces)
    assert np.array_equal(s["vertices"], m.vertices.astype(np.float32).astype(np.float64))


def _same_proxy(a, b) -> None:
    assert a.vertices.dtype == b.vertices.dtype and a.faces.dtype == b.faces.dtype
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    assert np.array_equal(a.offset, b.offset) and a.base_z == b.base_z
    assert (a.n_top_faces, a.n_boundary_edges, a.n_loops, a.unresolved_ends) == (
        b.n_top_faces, b.n_boundary_edges, b.n_loops, b.unresolved_ends)


def _with_degenerate_and_stray() -> TriMesh:
    """A holed grid plus a face repeating a vertex and a vertex no face uses."""
    m = holed_grid()
    v = np.vstack([m.vertices, [[99.0, 99.0, 5.0]]])
    f = np.vstack([m.faces, [[0, 0, 1]]])
    return TriMesh(v, f, coordinates="projected")


@pytest.mark.parametrize("make", [holed_grid, _with_degenerate_and_stray])
def test_skirt_closed_from_the_shared_mesh_is_the_proxy(make):
    """The child's proxy (shared vertices, int32 faces with the degenerate one still in, the
    skirt) equals the one built here, with the hand-counted sizes."""
    mesh = make()
    ctx = MeshContext(mesh)
    here = skirted_proxy(ctx)
    shared = common.shared_mesh(mesh.vertices, ctx.faces)
    there = skirt_of(ctx).close(shared["vertices"], shared["faces"])
    _same_proxy(here, there)
    # by hand: 48 patch faces, 20 outer + 4 hole boundary edges in 2 loops; 36 used
    # vertices, one base vertex per boundary edge, one cap centre per loop
    assert (here.n_top_faces, here.n_boundary_edges, here.n_loops) == (48, 24, 2)
    assert here.n_faces == 48 + 3 * 24 and len(here.vertices) == 36 + 24 + 2


UNGUARDED = """
import os, sys
with open(sys.argv[1], "a") as fh:
    fh.write("ran\\n")
from tinvalidate.crosscheck.common import ChildCall
call = ChildCall(os.getpid, (), "probe", fresh=True)
print("child", call.result() != os.getpid())
"""


@pytest.mark.skipif("forkserver" not in __import__("multiprocessing").get_all_start_methods(),
                    reason="no forkserver here")
def test_a_fresh_child_does_not_run_an_unguarded_script_again(tmp_path):
    """A script without ``if __name__ == "__main__":`` that starts a cross-check child (a
    strict ``validate`` from 500k faces does): the forkserver's child used to import the
    script as ``__mp_main__`` first, so the script ran twice and the child died starting
    its own child; now the script runs once and the child answers."""
    import subprocess
    import sys

    script, marker = tmp_path / "unguarded.py", tmp_path / "runs.txt"
    script.write_text(UNGUARDED)
    out = subprocess.run([sys.executable, str(script), str(marker)], capture_output=True,
                         text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["child", "True"]
    assert marker.read_text() == "ran\n"
