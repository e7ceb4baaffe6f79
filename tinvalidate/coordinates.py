"""How x, y are read: projected units or longitude/latitude degrees, and why.

One decision per run, in this order (the first that applies wins):

1. ``coordinates: projected|geographic`` in the rule file or ``--coordinates``;
2. a CRS, from ``--crs``/``geometry.crs`` or carried by the file (GeoTIFF, UGRID grid
   mapping): geographic iff pyproj says the CRS is geographic;
3. what the file format itself declares, as its reader hands it over
   (:class:`tinvalidate.mesh.CoordinateEvidence`: a UGRID coordinate variable with
   ``standard_name`` longitude/latitude or ``units`` degrees_east/north, an ``.npz``
   raster's ``longitude``/``latitude`` axes, a built-in sample), named in the evidence; the
   range test below adds its objection when numbers declared degrees cannot be;
4. a guess from the numbers, which says it is one and gives its evidence.

The guess errs towards projected. It is geographic only when all three hold:

- range: every x in -180..360 spanning at most 360 and every |y| <= 90;
- no local origin: the bounding box does not start at exactly (0, 0) (an engineering or
  lab frame: flumes, basins and synthetic meshes start there; lon/lat 0, 0 is open ocean
  in the Gulf of Guinea, where no mesh's corner falls exactly);
- sub-degree elements: the median edge is at most 1 unit (111 km if degrees; coastal and
  terrain meshes in lon/lat have elements of metres to tens of kilometres, while a mesh in
  metres that fits the lon/lat range is at most 360 m x 180 m, whose elements are metres),
  or the mesh spans at least 180 units of x (a global grid, coarse or not).

An 80 m flume (x in 0..80, y in 0..4, edges of a metre or two) fails the last two and is
projected; a fort.14 in degrees with 100 m elements is geographic. fort.14/gr3 and 2dm
carry no declaration (ADCIRC's ICS is in fort.15), so they are always guessed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import InputError
from .mesh import CoordinateEvidence

System = Literal["projected", "geographic"]
Source = Literal["rules", "crs", "input", "guess"]

SOURCE_TEXT = {"rules": "set by the rules/command line", "crs": "from the CRS",
               "input": "declared by the input file", "guess": "guessed from the numbers"}


@dataclass(frozen=True)
class Coordinates:
    """The decision: the system, where it came from, the evidence, and the CRS if any."""

    system: System
    source: Source
    evidence: str
    crs: str | None = None

    def describe(self) -> str:
        return f"{self.system} ({SOURCE_TEXT[self.source]}: {self.evidence})"


def _median_edge(vertices: np.ndarray, faces: np.ndarray | None,
                 wrap: bool = False) -> float | None:
    """Median plan length (raw units) of the first edge of up to 100 000 faces spread over
    the mesh (a sample: the guess must not cost a pass over 10 M faces); ``wrap`` measures
    x differences as longitudes (the short way round)."""
    if faces is None or len(faces) == 0:
        return None
    step = max(1, len(faces) // 100_000)
    f = faces[::step]
    if f.size and (f.min() < 0 or f.max() >= len(vertices)):
        return None
    d = vertices[f[:, 1], :2] - vertices[f[:, 0], :2]
    if wrap:
        d[:, 0] = np.mod(d[:, 0] + 180.0, 360.0) - 180.0
    length = np.hypot(d[:, 0], d[:, 1])
    length = length[np.isfinite(length)]
    return float(np.median(length)) if len(length) else None


def _circular_span(x: np.ndarray) -> float:
    """Smallest arc (degrees, to 0.1) holding every x taken as a longitude: 360 minus the
    widest empty run of a 3600-bin histogram round the circle."""
    occupied = np.bincount((np.mod(x, 360.0) * 10).astype(np.int64) % 3600,
                           minlength=3600) > 0
    if occupied.all():
        return 360.0
    ring = np.concatenate([occupied, occupied])
    idx = np.flatnonzero(ring)
    gap = int(np.diff(idx).max()) - 1 if len(idx) > 1 else 3599
    return max(0.0, 360.0 - gap / 10.0)


def _finite_xy(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    xy = vertices[:, :2]
    fin = np.isfinite(xy[:, 0]) & np.isfinite(xy[:, 1])
    if len(xy) and fin.all():  # the usual case: views, no copies of 10M coordinates
        return xy[:, 0], xy[:, 1]
    return (xy[fin, 0], xy[fin, 1]) if fin.any() else None


def _range_test(x: np.ndarray, y: np.ndarray) -> tuple[str, bool, tuple[float, ...]]:
    """(the bounding box as text, whether it fits longitude/latitude ranges: every x in
    -180..360 spanning at most 360, every |y| <= 90; the box x0, x1, y0, y1)."""
    x0, x1, y0, y1 = float(x.min()), float(x.max()), float(y.min()), float(y.max())
    box = f"x in [{x0:.6g}, {x1:.6g}], y in [{y0:.6g}, {y1:.6g}]"
    fits = x0 >= -180 and x1 <= 360 and x1 - x0 <= 360 and y0 >= -90 and y1 <= 90
    return box, fits, (x0, x1, y0, y1)


def guess(vertices: np.ndarray, faces: np.ndarray | None = None) -> Coordinates:
    """The guess of rule 4 of the module docstring, with its evidence."""
    finite = _finite_xy(vertices)
    if finite is None:
        return Coordinates("projected", "guess", "no finite coordinates")
    x, y = finite
    box, fits, (x0, x1, y0, _) = _range_test(x, y)
    if not fits:
        return Coordinates("projected", "guess", f"{box}: outside longitude/latitude ranges")
    if x0 == 0 and y0 == 0:
        return Coordinates("projected", "guess", f"{box}: fits lon/lat, but the box starts at "
                           "exactly (0, 0), a local frame")
    med = _median_edge(vertices, faces, x1 - x0 > 180)
    span = _circular_span(x) if x1 - x0 > 180 else x1 - x0
    if span < min(180.0, x1 - x0 - 1):
        box += f" (x spans {span:.6g} across the antimeridian)"
    if span >= 180:
        return Coordinates("geographic", "guess", f"{box}: fits lon/lat and spans "
                           f"{span:.6g} degrees of longitude, a global grid")
    if med is None or med > 1.0:
        why = "no edge to measure" if med is None else (
            f"the median edge is {med:.4g} units ({med * 111.195:.4g} km if degrees)")
        return Coordinates("projected", "guess", f"{box}: fits lon/lat, but {why}")
    metres = med * 111195.0
    size = f"{metres:.4g} m" if metres < 10_000 else f"{metres / 1000:.4g} km"
    return Coordinates("geographic", "guess", f"{box}: fits lon/lat, the median edge is "
                       f"{med:.4g} units ({size} if degrees)")


def crs_is_geographic(crs: str) -> bool:
    """Whether a CRS (``EPSG:4326``, WKT, PROJ string) is geographic (pyproj, lazily)."""
    try:
        from pyproj import CRS
        from pyproj.exceptions import CRSError
    except ImportError:
        raise InputError(f"--crs {crs}: pyproj is needed to read a CRS (a dependency of "
                         "tinvalidate: reinstall it)") from None
    try:
        c = CRS.from_user_input(crs)
    except CRSError as exc:
        raise InputError(f"--crs {crs}: not a CRS pyproj knows ({exc})") from None
    return bool(c.is_geographic)


def decide(option: str, option_crs: str | None, declared: str, file_crs: str | None,
           vertices: np.ndarray, faces: np.ndarray | None = None,
           evidence: CoordinateEvidence | None = None) -> Coordinates:
    """The decision of the module docstring. ``option``: the rules' ``coordinates``
    (auto/projected/geographic); ``option_crs``: ``--crs``/``geometry.crs``; ``declared``:
    the reader's kind (projected/geographic/unknown); ``file_crs``: the file's CRS;
    ``evidence``: where the reader found ``declared`` (named in the decision's evidence,
    with the range test's contradiction when numbers said to be degrees cannot be)."""
    crs = option_crs or file_crs
    crs_geo = None
    if option_crs:
        crs_geo = crs_is_geographic(option_crs)
    elif file_crs:
        try:
            crs_geo = crs_is_geographic(file_crs)
        except InputError:  # a file's own CRS we cannot read does not stop the run
            crs_geo = None
    if option in ("projected", "geographic"):
        if crs_geo is not None and option_crs and crs_geo != (option == "geographic"):
            raise InputError(f"coordinates: {option} contradicts --crs {option_crs} "
                             f"({'geographic' if crs_geo else 'projected'})")
        return Coordinates(option, "rules", f"coordinates: {option}", crs)  # type: ignore[arg-type]
    if crs_geo is not None:
        kind = "geographic" if crs_geo else "projected"
        where = "--crs" if option_crs else "the file's CRS"
        return Coordinates(kind, "crs", f"{where} {crs} is {kind}", crs)
    if evidence is not None:
        return Coordinates(evidence.kind, "input", _with_range_test(evidence, vertices), crs)
    if declared in ("projected", "geographic"):
        return Coordinates(declared, "input", "the file declares it", crs)  # type: ignore[arg-type]
    g = guess(vertices, faces)
    return Coordinates(g.system, g.source, g.evidence, crs)


def _with_range_test(evidence: CoordinateEvidence, vertices: np.ndarray) -> str:
    """The reader's evidence as report text, and the range test's objection to it: degrees
    whose numbers lie outside longitude/latitude ranges are said so (the declaration still
    decides: the numbers may be wrong, not the units)."""
    text = evidence.where
    finite = _finite_xy(vertices) if evidence.kind == "geographic" else None
    if finite is not None:
        box, fits, _ = _range_test(*finite)
        if not fits:
            text += f"; but {box} is outside longitude/latitude ranges"
    return text


def coordinates_of(ctx) -> Coordinates:
    """The decision for a run's mesh and geometry options (cached on the MeshContext):
    the one source the geometry layer and the report's input section both read."""
    def compute() -> Coordinates:
        opt = ctx.geometry
        option, crs = ("auto", None) if opt is None else (opt.coordinates, opt.crs)
        m = ctx.mesh
        faces = m.faces if ctx.index_valid else None
        return decide(option, crs, m.coordinates, m.crs, m.vertices, faces,
                      m.coordinate_evidence)
    return ctx.cached("coordinates", compute)
