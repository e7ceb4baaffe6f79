"""JSON: the pydantic report itself, deterministic apart from ``timings``."""

from __future__ import annotations

from typing import Any

from ..report import Report


def render(report: Report, *, mesh: Any = None) -> str:
    """The report as indented JSON (``tinvalidate schema report`` is its JSON Schema)."""
    return report.to_json() + "\n"
