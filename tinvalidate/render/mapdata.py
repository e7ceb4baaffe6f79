"""What the HTML report's interactive map draws: the mesh as line segments and the listed
findings as clickable shapes, in the map's plane, ready to be put into the page as JSON.

Two planes. A projected (or unknown) mesh is drawn in its own units, offset by the centre
of its extent so that float32 keeps sub-unit detail. A geographic mesh is drawn in
equirectangular lon/lat (both poles on the map as its top and bottom edges), with the
longitudes put in one 360° window that starts in the widest gap of the mesh's longitudes
(so a Pacific grid is not cut in two), and every segment or element that crosses the window's
seam drawn short, once on each side, never as a streak across the map. A pole node has no
longitude: an edge to it is drawn along the other end's meridian, an element around it as
the band up to the pole's latitude.

Big meshes are decimated to a budget of segments so that the page stays small and opens fast:
the boundary and the elements within two rings of each listed element or node finding are
drawn in full, the remaining interior edges as a deterministic random sample (the drawn and
total counts are shown). A 1M-face grid TIN gives a 6.8 MB page, a 10M-face one a 6.6 MB map
payload (benchmarks/bench_html_map.py); a long coastline adds at most 6.4 MB of boundary.
"""

from __future__ import annotations

import base64
import html
from typing import Any

import numpy as np

from .. import units
from ..report import CheckResult, Finding, Report

MAX_INTERIOR_SEGMENTS = 300_000  # sampled interior edges drawn for a big mesh
MAX_BOUNDARY_SEGMENTS = 300_000  # boundary edges drawn in full up to this many
MAX_POINTS = 20_000  # nodes drawn when the mesh has no usable element
NEAR_FINDING_RINGS = 2  # rings of elements drawn in full around each listed finding
POLE_LAT = 90.0 - 1e-5  # a node within ~1 m of a pole is on it (its longitude is noise)
PALETTE = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6",
           "#9a6324", "#800000", "#469990", "#000075", "#808000")
# model formats whose manuals say element and node (generic surface formats say face, vertex)
MODEL_FORMATS = ("fort.14", "14", "gr3", "grd", "2dm", "adcirc", "schism")


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


class Plane:
    """Maps file (x, y) to the map's (x, y); geographic: a lon window without a seam inside
    the mesh where it has a gap, projected: offsets from the extent's centre."""

    def __init__(self, xy: np.ndarray, geographic: bool):
        self.geographic = geographic
        ok = np.isfinite(xy).all(axis=1)
        good = xy[ok]
        if geographic:
            self.origin = (0.0, 0.0)
            self.cut = -180.0
            lon = np.unique(np.round(((good[:, 0] + 180.0) % 360.0) - 180.0, 6))
            if len(lon) > 1:
                gaps = np.append(np.diff(lon), lon[0] + 360.0 - lon[-1])
                i = int(np.argmax(gaps))
                if i < len(lon) - 1 and gaps[i] > 30.0:  # a regional grid across ±180
                    cut = float(lon[i] + gaps[i] / 2.0)
                    self.cut = cut - 360.0 if cut > 0 else cut
        elif len(good):
            lo, hi = good.min(axis=0), good.max(axis=0)
            self.origin = (float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2))
        else:
            self.origin = (0.0, 0.0)

    def points(self, xy: np.ndarray) -> np.ndarray:
        """Map coordinates of points (no wrap-around copies)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.geographic:
            lon = ((xy[:, 0] - self.cut) % 360.0) + self.cut
            return np.column_stack([lon, np.clip(xy[:, 1], -90.0, 90.0)])
        return xy - np.asarray(self.origin)

    def segments(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(n, 4) map segments x0, y0, x1, y1; geographic ones crossing the seam twice."""
        pa, pb = self.points(a), self.points(b)
        if not self.geographic or not len(pa):
            return np.column_stack([pa, pb])
        pole_a, pole_b = np.abs(pa[:, 1]) >= POLE_LAT, np.abs(pb[:, 1]) >= POLE_LAT
        pa[pole_a, 0] = pb[pole_a, 0]  # an edge to a pole runs along the meridian
        pb[pole_b & ~pole_a, 0] = pa[pole_b & ~pole_a, 0]
        keep = ~(pole_a & pole_b)
        pa, pb = pa[keep], pb[keep]
        pb[:, 0] -= 360.0 * np.round((pb[:, 0] - pa[:, 0]) / 360.0)  # the short way round
        seg = np.column_stack([pa, pb])
        over = pb[:, 0] >= self.cut + 360.0
        under = pb[:, 0] < self.cut
        copies = [seg, seg[over] - [360.0, 0, 360.0, 0], seg[under] + [360.0, 0, 360.0, 0]]
        return np.vstack(copies)

    def rings(self, coords: list[list[float]], closed: bool) -> list[list[list[float]]]:
        """One element's outline in map coordinates ([lat, lng] pairs, Leaflet's order),
        as one ring or, across the seam, one copy on each side."""
        p = self.points(np.asarray(coords, dtype=float))
        if not self.geographic:
            return [p[:, ::-1].tolist()]
        pole = np.abs(p[:, 1]) >= POLE_LAT
        if pole.all():
            return []
        out: list[list[float]] = []
        n = len(p)
        for i in range(n):  # a pole corner becomes the band between its neighbours' meridians
            if pole[i]:
                for j in ((i - 1) % n, (i + 1) % n) if closed else (i - 1, i + 1):
                    if 0 <= j < n and not pole[j]:
                        out.append([p[j, 0], p[i, 1]])
            else:
                out.append([p[i, 0], p[i, 1]])
        q = np.asarray(out, dtype=float)
        q[1:, 0] = q[0, 0] + np.cumsum((np.diff(q[:, 0]) + 180.0) % 360.0 - 180.0)
        turn = np.array([360.0, 0.0])
        rings = [q]
        if q[:, 0].max() >= self.cut + 360.0:
            rings.append(q - turn)
        if q[:, 0].min() < self.cut:
            rings.append(q + turn)
        return [r[:, ::-1].tolist() for r in rings]


def _unique_edges(faces: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges of the faces and how many faces use each."""
    a = faces.astype(np.int64, copy=False)
    b = np.roll(a, -1, axis=1)
    keys = (np.minimum(a, b) * n + np.maximum(a, b)).ravel()
    keys.sort()  # one sort of int64 keys: cheaper than np.unique on pairs
    if not len(keys):
        return np.zeros((0, 2), np.int64), np.zeros(0, np.int64)
    start = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    counts = np.diff(np.r_[start, len(keys)])
    keys = keys[start]
    return np.column_stack([keys // n, keys % n]), counts


def _near_findings(faces: np.ndarray, report: Report, n: int) -> np.ndarray:
    """Faces within NEAR_FINDING_RINGS rings of the listed face and vertex findings (edge
    and loop findings name edges by the analysis' own numbering, not kept here)."""
    seed = np.zeros(n, bool)
    for c in report.all_checks():
        for fd in c.findings:
            if fd.kind == "face" and 0 <= fd.index < len(faces):
                seed[faces[fd.index]] = True
            elif fd.kind == "vertex" and 0 <= fd.index < n:
                seed[fd.index] = True
    near = np.zeros(len(faces), bool)
    for _ in range(NEAR_FINDING_RINGS):
        if not seed.any():
            break
        near |= seed[faces].any(axis=1)
        seed[faces[near]] = True
    return near


def mesh_layer(mesh: Any, report: Report, plane: Plane,
               max_interior: int = MAX_INTERIOR_SEGMENTS) -> dict[str, Any]:
    """The mesh as base64 float32 segments: boundary, and interior (sampled when big)."""
    v = np.asarray(mesh.vertices, dtype=float)
    f = np.asarray(mesh.faces)
    n = len(v)
    ok_v = np.isfinite(v[:, :2]).all(axis=1) if n else np.zeros(0, bool)
    if len(f):
        f = f[(f >= 0).all(axis=1) & (f < n).all(axis=1)]
        f = f[ok_v[f].all(axis=1)]
    out: dict[str, Any] = {"edges_total": 0, "edges_drawn": 0, "boundary": "", "interior": "",
                           "points": ""}
    if not len(f):  # nothing to join: the nodes, a sample of them when there are many
        pts = v[ok_v, :2]
        if len(pts) > MAX_POINTS:
            pts = pts[np.sort(np.random.default_rng(0).choice(len(pts), MAX_POINTS,
                                                              replace=False))]
        out["points"] = _b64(plane.points(pts))
        return out
    edges, counts = _unique_edges(f, n)
    bnd = edges[counts == 1]
    if len(bnd) > MAX_BOUNDARY_SEGMENTS:
        bnd = bnd[np.random.default_rng(1).choice(len(bnd), MAX_BOUNDARY_SEGMENTS,
                                                  replace=False)]
    inner = edges[counts != 1]
    if len(inner) > max_interior:
        near = _near_findings(f, report, n)
        must, _ = _unique_edges(f[near], n) if near.any() else (np.zeros((0, 2), int), 0)
        pick = np.random.default_rng(0).choice(len(inner), max_interior, replace=False)
        inner = np.unique(np.vstack([inner[np.sort(pick)], must]), axis=0)
    xy = v[:, :2]
    out.update(edges_total=len(edges), edges_drawn=len(bnd) + len(inner),
               boundary=_b64(plane.segments(xy[bnd[:, 0]], xy[bnd[:, 1]])),
               interior=_b64(plane.segments(xy[inner[:, 0]], xy[inner[:, 1]])))
    return out


# --- findings ------------------------------------------------------------------------------
def words(fmt: str | None) -> dict[str, str]:
    """What a modeller calls each finding kind in this input's format."""
    model = str(fmt or "").lower() in MODEL_FORMATS
    return {"face": "element" if model else "face", "vertex": "node" if model else "vertex",
            "vertices": "nodes" if model else "vertices", "edge": "edge",
            "loop": "boundary loop", "mesh": "mesh"}


def unit_of(c: CheckResult) -> str:
    """The unit of a check's finding values, where its data or findings name one."""
    for d in (c.data, *(v for v in c.data.values() if isinstance(v, dict))):
        if isinstance(d, dict) and str(d.get("unit") or "").strip():
            return str(d["unit"]).strip()
    return ""


def fmt_value(v: Any, unit: str, code: str | None = None, geographic: bool = False) -> str:
    """A finding's value as every renderer writes it (``units.value``); a check the table
    does not know (a plugin) by the unit its data names."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    if code in units.VALUES:
        return units.value(code, v, geographic)
    if isinstance(v, int):
        return f"{v}{' ' + unit if unit else ''}"
    if unit in ("deg", "°"):
        return units.angle(v)
    return units.sig(v) + (f" {unit}" if unit else "")


def _coord_text(p: list[float | None], geographic: bool) -> str:
    if None in p:
        return ""
    x, y = (units.coordinate(float(c), geographic) for c in p[:2])  # type: ignore[arg-type]
    return f"lon {x}°, lat {y}°" if geographic else f"x {x}, y {y}"


def popup_html(c: CheckResult, fd: Finding, w: dict[str, str], unit: str,
               geographic: bool, at: list[float] | None) -> str:
    """Check, the finding's own label and nodes, value with unit, where it is (``at``: the
    marker's file coordinates) and, for an element or edge, its corners' coordinates."""
    e = html.escape
    kind = w.get(fd.kind, fd.kind)
    label = fd.label if fd.label is not None else fd.index
    rows = [f"<b>{e(c.code)} {e(c.name)}</b> <i>{e(c.severity.value)}</i>",
            f"<span class='tv-label'>{e(kind)} {e(str(label))}</span>"]
    if fd.vertices and fd.kind != "vertex":
        rows.append(f"{e(w['vertices'])} {e(', '.join(map(str, fd.vertices[:12])))}"
                    + (" …" if len(fd.vertices) > 12 else ""))
    if fd.value is not None:
        rows.append(f"value {e(fmt_value(fd.value, unit, c.code, geographic))}")
    if at is not None:
        rows.append("at " + e(_coord_text(at, geographic)))
    if fd.kind in ("face", "edge") and fd.coordinates:
        rows.append("corners: " + "; ".join(e(_coord_text(p, geographic))
                                            for p in fd.coordinates[:4]))
    if fd.note:
        rows.append(e(fd.note))
    return "<br>".join(rows)


def _css_word(code: str) -> str:
    """A check code as a CSS class word (plugin codes are free text)."""
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in code)


def marker_at(fd: Finding, coords: list[list[float | None]],
              shapes: list[list[list[float]]], plane: Plane) -> np.ndarray | None:
    """Where a finding's marker goes, in map coordinates. On a geographic plane an element,
    edge or loop is marked at the mean of its unwrapped outline (a plain mean of longitudes
    across the antimeridian lands on the far side of the globe), else at its location."""
    if plane.geographic and shapes and fd.kind in ("face", "edge", "loop"):
        ring = np.asarray(shapes[0], dtype=float)  # [lat, lng]
        return plane.points(ring.mean(axis=0)[::-1].reshape(1, 2))[0]
    if fd.location and None not in fd.location:
        return plane.points(np.asarray([fd.location], dtype=float))[0]
    if coords:
        return plane.points(np.asarray([coords[0]], dtype=float))[0]
    if shapes:
        return np.asarray(shapes[0][0], dtype=float)[::-1]
    return None


def finding_layers(report: Report, plane: Plane, loops: Any) -> list[dict[str, Any]]:
    """One layer per failing check with located findings: a marker per finding at its
    location and the element's own shape (element, edge, loop), each with a popup."""
    geographic = plane.geographic
    w = words(report.input.format)
    layers = []
    failing = [c for c in report.all_checks() if c.status == "fail" and c.findings]
    for i, c in enumerate(failing):
        unit = unit_of(c)
        items = []
        for fd in c.findings:
            coords = [p for p in fd.coordinates if None not in p]
            shapes: list[list[list[float]]] = []
            closed = fd.kind == "face" and len(coords) >= 3
            if closed or (fd.kind == "edge" and len(coords) == 2):
                shapes = plane.rings(coords, closed)
            elif fd.kind == "loop":
                for walk in loops.walks(fd.index) or []:
                    shapes.extend(plane.rings(walk, False))
            at = marker_at(fd, coords, shapes, plane)
            if at is None and not shapes:
                continue
            item: dict[str, Any] = {"shapes": shapes, "closed": closed}
            file_at = None
            if at is not None:
                item["at"] = [float(at[1]), float(at[0])]
                file_at = [float(at[0]) + plane.origin[0], float(at[1]) + plane.origin[1]]
                if geographic:
                    file_at[0] = (file_at[0] + 180.0) % 360.0 - 180.0
            item["popup"] = popup_html(c, fd, w, unit, geographic, file_at)
            items.append(item)
        if items:
            layers.append({"code": _css_word(c.code), "title": html.escape(f"{c.code} {c.name}"),
                           "severity": c.severity.value,
                           "count": c.finding_count, "listed": len(items),
                           "color": PALETTE[i % len(PALETTE)], "items": items})
    return layers


def map_payload(report: Report, mesh: Any) -> dict[str, Any] | None:
    """Everything the page's map script needs, or None when there is nothing to draw."""
    v = np.asarray(mesh.vertices, dtype=float)
    if not len(v):
        return None
    from .geojson import LoopGeometry

    geographic = report.input.coordinates == "geographic"
    plane = Plane(v[:, :2], geographic)
    ok = np.isfinite(v[:, :2]).all(axis=1)
    if not ok.any():
        return None
    p = plane.points(v[ok, :2])
    lo, hi = p.min(axis=0), p.max(axis=0)
    if geographic:
        lo[1], hi[1] = max(lo[1], -90.0), min(hi[1], 90.0)
    return {"crs": "geographic" if geographic else "simple",
            "origin": list(plane.origin),
            "bounds": [[float(lo[1]), float(lo[0])], [float(hi[1]), float(hi[0])]],
            "units": "degrees" if geographic else (report.input.crs or "mesh units"),
            "mesh": mesh_layer(mesh, report, plane),
            "layers": finding_layers(report, plane, LoopGeometry(mesh)),
            "faces": len(mesh.faces),
            "words": words(report.input.format)}
