"""UGRID netCDF (Delft3D FM, FVCOM, xugrid output): the 2-D mesh topology variable.

The mesh is the variable with ``cf_role = "mesh_topology"`` and ``topology_dimension = 2``;
its ``node_coordinates`` name the x/y variables and ``face_node_connectivity`` the face
table, whose ``start_index`` (0 or 1, default 0) and ``_FillValue`` (padding of rows with
fewer nodes) are honoured. Elevation: a node variable with ``standard_name`` altitude (z up)
or a sea-floor depth (z = -depth, also any ``positive = "down"`` variable), else z = 0.
How x, y are read: the CF ``standard_name``/``units`` of the node coordinates, handed over
as :class:`tinvalidate.mesh.CoordinateEvidence`, and the CRS of a CF grid mapping they or
the mesh variable name (``grid_mapping``).

netCDF-4 (HDF5) files need the optional extra ``netcdf`` (``pip install
'tinvalidate[netcdf]'``, the netCDF4 package); classic netCDF-3 files are read without it
through ``scipy.io.netcdf_file``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..mesh import BoundaryLines, CoordinateEvidence, TriMesh
from ._cells import split_quads

UP_NAMES = ("altitude", "height", "surface_altitude", "bedrock_altitude")
DOWN_NAMES = ("sea_floor_depth", "sea_floor_depth_below_geoid",
              "sea_floor_depth_below_sea_surface", "sea_floor_depth_below_mean_sea_level",
              "depth")


def _open(path: Path) -> tuple[Any, str]:
    with open(path, "rb") as fh:
        magic = fh.read(8)
    if magic[:3] == b"CDF":
        from scipy.io import netcdf_file
        try:
            return netcdf_file(str(path), "r", mmap=False, maskandscale=False), "scipy"
        except Exception as exc:  # malformed classic file: all bad input
            raise InputError(f"cannot read as netCDF: {exc}", str(path)) from None
    try:
        import netCDF4
    except ImportError:
        raise InputError("netCDF-4 (HDF5) input needs the netCDF4 package: pip install "
                         "'tinvalidate[netcdf]'", str(path)) from None
    try:
        ds = netCDF4.Dataset(str(path), "r")
    except Exception as exc:  # netCDF4 raises OSError and RuntimeError for bad files
        raise InputError(f"cannot read as netCDF: {exc}", str(path)) from None
    ds.set_auto_mask(False)
    ds.set_auto_scale(False)
    return ds, "netCDF4"


def _attr(var: Any, name: str, default: Any = None, sp: str | None = None) -> Any:
    v = getattr(var, name, default)
    if isinstance(v, bytes):
        try:
            v = v.decode()
        except UnicodeDecodeError:
            raise InputError(f"attribute {name} is not UTF-8 text: {v[:40]!r}", sp) from None
    if (isinstance(v, np.ndarray) and v.size == 1) or isinstance(v, np.generic):
        v = v.item()
    return v


_LON_UNITS = {"degrees_east", "degree_east", "degree_e", "degrees_e", "degreee", "degreese"}
_LAT_UNITS = {"degrees_north", "degree_north", "degree_n", "degrees_n", "degreen", "degreesn"}


def _declared_evidence(names: list[str], xv, yv) -> CoordinateEvidence | None:
    """What the CF attributes of the node coordinates declare, and which ones did:
    ``standard_name`` longitude/latitude or ``units`` degrees_east/north (CF conventions,
    section 4.1) is geographic; ``projection_x/y_coordinate`` or a length unit is
    projected; else None (left to the coordinate guess)."""
    std = [(_attr(v, "standard_name", "") or "").lower() for v in (xv, yv)]
    units = [(_attr(v, "units", "") or "").lower().replace(" ", "") for v in (xv, yv)]
    which = f"UGRID node coordinates {names[0]}, {names[1]}"
    if {"longitude", "latitude"} & set(std):
        return CoordinateEvidence("geographic", f"{which}: standard_name {std[0] or '-'}, "
                                  f"{std[1] or '-'}")
    if units[0] in _LON_UNITS or units[1] in _LAT_UNITS:
        return CoordinateEvidence("geographic", f"{which}: units {units[0] or '-'}, "
                                  f"{units[1] or '-'}")
    if {"projection_x_coordinate", "projection_y_coordinate"} & set(std):
        return CoordinateEvidence("projected", f"{which}: standard_name {std[0] or '-'}, "
                                  f"{std[1] or '-'}")
    if units[0] in ("m", "metre", "meter", "metres", "meters", "km"):
        return CoordinateEvidence("projected", f"{which}: units {units[0]}, {units[1] or '-'}")
    return None


def _grid_mapping_crs(variables, holders: list[Any], sp: str) -> str | None:
    """The CRS of a CF grid mapping (CF conventions, section 5.6) named by the
    ``grid_mapping`` attribute of the node coordinates or the mesh variable: its
    ``crs_wkt`` (CF 1.7), GDAL's ``spatial_ref`` or an ``epsg_code``; None without one."""
    try:
        for var in holders:
            name = _attr(var, "grid_mapping", None, sp)
            if isinstance(name, str) and name in variables:
                gm = variables[name]
                for key in ("epsg_code", "crs_wkt", "spatial_ref"):
                    value = _attr(gm, key, None, sp)
                    if isinstance(value, str) and value.strip():
                        return value.strip()
    except InputError:  # an unreadable grid mapping leaves the CRS undeclared
        return None
    return None


def _text_attr(var: Any, name: str, sp: str) -> str | None:
    """A text attribute (UGRID names variables and dimensions with these)."""
    v = _attr(var, name, None, sp)
    if v is not None and not isinstance(v, str):
        raise InputError(f"attribute {name} must be text, got {type(v).__name__} {v!r:.40}",
                         sp)
    return v


def _int_attr(var: Any, name: str, default: int, sp: str) -> int:
    """An integer attribute (start_index, topology_dimension)."""
    v = _attr(var, name, None, sp)
    if v is None:
        return default
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer, float,
                                                              np.floating)) \
            or not np.isfinite(v) or v != int(v):
        raise InputError(f"attribute {name} must be an integer, got {v!r:.40}", sp)
    return int(v)


def read_ugrid(path: Path, want_split: bool = False) -> TriMesh:
    sp = str(path)
    ds, _lib = _open(path)
    try:
        variables = ds.variables
        meshes = [n for n, v in variables.items()
                  if _attr(v, "cf_role", None, sp) == "mesh_topology"
                  and _int_attr(v, "topology_dimension", 0, sp) == 2]
        if not meshes:
            raise InputError("no UGRID 2-D mesh: no variable with cf_role = mesh_topology "
                             "and topology_dimension = 2", sp)
        mesh = variables[meshes[0]]
        coords = (_text_attr(mesh, "node_coordinates", sp) or "").split()
        conn_name = _text_attr(mesh, "face_node_connectivity", sp)
        if len(coords) < 2 or conn_name not in variables:
            raise InputError(f"mesh {meshes[0]}: node_coordinates or face_node_connectivity "
                             "missing", sp)
        for c in coords[:2]:
            if c not in variables:
                raise InputError(f"mesh {meshes[0]}: node coordinate {c} not in the file", sp)
        evidence = _declared_evidence(coords, variables[coords[0]], variables[coords[1]])
        crs = _grid_mapping_crs(variables, [variables[coords[0]], mesh], sp)
        x = np.asarray(variables[coords[0]][:], np.float64).ravel()
        y = np.asarray(variables[coords[1]][:], np.float64).ravel()
        conn_v = variables[conn_name]
        conn = np.asarray(conn_v[:])
        start = _int_attr(conn_v, "start_index", 0, sp)
        fill = _attr(conn_v, "_FillValue")
        dims = tuple(conn_v.dimensions)
        node_dim = variables[coords[0]].dimensions[0]
        if conn.ndim != 2:
            raise InputError(f"{conn_name} has {conn.ndim} dimensions, expected 2", sp)
        face_dim = _text_attr(mesh, "face_dimension", sp)
        if (face_dim is not None and dims and dims[0] != face_dim) or (
                face_dim is None and conn.shape[1] > 8 >= conn.shape[0]):
            conn = conn.T
        z = np.zeros(len(x))
        for n, v in variables.items():
            if tuple(v.dimensions) != (node_dim,) or n in coords:
                continue
            std = _attr(v, "standard_name", "", sp) or ""
            if std in UP_NAMES or n.endswith("node_z"):
                z = np.asarray(v[:], np.float64)
                if _attr(v, "positive") == "down":
                    z = -z
                break
            if std in DOWN_NAMES or _attr(v, "positive") == "down":
                z = -np.asarray(v[:], np.float64)
                break
        z = np.array(z, copy=True)
        bnd = _boundary_edges(variables, mesh, len(x))
    finally:
        ds.close()
    if len(x) != len(y):
        raise InputError(f"node coordinates differ in length ({len(x)} and {len(y)})", sp)
    if not len(x) or not len(conn):
        raise InputError("empty mesh: no nodes or no faces", sp)
    valid = np.ones(conn.shape, bool)
    if fill is not None:
        valid &= conn != fill
    if np.issubdtype(conn.dtype, np.floating):
        valid &= np.isfinite(conn)
    valid &= conn >= start  # negative padding (-999) is common without _FillValue
    nv = valid.sum(axis=1)
    c = np.where(valid, conn, start).astype(np.int64) - start
    if np.any(c[valid] >= len(x)):
        i = int(np.flatnonzero(np.any((c >= len(x)) & valid, axis=1))[0])
        raise InputError(f"{conn_name}: face {i} refers to node {int(conn[i].max())} but the "
                         f"mesh has {len(x)} nodes (start_index {start})", sp)
    tri, quad = nv == 3, nv == 4
    other = ~(tri | quad)
    if other.any():
        i = int(np.flatnonzero(other)[0])
        raise InputError(f"{conn_name}: face {i} has {nv[i]} nodes; only triangles (and "
                         "quadrilaterals with --split-quads) are supported", sp)
    if quad.any() and not want_split:
        i = int(np.flatnonzero(quad)[0])
        raise InputError(f"{conn_name}: face {i} is a quadrilateral ({int(quad.sum())} in "
                         "the file); use --split-quads to split each along its shorter "
                         "diagonal", sp)
    verts = np.column_stack([x, y, z])
    faces = c[tri, :3]
    # the file's own numbering: faces and nodes counted from start_index
    labels = np.flatnonzero(tri) + start
    if quad.any():
        faces = np.vstack([faces, split_quads(verts, c[quad, :4])])
        labels = np.concatenate([labels, np.repeat(np.flatnonzero(quad) + start, 2)])
    node_labels = np.arange(len(x), dtype=np.int64) + start if start else None
    return TriMesh(verts, faces, node_labels, labels, source=sp, format="ugrid", crs=crs,
                   coordinate_evidence=evidence,
                   extras={"ugrid_mesh": meshes[0], "start_index": start}, boundary_lines=bnd)


def _boundary_edges(variables, mesh, n_nodes: int) -> BoundaryLines | None:
    """UGRID's ``boundary_node_connectivity`` (the mesh's declared boundary edges, UGRID
    1.0 conventions), 0-based; None when absent or unusable."""
    name = _attr(mesh, "boundary_node_connectivity")
    if not name or name not in variables:
        return None
    v = variables[name]
    e = np.asarray(v[:])
    if e.ndim != 2 or 2 not in e.shape or not np.issubdtype(e.dtype, np.number):
        return None
    e = (e if e.shape[1] == 2 else e.T).astype(np.int64) - int(_attr(v, "start_index", 0) or 0)
    if not len(e) or e.min() < 0 or e.max() >= n_nodes:
        return None
    return BoundaryLines(e, f"UGRID {name}")
