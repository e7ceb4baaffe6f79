"""``tinvalidate fix`` on gmsh meshes: the physical groups a model's boundary conditions and
subdomains are named by (Thetis/Firedrake ``ds(tag)``, ``dx(tag)``) survive the repair,
with the node and element tags, and the boundary line elements follow the repaired nodes.

The meshes are hand-written gmsh 2.2 ASCII files (gmsh reference manual, "MSH file format
version 2"); what must come back is read from the construction, and the written file is
read back both by tinvalidate and by meshio directly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from conftest import run_cli

from tinvalidate.boundaries import expectation_from_boundaries
from tinvalidate.commands.fix import fix_file
from tinvalidate.fixer import run_repairs
from tinvalidate.io import read_mesh
from tinvalidate.mesh import BoundaryLines, TriMesh
from tinvalidate.rules import load_rules

# a 4 x 4 node grid (3 x 3 cells) with its centre cell left out: one piece, one island
NX = 4
OUTER = [0, 1, 2, 3, 7, 11, 15, 14, 13, 12, 8, 4]  # counter-clockwise, 0-based positions
ISLAND = [5, 9, 10, 6]
NAMES = [(1, 100, "open sea"), (1, 300, "island"), (2, 7, "water")]


def node_tag(k: int) -> int:
    return 10 * (k + 1)  # sparse, as gmsh leaves them after a merge or a crop


def ring_triangles() -> list[tuple[int, int, int]]:
    tris = []
    for j in range(3):
        for i in range(3):
            if (i, j) != (1, 1):
                a = i + NX * j
                tris += [(a, a + 1, a + 5), (a, a + 5, a + 4)]
    return tris


def write_msh(path: Path, orphan: bool = False, duplicate: bool = False) -> Path:
    """Lines (type 1) first, physical 100 entity 1 on the outer ring, physical 300 entity 2
    on the island; triangles (type 2) physical 7 entity 5, element tags 501, 502, ...;
    ``orphan`` adds a node (tag 3) no element uses, first in $Nodes; ``duplicate`` repeats
    the last triangle under a new tag."""
    nodes = [(node_tag(k), float(k % NX), float(k // NX)) for k in range(NX * NX)]
    if orphan:
        nodes.insert(0, (3, 9.5, 9.5))
    tris = ring_triangles()
    out = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$PhysicalNames", str(len(NAMES))]
    out += [f'{d} {t} "{n}"' for d, t, n in NAMES]
    out += ["$EndPhysicalNames", "$Nodes", str(len(nodes))]
    out += [f"{t} {x} {y} -{t / 100}" for t, x, y in nodes]
    elements = []
    for phys, ent, ring in ((100, 1, OUTER), (300, 2, ISLAND)):
        for a, b in zip(ring, ring[1:] + ring[:1], strict=True):
            elements.append(f"{len(elements) + 1} 1 2 {phys} {ent} {node_tag(a)} {node_tag(b)}")
    rows = [(501 + i, t) for i, t in enumerate(tris)]
    if duplicate:
        rows.append((900, tris[-1]))
    elements += [f"{tag} 2 2 7 5 {' '.join(str(node_tag(v)) for v in t)}" for tag, t in rows]
    out += ["$EndNodes", "$Elements", str(len(elements)), *elements, "$EndElements"]
    path.write_text("\n".join(out) + "\n")
    return path


def labelled_lines(mesh: TriMesh) -> list[tuple[int, int, int, int]]:
    """(physical, entity, node tag, node tag) of every boundary line element, sorted."""
    bl = mesh.boundary_lines
    assert bl is not None and bl.tags is not None and bl.entities is not None
    ends = mesh.vertex_label(bl.edges)
    return sorted(zip(bl.tags.tolist(), bl.entities.tolist(), ends[:, 0].tolist(),
                      ends[:, 1].tolist(), strict=True))


def expected_lines() -> list[tuple[int, int, int, int]]:
    out = []
    for phys, ent, ring in ((100, 1, OUTER), (300, 2, ISLAND)):
        out += [(phys, ent, node_tag(a), node_tag(b))
                for a, b in zip(ring, ring[1:] + ring[:1], strict=True)]
    return sorted(out)


def test_reader_keeps_the_physical_groups(tmp_path: Path) -> None:
    m = read_mesh(write_msh(tmp_path / "m.msh"))
    assert labelled_lines(m) == expected_lines()
    g = m.gmsh_groups
    assert g is not None and g.names == tuple(sorted(NAMES))
    assert set(g.face_physical.tolist()) == {7} and set(g.face_entity.tolist()) == {5}
    # the expectation names each curve's physical group as the file does
    assert expectation_from_boundaries(m).detail == (
        "16 gmsh line elements (physical tags 100 'open sea', 300 'island') close into 2 rings")


def test_fix_keeps_groups_tags_and_lines_of_a_gmsh_mesh(tmp_path: Path) -> None:
    import meshio

    src = write_msh(tmp_path / "in.msh", orphan=True, duplicate=True)
    out = tmp_path / "fixed.msh"
    rep = fix_file(str(src), str(out))
    applied = {r.code: r.count for r in rep.repairs if r.applied}
    # before the boundary lines followed the repair, removing the orphan shifted every
    # position by one and S104 was refused as making T301/T303 worse
    assert applied == {"S103": 1, "S104": 1}, rep.repairs
    assert rep.after.verdict == "PASS" and rep.after.errors == 0
    back = read_mesh(str(out))
    assert back.n_vertices == NX * NX and back.n_faces == len(ring_triangles())
    assert back.vertex_labels.tolist() == [node_tag(k) for k in range(NX * NX)]
    assert back.face_labels.tolist() == list(range(501, 501 + len(ring_triangles())))
    assert np.array_equal(back.vertices[:, 2], [-node_tag(k) / 100 for k in range(NX * NX)])
    assert labelled_lines(back) == expected_lines()
    g = back.gmsh_groups
    assert g is not None and g.names == tuple(sorted(NAMES))
    assert set(g.face_physical.tolist()) == {7} and set(g.face_entity.tolist()) == {5}
    exp = expectation_from_boundaries(back)
    assert (exp.source, exp.components, exp.holes) == ("boundary-lines", 1, 1)
    # meshio (an independent reader) sees the same groups and names
    m = meshio.read(str(out))
    phys = {c.type: set(np.asarray(t).tolist())
            for c, t in zip(m.cells, m.cell_data["gmsh:physical"], strict=True)}
    assert phys == {"line": {100, 300}, "triangle": {7}}
    assert {k: tuple(int(x) for x in v) for k, v in m.field_data.items()} == {
        "open sea": (100, 1), "island": (300, 1), "water": (7, 2)}
    # the file written is the file the "after" verdict describes
    rc, text, _ = run_cli("run", str(out))
    assert rc == 0 and "expected chi 0 (boundary-lines: 16 gmsh line elements" in text


def test_lines_follow_a_split_bowtie_to_the_copy_on_their_side() -> None:
    # two triangles meeting only at node 0, each ringed by its own physical curve
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]])
    f = np.array([[0, 1, 2], [0, 3, 4]])
    edges = np.array([[0, 1], [1, 2], [2, 0], [0, 3], [3, 4], [4, 0]])
    tags = np.array([10, 10, 10, 20, 20, 20])
    mesh = TriMesh(v, f, boundary_lines=BoundaryLines(edges, "gmsh line elements", tags,
                                                      tags // 10))
    res = run_repairs(mesh, ["M202"], load_rules("default").geometry)
    assert [r.code for r in res.repairs if r.applied] == ["M202"]
    fixed = res.mesh
    assert fixed.n_vertices == 6  # node 0 and its copy 5
    bl = fixed.boundary_lines
    assert bl is not None
    face_of = {frozenset(map(int, t)): i for i, t in enumerate(fixed.faces)}
    # every line is an edge of a face of its own curve: curve 10 on face 0, 20 on face 1
    for (a, b), tag in zip(bl.edges.tolist(), bl.tags.tolist(), strict=True):
        owner = [i for k, i in face_of.items() if {a, b} <= k]
        assert owner == [0 if tag == 10 else 1], (a, b, tag)
    assert bl.entities.tolist() == [1, 1, 1, 2, 2, 2]
    exp = expectation_from_boundaries(fixed)
    assert (exp.components, exp.holes) == (2, 0)


def test_lines_on_removed_or_merged_nodes_are_dropped() -> None:
    # node 4 is used by no face (S104 removes it): the line 3-4 loses an end and goes
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 2, 0]])
    f = np.array([[0, 1, 2], [1, 3, 2]])
    edges = np.array([[0, 1], [1, 3], [3, 4], [3, 2], [2, 0]])
    tags = np.array([1, 1, 2, 1, 1])
    mesh = TriMesh(v, f, boundary_lines=BoundaryLines(edges, "gmsh line elements", tags))
    res = run_repairs(mesh, ["S104"], load_rules("default").geometry)
    assert [r.code for r in res.repairs if r.applied] == ["S104"]  # node 4 is unused
    bl = res.mesh.boundary_lines
    assert bl is not None and res.mesh.n_vertices == 4
    assert bl.edges.tolist() == [[0, 1], [1, 3], [3, 2], [2, 0]]
    assert bl.tags.tolist() == [1, 1, 1, 1] and bl.entities is None
