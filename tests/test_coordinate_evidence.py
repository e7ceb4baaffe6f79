"""Readers that know how x, y are to be read hand it over typed (``TriMesh.coordinate_evidence``:
the kind and where they found it); the run's decision names it, adds the range test's
objection, and a derived mesh keeps only evidence that still holds (issue 13)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from handmade import write_ugrid

from tinvalidate import TriMesh, read_mesh, validate
from tinvalidate.mesh import CoordinateEvidence

# two triangles of a 0.01-degree cell off Cape Hatteras (lon/lat numbers), 0-based
XY = np.array([[-75.50, 35.20], [-75.49, 35.20], [-75.49, 35.21], [-75.50, 35.21]])
TRIS = np.array([[0, 1, 2], [0, 2, 3]])


def _evidence(mesh: TriMesh) -> tuple[str, str, str]:
    i = validate(mesh, select=["G401"]).input
    return i.coordinates, i.coordinates_source, i.coordinates_evidence


def test_ugrid_standard_name_is_named_in_the_evidence(tmp_path: Path):
    p = tmp_path / "lonlat.nc"
    write_ugrid(p, XY, TRIS, x_attrs={"standard_name": "longitude"},
                y_attrs={"standard_name": "latitude"})
    m = read_mesh(p)
    assert m.coordinate_evidence == CoordinateEvidence(
        "geographic", "UGRID node coordinates x, y: standard_name longitude, latitude")
    assert m.coordinates == "geographic"
    assert _evidence(m) == ("geographic", "input", "UGRID node coordinates x, y: "
                            "standard_name longitude, latitude")


def test_ugrid_units_decide_against_the_numbers(tmp_path: Path):
    """Metres declared by ``units`` win over numbers that would be guessed lon/lat."""
    p = tmp_path / "metres.nc"
    write_ugrid(p, XY, TRIS, x_attrs={"units": "m"}, y_attrs={"units": "m"})
    m = read_mesh(p)
    assert _evidence(m) == ("projected", "input", "UGRID node coordinates x, y: units m, m")
    # the same numbers without attributes are guessed geographic (sub-degree edges)
    q = tmp_path / "bare.nc"
    write_ugrid(q, XY, TRIS)
    bare = read_mesh(q)
    assert bare.coordinate_evidence is None and bare.coordinates == "unknown"
    assert _evidence(bare)[:2] == ("geographic", "guess")


def test_degrees_outside_lonlat_ranges_are_objected_to(tmp_path: Path):
    p = tmp_path / "utm_said_degrees.nc"
    utm = XY * 1e4  # x in [-755000, -754900]: no longitude
    write_ugrid(p, utm, TRIS, x_attrs={"units": "degrees_east"},
                y_attrs={"units": "degrees_north"})
    assert _evidence(read_mesh(p)) == (
        "geographic", "input", "UGRID node coordinates x, y: units degrees_east, "
        "degrees_north; but x in [-755000, -754900], y in [352000, 352100] is outside "
        "longitude/latitude ranges")


def test_ugrid_grid_mapping_gives_the_crs(tmp_path: Path):
    from scipy.io import netcdf_file

    p = tmp_path / "utm.nc"
    write_ugrid(p, XY * 1e4 + 1e6, TRIS)
    with netcdf_file(str(p), "a") as f:
        f.variables["x"].grid_mapping = "crs"
        f.createVariable("crs", "i", ()).epsg_code = "EPSG:32618"
    m = read_mesh(p)
    assert m.crs == "EPSG:32618" and m.coordinate_evidence is None
    assert _evidence(m) == ("projected", "crs", "the file's CRS EPSG:32618 is projected")


def test_npz_longitude_latitude_axes_and_plain_x_y(tmp_path: Path):
    z = np.arange(12, dtype=float).reshape(3, 4)
    lon, lat = np.linspace(-75.5, -75.47, 4), np.linspace(35.22, 35.20, 3)
    np.savez(tmp_path / "ll.npz", z=z, longitude=lon, latitude=lat)
    m = read_mesh(tmp_path / "ll.npz")
    assert m.coordinate_evidence == CoordinateEvidence("geographic",
                                                       ".npz axes longitude, latitude")
    assert _evidence(m) == ("geographic", "input", ".npz axes longitude, latitude")
    np.savez(tmp_path / "xy.npz", z=z, x=lon, y=lat)
    plain = read_mesh(tmp_path / "xy.npz")
    assert plain.coordinate_evidence is None and _evidence(plain)[1] == "guess"


def test_sample_says_where_its_degrees_come_from():
    m = read_mesh("sample:topobathy?stride=8")
    assert _evidence(m) == ("geographic", "input", "built-in sample topobathy: matplotlib's "
                            "DEM on longitude/latitude axes")


def test_formats_without_evidence_say_nothing(tmp_path: Path):
    p = tmp_path / "m.14"
    p.write_text("t\n1 3\n1 0 0 1\n2 1 0 1\n3 0 1 1\n1 3 1 2 3\n0\n0\n0\n0\n")
    m = read_mesh(p)
    assert m.coordinate_evidence is None and m.coordinates == "unknown"


def test_with_vertices_keeps_units_evidence_and_drops_range_evidence():
    units = TriMesh(np.column_stack([XY, np.zeros(4)]), TRIS,
                    coordinate_evidence=CoordinateEvidence("geographic", "units degrees"))
    moved = units.with_vertices(units.vertices + np.array([0.001, 0.0, 0.0]))
    assert moved.coordinate_evidence == units.coordinate_evidence
    assert moved.coordinates == "geographic"
    ranged = TriMesh(np.column_stack([XY, np.zeros(4)]), TRIS,
                     coordinate_evidence=CoordinateEvidence("geographic", "extent of x, y",
                                                            "range"))
    assert ranged.with_vertices(ranged.vertices.copy()).coordinate_evidence is not None
    gone = ranged.with_vertices(ranged.vertices * 1e5)
    assert gone.coordinate_evidence is None and gone.coordinates == "unknown"
    assert _evidence(gone)[:2] == ("projected", "guess")


def test_evidence_and_a_contradicting_kind_are_refused():
    with pytest.raises(ValueError, match="evidence says geographic"):
        TriMesh(np.column_stack([XY, np.zeros(4)]), TRIS, coordinates="projected",
                coordinate_evidence=CoordinateEvidence("geographic", "units degrees"))
