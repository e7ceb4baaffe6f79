"""Figures 2-8 of the paper, as PNG and SVG, drawn from a protocol run.

Matplotlib is used through ``matplotlib.figure.Figure`` with the Agg canvas (no pyplot, no
display, no global backend switch), and SVGs are made reproducible (fixed hash salt, no
date). A figure whose data a ``--quick`` run did not compute is left out (Fig. 2 needs the
Jacksboro stride-2 ensemble); a panel of a two-panel figure likewise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .tables import DATASET_LABEL, TABLE4_CASES

RULE_STYLE = {"main": ("C0", "-"), "anti": ("C1", "--"), "checkerboard": ("C2", "-."),
              "adaptive": ("C3", ":")}


def _figure(w: float, h: float, **adjust: float) -> Any:
    """A figure on the Agg canvas with fixed margins (a layout engine would triple the cost
    of every save)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(**{"left": 0.11, "right": 0.97, "bottom": 0.11, "top": 0.88,
                           **adjust})
    return fig


def _save(fig: Any, outdir: Path, stem: str) -> list[Path]:
    import matplotlib

    out = []
    with matplotlib.rc_context({"svg.hashsalt": "tinvalidate", "svg.fonttype": "none"}):
        for ext, meta in (("png", {"Software": None}), ("svg", {"Date": None})):
            p = outdir / f"{stem}.{ext}"
            fig.savefig(p, dpi=120, metadata=meta)
            out.append(p)
    return out


def envelope_figure(env: Any, name: str, stride: int, fig_no: int) -> Any:
    """Fig. 2 / 3: (a) the ECCs of the four rules, (b) the envelope width U(h)."""
    fig = _figure(7.0, 5.6, hspace=0.3, top=0.9, bottom=0.09)
    a, b = fig.subplots(2, 1, sharex=True)
    th = env.thresholds
    for rule, chi in env.members.items():
        color, ls = RULE_STYLE.get(rule, ("k", "-"))
        a.plot(th, chi, color=color, ls=ls, lw=1.0, label=rule)
    a.set_ylabel("Euler characteristic χ(K_h)")
    a.legend(fontsize=8, ncol=4)
    a.set_title(f"(a) ECCs under four triangulations: {DATASET_LABEL[name]}, stride {stride}",
                fontsize=9, loc="left")
    b.plot(th, env.width, color="k", lw=1.0)
    i = int(np.argmax(env.width))
    b.plot([th[i]], [env.width[i]], "o", color="C3")
    b.annotate(f"max U = {env.max} at {th[i]:.2f}", (th[i], env.width[i]),
               textcoords="offset points", xytext=(8, -4), fontsize=8)
    b.set_ylabel("U(h)")
    b.set_xlabel("threshold h (source units)")
    b.set_title(f"(b) envelope width, mean {env.mean:.2f}", fontsize=9, loc="left")
    fig.suptitle(f"Figure {fig_no}", fontsize=10)
    return fig


def resolution_figure(res: dict[str, Any]) -> Any:
    """Fig. 4: adaptive ECC / V at strides 1-8 against thresholds normalised to 0..1."""
    names = list(res)
    fig = _figure(4.2 * len(names), 3.6, wspace=0.35, left=0.2 / len(names), bottom=0.14,
                  right=1 - 0.04 / len(names))
    axes = np.atleast_1d(fig.subplots(1, len(names)))
    for ax, name, tag in zip(axes, names, "ab", strict=False):
        r = res[name]
        th = np.asarray(r["thresholds"])
        u = (th - th[0]) / (th[-1] - th[0])
        for s, c in r["curves"].items():
            ax.plot(u, c, lw=1.0, label=f"stride {s}")
        ax.set_xlabel("normalised threshold")
        ax.set_ylabel("χ(K_h) / V")
        ax.set_title(f"({tag}) {DATASET_LABEL[name]}", fontsize=9, loc="left")
        ax.legend(fontsize=8)
    fig.suptitle("Figure 4: resolution sensitivity (adaptive rule)", fontsize=10)
    return fig


def corruption_figure(c: dict[str, Any]) -> Any:
    """Fig. 5: R_chi (the gate's exact T301 residual) against k for the three families."""
    from fractions import Fraction

    fig = _figure(5.2, 4.0, left=0.12, bottom=0.12, top=0.86)
    ax = fig.subplots()
    ks = np.array(c["ks"])
    ax.plot([0, ks.max()], [0, ks.max()], color="0.7", lw=3, label="identity R_χ = k")
    for fam, m, label in (("missing", "o", "deleted interior faces"),
                          ("duplicate", "s", "duplicated faces"),
                          ("orphan", "^", "orphan vertices")):
        r = [float(Fraction(c[fam][str(k)]["residual_exact"])) for k in ks]
        ax.plot(ks, r, m, mfc="none", ms=7, label=label)
    ax.set_xlabel("injected defects k")
    ax.set_ylabel("R_χ")
    ax.legend(fontsize=8)
    ax.set_title("Figure 5: static residual under controlled corruption\n"
                 "(Jacksboro stride 4, main diagonal)", fontsize=9)
    return fig


def topology_geometry_figure(t4: dict[str, Any]) -> Any:
    """Fig. 6: R_chi and min angle of the Table 4 cases side by side."""
    from fractions import Fraction

    fig = _figure(8.0, 3.4, left=0.2, right=0.9, wspace=0.1, bottom=0.15,
                  top=0.82)
    a, b = fig.subplots(1, 2, sharey=True)
    labels = [lab for _, lab in TABLE4_CASES]
    y = np.arange(len(labels))
    r = [float(Fraction(t4[k]["residual_exact"])) for k, _ in TABLE4_CASES]
    ang = [t4[k]["min_angle"] for k, _ in TABLE4_CASES]
    a.barh(y, r, color=["C3" if v else "C0" for v in r])
    a.set_yticks(y, labels, fontsize=8)
    a.invert_yaxis()
    a.set_xlabel("R_χ (topology)")
    a.set_title("(a) topology: T301", fontsize=9, loc="left")
    base = t4["baseline"]["min_angle"]
    b.barh(y, ang, color=["C3" if v < base - 1e-6 else "C0" for v in ang])
    b.set_xlabel("minimum plan-view angle (deg)")
    b.set_title("(b) geometry: G401", fontsize=9, loc="left")
    for yi, v in zip(y, ang, strict=True):
        b.annotate(f"{v:.4f}", (v, yi), textcoords="offset points", xytext=(3, -3),
                   fontsize=7)
    fig.suptitle("Figure 6: topology and geometry checks fail on different defects",
                 fontsize=10)
    return fig


def delta_k_figure(loc: dict[str, Any], raster: tuple[np.ndarray, np.ndarray, np.ndarray],
                   stride: int) -> Any:
    """Fig. 7: map of delta k (T305 findings) for the 10 removed faces, over the terrain."""
    from matplotlib.patches import Polygon

    z, x, y = raster
    mesh = loc["mesh"]
    fig = _figure(7.0, 5.6, right=0.98, top=0.92)
    ax = fig.subplots()
    zs = np.asarray(z, np.float64)[::stride, ::stride]
    xs, ys = np.asarray(x)[::stride], np.asarray(y)[::stride]
    ax.imshow(zs, extent=(xs[0], xs[-1], ys[-1], ys[0]) if ys[0] > ys[-1] else
              (xs[0], xs[-1], ys[0], ys[-1]), origin="upper" if ys[0] > ys[-1] else "lower",
              cmap="Greys", alpha=0.45, aspect="auto")
    v = mesh.vertices
    for f in loc["removed"]:
        ax.add_patch(Polygon(v[mesh.faces[f], :2], closed=True, fc="gold", ec="k",
                             lw=0.6, zorder=2))
    sc = ax.scatter(v[loc["vertices"], 0], v[loc["vertices"], 1], c=loc["delta"], s=28,
                    cmap="coolwarm", vmin=-1 / 3, vmax=1 / 3, edgecolors="k", linewidths=0.3,
                    zorder=3)
    cb = fig.colorbar(sc, ax=ax, shrink=0.8)
    cb.set_label("Δκ_χ(v)")
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    total = float(np.sum(loc["delta"]))
    ax.set_title(f"Figure 7: Δκ_χ for 10 removed faces (Jacksboro stride {stride}): "
                 f"{len(loc['vertices'])} vertices, sum {total:.0f}", fontsize=9)
    return fig


def raster_figure(ras: dict[str, Any], strides: dict[str, int]) -> Any:
    """Fig. 8: adaptive TIN ECC and the raster 4- and 8-neighbour ECCs."""
    names = list(ras)
    fig = _figure(4.4 * len(names), 3.6, wspace=0.3, left=0.2 / len(names), bottom=0.14,
                  right=1 - 0.04 / len(names))
    axes = np.atleast_1d(fig.subplots(1, len(names)))
    for ax, name, tag in zip(axes, names, "ab", strict=False):
        r = ras[name]
        ax.plot(r["thresholds"], r["tin"], color="k", lw=1.1, label="adaptive TIN")
        ax.plot(r["thresholds"], r["raster4"], color="C0", ls="--", lw=1.0,
                label="raster 4-neighbour")
        ax.plot(r["thresholds"], r["raster8"], color="C1", ls="-.", lw=1.0,
                label="raster 8-neighbour")
        ax.set_xlabel("threshold h (source units)")
        ax.set_ylabel("Euler characteristic")
        ax.set_title(f"({tag}) {DATASET_LABEL[name]}, stride {strides[name]}", fontsize=9,
                     loc="left")
        ax.legend(fontsize=8)
    fig.suptitle("Figure 8: TIN against raster connectivity", fontsize=10)
    return fig


def write_figures(run: Any, rasters: dict[str, Any], outdir: Path) -> dict[str, list[Path]]:
    """Every figure the run has data for: ``{stem: [png, svg]}``."""
    from .protocol import ANALYSIS_STRIDE, CORRUPTION_BASE

    r, cv = run.results, run.curves
    figs: dict[str, Any] = {}
    env = cv.get("envelope", {})
    if "jacksboro" in env:
        figs["fig2_jacksboro_envelope"] = envelope_figure(env["jacksboro"], "jacksboro",
                                                          ANALYSIS_STRIDE["jacksboro"], 2)
    if "topobathy" in env:
        figs["fig3_topobathy_envelope"] = envelope_figure(env["topobathy"], "topobathy",
                                                          ANALYSIS_STRIDE["topobathy"], 3)
    if cv.get("resolution"):
        figs["fig4_resolution"] = resolution_figure(cv["resolution"])
    figs["fig5_corruption"] = corruption_figure(r["4.5"])
    figs["fig6_topology_geometry"] = topology_geometry_figure(r["4.6"]["table4"])
    figs["fig7_delta_k_map"] = delta_k_figure(cv["localisation"], rasters[CORRUPTION_BASE[0]],
                                              CORRUPTION_BASE[1])
    if cv.get("raster"):
        figs["fig8_raster"] = raster_figure(cv["raster"], ANALYSIS_STRIDE)
    return {stem: _save(fig, outdir, stem) for stem, fig in figs.items()}
