"""Built-in samples: matplotlib's bundled DEMs as grid TINs (``sample:jacksboro?rule=…``)."""

from __future__ import annotations

from urllib.parse import parse_qs, urlsplit

import numpy as np

from .errors import InputError
from .mesh import CoordinateEvidence, SourceRaster, TriMesh
from .triangulate import RULES, grid_tin

SAMPLES = ("jacksboro", "topobathy")


def sample_raster(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z, x, y) of a bundled sample; rows run along y, row 0 first.

    Jacksboro: ``linspace(xmin, xmax, 403)``, ``linspace(ymin, ymax, 344)`` (its ``ymin`` is
    the north edge, so row 0 is north). Topobathy: its own longitude/latitude vectors.
    """
    from matplotlib import cbook

    if name == "jacksboro":
        d = cbook.get_sample_data("jacksboro_fault_dem.npz")
        z = np.asarray(d["elevation"])
        x = np.linspace(float(d["xmin"]), float(d["xmax"]), z.shape[1])
        y = np.linspace(float(d["ymin"]), float(d["ymax"]), z.shape[0])
        return z, x, y
    if name == "topobathy":
        d = cbook.get_sample_data("topobathy.npz")
        return (np.asarray(d["topo"]), np.asarray(d["longitude"], np.float64),
                np.asarray(d["latitude"], np.float64))
    raise InputError(f"unknown sample {name!r}; available: {', '.join(SAMPLES)}")


def parse_sample(spec: str) -> tuple[str, str, int]:
    """``sample:NAME?rule=R&stride=S`` -> (name, rule, stride)."""
    parts = urlsplit(spec[len("sample:"):])
    name = parts.path or "jacksboro"
    q = parse_qs(parts.query, keep_blank_values=True)
    unknown = set(q) - {"rule", "stride"}
    if unknown:
        raise InputError(f"unknown sample option(s) {', '.join(sorted(unknown))}; "
                         "use rule= and stride=", spec)
    rule = q.get("rule", ["main"])[-1]
    if rule not in RULES:
        raise InputError(f"unknown diagonal rule {rule!r}; use one of {', '.join(RULES)}",
                         spec)
    try:
        stride = int(q.get("stride", ["1"])[-1])
    except ValueError:
        raise InputError("stride must be a positive integer", spec) from None
    if stride < 1:
        raise InputError("stride must be a positive integer", spec)
    return name, rule, stride


def load_sample(spec: str = "sample:jacksboro") -> TriMesh:
    name, rule, stride = parse_sample(spec)
    z, x, y = sample_raster(name)
    try:
        verts, faces = grid_tin(z, x, y, rule, stride)  # type: ignore[arg-type]
    except ValueError as exc:  # e.g. a stride larger than the raster
        raise InputError(str(exc), spec) from None
    evidence = CoordinateEvidence("geographic", f"built-in sample {name}: matplotlib's DEM "
                                  "on longitude/latitude axes")
    return TriMesh(verts, faces, source=spec, format="sample", coordinate_evidence=evidence,
                   raster=SourceRaster(z, x, y, stride, rule))
