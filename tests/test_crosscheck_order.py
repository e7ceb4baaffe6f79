"""The libraries' relabelling (``crosscheck.common.spatial_order``) hands them the same mesh:
the same triangles with the same orientation, only numbered differently."""

from __future__ import annotations

import numpy as np
import pytest

from tests import handmade
from tinvalidate.crosscheck.common import spatial_order


def _oriented_triangles(v: np.ndarray, f: np.ndarray) -> list[tuple]:
    """Each face as its corner coordinates, rotated to start at its smallest corner (the
    cyclic order, so orientation, kept), sorted: independent of any numbering."""
    out = []
    for tri in f.tolist():
        pts = [tuple(v[i].tolist()) for i in tri]
        k = pts.index(min(pts))
        out.append(tuple(pts[k:] + pts[:k]))
    return sorted(out)


def _shuffled(mesh, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    perm = rng.permutation(mesh.n_vertices)
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    f = inv[mesh.faces][rng.permutation(mesh.n_faces)]
    return mesh.vertices[perm], f


@pytest.mark.parametrize("make", [handmade.holed_grid, handmade.bowtie, handmade.fin,
                                  handmade.moebius, handmade.flipped_face])
def test_same_triangles_same_orientation(make):
    mesh = make()
    mesh = mesh[0] if isinstance(mesh, tuple) else mesh
    v, f = _shuffled(mesh, 7)
    v2, f2 = spatial_order(v, f)
    assert f2.dtype == f.dtype and v2.shape == v.shape and f2.shape == f.shape
    assert sorted(map(tuple, v2.tolist())) == sorted(map(tuple, v.tolist()))
    assert _oriented_triangles(v2, f2) == _oriented_triangles(v, f)


def test_neighbours_get_nearby_numbers():
    mesh = handmade.grid(40, 40)
    v, f = _shuffled(mesh, 3)
    _, f2 = spatial_order(v, f)
    span = np.median(np.abs(f[:, 0] - f[:, 1]))
    span2 = np.median(np.abs(f2[:, 0] - f2[:, 1]))
    assert span > 200 and span2 <= 45  # one strip of 20 cells holds about 80 vertices
    assert np.all(np.diff(f2.min(axis=1)) >= 0)  # faces by their lowest vertex


def test_unusable_coordinates_left_as_they_are():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [np.nan, 1, 0]])
    f = np.array([[2, 1, 0]])
    v2, f2 = spatial_order(v, f)
    assert v2 is v and f2 is f
    one = np.array([[0.0, 0, 0]])
    assert spatial_order(one, np.zeros((0, 3), np.int64))[0] is one
