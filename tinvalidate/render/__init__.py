"""Renderers: one module per output format, each ``render(report) -> str``."""

from __future__ import annotations

from collections.abc import Callable

from ..report import Report


def renderers() -> dict[str, Callable[[Report], str]]:
    from . import json as json_r
    from . import text

    out: dict[str, Callable[[Report], str]] = {"text": text.render, "json": json_r.render}
    for name in ("junit", "github", "geojson", "html"):
        try:
            mod = __import__(f"tinvalidate.render.{name}", fromlist=["render"])
        except ModuleNotFoundError:
            continue
        out[name] = mod.render
    return out


SUFFIX_FORMAT = {".json": "json", ".txt": "text", ".xml": "junit", ".geojson": "geojson",
                 ".html": "html", ".htm": "html"}
