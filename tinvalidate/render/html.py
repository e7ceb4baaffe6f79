"""HTML: one self-contained page a person can read top to bottom.

The verdict comes first, then the checks as a table with pass/fail badges (failures first,
findings folded under each), an interactive map of the mesh with the listed defects of each
failing check as a layer of clickable shapes (Leaflet, vendored from npm and inlined; what it
draws is built in ``mapdata``), every histogram and curve the checks put in
``CheckResult.data`` (angle and quality histograms from the geometry layer on log counts with
the failing side in red, ECC/Betti/envelope curves from the filtration layer on integer axes
over elevation), and the inputs and rule set used. Figures are matplotlib PNGs embedded as
base64 data URIs; a Content-Security-Policy forbids every network fetch, so the page renders
the same from a CI artifact, an e-mail attachment or a laptop offline.

``data`` is read defensively: ``{"counts": [...], "edges": [...]}`` (len(edges) ==
len(counts) + 1) is a histogram; a mapping with a ``thresholds`` list and other lists of the
same length is a family of curves over the thresholds. Anything else is shown as JSON.
"""

from __future__ import annotations

import base64
import html
import io
import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .. import units
from ..escape import mathtext, xml_text
from ..report import CheckResult, Report
from .describe import summary_line, where, words

MAX_LISTED = 50
_ORDER = {"error": 0, "fail": 1, "pass": 2, "skipped": 3}
_SEV_COLOR = {"error": "#cf222e", "warning": "#bf8700", "info": "#0969da"}

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0;
color:#1f2328;background:#fff}
main{max-width:1100px;margin:0 auto;padding:0 16px 48px}
.verdict{padding:20px 24px;color:#fff;margin:0 0 16px}
.verdict.PASS{background:#1a7f37}.verdict.FAIL{background:#cf222e}
.verdict h1{margin:0;font-size:40px;letter-spacing:1px}
.verdict p{margin:6px 0 0;font-size:16px}
h2{border-bottom:1px solid #d0d7de;padding-bottom:4px;margin-top:32px}
table{border-collapse:collapse;width:100%;font-size:14px}
th,td{text-align:left;padding:4px 8px;border-bottom:1px solid #eaeef2;vertical-align:top}
th{background:#f6f8fa}
.badge{display:inline-block;min-width:64px;text-align:center;border-radius:10px;
padding:1px 8px;font-size:12px;font-weight:600;color:#fff}
.b-pass{background:#1a7f37}.b-error{background:#cf222e}.b-warning{background:#bf8700}
.b-info{background:#0969da}.b-skipped{background:#8c959f}.b-check-error{background:#8250df}
details{margin:2px 0}summary{cursor:pointer}
code,pre{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:12px}
pre{background:#f6f8fa;padding:8px;overflow:auto}
figure{margin:12px 0}figcaption{font-size:13px;color:#59636e}
img.fig{max-width:100%;height:auto;border:1px solid #eaeef2}
#tv-map{height:640px;border:1px solid #d0d7de;background:#f6f8fa}
.tv-pos{background:rgba(255,255,255,.85);padding:1px 6px;font:12px ui-monospace,monospace}
.leaflet-popup-content{font-size:13px}
.grid{display:flex;flex-wrap:wrap;gap:12px}.grid figure{flex:1 1 460px}
"""

# Marks the page once every embedded figure has decoded (tests read it; harmless otherwise).
SCRIPT = """
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.querySelectorAll('img.fig'));
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.documentElement.setAttribute('data-figures', imgs.length);
  document.documentElement.setAttribute('data-figures-ok', ok);
});
"""

CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; "
       "script-src 'unsafe-inline'")


def _e(x: Any) -> str:
    """Text for HTML: markup escaped, control characters (no meaning in HTML) as \\xNN."""
    return html.escape(xml_text("" if x is None else x))


def _png(fig: Any) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _figure(b64: str, caption: str, fig_id: str) -> str:
    return (f'<figure id="{_e(fig_id)}"><img class="fig" alt="{_e(caption)}" '
            f'src="data:image/png;base64,{b64}"><figcaption>{_e(caption)}</figcaption>'
            "</figure>")


def _badge(c: CheckResult) -> str:
    if c.status == "fail":
        return f'<span class="badge b-{c.severity.value}">{c.severity.value.upper()}</span>'
    if c.status == "error":
        return '<span class="badge b-check-error">CHECK ERROR</span>'
    return f'<span class="badge b-{c.status}">{c.status.upper()}</span>'


# --- data found in CheckResult.data ------------------------------------------------------
def _numeric_list(x: Any) -> np.ndarray | None:
    if not isinstance(x, (list, tuple)) or not x:
        return None
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return None
    return a if a.ndim == 1 else None


def _histogram(d: Any) -> tuple[np.ndarray, np.ndarray] | None:
    if not isinstance(d, dict):
        return None
    counts, edges = _numeric_list(d.get("counts")), _numeric_list(d.get("edges"))
    if counts is None or edges is None or len(edges) != len(counts) + 1:
        return None
    if not (np.isfinite(edges).all() and np.isfinite(counts).all()):
        return None
    return counts, edges


def _curves(d: Any) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
    """Lists as long as ``d["thresholds"]``, top level and one mapping deep (``envelope`` ->
    ``curves`` -> one curve per diagonal rule) as ``parent.key``."""
    if not isinstance(d, dict):
        return None
    t = _numeric_list(d.get("thresholds"))
    if t is None:
        return None
    ys: dict[str, np.ndarray] = {}
    for k, v in d.items():
        if k == "thresholds":
            continue
        if isinstance(v, dict):
            for k2, v2 in v.items():
                a = _numeric_list(v2)
                if a is not None and len(a) == len(t):
                    ys[f"{k}.{k2}"] = a
        else:
            a = _numeric_list(v)
            if a is not None and len(a) == len(t):
                ys[k] = a
    return (t, ys) if ys else None


def data_items(c: CheckResult) -> Iterator[tuple[str, str, Any]]:
    """(kind, key, payload) for each plottable thing in a check's data, top level first."""
    d = c.data
    if _histogram(d):
        yield "hist", "", _histogram(d)
    if _curves(d):
        yield "curves", "", _curves(d)
    for k, v in d.items():
        if _histogram(v):
            yield "hist", k, _histogram(v)
        elif _curves(v):
            yield "curves", k, _curves(v)


def _axis_label(c: CheckResult, key: str) -> str:
    """``measure (unit)`` when the data names them, else the data key or the check name."""
    d = c.data.get(key, c.data) if key else c.data
    measure = d.get("measure") if isinstance(d, dict) else None
    unit = str(d.get("unit") or "").strip() if isinstance(d, dict) else ""
    label = str(measure) if measure else (key if key and key != "histogram" else c.name)
    return f"{label} ({unit})" if unit else label


def failing_side(name: str) -> int:
    """-1 when values below a threshold fail (``min_*``, ``*_min``), +1 above (``max_*``,
    ``*_max``), 0 when the name does not say."""
    parts = name.split("_")
    return -1 if "min" in (parts[0], parts[-1]) else 1 if "max" in (parts[0], parts[-1]) else 0


def hist_figure(c: CheckResult, key: str, counts: np.ndarray, edges: np.ndarray) -> Any:
    """Counts on a log axis (a bin of one beside a bin of a million stays visible); the
    bins on the failing side of each ``min_*``/``max_*`` threshold drawn red, that side
    shaded."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2, 3.2), layout="constrained")
    ax = fig.add_subplot()
    fail = np.zeros(len(counts), bool)
    lo_x, hi_x = float(edges[0]), float(edges[-1])
    for name, v in c.thresholds.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool) and lo_x <= v <= hi_x:
            side = failing_side(name)
            if side < 0:
                fail |= edges[:-1] < v
                ax.axvspan(lo_x, v, color="#ffebe9", zorder=0)
            elif side > 0:
                fail |= edges[1:] > v
                ax.axvspan(v, hi_x, color="#ffebe9", zorder=0)
            ax.axvline(v, color="#cf222e", ls="--", lw=1.2, label=f"{name} = {v:g}")
    ax.bar(edges[:-1], counts, width=np.diff(edges), align="edge", linewidth=0.6,
           color=np.where(fail, "#cf222e", "#54aeff"),
           edgecolor=np.where(fail, "#82071e", "#0969da"), zorder=2)
    if counts.max() > 0:
        ax.set_yscale("log")
        ax.set_ylim(0.5, float(counts.max()) * 2.0)
        ax.set_ylabel("count (log scale)")
    else:
        ax.set_ylabel("count")
    n_fail = int(counts[fail].sum())
    if n_fail:
        ax.plot([], [], "s", color="#cf222e", label=f"failing side: {n_fail} in red bins")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.set_xlim(lo_x, hi_x)
    ax.set_xlabel(_axis_label(c, key))
    ax.set_title(mathtext(f"{c.code} {c.name}" + (f" — {key}" if key else "")), fontsize=10)
    return fig


def _plot_hist(c: CheckResult, key: str, counts: np.ndarray, edges: np.ndarray) -> str:
    return _png(hist_figure(c, key, counts, edges))


# series drawn on a second axis: counts of a different kind than the curves themselves
_SECONDARY = ("width", "outside")
# series that are Euler characteristics or Betti numbers: integers over elevation thresholds
_TOPOLOGICAL = ("chi", "lower", "upper", "main", "anti", "width", "outside")


def _is_ecc(ys: dict[str, np.ndarray]) -> bool:
    return any(k.split(".")[-1] == "chi" or k.split(".")[-1].startswith("beta")
               or k.startswith("curves.") for k in ys) and all(
        k.split(".")[-1] in _TOPOLOGICAL or k.split(".")[-1].startswith("beta")
        or k.startswith("curves.") for k in ys)


def elevation_label(z: str | None) -> str:
    """x label of curves over elevation thresholds: says so when the file stores depth."""
    return "elevation (z = −depth)" if z == "-depth" else "elevation z"


def _integer_axis(ax: Any) -> None:
    """Integer ticks; a flat curve's axis is widened to [mid - 1, mid + 1] so that there
    are integers to tick (matplotlib falls back to fractions on a span below one)."""
    from matplotlib.ticker import MaxNLocator

    lo, hi = ax.get_ylim()
    if hi - lo < 2:
        mid = round((lo + hi) / 2)
        ax.set_ylim(mid - 1.2, mid + 1.2)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))


def curves_figure(c: CheckResult, key: str, t: np.ndarray, ys: dict[str, np.ndarray],
                  z: str | None = None) -> Any:
    """Curves over the thresholds; ``lower``/``upper`` become a shaded envelope band.
    ECC/Betti curves get integer ticks and an elevation axis."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2, 3.2), layout="constrained")
    ax = fig.add_subplot()
    ecc = _is_ecc(ys)
    has_chi = any(k.split(".")[-1] in ("chi", "lower", "upper") or k.startswith("curves.")
                  for k in ys)
    ys = dict(ys)
    if "lower" in ys and "upper" in ys:
        ax.fill_between(t, ys.pop("lower"), ys.pop("upper"), step="post", color="#d0d7de",
                        alpha=0.8, label="envelope")
    second = {k: ys.pop(k) for k in list(ys) if k.split(".")[-1] in _SECONDARY}
    for name, y in ys.items():
        ax.plot(t, y, lw=1.2, label=name, drawstyle="steps-post")
    if second:
        ax2 = ax.twinx()
        for name, y in second.items():
            ax2.plot(t, y, lw=1.0, ls="--", color="#8250df", label=name,
                     drawstyle="steps-post")
        ax2.set_ylabel(", ".join(second), fontsize=8)
        if ecc:
            _integer_axis(ax2)
        h2, l2 = ax2.get_legend_handles_labels()
    else:
        h2, l2 = [], []
    h1, l1 = ax.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7)
    d = c.data.get(key, c.data) if key else c.data
    if ecc:
        _integer_axis(ax)
        ax.set_ylabel("Euler characteristic χ" if has_chi else "Betti number")
        ax.set_xlabel(elevation_label(z))
    else:
        ax.set_xlabel(_axis_label(c, key) if isinstance(d, dict) and d.get("measure")
                      else "threshold")
    ax.set_title(mathtext(f"{c.code} {c.name}" + (f" — {key}" if key else "")), fontsize=10)
    return fig


def _plot_curves(c: CheckResult, key: str, t: np.ndarray, ys: dict[str, np.ndarray],
                 z: str | None = None) -> str:
    return _png(curves_figure(c, key, t, ys, z))


# --- the map -------------------------------------------------------------------------------
_HERE = Path(__file__).parent
_LEAFLET = _HERE / "vendor" / "leaflet"


def _vendored() -> tuple[str, str, str]:
    """Leaflet's JS, CSS and licence as inlined: CSS image ``url()``s (blocked by the CSP,
    not needed with the layer control expanded) and the source-map comment taken out."""
    js = (_LEAFLET / "leaflet.js").read_text(encoding="utf-8")
    js = re.sub(r"\n//# sourceMappingURL=\S*\s*$", "\n", js)
    css = (_LEAFLET / "leaflet.css").read_text(encoding="utf-8")
    css = re.sub(r"[\w-]+\s*:\s*url\([^)]*\)\s*;?", "", css)
    lic = (_LEAFLET / "LICENSE").read_text(encoding="utf-8")
    return js, css, lic


def _script(js: str) -> str:
    return "<script>" + js.replace("</script", "<\\/script") + "</script>"


def _interactive_map(report: Report, mesh: Any) -> str | None:
    """The map section: Leaflet (licence in a comment), the map data as JSON, our script."""
    from .mapdata import map_payload

    payload = map_payload(report, mesh)
    if payload is None:
        return None
    js, css, lic = _vendored()
    data = json.dumps(payload, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    own = (_HERE / "map.js").read_text(encoding="utf-8")
    geo = payload["crs"] == "geographic"
    plane = ("equirectangular longitude/latitude (EPSG:4326 plane), poles at the top and "
             "bottom" if geo else f"the mesh's own plane ({payload['units']})")
    drawn = payload["mesh"]
    note = (f"{drawn['edges_drawn']} of {drawn['edges_total']} edges drawn: the boundary and "
            "the elements around each listed element/node finding in full, a sample of "
            "the rest"
            if drawn["edges_drawn"] < drawn["edges_total"] else "every edge drawn")
    return (f"<style>{css}</style>"
            f"<!-- Leaflet 1.9.4, inlined unmodified except as noted in "
            f"tinvalidate/render/vendor/README.md. Its licence:\n{_e(lic)}-->"
            f"{_script(js)}"
            f'<figure id="map"><div id="tv-map" role="application" '
            f'aria-label="interactive map of the mesh and its findings"></div>'
            f"<figcaption>Mesh and listed findings of each failing check (one layer each; "
            f"click a marker or shape for its labels, value and coordinates) in {_e(plane)}; "
            f"{_e(note)}.</figcaption>"
            "<noscript>The map needs JavaScript.</noscript></figure>"
            f'<script type="application/json" id="tv-map-data">{data}</script>'
            f"{_script(own)}")


def value_maps(report: Report) -> Iterator[tuple[CheckResult, dict]]:
    """Checks whose data holds a gridded value map (``{"x_edges", "y_edges", "max"}``, the
    readiness layer's per-cell maxima of R801 Courant numbers and R803 slope ratios)."""
    for c in report.all_checks():
        d = c.data.get("map") if isinstance(c.data, dict) else None
        if not isinstance(d, dict):
            continue
        xe, ye = _numeric_list(d.get("x_edges")), _numeric_list(d.get("y_edges"))
        grid = d.get("max")
        if xe is None or ye is None or not isinstance(grid, list) or len(grid) != len(ye) - 1:
            continue
        yield c, d


def _plot_value_map(c: CheckResult, d: dict, geographic: bool) -> str:
    from matplotlib.figure import Figure

    xe, ye = np.asarray(d["x_edges"], float), np.asarray(d["y_edges"], float)
    g = np.array([[np.nan if v is None else float(v) for v in row] for row in d["max"]])
    fig = Figure(figsize=(6.4, 5.0), layout="constrained")
    ax = fig.add_subplot()
    pc = ax.pcolormesh(xe, ye, np.ma.masked_invalid(g), cmap="viridis", rasterized=True)
    unit = str(d.get("unit") or "").strip()
    label = f"{d.get('measure', c.name)}" + (f" ({unit})" if unit else "")
    fig.colorbar(pc, ax=ax, shrink=0.8, label=f"{label}, max per cell")
    if geographic:
        lat = float(np.clip(np.mean(ye), -89, 89))
        ax.set_aspect(1.0 / np.cos(np.radians(lat)))
    else:
        ax.set_aspect("equal")
    ax.set_title(f"{c.code} {c.name}: {d.get('of', 'values')}", fontsize=10)
    return _png(fig)


# --- page ----------------------------------------------------------------------------------
def _kv_table(rows: list[tuple[str, Any]]) -> str:
    body = "".join(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>" for k, v in rows)
    return f"<table class='kv'>{body}</table>"


def _check_rows(report: Report, mesh: Any = None) -> str:
    rows = []
    checks = sorted(report.all_checks(), key=lambda c: _ORDER[c.status])
    for c in checks:
        extra = []
        if c.findings:
            n = min(MAX_LISTED, len(c.findings))
            items = "".join(f"<li><code>{_e(where(f, report, mesh, c.code))}</code></li>"
                            for f in c.findings[:n])
            extra.append(f"<details><summary>first {n} of "
                         f"{units.count(c.finding_count, 'finding')}"
                         f"</summary><ul>{items}</ul></details>")
        info = {k: v for k, v in (("thresholds", c.thresholds), ("measured", c.measured),
                                  ("params", c.params)) if v}
        if info:
            extra.append("<details><summary>measured, thresholds, params</summary>"
                         f"<pre>{_e(json.dumps(info, indent=1, default=str))}</pre></details>")
        rows.append(
            f"<tr class='check {c.status}' data-code='{_e(c.code)}'><td>{_badge(c)}</td>"
            f"<td><code>{_e(c.code)}</code></td><td>{_e(c.name)}</td><td>{_e(c.layer)}</td>"
            f"<td>{c.finding_count or ''}</td><td>{_e(words(c.message, report))}"
            f"{''.join(extra)}</td></tr>")
    return ("<table id='checks'><tr><th>status</th><th>code</th><th>name</th><th>layer</th>"
            f"<th>count</th><th>message</th></tr>{''.join(rows)}</table>")


def render(report: Report, *, mesh: Any = None) -> str:
    s, m = report.summary, report.mesh
    parts = [f"<section class='verdict {report.verdict}' id='verdict'>"
             f"<h1>{report.verdict}</h1><p>{_e(summary_line(report))}</p>"
             f"<p>{s.passed} passed · {s.errors} errors · {s.warnings} warnings · "
             f"{s.infos} infos · {s.skipped} skipped · {s.check_errors} check errors</p>"
             "</section>"]
    parts.append("<h2>Mesh</h2>" + _kv_table([
        ("vertices", m.vertices), ("faces", m.faces), ("edges", m.edges),
        ("boundary edges", m.boundary_edges), ("boundary loops", m.boundary_loops),
        ("components", m.components), ("holes", m.holes), ("Euler characteristic", m.chi),
        ("sum of curvature k", m.sum_k),
        ("expected", f"chi={report.expected.chi} components={report.expected.components} "
                     f"holes={report.expected.holes} ({report.expected.source})")]))
    parts.append("<h2>Checks</h2>" + _check_rows(report, mesh))
    figs = []
    if mesh is not None:
        section = _interactive_map(report, mesh)
        if section:
            figs.append(section)
    else:
        figs.append("<p>No mesh was given to the renderer, so there is no map.</p>")
    for c, d in value_maps(report):
        b64 = _plot_value_map(c, d, report.input.coordinates == "geographic")
        figs.append(_figure(b64, f"{c.code} {c.name} map ({d.get('of', 'values')})",
                            f"fig-map-{c.code}"))
    plots = []
    for c in report.all_checks():
        for kind, key, payload in data_items(c):
            b64 = (_plot_hist(c, key, *payload) if kind == "hist"
                   else _plot_curves(c, key, *payload, z=report.input.z))
            label = "histogram" if kind == "hist" else "curves"
            what = key if key and key not in ("histogram", "curves") else ""
            caption = " ".join(x for x in (c.code, c.name, what, label) if x)
            plots.append(_figure(b64, caption, f"fig-{c.code}-{key or kind}"))
    parts.append("<h2>Map</h2>" + "".join(figs))
    if plots:
        parts.append("<h2>Distributions and curves</h2><div class='grid'>"
                     + "".join(plots) + "</div>")
    i, r = report.input, report.rules
    parts.append("<h2>Inputs and rule set</h2>" + _kv_table([
        ("file", i.path), ("format", i.format), ("sha256", i.sha256),
        ("coordinates", i.coordinates), ("coordinates from", i.coordinates_source),
        ("coordinates evidence", i.coordinates_evidence), ("crs", i.crs), ("rules", r.name),
        ("rule file", r.path), ("rule file sha256", r.sha256),
        ("select", ", ".join(r.select) or "—"), ("ignore", ", ".join(r.ignore) or "—"),
        ("tinvalidate", report.tool.version),
        ("total time (s)", report.timings.get("total"))]))
    body = "".join(parts)
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<meta http-equiv='Content-Security-Policy' content=\"{CSP}\">"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>tinvalidate {report.verdict}: {_e(i.path)}</title>"
            f"<style>{CSS}</style><script>{SCRIPT}</script></head>"
            f"<body><main>{body}</main></body></html>\n")
