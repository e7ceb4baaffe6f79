"""JSON: the pydantic report itself, deterministic apart from ``timings``."""

from __future__ import annotations

from ..report import Report


def render(report: Report) -> str:
    return report.to_json() + "\n"
