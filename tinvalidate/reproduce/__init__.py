"""``tinvalidate reproduce``: the paper's experiments, tables and figures from the sample data.

A method is trusted when its numbers can be regenerated. This package runs the paper's
protocol (sections 3.2-3.8) through the library's public API and writes Tables 1-4 as CSV,
``results.json`` with every number of sections 4.1-4.8, Figures 2-8 (PNG and SVG) and a
``report.md`` that puts each computed value beside the value the paper prints.

Modules: ``protocol`` (the stages), ``corrupt`` (the controlled defects), ``paper`` (the
printed values, typed from the paper), ``tables``, ``figures``, ``report``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .protocol import STAGES, Plan, Protocol

OUTPUT_STAGES = (("tables", "writing tables and results.json"), ("figures", "drawing figures"),
                 ("report", "writing report.md"))
ALL_STAGES = tuple(label for _, label in STAGES) + tuple(label for _, label in OUTPUT_STAGES)


@dataclass
class Reproduction:
    """What a run wrote and how it compares with the paper."""

    outdir: Path
    results: dict[str, Any]
    comparison: list[dict[str, Any]]
    outputs: dict[str, list[str]]
    elapsed: float

    @property
    def compared(self) -> int:
        return sum(r["agrees"] is not None for r in self.comparison)

    @property
    def disagreements(self) -> list[dict[str, Any]]:
        return [r for r in self.comparison if r["agrees"] is False]


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def reproduce(outdir: str | Path, quick: bool = False,
              progress: Callable[[str], None] | None = None) -> Reproduction:
    """Run the protocol and write every output into ``outdir`` (created if needed)."""
    from .. import __version__
    from .figures import write_figures
    from .report import compare, conventions, write_report
    from .tables import write_tables

    t0 = time.perf_counter()
    step = progress or (lambda _s: None)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    proto = Protocol(Plan(quick), step)
    run = proto.execute()
    results = run.results
    step(OUTPUT_STAGES[0][1])
    t = time.perf_counter()
    tables = write_tables(results, out)
    outputs: dict[str, list[str]] = {"tables": [p.name for p in tables]}
    step(OUTPUT_STAGES[1][1])
    run.timings["tables"] = round(time.perf_counter() - t, 4)
    t = time.perf_counter()
    figs = write_figures(run, proto.rasters, out)
    run.timings["figures"] = round(time.perf_counter() - t, 4)
    outputs["figures"] = [p.name for ps in figs.values() for p in ps]
    outputs["data"] = ["results.json"]
    step(OUTPUT_STAGES[2][1])
    comparison = compare(results)
    elapsed = time.perf_counter() - t0
    results["tinvalidate_version"] = __version__
    results["conventions"] = conventions(results)
    results["timings"] = {**run.timings, "total": round(elapsed, 4)}
    results["paper_comparison"] = [{k: r[k] for k in ("section", "label", "path", "paper",
                                                      "rounded", "agrees")}
                                   for r in comparison]
    with open(out / "results.json", "w", encoding="utf-8") as fh:
        json.dump(results, fh, indent=1, default=_json_default)
        fh.write("\n")
    write_report(results, outputs, elapsed, out / "report.md")
    outputs["report"] = ["report.md"]
    return Reproduction(out, results, comparison, outputs, elapsed)


__all__ = ["ALL_STAGES", "Reproduction", "reproduce"]
