"""The boundary layer on the renumbered path (``_renumber``): a scattered coastal fort.14
with an open boundary, land boundaries, an island and two declaration defects, and a
scattered gmsh-like mesh with boundary lines, give the plain path's reports under the
coastal, ADCIRC and SCHISM rules, with the findings hand-derived from the grid, and never
build the file-order edge table (it cost seconds at 10M faces on every coastal run)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tinvalidate import TriMesh, _fast, read_mesh, validate
from tinvalidate.context import MeshContext
from tinvalidate.mesh import BoundaryLines

pytestmark = pytest.mark.skipif(not _fast.HAVE_NUMBA, reason="numba not installed")

N = 12  # nodes a side


def _node(i: int, j: int) -> int:
    return j * N + i


def _grid_faces(hole: set[tuple[int, int]]) -> list[tuple[int, int, int]]:
    """Two counter-clockwise triangles per cell of the N x N node grid, but ``hole``'s."""
    faces = []
    for j in range(N - 1):
        for i in range(N - 1):
            if (i, j) not in hole:
                a, b, c, d = _node(i, j), _node(i + 1, j), _node(i + 1, j + 1), _node(i, j + 1)
                faces += [(a, b, c), (a, c, d)]
    return faces


def _scattered_coast(tmp_path) -> tuple[str, np.ndarray]:
    """A fort.14 of the grid with a 2 x 1-cell island at cells (5, 5)-(6, 5), nodes and
    elements in random file order, and its boundary section: open boundary 1 along the east
    side; land boundary 1 (type 20) from the north-east corner round north and west to the
    south-west corner; land boundary 2 (20) along the south side's first 5 edges only (its
    other 6 edges undeclared: B709); land boundary 3 (21) round the island; land boundary 4
    (20) on the interior edge (2, 2)-(3, 2) (B701). Returns the path and each grid node's
    file label."""
    faces = _grid_faces({(5, 5), (6, 5)})
    rng = np.random.default_rng(3)
    label = rng.permutation(N * N) + 1  # file label of grid node q
    row_of = rng.permutation(len(faces))  # file row of face k
    lines = ["scattered coast", f"{len(faces)} {N * N}"]
    node_at = np.argsort(label)  # grid node at file position p
    lines += [f"{p + 1} {node_at[p] % N}.0 {node_at[p] // N}.0 10.0" for p in range(N * N)]
    face_at = np.argsort(row_of)
    lines += [f"{r + 1} 3 " + " ".join(str(label[x]) for x in faces[face_at[r]])
              for r in range(len(faces))]
    east = [_node(N - 1, j) for j in range(N)]
    land = [([_node(i, N - 1) for i in range(N - 1, -1, -1)]
             + [_node(0, j) for j in range(N - 2, -1, -1)], 20),
            ([_node(i, 0) for i in range(6)], 20),
            ([_node(5, 5), _node(5, 6), _node(6, 6), _node(7, 6), _node(7, 5), _node(6, 5)], 21),
            ([_node(2, 2), _node(3, 2)], 20)]
    lines += ["1 = NOPE", f"{N} = NETA", f"{N} 0", *(str(label[x]) for x in east),
              f"{len(land)} = NBOU", f"{sum(len(s) for s, _ in land)} = NVEL"]
    for nodes, ibtype in land:
        lines += [f"{len(nodes)} {ibtype}", *(str(label[x]) for x in nodes)]
    path = tmp_path / "coast.14"
    path.write_text("\n".join(lines) + "\n")
    return str(path), label


def _forbid_file_order_table(monkeypatch) -> None:
    import tinvalidate._renumber as ren_mod

    for name in ("_records", "_edges_back"):
        monkeypatch.setattr(ren_mod, name, None)


def _edge_findings(rep, code: str) -> list[tuple[int, int]]:
    c = next(c for ly in rep.layers for c in ly.checks if c.code == code)
    return sorted(tuple(sorted(f.vertices)) for f in c.findings if f.kind == "edge")


@pytest.mark.parametrize("rules", ["coastal", "adcirc", "schism"])
def test_coastal_declarations_on_a_scattered_mesh_need_no_file_order_table(
        monkeypatch, tmp_path, rules):
    path, label = _scattered_coast(tmp_path)
    undeclared = sorted(tuple(sorted((int(label[_node(i, 0)]), int(label[_node(i + 1, 0)]))))
                        for i in range(5, N - 1))
    interior = [tuple(sorted((int(label[_node(2, 2)]), int(label[_node(3, 2)]))))]
    texts = []
    for ren in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        mesh = read_mesh(path)
        assert (MeshContext(mesh).renumbering is not None) == (ren == "1")
        if ren == "1":
            _forbid_file_order_table(monkeypatch)
        rep = validate(mesh, rules)
        assert _edge_findings(rep, "B709") == undeclared
        assert _edge_findings(rep, "B701") == interior
        assert rep.mesh.boundary_edges == 4 * (N - 1) + 6 and rep.mesh.boundary_loops == 2
        texts.append(rep.to_json(timings=False))
    assert texts[0] == texts[1]


def test_boundary_lines_on_a_scattered_mesh_need_no_file_order_table(monkeypatch):
    """B710 on the grid without a hole, in random vertex order, its lines the outer boundary
    but the last two edges of the south side, plus one interior line and one between nodes
    that share no edge."""
    faces = np.array(_grid_faces(set()))
    rng = np.random.default_rng(11)
    new = rng.permutation(N * N)  # new number of grid node q
    xy = np.array([(q % N, q // N, 0.0) for q in range(N * N)], float)
    v = np.empty_like(xy)
    v[new] = xy
    f = new[faces][rng.permutation(len(faces))]
    ring = ([_node(i, 0) for i in range(N)] + [_node(N - 1, j) for j in range(1, N)]
            + [_node(i, N - 1) for i in range(N - 2, -1, -1)]
            + [_node(0, j) for j in range(N - 2, -1, -1)])
    outer = list(itertools.pairwise(ring))
    lines = [*outer[2:], (_node(4, 4), _node(5, 4)), (_node(1, 1), _node(8, 8))]
    ln = BoundaryLines(new[np.array(lines)], "gmsh line elements")
    texts = []
    for ren in ("0", "1"):
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        monkeypatch.setenv("TINVALIDATE_RENUMBER", ren)
        mesh = TriMesh(v, f, boundary_lines=ln)
        if ren == "1":
            _forbid_file_order_table(monkeypatch)
        rep = validate(mesh, "coastal")
        c = next(c for ly in rep.layers for c in ly.checks if c.code == "B710")
        assert c.measured["interior_lines"] == 1 and c.measured["non_adjacent_lines"] == 1
        assert c.measured["undeclared_boundary_edges"] == 2
        want = sorted(tuple(sorted((int(new[a]), int(new[b]))))
                      for a, b in [*outer[:2], (_node(4, 4), _node(5, 4))])
        assert _edge_findings(rep, "B710") == want
        texts.append(rep.to_json(timings=False))
    assert texts[0] == texts[1]
