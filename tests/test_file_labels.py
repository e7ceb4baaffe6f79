"""Findings name the file's own labels (issue 14, class 6): gmsh node and element tags
(.msh 2.2 and 4.1, non-contiguous), UGRID numbers counted from start_index 1, and the
Thetis North Sea mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from handmade import write_ugrid

from tinvalidate import read_mesh, validate

REAL = Path(__file__).resolve().parents[2] / "shared" / "realdata"

# a unit square of two triangles, a third triangle that repeats the second (S103), a node
# no element uses (S104), and a boundary line element; tags chosen sparse and unordered
NODES = [(10, 0.0, 0.0), (20, 1.0, 0.0), (35, 1.0, 1.0), (7, 0.0, 1.0), (99, 5.0, 5.0)]
LINES = [(3, 10, 20)]
TRIANGLES = [(1201, 10, 20, 35), (1307, 10, 35, 7), (1450, 35, 7, 10)]


def msh22(path: Path) -> Path:
    """gmsh 2.2 ASCII: ``elm-number elm-type number-of-tags <tags> nodes``, type 1 line,
    type 2 triangle, two tags (physical, elementary)."""
    out = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", str(len(NODES))]
    out += [f"{t} {x} {y} 0" for t, x, y in NODES]
    out += ["$EndNodes", "$Elements", str(len(LINES) + len(TRIANGLES))]
    out += [f"{t} 1 2 100 1 {a} {b}" for t, a, b in LINES]
    out += [f"{t} 2 2 0 1 {a} {b} {c}" for t, a, b, c in TRIANGLES]
    out += ["$EndElements"]
    path.write_text("\n".join(out) + "\n")
    return path


def msh41(path: Path) -> Path:
    """gmsh 4.1 ASCII: entity blocks; ``$Nodes`` block = header, tags, then coordinates;
    ``$Elements`` block = header, then ``tag nodes`` lines."""
    tags = [t for t, _, _ in NODES]
    out = ["$MeshFormat", "4.1 0 8", "$EndMeshFormat",
           "$Nodes", f"1 {len(NODES)} {min(tags)} {max(tags)}", f"2 1 0 {len(NODES)}"]
    out += [str(t) for t in tags]
    out += [f"{x} {y} 0" for _, x, y in NODES]
    all_tags = [t for t, *_ in LINES + TRIANGLES]
    out += ["$EndNodes", "$Elements",
            f"2 {len(all_tags)} {min(all_tags)} {max(all_tags)}", f"1 1 1 {len(LINES)}"]
    out += [f"{t} {a} {b}" for t, a, b in LINES]
    out += [f"2 1 2 {len(TRIANGLES)}"]
    out += [f"{t} {a} {b} {c}" for t, a, b, c in TRIANGLES]
    out += ["$EndElements"]
    path.write_text("\n".join(out) + "\n")
    return path


def msh22_binary(path: Path) -> Path:
    """gmsh 2.2 binary: nodes as (int32 tag, 3 float64); elements in blocks headed by
    (type, count, number of tags), each element int32 (number, tags, nodes). meshio reads
    binary 2.2 only with node tags 1..N, so the nodes are renumbered in file order; the
    element tags stay sparse."""
    new = {t: k + 1 for k, (t, _, _) in enumerate(NODES)}
    out = [b"$MeshFormat\n2.2 1 8\n", np.array([1], "<i4").tobytes(),
           b"\n$EndMeshFormat\n$Nodes\n", f"{len(NODES)}\n".encode()]
    out += [np.array([new[t]], "<i4").tobytes() + np.array([x, y, 0.0], "<f8").tobytes()
            for t, x, y in NODES]
    out += [b"\n$EndNodes\n$Elements\n", f"{len(LINES) + len(TRIANGLES)}\n".encode()]
    for etype, rows in ((1, LINES), (2, TRIANGLES)):
        out.append(np.array([etype, len(rows), 2], "<i4").tobytes())
        out += [np.array([r[0], 0, 1, *(new[t] for t in r[1:])], "<i4").tobytes()
                for r in rows]
    out.append(b"\n$EndElements\n")
    path.write_bytes(b"".join(out))
    return path


def msh41_binary(path: Path) -> Path:
    """gmsh 4.1 binary: size_t counts and tags, int entity headers, float64 coordinates."""
    def st(*v):
        return np.array(v, "<u8").tobytes()

    def i4(*v):
        return np.array(v, "<i4").tobytes()

    tags = [t for t, _, _ in NODES]
    out = [b"$MeshFormat\n4.1 1 8\n", i4(1), b"\n$EndMeshFormat\n$Nodes\n",
           st(1, len(NODES), min(tags), max(tags)), i4(2, 1, 0), st(len(NODES)), st(*tags),
           np.array([[x, y, 0.0] for _, x, y in NODES], "<f8").tobytes(),
           b"\n$EndNodes\n$Elements\n"]
    all_tags = [t for t, *_ in LINES + TRIANGLES]
    out += [st(2, len(all_tags), min(all_tags), max(all_tags)),
            i4(1, 1, 1), st(len(LINES)), st(*[v for r in LINES for v in r]),
            i4(2, 1, 2), st(len(TRIANGLES)), st(*[v for r in TRIANGLES for v in r]),
            b"\n$EndElements\n"]
    path.write_bytes(b"".join(out))
    return path


@pytest.mark.parametrize("write", [msh22, msh41, msh41_binary])
def test_gmsh_findings_name_node_and_element_tags(tmp_path, write):
    m = read_mesh(write(tmp_path / "m.msh"))
    assert m.vertex_labels.tolist() == [t for t, _, _ in NODES]
    _check_findings(m, orphan_label=99)


def _check_findings(m, orphan_label: int) -> None:
    assert m.face_labels.tolist() == [t for t, *_ in TRIANGLES]
    r = validate(m, "strict", select=["S103", "S104"])
    dup = r.check("S103")
    # the repeat of element 1307 (same three nodes) is element 1450
    assert dup.finding_count == 1 and dup.findings[0].label == 1450
    orphan = r.check("S104")
    assert orphan.finding_count == 1 and orphan.findings[0].label == orphan_label
    assert orphan.findings[0].location == [5.0, 5.0]


def test_binary_22_findings_name_element_tags(tmp_path):
    m = read_mesh(msh22_binary(tmp_path / "m.msh"))
    assert m.vertex_labels.tolist() == [1, 2, 3, 4, 5]
    _check_findings(m, orphan_label=5)


def test_unreadable_tags_fall_back_to_positions_and_say_so(tmp_path):
    """A big-endian binary .msh (its int 1 reads as 16777216 here) is not read for tags:
    the mesh says its labels are positions rather than guessing."""
    p = msh22_binary(tmp_path / "m.msh")
    m = read_mesh(p)
    assert m.labels == "gmsh node and element tags"
    from tinvalidate.io.gmsh_labels import labels_for

    data = p.read_bytes().replace(np.array([1], "<i4").tobytes() + b"\n$EndMeshFormat",
                                  np.array([1], ">i4").tobytes() + b"\n$EndMeshFormat", 1)
    q = tmp_path / "be.msh"
    q.write_bytes(data)
    assert labels_for(q, 5, m.faces) is None


def test_tags_beyond_int64_fall_back_to_positions(tmp_path):
    """A node tag of 2^64 + 1 (size_t can hold 2^64 - 1; int64 cannot) is not a crash
    (the long fuzz run's exit 3): the labels are positions, and the reader says so."""
    from tinvalidate.io.gmsh_labels import labels_for

    p = msh41(tmp_path / "m.msh")
    text = p.read_text().splitlines()
    i = text.index("$Nodes") + 3  # the first node tag
    text[i] = str(2**64 + 1)
    q = tmp_path / "big.msh"
    q.write_text("\n".join(text) + "\n")
    m = read_mesh(p)
    assert labels_for(q, m.n_vertices, m.faces) is None


# the long fuzz run's case (a 3x3 grid, one triangle line cut to one 20-digit number): meshio
# reads it, since it takes the block's numbers regardless of lines, and misreads the rest
SHORT_TRIANGLE_LINE_41 = """\
$MeshFormat
4.1 0 8
$EndMeshFormat
$Nodes
1 9 1 9
2 0 0 9
1
2
3
4
5
6
7
8
9
0.0000000000000000e+00 0.0000000000000000e+00 0.0000000000000000e+00
1.0000000000000000e+00 0.0000000000000000e+00 1.0000000000000001e-01
2.0000000000000000e+00 0.0000000000000000e+00 2.0000000000000001e-01
0.0000000000000000e+00 1.0000000000000000e+00 2.0000000000000001e-01
1.0000000000000000e+00 1.0000000000000000e+00 3.0000000000000004e-01
2.0000000000000000e+00 1.0000000000000000e+00 4.0000000000000002e-01
0.0000000000000000e+00 2.0000000000000000e+00 4.0000000000000002e-01
1.0000000000000000e+00 2.0000000000000000e+00 5.0000000000000000e-01
2.0000000000000000e+00 2.0000000000000000e+00 6.0000000000000009e-01
$EndNodes
$Elements
1 8 1 8
2 0 2 8
1 1 2 5
21474836482147483648
2 2 3 6
3 4 5 8
4 5 6 9
5 1 5 4
6 2 6 5
7 4 8 7
8 5 9 8
$EndElements
$EndElements
"""


def test_a_short_gmsh41_triangle_line_is_an_input_error(tmp_path, capsys):
    """Exit 2 at that line (it was exit 3, an OverflowError in the tag pass), not a report on
    meshio's misread triangles."""
    from tinvalidate.cli import main

    p = tmp_path / "m.msh"
    p.write_text(SHORT_TRIANGLE_LINE_41)
    assert main(["run", str(p), "-q"]) == 2
    line = SHORT_TRIANGLE_LINE_41.splitlines().index("21474836482147483648") + 1
    assert line == 30
    assert f"m.msh:{line}: a triangle element line needs" in capsys.readouterr().err


def _ugrid(path: Path, start: int) -> Path:
    # the same square and its repeated face, and an unused node (the fifth)
    xy = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [5, 5]])
    write_ugrid(path, xy, np.array([[0, 1, 2], [0, 2, 3], [2, 3, 0]]), x_attrs={"units": "m"},
                y_attrs={"units": "m"}, start=start, face_dimension=True)
    return path


@pytest.mark.parametrize("start", [0, 1])
def test_ugrid_findings_count_from_start_index(tmp_path, start):
    m = read_mesh(_ugrid(tmp_path / "m.nc", start))
    assert m.coordinates == "projected"  # units = "m" declares it
    r = validate(m, "strict", select=["S103", "S104"])
    assert r.input.coordinates_source == "input"
    assert r.check("S103").findings[0].label == 2 + start  # the third face
    assert r.check("S104").findings[0].label == 4 + start  # the fifth node


@pytest.mark.skipif(not (REAL / "north_sea.msh").exists(), reason="../shared/realdata absent")
def test_north_sea_findings_are_gmsh_element_tags():
    """Thetis' North Sea mesh (gmsh 2.2): its triangles are elements 2281..13200 (1..2280
    are the boundary lines); each finding's label is the element whose nodes, read here
    from the file, are the finding's face."""
    path = REAL / "north_sea.msh"
    lines = path.read_text().splitlines()
    i = lines.index("$Nodes")
    n = int(lines[i + 1])
    coords = {int(s.split()[0]): tuple(map(float, s.split()[1:3]))
              for s in lines[i + 2:i + 2 + n]}
    j = lines.index("$Elements")
    tri = {}
    for s in lines[j + 2:j + 2 + int(lines[j + 1])]:
        p = s.split()
        if p[1] == "2":
            tri[int(p[0])] = [int(t) for t in p[3 + int(p[2]):]]
    assert min(tri) == 2281 and max(tri) == 13200 and len(tri) == 10920
    m = read_mesh(path)
    r = validate(m, "strict", select=["G401"], max_findings=1000)
    g = r.check("G401")
    assert g.status == "fail" and g.finding_count == len(g.findings) > 0
    for f in g.findings:
        assert f.label in tri
        want = sorted(coords[t] for t in tri[f.label])
        got = sorted(map(tuple, m.vertices[m.faces[f.index], :2].tolist()))
        assert got == want
    assert set(m.vertex_labels.tolist()) == set(coords)
