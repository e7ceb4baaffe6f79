"""Rasters to grid TINs: ``.npz`` (named arrays), ESRI ASCII grid ``.asc`` (no dependency)
and GeoTIFF (optional ``rasterio``), triangulated by :func:`tinvalidate.triangulate.grid_tin`
with one of the paper's four diagonal rules and a stride.

Nodata cells become NaN, and grid_tin leaves out every triangle touching one, so the TIN
has holes where the raster has gaps; ``extras["nodata_cells"]`` counts them so a report
reader knows the holes are intended. The source raster itself (``z`` with nodata as NaN, ``x``,
``y``) stays attached as ``TriMesh.raster``, as for ``sample:`` meshes, for the checks that
read it (F501/F502's raster ensemble when no sample was dropped, X603).

``.npz`` arrays: the elevation is ``z``, ``elevation``, ``topo``, ``dem``, ``band1`` or the
only 2-D array; coordinates from 1-D ``x``/``y`` (or ``longitude``/``latitude``), else
``xmin``/``xmax``/``ymin``/``ymax`` scalars (matplotlib's sample DEMs), else cell indices;
an optional ``nodata`` scalar marks gaps besides NaN. ``longitude``/``latitude`` (or
``lon``/``lat``) axes are the file's evidence that x, y are degrees.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..mesh import CoordinateEvidence, SourceRaster, TriMesh
from ..triangulate import RULES, grid_tin
from ._guard import require_regular
from ._text import LineFile

Z_NAMES = ("z", "elevation", "topo", "dem", "band1", "depth")


def read_raster(path: Path, fmt: str, rule: str = "main", stride: int = 1) -> TriMesh:
    if rule not in RULES:
        raise InputError(f"unknown diagonal rule {rule!r}; use one of {', '.join(RULES)}",
                         str(path))
    if stride < 1:
        raise InputError(f"stride must be >= 1, got {stride}", str(path))
    z, x, y, crs, evidence = read_grid(path, fmt)
    if min(z.shape[0], z.shape[1]) < 2 or (z.shape[0] - 1) // stride < 1 or (
            z.shape[1] - 1) // stride < 1:
        raise InputError(f"raster of shape {z.shape} has no cells at stride {stride}",
                         str(path))
    zs = z[::stride, ::stride]
    nodata = int(np.count_nonzero(~np.isfinite(zs)))
    v, f = grid_tin(z, x, y, rule, stride)  # type: ignore[arg-type]
    if len(f) == 0:
        raise InputError("empty mesh: every raster cell touches nodata", str(path))
    # nodata samples (and valid ones no triangle reaches) are not TIN vertices: drop them,
    # keeping the raster index (row * ncols + col) of every vertex as its label
    used = np.zeros(len(v), bool)
    used[f.reshape(-1)] = True
    keep = np.flatnonzero(used)
    remap = np.full(len(v), -1, np.int64)
    remap[keep] = np.arange(len(keep))
    return TriMesh(v[keep], remap[f], keep, source=str(path), format=fmt, crs=crs,
                   coordinate_evidence=evidence,  # else a CRS, if any, or the guess
                   extras={"nodata_cells": nodata, "dropped_samples": int(len(v) - len(keep))},
                   raster=SourceRaster(z, x, y, stride, rule),
                   expected_topology=mask_topology(used.reshape(zs.shape)))


def read_grid(path: Path, fmt: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, str | None,
                                             CoordinateEvidence | None]:
    """``(z, x, y, crs, coordinate evidence)`` of a raster file: ``fmt`` is ``npz``,
    ``asc`` or ``geotiff``."""
    require_regular(path)
    if fmt == "npz":
        return _npz(path)
    if fmt == "asc":
        return (*_asc(path), None)
    return (*_geotiff(path), None)


def mask_topology(valid: np.ndarray) -> dict:
    """The topology the nodata layout intends, from the mask of TIN samples alone (not from
    the triangles): components = 4-connected regions of samples, holes = 8-connected
    regions of dropped samples (nodata) that do not touch the raster edge. Whether the TIN
    realises it depends on the diagonal rule, which is what T301/T303 then measure
    (``expected: from-boundaries``)."""
    from scipy import ndimage

    comps = int(ndimage.label(valid)[1])
    lab, n = ndimage.label(~valid, structure=np.ones((3, 3), bool))
    edge = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
    holes = int(n - np.count_nonzero(edge))
    return {"components": comps, "holes": holes,
            "basis": "raster nodata mask: interior nodata regions are holes"}


NPZ_MAX_RATIO = 200  # decompressed bytes per stored byte beyond NPZ_FREE_BYTES
NPZ_FREE_BYTES = 64 << 20


def npz_arrays(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz``, numeric only, after checking each member's declared size
    (zip and ``.npy`` headers) against the bytes present: a zip bomb or a header declaring
    more than its data holds is an input error, not gigabytes of zeros."""
    import zipfile

    sp = str(path)
    size = require_regular(path)
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            total = sum(i.file_size for i in infos)
            if total > NPZ_FREE_BYTES + NPZ_MAX_RATIO * size:
                raise InputError(f"the .npz declares {total} bytes uncompressed from {size} "
                                 f"stored, more than {NPZ_MAX_RATIO}x (a zip bomb?)", sp)
            arrays: dict[str, np.ndarray] = {}
            for info in infos:
                if not info.filename.endswith(".npy"):
                    continue
                name = info.filename[:-4]
                with zf.open(info) as fh:
                    version = np.lib.format.read_magic(fh)
                    read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                                   else np.lib.format.read_array_header_2_0)
                    shape, fortran, dtype = read_header(fh)
                    if dtype.kind not in "biuf" or dtype.fields is not None:
                        raise InputError(f"array {name!r} has dtype {dtype}; numbers only",
                                         sp)
                    n = int(np.prod(shape, dtype=object)) * dtype.itemsize
                    if n > info.file_size:
                        raise InputError(f"array {name!r} declares shape {shape} "
                                         f"({n} bytes); its member holds {info.file_size}",
                                         sp)
                    data = fh.read(n)
                    if len(data) != n:
                        raise InputError(f"array {name!r} is cut short", sp)
                a = np.frombuffer(data, dtype=dtype)
                a = a.reshape(shape[::-1]).T if fortran else a.reshape(shape)
                arrays[name] = a
    except InputError:
        raise
    except Exception as exc:  # zip, header, format errors: all bad input
        raise InputError(f"cannot read as .npz: {exc}", sp) from None
    return arrays


def _scalar(arrays: dict[str, np.ndarray], key: str, sp: str) -> float:
    a = arrays[key]
    if a.size != 1:
        raise InputError(f"{key} must be a single number, got shape {a.shape}", sp)
    v = float(a.reshape(-1)[0])
    if not np.isfinite(v) and key != "nodata":
        raise InputError(f"{key} is not finite: {v}", sp)
    return v


def _npz(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, None,
                              CoordinateEvidence | None]:
    sp = str(path)
    arrays = npz_arrays(path)
    name = next((n for n in Z_NAMES if n in arrays and arrays[n].ndim == 2), None)
    if name is None:
        two = [k for k, a in arrays.items() if a.ndim == 2]
        if len(two) != 1:
            raise InputError(f"no elevation array: name it one of {', '.join(Z_NAMES)} "
                             f"(found {', '.join(arrays) or 'nothing'})", sp)
        name = two[0]
    z = arrays[name].astype(np.float64)
    if "nodata" in arrays:
        z = np.where(z == _scalar(arrays, "nodata", sp), np.nan, z)
    nr, nc = z.shape
    xk = next((k for k in ("x", "longitude", "lon") if k in arrays), None)
    yk = next((k for k in ("y", "latitude", "lat") if k in arrays), None)
    xs = None if xk is None else arrays[xk]
    ys = None if yk is None else arrays[yk]
    evidence = None
    if xs is not None and ys is not None and xk != "x" and yk != "y":
        evidence = CoordinateEvidence("geographic", f".npz axes {xk}, {yk}")
    if xs is not None and ys is not None:
        x, y = np.asarray(xs, np.float64).ravel(), np.asarray(ys, np.float64).ravel()
    elif all(k in arrays for k in ("xmin", "xmax", "ymin", "ymax")):
        x = np.linspace(_scalar(arrays, "xmin", sp), _scalar(arrays, "xmax", sp), nc)
        y = np.linspace(_scalar(arrays, "ymin", sp), _scalar(arrays, "ymax", sp), nr)
    else:
        x, y = np.arange(nc, dtype=np.float64), np.arange(nr, dtype=np.float64)[::-1]
    if len(x) != nc or len(y) != nr:
        raise InputError(f"{name} has shape {z.shape} but x has {len(x)} and y {len(y)} "
                         "values", sp)
    return z, x, y, None, evidence


ASC_KEYS = ("ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize",
            "nodata_value", "dx", "dy")


def _asc(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, str | None]:
    """ESRI ASCII grid: a ``key value`` header, then ``nrows`` rows north to south."""
    with LineFile(path) as lf:
        sp = lf.path
        head: dict[str, float] = {}
        i = 0
        while i < lf.n_lines:
            tok = lf.fields(i, "")
            if not tok:
                i += 1
                continue
            if tok[0].lower() not in ASC_KEYS:
                break
            if len(tok) < 2:
                raise InputError(f"header key {tok[0]} has no value", sp, i + 1)
            try:
                head[tok[0].lower()] = float(tok[1])
            except ValueError:
                raise InputError(f"header {tok[0]}: {tok[1]!r} is not a number", sp,
                                 i + 1) from None
            if not np.isfinite(head[tok[0].lower()]):
                raise InputError(f"header {tok[0]}: {tok[1]!r} is not a finite number", sp,
                                 i + 1)
            i += 1
        if lf.n_lines == 0:
            raise InputError("empty file: expected an ESRI ASCII grid header", sp, 1)
        for k in ("ncols", "nrows"):
            if k not in head:
                raise InputError(f"ESRI ASCII grid header lacks {k}", sp, i + 1)
        nc, nr = int(head["ncols"]), int(head["nrows"])
        if nc <= 0 or nr <= 0 or nc != head["ncols"] or nr != head["nrows"]:
            raise InputError(f"ncols/nrows must be positive integers, got {nc} x {nr}", sp, 1)
        dx = head.get("cellsize", head.get("dx"))
        dy = head.get("cellsize", head.get("dy"))
        if dx is None or dy is None or dx <= 0 or dy <= 0:
            raise InputError("ESRI ASCII grid header lacks a positive cellsize", sp, i + 1)
        rows = _nonblank(lf, np.arange(i, lf.n_lines))
        total = nr * nc
        # fail fast: at least one byte and a separator per value
        room = len(lf.buf) - (lf.starts[i] if i < lf.n_lines else len(lf.buf))
        if 2 * total - 1 > room:
            raise InputError(f"header declares {nr} x {nc} = {total} values; the {room} "
                             "bytes after the header cannot hold them (truncated file?)", sp,
                             1)
        if not len(rows):
            raise InputError("no data rows after the header", sp, i + 1)
        # a line holds at most (length + 1) // 2 values: the table is never wider than the
        # bytes justify, nor (rows wrapped unevenly) much bigger than the grid itself
        width = int(min(nc, (int((lf.ends[rows] - lf.starts[rows]).max()) + 1) // 2))
        if len(rows) * width > 4 * total + 4096:
            raise InputError(f"header declares {nr} rows x {nc} columns; the {len(rows)} data "
                             f"lines (the longest with up to {width} values) do not lay out "
                             "as that grid", sp, int(rows[0]) + 1)
        vals, counts = lf.table(0, 0, 1, max(width, 1), "grid row", b"", lines=rows)
        wide = np.flatnonzero(counts > nc)
        if len(wide):
            raise InputError(f"grid row has {counts[wide[0]]} values, ncols is {nc}", sp,
                             int(rows[wide[0]]) + 1)
        if counts.sum() != total:
            if len(rows) == nr:
                bad = int(np.flatnonzero(counts != nc)[0])
                raise InputError(f"grid row has {counts[bad]} values, ncols is {nc}", sp,
                                 int(rows[bad]) + 1)
            raise InputError(f"header declares {nr} rows x {nc} columns = {total} values, the "
                             f"file has {int(counts.sum())}", sp, int(rows[-1]) + 1)
        flat = vals[np.arange(vals.shape[1]) < counts[:, None]]
        z = flat.reshape(nr, nc)
    if "nodata_value" in head:
        z = np.where(z == head["nodata_value"], np.nan, z)
    if not np.all(np.isfinite(z) | np.isnan(z)):
        raise InputError("grid has infinite values", sp)
    x0 = head.get("xllcenter", head.get("xllcorner", 0.0) + dx / 2)
    y0 = head.get("yllcenter", head.get("yllcorner", 0.0) + dy / 2)
    x = x0 + dx * np.arange(nc)
    y = y0 + dy * np.arange(nr)[::-1]
    return z, x, y, None


def _nonblank(lf: LineFile, rows: np.ndarray) -> np.ndarray:
    nonempty = lf.ends[rows] > lf.starts[rows]
    rows = rows[nonempty]
    # a line of only spaces/CR is blank too
    keep = np.ones(len(rows), bool)
    short = np.flatnonzero(lf.ends[rows] - lf.starts[rows] < 8)
    for j in short.tolist():
        keep[j] = bool(lf.fields(int(rows[j]), ""))
    return rows[keep]


def _geotiff(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, str | None]:
    try:
        import rasterio
    except ImportError:
        raise InputError("GeoTIFF input needs rasterio: pip install 'tinvalidate[geotiff]'",
                         str(path)) from None
    try:
        with rasterio.open(path) as ds:
            z = ds.read(1, masked=True).astype(np.float64).filled(np.nan)
            t = ds.transform
            crs = ds.crs.to_string() if ds.crs else None
    except Exception as exc:  # GDAL raises many types: all bad input
        raise InputError(f"cannot read as GeoTIFF: {exc}", str(path)) from None
    if abs(t.b) > 0 or abs(t.d) > 0:
        raise InputError("rotated GeoTIFF grids are not supported", str(path))
    nr, nc = z.shape
    x = t.c + t.a * (np.arange(nc) + 0.5)
    y = t.f + t.e * (np.arange(nr) + 0.5)
    return z, x, y, crs
