"""The SELAFIN (.slf) reader against files built here byte by byte with ``struct``, to the
record layout TELEMAC's own writer uses (scripts/python27/parsers/parserSELAFIN.py
``appendHeaderSLF``; the same layout MDAL's mdal_selafin.cpp and the R package telemac's
``write_slf_header`` write). No independent SELAFIN reader is installed here (GDAL's Selafin
driver needs the GDAL bindings, which the venv does not have), so the documented byte layout
is the oracle: every expected vertex, face and label below is the value written."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from tinvalidate.errors import InputError
from tinvalidate.io import read_mesh, sniff_format

# a unit square split into two triangles, plus a node off to the right: 5 nodes, 3 triangles
X = [0.0, 1.0, 1.0, 0.0, 2.0]
Y = [0.0, 0.0, 1.0, 1.0, 0.5]
IKLE = [[1, 2, 3], [1, 3, 4], [2, 5, 3]]
BOTTOM = [-1.0, -2.0, -3.0, -4.0, -5.5]
IPOBO = [1, 2, 3, 4, 5]


def rec(e: str, payload: bytes, marker: int | None = None, tail: int | None = None) -> bytes:
    n = len(payload) if marker is None else marker
    return struct.pack(e + "i", n) + payload + struct.pack(e + "i", n if tail is None else tail)


def slf(e: str = ">", double: bool = False, date: bool = False, names=("BOTTOM",),
        steps: int = 1, x=X, y=Y, ikle=IKLE, ndp: int = 3, nplan: int = 0,
        values=None, header=None) -> bytes:
    """A SELAFIN file in byte order ``e``; ``header`` overrides (NELEM, NPOIN, NDP)."""
    f = e + ("d" if double else "f")
    npoin = len(x)
    title = b"tiny test mesh".ljust(72) + (b"SERAFIND" if double else b"SERAFIN ")
    out = [rec(e, title), rec(e, struct.pack(e + "2i", len(names), 0))]
    out += [rec(e, n.encode().ljust(16) + b"M".ljust(16)) for n in names]
    iparam = [1, 0, 0, 0, 0, 0, nplan, 0, 0, 1 if date else 0]
    out.append(rec(e, struct.pack(e + "10i", *iparam)))
    if date:
        out.append(rec(e, struct.pack(e + "6i", 2024, 5, 17, 12, 0, 0)))
    nelem = len(ikle)
    hdr = header or (nelem, npoin, ndp)
    out.append(rec(e, struct.pack(e + "4i", *hdr, 1)))
    out.append(rec(e, struct.pack(e + f"{nelem * ndp}i", *(n for el in ikle for n in el))))
    out.append(rec(e, struct.pack(e + f"{npoin}i", *IPOBO[:npoin], *([0] * (npoin - 5)))))
    out.append(rec(e, struct.pack(e + f"{npoin}" + f[-1], *x)))
    out.append(rec(e, struct.pack(e + f"{npoin}" + f[-1], *y)))
    for t in range(steps):
        out.append(rec(e, struct.pack(f, float(t))))
        for k, _ in enumerate(names):
            vals = (values or BOTTOM) if k == 0 else [float(k)] * npoin
            out.append(rec(e, struct.pack(e + f"{npoin}" + f[-1], *vals)))
    return b"".join(out)


def write(tmp_path: Path, data: bytes, name: str = "mesh.slf") -> Path:
    p = tmp_path / name
    p.write_bytes(data)
    return p


@pytest.mark.parametrize("e", [">", "<"])
@pytest.mark.parametrize("double", [False, True])
@pytest.mark.parametrize("date", [False, True])
def test_reads_vertices_faces_labels_exactly(tmp_path, e, double, date):
    m = read_mesh(write(tmp_path, slf(e, double, date, names=("VELOCITY U", "BOTTOM"),
                                      steps=2, values=[9.0] * 5)))
    # BOTTOM is the second variable here: its values are [1.0] * 5 (variable index 1)
    assert m.format == "selafin"
    assert m.vertices.tolist() == [[a, b, 1.0] for a, b in zip(X, Y, strict=True)]
    assert m.faces.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 2]]
    assert m.vertex_labels.tolist() == [1, 2, 3, 4, 5]
    assert m.face_labels.tolist() == [1, 2, 3]
    assert m.title == "tiny test mesh"
    assert m.elevation == "BOTTOM (first time step)"
    assert m.extras["precision"] == ("double" if double else "single")
    assert m.extras["endian"] == ("big" if e == ">" else "little")
    assert m.extras["boundary_nodes"] == 5
    assert m.extras.get("date") == ([2024, 5, 17, 12, 0, 0] if date else None)


@pytest.mark.parametrize("name", ["BOTTOM", "FOND", "BOTTOM LEVEL"])
def test_bottom_variable_is_z_of_the_first_time_step(tmp_path, name):
    m = read_mesh(write(tmp_path, slf(names=(name,), steps=3)))
    assert m.vertices[:, 2].tolist() == BOTTOM
    assert m.elevation == f"{name} (first time step)"


def test_precision_comes_from_the_x_record_and_a_disagreeing_title_is_noted(tmp_path):
    data = slf(double=True).replace(b"SERAFIND", b"SERAFIN ", 1)
    m = read_mesh(write(tmp_path, data))
    assert m.extras["precision"] == "double" and m.vertices[:, 2].tolist() == BOTTOM
    assert m.extras["precision_tag"] == "title says 'SERAFIN', the X record holds 8-byte reals"
    assert "precision_tag" not in read_mesh(write(tmp_path, slf(double=True))).extras


def test_float32_values_are_read_as_written(tmp_path):
    x = [0.1, 1.3, 1.3, 0.1, 2.7]
    m = read_mesh(write(tmp_path, slf(x=x)))
    assert m.vertices[:, 0].tolist() == np.array(x, np.float32).astype(float).tolist()


@pytest.mark.parametrize("steps,names", [(0, ()), (1, ("WATER DEPTH",)), (0, ("DEPTH",))])
def test_without_bottom_z_is_zero_and_the_mesh_says_so(tmp_path, steps, names):
    # (0, ("DEPTH",)): a variable but no time step is allowed when it is not the bottom
    m = read_mesh(write(tmp_path, slf(names=names, steps=steps)))
    assert m.vertices[:, 2].tolist() == [0.0] * 5
    assert m.elevation == "none: no BOTTOM/FOND variable, z = 0"


def test_quads_split_with_the_option_and_refused_without(tmp_path):
    quad = slf(x=[0.0, 1.0, 1.0, 0.0], y=[0.0, 0.0, 1.0, 1.0], ikle=[[1, 2, 3, 4]], ndp=4,
               names=(), steps=0)
    p = write(tmp_path, quad)
    with pytest.raises(InputError) as exc:
        read_mesh(p)
    assert "NDP = 4: 1 quadrilaterals; use --split-quads" in str(exc.value)
    m = read_mesh(p, split_quads=True)
    assert m.faces.tolist() == [[0, 1, 2], [0, 2, 3]] and m.face_labels.tolist() == [1, 1]


@pytest.mark.parametrize("e", [">", "<"])
def test_sniffed_by_structure_whatever_the_suffix(tmp_path, e):
    for name in ("mesh.slf", "mesh.selafin", "mesh.srf", "geo_t2d", "mesh.dat"):
        assert sniff_format(write(tmp_path, slf(e), name)) == "selafin", name


def test_run_validates_it(tmp_path):
    rc, _, err = run_cli("run", str(write(tmp_path, slf())), "-q")
    assert rc in (0, 1), err
    assert "Traceback" not in err


# --- malformed files: exit 2, one line naming the record ---------------------------------
def _cut_points(data: bytes) -> list[int]:
    """The byte offset of every record start of a file."""
    out, pos = [], 0
    while pos < len(data):
        out.append(pos)
        pos += 8 + struct.unpack(">i", data[pos:pos + 4])[0]
    return out


GOOD = slf(names=("BOTTOM", "VELOCITY U"), date=True)
RECORDS = ["TITLE", "NBV1 NBV2", "variable name", "variable name", "IPARAM", "DATE",
           "NELEM NPOIN NDP 1", "IKLE", "IPOBO", "X", "Y"]


# a cut inside the name records or the arrays contradicts the count record before them
# (NBV1 NBV2, NELEM NPOIN NDP 1), which is then the record named
BLAMED = [1, 2, 2, 2, 5, 6, 7, 7, 7, 7, 7]


@pytest.mark.parametrize("k", range(len(RECORDS)))
def test_truncated_in_each_header_record(tmp_path, k):
    start = _cut_points(GOOD)[k]
    blamed = BLAMED[k] if k else 1
    for cut in (start + 2, start + 6):  # inside the opening marker, inside the payload
        p = write(tmp_path, GOOD[:cut])
        rc, _, err = run_cli("run", str(p), "-q")
        assert rc == 2, (k, cut, err)
        assert err.count("\n") == 1 and "Traceback" not in err
        if cut > 4:
            assert f"record {blamed} ({RECORDS[blamed - 1]})" in err, err


def test_truncated_time_step(tmp_path):
    p = write(tmp_path, GOOD[:-10])
    rc, _, err = run_cli("run", str(p), "-q")
    assert rc == 2 and err.count("\n") == 1
    assert "after record 11 (Y)" in err and "not whole time steps" in err


def test_wrong_closing_marker(tmp_path):
    starts = _cut_points(GOOD)
    k = RECORDS.index("IKLE")
    start, end = starts[k], starts[k + 1]
    data = GOOD[:end - 4] + struct.pack(">i", 999) + GOOD[end:]
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, data))
    assert str(exc.value).endswith(f"record 8 (IKLE) at byte {start}: the closing length "
                                   "marker is 999, the opening one 36 (corrupt record)")


def test_wrong_opening_marker(tmp_path):
    starts = _cut_points(GOOD)
    k = RECORDS.index("IPARAM")
    data = bytearray(GOOD)
    data[starts[k]:starts[k] + 4] = struct.pack(">i", 44)
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, bytes(data)))
    assert f"record 5 (IPARAM) at byte {starts[k]}: record length marker 44, expected 40" \
        in str(exc.value)


def test_not_selafin_first_marker(tmp_path):
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, b"\x00\x00\x00\x10" + bytes(100)))
    assert "not a SELAFIN file: record 1 (TITLE) at byte 0: the length marker is 16" \
        in str(exc.value)


def test_prisms_and_other_ndp_are_refused(tmp_path):
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, slf(nplan=2)))
    assert "a 3-D mesh: IPARAM(7) = 2 planes" in str(exc.value)
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, slf(ikle=[[1, 2, 3, 4, 5, 1]], ndp=6)))
    assert "NDP = 6 nodes per element" in str(exc.value)


@pytest.mark.parametrize("header", [(10**9, 5, 3), (3, 10**9, 3), (2**31 - 1, 2**31 - 1, 3)])
def test_counts_beyond_the_file_size_are_refused_before_allocating(tmp_path, header):
    p = write(tmp_path, slf(header=header))
    rc, _, err = run_cli("run", str(p), "-q")
    assert rc == 2 and err.count("\n") == 1
    assert "record 5 (NELEM NPOIN NDP 1)" in err and "need at least" in err


def test_huge_variable_count_is_refused(tmp_path):
    data = bytearray(GOOD)
    data[92:96] = struct.pack(">i", 10**8)
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, bytes(data)))
    assert "record 2 (NBV1 NBV2) at byte 88: 100000000 + 0 variables" in str(exc.value)


def test_node_number_out_of_range(tmp_path):
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, slf(ikle=[[1, 2, 3], [1, 3, 6], [2, 5, 3]])))
    assert "record 6 (IKLE)" in str(exc.value)
    assert "element 2 refers to node 6 but the mesh has nodes 1..5" in str(exc.value)


@pytest.mark.parametrize("double", [False, True])
def test_nan_coordinates_and_bottom(tmp_path, double):
    x = list(X)
    x[3] = float("nan")
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, slf(x=x, double=double)))
    assert "record 8 (X)" in str(exc.value) and "node 4 has x = nan" in str(exc.value)
    y = list(Y)
    y[1] = float("inf")
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, slf(y=y, double=double)))
    assert "record 9 (Y)" in str(exc.value) and "node 2 has y = inf" in str(exc.value)
    b = list(BOTTOM)
    b[4] = float("nan")
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, slf(values=b, double=double)))
    assert "record 11 (variable BOTTOM at the first time step)" in str(exc.value)
    assert "node 5 has BOTTOM = nan" in str(exc.value)


def test_bottom_declared_but_no_time_step(tmp_path):
    with pytest.raises(InputError) as exc:
        read_mesh(write(tmp_path, slf(steps=0)))
    assert "declares the variable BOTTOM but has no time step holding it" in str(exc.value)


# --- the boundary conditions file (.cli) beside the .slf ----------------------------------
def cli_line(n: int, k: int, lihbor: int = 2) -> str:
    """A CONLIM line: LIHBOR LIUBOR LIVBOR HBOR UBOR VBOR AUBOR LITBOR TBOR ATBOR BTBOR N K
    (a wall: 2 2 2; an open boundary with prescribed depth: 5 4 4)."""
    li = "2 2 2" if lihbor == 2 else "5 4 4"
    return f"{li} 0.000 0.000 0.000 0.000 2 0.000 0.000 0.000 {n} {k}"


def pair(tmp_path: Path, cli: list[str]) -> Path:
    p = write(tmp_path, slf())
    (tmp_path / "mesh.cli").write_text("\n".join(cli) + "\n")
    return p


# all five nodes are on the boundary (IPOBO 1..5); nodes 1, 2 open, the rest walls
GOOD_CLI = [cli_line(1, 1, 5), cli_line(2, 2, 5), cli_line(5, 3), cli_line(3, 4),
            cli_line(4, 5)]


def test_cli_beside_the_mesh_is_read_and_counted(tmp_path):
    m = read_mesh(pair(tmp_path, [*GOOD_CLI, "", cli_line(1, 6)]))
    assert m.extras["cli"] == {"file": "mesh.cli", "boundary_nodes": 5, "solid_nodes": 3,
                               "liquid_nodes": 2, "ignored_lines": 1}
    assert "cli" not in read_mesh(write(tmp_path, slf(), "other.slf")).extras  # no other.cli


def test_cli_with_fewer_lines_than_nptfr_is_what_telemac_stops_on(tmp_path):
    rc, _, err = run_cli("run", str(pair(tmp_path, GOOD_CLI[:4])), "-q")
    assert rc == 2 and err.count("\n") == 1
    assert "mesh.cli:4: 4 boundary node lines, the mesh has NPTFR = 5 boundary nodes" in err
    assert "4 LINES INSTEAD OF 5 REQUESTED" in err


@pytest.mark.parametrize(("k", "line", "message"), [
    (2, cli_line(9, 3), "mesh.cli:3: boundary node 9 (column N) is not a node of the mesh "
                        "(1..5)"),
    (0, cli_line(2, 1), "mesh.cli:2: node 2 (column N) is listed twice (first at line 1)"),
    (4, "2 2 2 0 0 0 0 2 0 0 0 4.5 5", "mesh.cli:5: column N is not an integer"),
    (1, "2 2 2 0 0 0 0 2 0 0 0 2", "mesh.cli:2: boundary node line has 12 fields, expected 13"),
])
def test_cli_bad_lines_are_one_line_errors_at_the_line(tmp_path, k, line, message):
    cli = list(GOOD_CLI)
    cli[k] = line
    rc, _, err = run_cli("run", str(pair(tmp_path, cli)), "-q")
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert message in err, err


def test_cli_node_inside_the_mesh_is_refused(tmp_path):
    # node 5 made an interior node in IPOBO (0): the .cli still lists it
    data = slf()
    ipobo = struct.pack(">5i", 1, 2, 3, 4, 5)
    data = data.replace(ipobo, struct.pack(">5i", 1, 2, 3, 4, 0), 1)
    p = write(tmp_path, data)
    (tmp_path / "mesh.cli").write_text("\n".join([*GOOD_CLI[:4], cli_line(5, 5)]) + "\n")
    with pytest.raises(InputError) as exc:
        read_mesh(p)
    assert str(exc.value).endswith("mesh.cli:3: node 5 (column N) is not on the mesh boundary "
                                   "(IPOBO = 0): TELEMAC would impose this line's boundary "
                                   "conditions on an interior node")
