"""Generic formats through meshio: each suffix reads back the triangles it was written with;
other cell types are an input error naming them."""

from __future__ import annotations

import meshio
import numpy as np
import pytest

from tinvalidate import read_mesh, validate
from tinvalidate.errors import InputError

PTS = np.array([[0, 0, 1.5], [1, 0, 2.0], [1, 1, 2.5], [0, 1, 3.0]])
TRI = np.array([[0, 1, 2], [0, 2, 3]])


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".off", ".vtk", ".vtu", ".stl"])
def test_each_meshio_format_reads_the_triangles(tmp_path, suffix):
    p = tmp_path / f"square{suffix}"
    meshio.write(str(p), meshio.Mesh(PTS, [("triangle", TRI)]))
    m = read_mesh(p)
    assert m.format == suffix[1:] and m.source == str(p)
    if suffix == ".stl":  # STL stores each triangle's corners; meshio merges them back
        assert m.n_faces == 2 and m.n_vertices == 4
    else:
        assert np.allclose(m.vertices, PTS) and np.array_equal(m.faces, TRI)
    r = validate(m, rules={"select": ["S", "M", "T"]})
    assert r.ok and r.mesh.chi == 1


def test_quads_are_an_input_error_naming_the_cell_type(tmp_path):
    p = tmp_path / "quad.vtu"
    meshio.write(str(p), meshio.Mesh(PTS, [("quad", np.array([[0, 1, 2, 3]]))]))
    with pytest.raises(InputError, match="quad"):
        read_mesh(p)
