"""``report.md``: every value the paper prints beside the value this run computed.

The comparison itself is :func:`compare` (used by the command's summary and exit status);
the conventions the paper leaves implicit are written out here, once, so a reader can see
exactly what was pinned.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .. import __version__
from .paper import PRINTED, agrees, at_precision, lookup

CONVENTIONS = [
    "Inputs: matplotlib's bundled `jacksboro_fault_dem.npz` and `topobathy.npz`, read with "
    "`tinvalidate.samples.sample_raster`.",
    "Jacksboro plan coordinates: `linspace(xmin, xmax, 403)` and `linspace(ymin, ymax, 344)`; "
    "the file's `ymin` is the north edge, so row 0 is north. Topobathy: its own longitude "
    "and latitude vectors (longitudes 234..238, shown here as -125.98..-122.02).",
    "Striding: `z[::s, ::s]` and `x[::s]`, `y[::s]` before triangulation.",
    "Diagonals (`tinvalidate.triangulate`): main = top-left to bottom-right; checkerboard: "
    "cells with even row + column take the main diagonal; adaptive: the diagonal whose two "
    "endpoints differ less in elevation, ties to main.",
    "Plan-view geometry (G401 min angle, G402 q = 4√3 A / (a² + b² + c²)): geographic "
    "coordinates, equirectangular frame at the mean latitude of the vertices actually used "
    "(after striding; orphan vertices are not used), R = 6371008.8 m, elevation ignored.",
    "Expected topology: a disk, chi = 1, for every mesh (also the corrupted ones: R_chi is "
    "measured against the intended topology).",
    "Static residual: the gate's T301 sums 6 k(v) = 6 - 3 d(v) + 2 t(v) in integers, so "
    "its R_chi is exact (a fraction). The paper's float residual is also computed, the "
    "paper's way: k(v) = 1 - d/2 + t/3 in float64, summed with `np.sum` (see below).",
    "Envelope, pairwise MAD, local-curvature and raster comparisons: Jacksboro at stride 2, "
    "topobathy at stride 1; 401 evenly spaced thresholds over the analysed (strided) "
    "array's own min..max; sublevel sets z <= h (inclusive). The location of the envelope "
    "maximum is the first threshold where it is reached.",
    "Resolution curves (Table 3): the adaptive rule at strides 1, 2, 4, 8 on one common set "
    "of 401 thresholds over the full unstrided range; curves chi/V; RMSE and MAE against "
    "stride 1, times 10^4.",
    "Raster ECCs: 4-neighbour foreground (cells born at the max of their pixels) and "
    "8-neighbour foreground (closed pixel squares), as `skimage.measure.euler_number` with "
    "connectivity 1 and 2; the TIN curve is the adaptive rule's ECC at the same thresholds.",
    "Corruption base: Jacksboro stride 4, main diagonal (8686 vertices, 17000 faces, 8500 "
    "cells). Missing / duplicated facets and orphans use the same faces: pairwise "
    "vertex-disjoint faces with three interior vertices, in the order of "
    "`numpy.random.default_rng(SEED).permutation`, the first k for each k (nested sets). "
    "Orphans sit at those faces' centroids. Duplicates are exact copies appended.",
    "Diagonal flips: the same grid with the anti rule (every one of the 8500 cells takes the "
    "other diagonal; counted from the rules and from the changed edges).",
    "Sliver: the central interior vertex (row {row}, column {col} of the stride-4 grid, "
    "vertex {index}) moved to east neighbour + 0.01 × (vertex − neighbour), plan coordinates "
    "only. On this regular "
    "grid every cell has the same plan shape in the mean-latitude frame, so any interior "
    "vertex gives the same angles.",
    "Localisation: T305 with the baseline as `--reference` and the 10-missing-facet mesh as "
    "the mesh.",
    "Agreement: a computed value agrees when it prints as the paper's value at the paper's "
    "precision (its decimals, or significant digits in scientific notation; integers as "
    "integers up to 1e-9 relative; 1/3 as a fraction).",
]

FLOAT_NOTE = """\
The paper reports the largest static residual over its 32 valid meshes as 1.74×10^-11
(Jacksboro) and 1.33×10^-12 (topobathy), and 1.11×10^-16 for the stride-4 baseline. Those
are floating-point artefacts, not topology: summing k(v) = 1 - d(v)/2 + t(v)/3 in float64,
the way the paper does, reproduces them exactly (column *float*). The term t/3 is rounded
whenever t is not a multiple of 3. With the main or anti diagonal every interior vertex has
d = t = 6 (k = 0 exactly) and only a few boundary terms are rounded, hence 1.11e-16; the
checkerboard rule makes every interior vertex d = t = 4 or d = t = 8 (k = ±1/3, each
rounded), and 138,632 such terms accumulate 1.74e-11. tinvalidate's T301 sums
6 k(v) = 6 - 3 d + 2 t in integers (int64) and divides once, as a fraction, so its residual
is exactly 0 on every valid mesh (column *exact*) and exactly k on the corrupted ones: the
gate does not need a tolerance, and a residual of 1e-11 could never hide a defect."""


HEADINGS = {"3.1": "Section 3.1: the data", "4.1": "Section 4.1: static invariance",
            "Table 1": "Table 1: full-resolution static statistics (main diagonal)",
            "4.2": "Section 4.2 and Table 2: local curvature sensitivity",
            "4.3": "Section 4.3 and Table 2: triangulation envelopes",
            "Table 3": "Section 4.4 and Table 3: resolution sensitivity",
            "4.5": "Section 4.5: controlled corruption",
            "Table 4": "Sections 4.5-4.6 and Table 4: controlled-quality cases (stride-4 "
                       "Jacksboro)",
            "4.7": "Section 4.7: localisation with a reference mesh",
            "4.8": "Section 4.8: raster connectivity"}


def conventions(results: dict[str, Any]) -> list[str]:
    """The pinned conventions, with this run's sliver vertex filled in."""
    sv = results.get("4.6", {}).get("sliver_vertex", {"row": "?", "col": "?", "index": "?"})
    return [c.format(**sv) for c in CONVENTIONS]


def compare(results: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per printed value: the computed value, its rounding, agreement (None when
    this run did not compute it)."""
    rows = []
    quick = results.get("mode") == "quick"
    for p in PRINTED:
        v = None if (quick and p.needs_full) else lookup(results, p.path)
        ex = lookup(results, p.exact_path) if p.exact_path else None
        rows.append({"section": p.section, "label": p.label, "path": p.path,
                     "paper": p.printed, "value": v, "exact": ex,
                     "rounded": None if v is None else at_precision(v, p.printed),
                     "agrees": None if v is None else agrees(v, p.printed)})
    return rows


def _full(v: Any) -> str:
    if v is None:
        return ""
    return repr(v) if isinstance(v, float) else str(v)


def render(results: dict[str, Any], outputs: dict[str, list[str]], elapsed: float) -> str:
    rows = compare(results)
    done = [r for r in rows if r["agrees"] is not None]
    bad = [r for r in done if not r["agrees"]]
    mode = results.get("mode", "full")
    lines = [
        "# Reproduction of the paper's numbers",
        "",
        "*Topology-Aware Quality Control of Triangulated Terrain Models Using Local Euler "
        "Curvature and Elevation-Filtration Curves*, sections 3.1 and 4.1–4.8, Tables 1–4, "
        "regenerated by `tinvalidate reproduce` "
        f"(tinvalidate {__version__}, {mode} run, {elapsed:.1f} s).",
        "",
        f"**{len(done) - len(bad)} of {len(done)} printed values agree** at the paper's "
        "precision" + (f"; {len(rows) - len(done)} were not computed in this --quick run."
                       if len(done) < len(rows) else "."),
        "",
    ]
    if bad:
        lines += ["Disagreements:", ""]
        lines += [f"- {r['section']} {r['label']}: paper {r['paper']}, computed "
                  f"{r['rounded']} ({_full(r['value'])})" for r in bad]
        lines.append("")
    lines += ["## Conventions", "", "The paper leaves these implicit; this run pins them:", ""]
    lines += [f"- {c}" for c in conventions(results)]
    seed = results.get("4.5", {}).get("seed")
    if seed is not None:
        lines += ["", f"SEED = {seed}."]
    lines += ["", "## Exact and floating-point residuals", "", FLOAT_NOTE, "",
              "| data set | stride | rule | chi | sum k (exact) | R_chi exact | R_chi float |",
              "| --- | ---: | --- | ---: | ---: | ---: | ---: |"]
    for m in results["4.1"]["meshes"]:
        lines.append(f"| {m['dataset']} | {m['stride']} | {m['rule']} | {m['chi']} | "
                     f"{m['sum_k']} | {m['residual_exact']} | {m['residual_float']:.3g} |")
    lines += ["", "## Values, section by section", ""]
    sections: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        sections.setdefault(r["section"], []).append(r)
    order = [s for s in HEADINGS if s in sections] + [s for s in sections if s not in HEADINGS]
    for sec in order:
        lines += [f"### {HEADINGS.get(sec, sec)}", "",
                  "| quantity | paper | computed | full value | exact (gate) | agrees |",
                  "| --- | ---: | ---: | ---: | ---: | :---: |"]
        for r in sections[sec]:
            if r["agrees"] is None:
                lines.append(f"| {r['label']} | {r['paper']} | not computed (--quick) | | | |")
                continue
            lines.append(f"| {r['label']} | {r['paper']} | {r['rounded']} | {_full(r['value'])}"
                         f" | {_full(r['exact'])} | {'yes' if r['agrees'] else '**no**'} |")
        lines.append("")
    lines += ["## Outputs", ""]
    for kind, paths in outputs.items():
        lines.append(f"- {kind}: " + ", ".join(f"`{p}`" for p in paths))
    lines.append("")
    return "\n".join(lines)


def write_report(results: dict[str, Any], outputs: dict[str, list[str]], elapsed: float,
                 path: Path) -> Path:
    path.write_text(render(results, outputs, elapsed), encoding="utf-8")
    return path
