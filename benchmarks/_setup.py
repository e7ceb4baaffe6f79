"""The mesh set-up the layer benchmarks share: a grid TIN, a context that already holds what
the S/M/T layers build in every normal run, and timing one layer's checks on a fresh copy."""

from __future__ import annotations

import time

import numpy as np

from tinvalidate import TriMesh
from tinvalidate.checks.base import SkipCheck
from tinvalidate.checks.registry import all_checks
from tinvalidate.context import MeshContext
from tinvalidate.expected import ResolvedExpectation
from tinvalidate.topology import twin_pairs
from tinvalidate.triangulate import grid_tin

# derived data the S/M/T layers leave on the context before G and R run
SHARED = ("faces", "renumbering", "incidence", "boundary", "face_count", "fans")


def grid_mesh(rows: int, cols: int, geographic: bool, z: np.ndarray) -> TriMesh:
    """A main-diagonal grid TIN of ``rows`` x ``cols`` vertices with elevations ``z``: 30 m
    cells in projected metres, or 10 x 7 degrees of lon/lat with ``geographic``."""
    if geographic:
        x = np.linspace(-70.0, -60.0, cols)
        y = np.linspace(45.0, 38.0, rows)
    else:
        x = np.arange(cols) * 30.0 + 500000.0
        y = 4.5e6 - np.arange(rows) * 30.0
    v, f = grid_tin(z, x, y, "main")
    return TriMesh(v, f, coordinates="geographic" if geographic else "projected")


def warm_context(mesh: TriMesh) -> tuple[MeshContext, float]:
    """(a context with the edge incidence, boundary loops and twin pairs built, seconds)."""
    warm = MeshContext(mesh)
    t0 = time.perf_counter()
    warm.incidence  # noqa: B018 - built by the M/T layers in a normal run
    warm.boundary  # noqa: B018
    twin_pairs(warm.incidence)  # cached on the incidence by M203 in a normal run
    return warm, time.perf_counter() - t0


def fresh_context(mesh: TriMesh, rules, warm: MeshContext | None) -> MeshContext:
    """A new context with the rule set's options; with ``warm`` it reuses that context's
    ``SHARED`` data, so a layer is timed without what the earlier layers built."""
    ctx = MeshContext(mesh, expected=ResolvedExpectation.resolve(None, "default"),
                      geometry=rules.geometry, readiness=rules.readiness)
    if warm is not None:
        for name in SHARED:
            ctx.__dict__[name] = getattr(warm, name)
    return ctx


def run_layer(prefix: str, mesh: TriMesh, rules, warm: MeshContext | None
              ) -> tuple[float, float, dict]:
    """Wall and CPU seconds of every check whose code starts with ``prefix`` (``run``
    only, in code order, on a fresh context), and (wall, CPU, passed) per check."""
    return time_checks(prefix, fresh_context(mesh, rules, warm), rules)


def time_checks(prefix: str, ctx: MeshContext, rules) -> tuple[float, float, dict]:
    """``run_layer`` on a given context (e.g. one the previous layers built on, as in the
    engine): wall and CPU seconds of the ``prefix`` checks, and (wall, CPU, passed) each
    (passed None: the check skipped itself)."""
    per: dict[str, tuple[float, float, bool]] = {}
    w0, c0 = time.perf_counter(), time.process_time()
    for code, cls in all_checks().items():
        if not code.startswith(prefix):
            continue
        w, c = time.perf_counter(), time.process_time()
        try:
            passed = cls().run(ctx, rules.params_for(code)).passed
        except SkipCheck:  # e.g. T305 without a reference mesh: skipped, as the engine does
            passed = None
        per[code] = (time.perf_counter() - w, time.process_time() - c, passed)
    return time.perf_counter() - w0, time.process_time() - c0, per
