"""GeoJSON: every listed finding with a location as a Feature, to drop onto the mesh in QGIS.

Geometry follows the element: a vertex is a Point, an edge a LineString, a boundary loop a
LineString along the loop (closed when the loop is), a face a Polygon with a closed ring.
Coordinates are WGS 84 longitude/latitude, as RFC 7946 requires: projected x, y are
transformed with pyproj from the mesh's CRS, and a projected mesh without a CRS is refused
(see :mod:`tinvalidate.render.crs` for the rule, guessed coordinates included). Findings
without usable coordinates (whole-mesh findings, out-of-range indices, non-finite
coordinates) have no geometry and are left out; ``properties`` of the collection counts
them and names each file's source CRS.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..report import CheckResult, Finding, Report
from .crs import Transform, to_wgs84


def _pts(coords: list[list[float | None]]) -> list[list[float]] | None:
    if not coords or any(None in p for p in coords):
        return None
    return [[float(p[0]), float(p[1])] for p in coords]  # type: ignore[arg-type]


def _chains(edges: np.ndarray) -> list[list[int]]:
    """Vertex walks covering an edge set (one walk per loop; more where a loop pinches).

    Only used for the listed loop findings, so a plain walk over their edges is fine.
    """
    adj: dict[int, list[int]] = {}
    for e, (a, b) in enumerate(edges.tolist()):
        adj.setdefault(a, []).append(e)
        adj.setdefault(b, []).append(e)
    used = np.zeros(len(edges), bool)
    walks: list[list[int]] = []
    # open walks start at a vertex of odd degree, closed ones anywhere
    starts = [v for v, es in adj.items() if len(es) % 2] + list(adj)
    for s in starts:
        if all(used[e] for e in adj[s]):
            continue
        walk, v = [s], s
        while True:
            nxt = next((e for e in adj[v] if not used[e]), None)
            if nxt is None:
                break
            used[nxt] = True
            a, b = edges[nxt].tolist()
            v = b if a == v else a
            walk.append(v)
        walks.append(walk)
    return walks


class LoopGeometry:
    """Ordered boundary-loop vertices, from the mesh the report was made from."""

    def __init__(self, mesh: Any):
        self.mesh = mesh
        self._ctx: Any = None

    def walks(self, loop: int) -> list[list[list[float]]] | None:
        if self.mesh is None:
            return None
        try:
            if self._ctx is None:
                from ..context import MeshContext
                self._ctx = MeshContext(self.mesh)
            b = self._ctx.boundary
            if loop < 0 or loop >= b.n_loops:
                return None
            es = self._ctx.edge_vertices(b.edges[b.loop_of_edge == loop])
        except Exception:  # a mesh the boundary tracer cannot handle: no order known
            return None
        xy = self.mesh.vertices[:, :2]
        return [xy[w].tolist() for w in _chains(es)]


def _geometry(f: Finding, loops: LoopGeometry) -> dict[str, Any] | None:
    pts = _pts(f.coordinates)
    if f.kind == "vertex":
        return {"type": "Point", "coordinates": pts[0]} if pts else None
    if f.kind == "edge":
        return {"type": "LineString", "coordinates": pts} if pts and len(pts) == 2 else None
    if f.kind == "face":
        if not pts or len(pts) < 3:
            return None
        return {"type": "Polygon", "coordinates": [[*pts, pts[0]]]}
    if f.kind == "loop":
        walks = loops.walks(f.index)
        if walks is None:
            # without the mesh the loop's order is unknown: its vertices as points
            return {"type": "MultiPoint", "coordinates": pts} if pts else None
        if not all(np.isfinite(np.asarray(w)).all() for w in walks):
            return None
        if len(walks) == 1:
            return {"type": "LineString", "coordinates": walks[0]}
        return {"type": "MultiLineString", "coordinates": walks}
    return None


def _finite(x: Any) -> Any:
    """JSON has no NaN/inf: such values are written as strings."""
    return str(x) if isinstance(x, float) and not np.isfinite(x) else x


def _props(report: Report, c: CheckResult, f: Finding) -> dict[str, Any]:
    props = {"file": report.input.path, "code": c.code, "name": c.name, "layer": c.layer,
            "severity": c.severity.value, "status": c.status, "message": c.message,
            "kind": f.kind, "index": f.index, "label": f.label,
            "vertices": ",".join(map(str, f.vertices)) if f.vertices else None,
            "value": f.value, "note": f.note, **{f"extra.{k}": v for k, v in f.extra.items()}}
    return {k: _finite(v) for k, v in props.items()}


def features(report: Report, mesh: Any = None) -> tuple[list[dict[str, Any]], int]:
    """(features, findings left out for lack of coordinates) of one report."""
    loops = LoopGeometry(mesh)
    out: list[dict[str, Any]] = []
    dropped = 0
    for c in report.all_checks():
        for f in c.findings:
            g = _geometry(f, loops)
            if g is None:
                dropped += 1
                continue
            out.append({"type": "Feature", "geometry": g, "properties": _props(report, c, f)})
    return out, dropped


def _reproject(geometry: dict[str, Any], transform: Transform) -> dict[str, Any] | None:
    """The geometry with every position mapped by ``transform`` (one call per geometry);
    None when a position falls outside the projection's domain (no finite lon/lat)."""
    c = geometry["coordinates"]
    kind = geometry["type"]
    depth = {"Point": 0, "MultiPoint": 1, "LineString": 1, "MultiLineString": 2,
             "Polygon": 2}[kind]
    parts = [c] if depth == 0 else [c] if depth == 1 else c
    flat = np.array([p for part in parts for p in ([part] if depth == 0 else part)], float)
    out = transform(flat)
    if not np.isfinite(out).all():
        return None
    moved = out.tolist()
    if depth == 0:
        new: Any = moved[0]
    elif depth == 1:
        new = moved
    else:
        new, k = [], 0
        for part in c:
            new.append(moved[k:k + len(part)])
            k += len(part)
    return {"type": kind, "coordinates": new}


def render_many(items: Sequence[tuple[Report, Any]]) -> str:
    feats: list[dict[str, Any]] = []
    dropped = 0
    transforms = to_wgs84([r for r, _ in items])  # refuses a projected mesh without a CRS
    for (report, mesh), transform in zip(items, transforms, strict=True):
        fs, d = features(report, mesh)
        if transform is not None:
            for f in fs:
                f["geometry"] = _reproject(f["geometry"], transform)
            d += sum(f["geometry"] is None for f in fs)
            fs = [f for f in fs if f["geometry"] is not None]
        feats.extend(fs)
        dropped += d
    doc: dict[str, Any] = {"type": "FeatureCollection"}
    doc["properties"] = {"files": [r.input.path for r, _ in items],
                         "source_crs": [r.input.crs for r, _ in items],
                         "findings_without_geometry": dropped}
    # one feature per line: small files that still diff and grep well
    head = json.dumps(doc, ensure_ascii=False)[:-1]
    body = ",\n".join(json.dumps(f, ensure_ascii=False, allow_nan=False) for f in feats)
    return f'{head}, "features": [\n{body}\n]}}\n'


def render(report: Report, *, mesh: Any = None) -> str:
    return render_many([(report, mesh)])
