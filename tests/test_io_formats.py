"""Readers of every format against hand-written files with known contents, the writers'
round trips, and the read-only guarantee."""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from handmade import write_ugrid

from tinvalidate.boundaries import BoundaryDeclarations, BoundarySegment
from tinvalidate.engine import validate
from tinvalidate.errors import InputError
from tinvalidate.io import read_mesh, sniff_format
from tinvalidate.io.writers import write_2dm, write_fort14
from tinvalidate.mesh import TriMesh

DATA = Path(__file__).resolve().parent / "data_malformed"

# good.14 by hand: node k at (i, j) = ((k-1) % 3, (k-1) // 3), depth 10 + i + j
GOOD_XY = np.array([[i, j] for j in range(3) for i in range(3)], float)
GOOD_DEPTH = 10.0 + GOOD_XY.sum(axis=1)
GOOD_ELEMS = np.array([[1, 2, 5], [1, 5, 4], [2, 3, 6], [2, 6, 5], [4, 5, 8], [4, 8, 7],
                       [5, 6, 9], [5, 9, 8]])


def test_fort14_nodes_elements_boundaries_exact() -> None:
    m = read_mesh(DATA / "good.14")
    assert m.format == "adcirc" and m.coordinates == "unknown"  # fort.14 declares no ICS
    assert np.array_equal(m.vertices[:, :2], GOOD_XY)
    assert np.array_equal(m.vertices[:, 2], -GOOD_DEPTH)  # elevation = -depth
    assert m.elevation == "-depth"
    assert np.array_equal(m.vertex_labels, np.arange(1, 10))
    assert np.array_equal(m.faces, GOOD_ELEMS - 1)
    b = m.boundaries
    assert isinstance(b, BoundaryDeclarations)
    assert (b.neta, b.nvel, b.neta_line, b.nvel_line) == (3, 7, 21, 27)
    (op,) = b.open
    (ld,) = b.land
    assert op.nodes.tolist() == [2, 5, 8] and op.ibtype is None and op.line == 22
    assert ld.nodes.tolist() == [8, 7, 6, 3, 0, 1, 2] and ld.ibtype == 0 and ld.line == 28
    assert b.trailing_line is None


def test_fort14_without_boundary_section_has_no_declarations(tmp_path: Path) -> None:
    text = (DATA / "good.14").read_text().splitlines()[:19]
    p = tmp_path / "nob.grd"
    p.write_text("\n".join(text) + "\n\n")
    m = read_mesh(p)
    assert m.n_faces == 8 and m.boundaries is None


def test_barrier_columns_by_ibtype(tmp_path: Path) -> None:
    """IBTYPE 3 (node, BARLANHT, BARLANCFSP), 24 (node, IBCONN, BARINHT, BARINCFSB,
    BARINCFSP) and 5 (+ PIPEHT PIPECOEF PIPEDIAM) column layouts."""
    head = (DATA / "good.14").read_text().splitlines()[:19]
    sect = ["0", "0", "3", "7",
            "2 3", "1 1.5 0.9", "2 1.6 0.8",
            "2 24", "4 5 2.5 1.0 0.7", "7 8 2.6 1.0 0.6",
            "1 5", "3 6 3.5 1.0 0.5 0.1 0.2 0.3"]
    p = tmp_path / "barriers.14"
    p.write_text("\n".join(head + sect) + "\n")
    b = read_mesh(p).boundaries
    s3, s24, s5 = b.land
    assert s3.ibtype == 3 and s3.paired is None
    assert np.array_equal(s3.values["BARLANHT"], [1.5, 1.6])
    assert np.array_equal(s3.values["BARLANCFSP"], [0.9, 0.8])
    assert s24.nodes.tolist() == [3, 6] and s24.paired.tolist() == [4, 7]
    assert np.array_equal(s24.values["BARINHT"], [2.5, 2.6])
    assert np.array_equal(s24.values["BARINCFSP"], [0.7, 0.6])
    assert s5.paired.tolist() == [5]
    assert np.array_equal(s5.values["PIPEDIAM"], [0.3])
    assert b.counted_nvel() == 2 + 4 + 2  # barrier pairs count twice (ADCIRC)


def test_schism_quads_split_on_request() -> None:
    path = DATA / "mixed_elements.gr3"
    assert sniff_format(path) == "schism"
    with pytest.raises(InputError, match="quadrilateral"):
        read_mesh(path)
    m = read_mesh(path, split_quads=True)
    good = read_mesh(DATA / "good.14")
    # the unit-square quad 1-2-5-4 splits on its 1-5 diagonal: good.14's first two faces
    assert np.array_equal(m.faces[-2:], good.faces[:2])
    assert np.array_equal(np.sort(m.faces, axis=0), np.sort(good.faces, axis=0))
    assert m.face_labels.tolist() == [2, 3, 4, 5, 6, 7, 1, 1]
    assert m.extras["quads_split"] == 1


def test_split_quads_takes_the_shorter_diagonal() -> None:
    from tinvalidate.io._cells import split_quads

    v = np.array([[0, 0, 0], [4, 0, 0], [4, 1, 0], [0, 1.5, 0]], float)  # 1-3 shorter? no
    # diagonals: a-c = hypot(4, 1) = 4.12, b-d = hypot(4, 1.5) = 4.27 -> a-c
    assert split_quads(v, np.array([[0, 1, 2, 3]])).tolist() == [[0, 1, 2], [0, 2, 3]]
    v[2] = [4, 2, 0]  # a-c = hypot(4, 2) = 4.47 > b-d = 4.27 -> b-d
    assert split_quads(v, np.array([[0, 1, 2, 3]])).tolist() == [[0, 1, 3], [1, 2, 3]]


def test_2dm_matches_fort14_and_keeps_corners_of_e6t(tmp_path: Path) -> None:
    m = read_mesh(DATA / "good.2dm")
    assert m.format == "2dm"
    assert np.array_equal(m.vertices[:, :2], GOOD_XY)
    assert np.array_equal(m.vertices[:, 2], GOOD_DEPTH)  # 2dm z is written as is
    assert np.array_equal(m.faces, GOOD_ELEMS - 1)
    p = tmp_path / "e6t.2dm"
    p.write_text("MESH2D\nND 10 0 0 1\nND 11 1 0 2\nND 12 2 0 3\nND 13 1 1 4\nND 14 0 2 5\n"
                 "ND 15 0 1 6\nE6T 1 10 11 12 13 14 15 1\n"
                 "NS 10 11 -12 bank\nNS 14\tNS_cont\n")
    e = read_mesh(p)
    # corners 10, 12, 14; the mid-side nodes 11, 13, 15 are not vertices of the linear mesh
    assert e.faces.tolist() == [[0, 1, 2]] and e.vertex_labels.tolist() == [10, 12, 14]
    assert e.vertices[:, 2].tolist() == [1, 3, 5]
    assert e.extras["midside_nodes_dropped"] == 3
    assert [s.tolist() for s in e.nodestrings] == [[0, 1]]  # 10, (11), 12


def test_2dm_interleaved_cards_and_quads_split(tmp_path: Path) -> None:
    p = tmp_path / "q.2dm"
    p.write_text("MESH2D\nMESHNAME \"x\"\nND 1 0 0 0\nE4Q 1 1 2 3 4 1\nND 2 1 0 0\n"
                 "ND 3 1 1 0\r\nND 4 0 1 0\nE3T 2 2 5 3 1\nND 5 2 0.5 0\n")
    m = read_mesh(p, split_quads=True)
    assert m.faces.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 2]]
    assert m.face_labels.tolist() == [1, 1, 2]


def test_triangle_node_ele_zero_and_one_based(tmp_path: Path) -> None:
    for base in (0, 1):
        (tmp_path / "t.node").write_text(
            "# a comment\n4 2 1 1\n" + "".join(
                f"{k + base} {x} {y} {z} 1\n" for k, (x, y, z) in enumerate(
                    [(0, 0, 5), (1, 0, 6), (1, 1, 7), (0, 1, 8)])))
        (tmp_path / "t.ele").write_text(
            f"2 3 0\n{base} {base} {1 + base} {2 + base}\n\n"
            f"{1 + base} {base} {2 + base} {3 + base}  # second\n")
        m = read_mesh(tmp_path / "t.ele")
        assert m.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
        assert m.vertices[:, 2].tolist() == [5, 6, 7, 8]
        assert m.extras["numbering"] == base
    (tmp_path / "q.node").write_text("6 2 0 0\n1 0 0\n2 2 0\n3 0 2\n4 1 0\n5 1 1\n6 0 1\n")
    (tmp_path / "q.ele").write_text("1 6 0\n1 1 2 3 5 6 4\n")  # corners, then mid-sides
    q = read_mesh(tmp_path / "q.node")
    assert q.faces.tolist() == [[0, 1, 2]] and q.vertex_labels.tolist() == [1, 2, 3]
    assert q.extras["midside_nodes_dropped"] == 3


def test_asc_nodata_becomes_holes_and_coordinates(tmp_path: Path) -> None:
    p = tmp_path / "g.asc"
    z = np.arange(20, dtype=float).reshape(4, 5)
    z[2, 2] = -9999
    p.write_text("ncols 5\nnrows 4\nxllcorner 100\nyllcorner 200\ncellsize 10\n"
                 "NODATA_value -9999\n" + "\n".join(" ".join(f"{v:g}" for v in r) for r in z)
                 + "\n")
    m = read_mesh(p)
    # cell centres: x = 105 + 10 i, row 0 is the north edge: y = 235 - 10 r
    assert m.vertices[:5, 0].tolist() == [105, 115, 125, 135, 145]
    assert m.vertices[::5, 1].tolist() == [235, 225, 215, 205]
    # brute force: main diagonal triangles (tl, bl, br), (tl, br, tr) without the nodata vertex
    keep = 0
    for r in range(3):
        for c in range(4):
            tl, tr, bl, br = (r, c), (r, c + 1), (r + 1, c), (r + 1, c + 1)
            for tri in ((tl, bl, br), (tl, br, tr)):
                keep += all(z[v] != -9999 for v in tri)
    assert m.n_faces == keep == 24 - 6
    assert m.extras["nodata_cells"] == 1
    # the nodata sample (row 2, col 2: raster index 12) is not a vertex; labels keep the
    # raster index of the others
    assert m.n_vertices == 19 and 12 not in m.vertex_labels.tolist()
    assert m.vertex_labels[:13].tolist() == [*range(12), 13]
    assert np.all(np.isfinite(m.vertices))


def test_npz_named_arrays_rule_and_stride(tmp_path: Path) -> None:
    z = np.arange(35, dtype=float).reshape(5, 7)
    p = tmp_path / "dem.npz"
    np.savez(p, elevation=z, x=np.arange(7.0) * 2, y=np.arange(5.0)[::-1])
    m = read_mesh(f"{p}?rule=anti&stride=2")
    assert m.vertices.shape == (3 * 4, 3) and m.n_faces == 2 * 2 * 3
    assert m.vertices[:4, 0].tolist() == [0, 4, 8, 12]
    info = m.raster
    assert (info.z.shape, info.rule, info.stride) == ((5, 7), "anti", 2)
    # the source raster stays attached, unstrided (X603 and F501/F502 read it)
    assert np.array_equal(info.z, z) and info.x.tolist() == [0, 2, 4, 6, 8, 10, 12]
    # anti diagonal: the first cell's faces are (tl, bl, tr), (bl, br, tr)
    assert m.faces[:2].tolist() == [[0, 4, 1], [4, 5, 1]]
    with pytest.raises(InputError, match="unknown diagonal rule"):
        read_mesh(f"{p}?rule=zigzag")


def _ugrid_classic(path: Path, conn: np.ndarray, start: int, fill: int) -> None:
    """Five nodes with altitudes 1..5 and the file's connectivity ``conn`` as written (counted
    from ``start``, padded with ``fill``)."""
    xy = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [2, 0.5]])
    write_ugrid(path, xy, np.where(conn == fill, -1, conn - start), start=start, fill=fill,
                z=np.array([1.0, 2, 3, 4, 5]), z_attrs={"standard_name": "altitude"},
                face_dimension=True)


def test_ugrid_classic_netcdf_start_index_fill_value(tmp_path: Path) -> None:
    p = tmp_path / "m.nc"
    conn = np.array([[1, 2, 3, 4], [2, 5, 3, -999]])  # a quad and a padded triangle
    _ugrid_classic(p, conn, start=1, fill=-999)
    with pytest.raises(InputError, match="face 0 is a quadrilateral"):
        read_mesh(p)
    m = read_mesh(p, split_quads=True)
    assert m.faces.tolist() == [[1, 4, 2], [0, 1, 2], [0, 2, 3]]
    assert m.face_labels.tolist() == [2, 1, 1]  # the file counts faces from start_index 1
    assert m.vertex_labels.tolist() == [1, 2, 3, 4, 5]
    assert m.vertices[:, 2].tolist() == [1, 2, 3, 4, 5]
    bad = tmp_path / "bad.nc"
    _ugrid_classic(bad, np.array([[1, 2, 9]]), start=1, fill=-999)
    with pytest.raises(InputError, match="face 0 refers to node 9 but the mesh has 5 nodes"):
        read_mesh(bad)


@pytest.mark.skipif(importlib.util.find_spec("netCDF4") is None,
                    reason="netCDF4 not installed: netCDF-4/HDF5 UGRID needs the optional "
                           "extra tinvalidate[netcdf]")
def test_ugrid_netcdf4(tmp_path: Path) -> None:  # pragma: no cover - optional dependency
    """The same mesh as the classic test, as netCDF-4/HDF5 (face dimension second, as
    some writers store it; ``face_dimension`` says which)."""
    import netCDF4

    p = tmp_path / "m4.nc"
    with netCDF4.Dataset(p, "w") as f:
        f.createDimension("nNodes", 5)
        f.createDimension("nMax", 4)
        f.createDimension("nFaces", 2)
        m = f.createVariable("mesh2d", "i4")
        m.cf_role, m.topology_dimension = "mesh_topology", 2
        m.node_coordinates, m.face_node_connectivity = "nx ny", "fn"
        m.face_dimension = "nFaces"
        f.createVariable("nx", "f8", ("nNodes",))[:] = [0.0, 1, 1, 0, 2]
        f.createVariable("ny", "f8", ("nNodes",))[:] = [0.0, 0, 1, 1, 0.5]
        d = f.createVariable("depth", "f8", ("nNodes",))
        d.standard_name = "sea_floor_depth_below_geoid"
        d[:] = [1, 2, 3, 4, 5]
        c = f.createVariable("fn", "i4", ("nMax", "nFaces"), fill_value=-1)
        c.start_index = 1
        c[:] = np.array([[1, 2, 3, 4], [2, 5, 3, -1]]).T
    m = read_mesh(p, split_quads=True)
    assert m.faces.tolist() == [[1, 4, 2], [0, 1, 2], [0, 2, 3]]
    assert m.vertices[:, 2].tolist() == [-1, -2, -3, -4, -5]  # z = -depth


def test_netcdf4_without_the_extra_is_a_clear_input_error(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "netCDF4", None)  # as if the extra were not installed
    p = tmp_path / "h5.nc"
    p.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 64)
    with pytest.raises(InputError, match=r"pip install 'tinvalidate\[netcdf\]'"):
        read_mesh(p)


@pytest.mark.skipif(importlib.util.find_spec("rasterio") is None,
                    reason="rasterio not installed: GeoTIFF input is the optional extra "
                           "tinvalidate[geotiff]")
def test_geotiff(tmp_path: Path) -> None:  # pragma: no cover - optional dependency
    import rasterio
    from rasterio.transform import from_origin

    p = tmp_path / "d.tif"
    z = np.arange(12, dtype="float32").reshape(3, 4)
    with rasterio.open(p, "w", driver="GTiff", height=3, width=4, count=1, dtype="float32",
                       transform=from_origin(0, 3, 1, 1), nodata=-1) as ds:
        ds.write(z, 1)
    m = read_mesh(p)
    assert m.n_faces == 12 and m.vertices[0, :2].tolist() == [0.5, 2.5]
    z[1, 1] = -1  # nodata: the 6 main-diagonal triangles around that interior vertex go
    with rasterio.open(p, "w", driver="GTiff", height=3, width=4, count=1, dtype="float32",
                       transform=from_origin(0, 3, 1, 1), nodata=-1) as ds:
        ds.write(z, 1)
    hole = read_mesh(p)
    assert hole.n_faces == 6 and hole.extras["nodata_cells"] == 1


def test_meshio_formats_still_read(tmp_path: Path) -> None:
    import meshio

    p = tmp_path / "m.ply"
    meshio.write_points_cells(p, np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.5]]),
                              [("triangle", np.array([[0, 1, 2]]))])
    m = read_mesh(p)
    assert m.faces.tolist() == [[0, 1, 2]] and m.vertices[2, 2] == 0.5


def test_sniffing_fort14_without_suffix(tmp_path: Path) -> None:
    for name in ("fort.14", "hgrid.gr3", "mygrid"):
        p = tmp_path / name
        p.write_bytes((DATA / "good.14").read_bytes())
        assert sniff_format(p) == ("schism" if name.startswith("hgrid") else "adcirc")
        assert read_mesh(p).n_faces == 8


def _barrier_mesh() -> TriMesh:
    good = read_mesh(DATA / "good.14")
    seg24 = BoundarySegment("land", 2, 24, np.array([0, 1]), 0, np.array([3, 4]),
                            {"BARINHT": np.array([1.25, 1 / 3]),
                             "BARINCFSB": np.array([1.0, 1.0]),
                             "BARINCFSP": np.array([0.1, 0.7])})
    seg13 = BoundarySegment("land", 3, 13, np.array([6, 7]), 0, None,
                            {"BARLANHT": np.array([2.0, np.pi]),
                             "BARLANCFSP": np.array([0.5, 0.25])})
    b = good.boundaries
    decl = BoundaryDeclarations(b.open, [b.land[0], seg24, seg13], 3, 99, 0, 0)
    return TriMesh(good.vertices + np.array([1e-9, np.e, 0.1]), good.faces,
                   good.vertex_labels * 10, good.face_labels + 100, boundaries=decl,
                   title="barriers")


@pytest.mark.parametrize("kind", ["fort14", "2dm"])
def test_writers_round_trip_identical_arrays(tmp_path: Path, kind: str) -> None:
    m = _barrier_mesh()
    p = tmp_path / ("out.14" if kind == "fort14" else "out.2dm")
    (write_fort14 if kind == "fort14" else write_2dm)(m, p)
    r = read_mesh(p)
    assert np.array_equal(r.vertices[:, :2], m.vertices[:, :2])
    assert np.array_equal(r.vertices[:, 2], m.vertices[:, 2])
    assert np.array_equal(r.faces, m.faces)
    assert np.array_equal(r.vertex_labels, m.vertex_labels)
    assert np.array_equal(r.face_labels, m.face_labels)
    if kind == "2dm":
        return
    a, b = m.boundaries, r.boundaries
    assert (b.neta, b.nvel) == (3, 99)  # declared totals written as they are
    for s, t in zip(a.segments, b.segments, strict=True):
        assert (s.kind, s.ibtype) == (t.kind, t.ibtype)
        assert np.array_equal(s.nodes, t.nodes)
        assert (s.paired is None) == (t.paired is None)
        if s.paired is not None:
            assert np.array_equal(s.paired, t.paired)
        assert s.values.keys() == t.values.keys()
        for k in s.values:
            assert np.array_equal(s.values[k], t.values[k])


def test_real_grids_round_trip(realdata: Path, tmp_path: Path) -> None:
    for name in ("quarterannular.14", "shinnecock_inlet.14", "katrina.14"):
        m = read_mesh(realdata / name)
        out = write_fort14(m, tmp_path / name)
        r = read_mesh(out)
        assert np.array_equal(r.vertices, m.vertices)
        assert np.array_equal(r.faces, m.faces)
        assert [s.nodes.tolist() for s in r.boundaries.segments] == [
            s.nodes.tolist() for s in m.boundaries.segments]


def test_inputs_are_never_modified(realdata: Path) -> None:
    """Reading and validating leaves every input byte-identical with the same mtime (the
    real grids are also read-only on disk, so a write attempt would raise)."""
    paths = [realdata / "katrina.14", DATA / "good.14", DATA / "good.2dm"]
    before = {p: (hashlib.sha256(p.read_bytes()).hexdigest(), os.stat(p).st_mtime_ns)
              for p in paths}
    for p in paths:
        read_mesh(p)
    rc, _, _ = run_cli("run", str(paths[1]), "--rules", "strict", "-q")
    assert rc in (0, 1)
    after = {p: (hashlib.sha256(p.read_bytes()).hexdigest(), os.stat(p).st_mtime_ns)
             for p in paths}
    assert after == before


def _nodata_dem(tmp_path: Path, edge_col: int) -> Path:
    z = np.add.outer(np.arange(8.0), np.arange(9.0)) % 5
    z[2, 2] = z[5, 5] = z[5, 6] = z[0, edge_col] = np.nan
    p = tmp_path / f"dem{edge_col}.npz"
    np.savez(p, z=z)
    return p


@pytest.mark.parametrize("rule", ["main", "anti", "checkerboard", "adaptive"])
def test_raster_nodata_holes_are_the_expected_topology(tmp_path: Path, rule: str) -> None:
    """Two interior nodata blobs and one on the edge: the mask says 1 component, 2 holes;
    with ``expected: from-boundaries`` the TIN of every diagonal rule realises it (an
    interior nodata sample removes every triangle around it, whatever the diagonals)."""
    m = read_mesh(f"{_nodata_dem(tmp_path, 8)}?rule={rule}")
    assert m.expected_topology["components"] == 1
    assert m.expected_topology["holes"] == 2
    assert m.n_vertices == 72 - 4 and m.extras["dropped_samples"] == 4
    rules = tmp_path / "r.yaml"
    rules.write_text("extends: default\nexpected: from-boundaries\n")
    rep = validate(m, str(rules), select=["S", "T301", "T302", "T303"])
    assert rep.expected.model_dump() == {"chi": -1, "components": 1, "holes": 2,
                                         "source": "raster-mask"}
    assert rep.ok, [c.message for lay in rep.layers for c in lay.checks]
    assert rep.mesh.holes == 2


@pytest.mark.parametrize("rule", ["main", "anti", "checkerboard", "adaptive"])
def test_raster_diagonals_can_pinch_a_hole_into_the_edge(tmp_path: Path, rule: str) -> None:
    """Nodata at (0, 4) on the edge and (2, 2) inside. The anti diagonal of cell (0, 3)
    joins (1, 3) to (0, 4) and that of cell (1, 2) joins (1, 3) to (2, 2), so with the anti
    diagonal there (anti, and checkerboard, whose cells (0, 3) and (1, 2) are odd) sample
    (1, 3) (label 1 * 9 + 3 = 12) lies on both the edge notch and the hole: a pinched
    boundary node, and the hole merges into the outer loop. Main diagonals avoid it; the
    adaptive rule picks main in both cells on this surface (z = (r + c) % 5)."""
    m = read_mesh(f"{_nodata_dem(tmp_path, 4)}?rule={rule}")
    rules = tmp_path / "r.yaml"
    rules.write_text("extends: strict\nexpected: from-boundaries\n")
    r = {c.code: c for lay in validate(m, str(rules), select=["T303", "B704"]).layers
         for c in lay.checks}
    pinched = rule in ("anti", "checkerboard")
    assert r["T303"].status == ("fail" if pinched else "pass")
    assert r["T303"].measured["holes"] == (1 if pinched else 2)
    assert [f.label for f in r["B704"].findings] == ([12] if pinched else [])


def test_binary_content_beats_a_text_suffix(tmp_path: Path) -> None:
    """A GMT-style ``.grd`` that is really netCDF is read as netCDF, not as a fort.14."""
    p = tmp_path / "bathy.grd"
    _ugrid_classic(p, np.array([[1, 2, 3, -999], [1, 3, 4, -999]]), start=1, fill=-999)
    assert sniff_format(p) == "ugrid"
    assert read_mesh(p).faces.tolist() == [[0, 1, 2], [0, 2, 3]]


def test_line_tables_match_a_python_parse_across_chunks(tmp_path: Path, monkeypatch) -> None:
    """The vectorised table parser against float() on every field: contiguous and selected
    lines, ragged rows, comments, CR/tab noise, and chunk boundaries every 7 lines."""
    from tinvalidate.io import _text

    rng = np.random.default_rng(3)
    rows = []
    for i in range(200):
        k = int(rng.integers(2, 6))
        vals = rng.normal(size=k) * 10.0 ** rng.integers(-3, 6, size=k)
        sep = ["\t", " ", "  "][i % 3]
        rows.append(sep.join(repr(float(v)) for v in vals) + (" ! c 1 2" if i % 5 == 0 else "")
                    + ("\r" if i % 4 == 0 else ""))
    p = tmp_path / "t.txt"
    p.write_text("\n".join(rows))  # no newline at the end
    monkeypatch.setattr(_text, "CHUNK_LINES", 7)
    with _text.LineFile(p) as lf:
        sel = np.sort(rng.choice(200, 90, replace=False))
        for lines in (None, sel):
            vals, counts = lf.table(0, 200, 2, 4, "row", lines=lines)
            want = [rows[i].split("!")[0].split() for i in (range(200) if lines is None
                                                             else sel)]
            assert counts.tolist() == [len(w) for w in want]
            for got, w in zip(vals, want, strict=True):
                ref = [float(x) for x in w[:4]]
                assert got[:len(ref)].tolist() == ref
                assert np.all(np.isnan(got[len(ref):]))
