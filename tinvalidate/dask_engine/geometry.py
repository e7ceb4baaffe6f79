"""G401-G405 of a store, a face chunk at a time: the per-face measures are the in-memory
engine's (``geometry.measures.face_geometry`` in the frame the run resolved, numba or numpy
as the in-memory engine picks for the whole mesh); G404/G405's counts add over chunks, the
shape checks' statistics merge exactly (``summaries.py``), and the outcomes are the
checks' own builders. Run when the check runs (after its gates): G404 and G405 share one
pass, each shape check has its own (its measures stay on the workers until it is done)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..checks.base import Outcome
from ..checks.geometry import _WORST, InvertedFace, ZeroArea, setup, worst_entries
from . import kernels
from .summaries import GATHER, listed, summarize_chunks


def _cat(xs: list[np.ndarray], dtype: Any = np.int64) -> np.ndarray:
    return np.concatenate(xs) if xs else np.zeros(0, dtype)


class FacePass:
    """The chunk results of one store, computed on first use."""

    def __init__(self, client: Any, path: str, ctx: Any, ranges: list[tuple[int, int]],
                 min_area: float, scratch: str | None = None):
        self.client, self.path, self.ctx, self.ranges = client, path, ctx, ranges
        self.scratch = scratch
        self.min_area = min_area
        self.gather = GATHER  # values a summary gathers whole (tests lower it)
        self._res: list[dict[str, Any]] | None = None

    def _args(self) -> tuple:
        from .._fast import use_fast

        s = setup(self.ctx)
        return s.frame, s.mode, bool(use_fast(self.ctx.n_faces)), self.min_area

    @property
    def res(self) -> list[dict[str, Any]]:
        if self._res is None:
            from dask import delayed

            args = self._args()
            self._res = self.client.compute(
                [delayed(kernels.face_chunk_geometry)(self.path, a, b, *args)
                 for a, b in self.ranges], sync=True)
        return self._res

    def zero_area(self, _params: Any) -> Outcome:
        r = self.res
        return ZeroArea.outcome(_cat([c["zero"] for c in r]),
                                _cat([c["zero_area"] for c in r], np.float32),
                                sum(c["exact"] for c in r), len(self.ctx.parts["degenerate"]),
                                setup(self.ctx).measured())

    def inverted(self, params: Any) -> Outcome:
        r = self.res
        ccw, cw = sum(c["ccw"] for c in r), sum(c["cw"] for c in r)
        dominant, want, wrong = InvertedFace.wanted(ccw, cw, params.expected)
        # a chunk that listed the other orientation is measured again for this one
        redo = [i for i, c in enumerate(r) if c["sign"] != wrong and
                (c["cw"] if wrong < 0 else c["ccw"])]
        if redo:
            from dask import delayed

            args = self._args()
            again = self.client.compute(
                [delayed(kernels.face_chunk_geometry)(self.path, *self.ranges[i], *args,
                                                      sign=wrong) for i in redo], sync=True)
            r = list(r)
            for i, c in zip(redo, again, strict=True):
                r[i] = c
        mine = [c for c in r if c["sign"] == wrong]
        return InvertedFace.outcome(_cat([c["odd"] for c in mine]),
                                    _cat([c["odd_area"] for c in mine], np.float32),
                                    ccw, cw, self.ctx.n_faces, dominant, want,
                                    sum(c["wrapped"] for c in r), setup(self.ctx).measured())

    def shape(self, check: Any, params: Any) -> Outcome:
        """G401-G403 (``check``, a ``_ShapeCheck``) from the chunks' measures."""
        frame, mode, fast, _ = self._args()
        _, limit = check.threshold(params)
        futs = [self.client.submit(kernels.face_chunk_shape, self.path, a, b, frame, mode,
                                   fast, (check.measure, *check.also), check.largest_is_worse,
                                   limit, _WORST, pure=False) for a, b in self.ranges]
        try:
            summ, first = summarize_chunks(
                self.client, futs, {check.measure: check.hist_range,
                                    **{m: (0.0, 1.0) for m in check.also}},
                ("bad", "bad_v", "worst", "worst_v"), self.gather)
        finally:
            self.client.cancel(futs)
        stats, hist = summ[check.measure]
        also = {m: summ[m][0] for m in check.also}
        bad, bad_v, w, wv = listed(first, check.largest_is_worse, _WORST)
        n_rep = len(self.ctx.parts["degenerate"])
        return check.outcome(params, stats, hist, also, bad, bad_v,
                             worst_entries(self.ctx, w, wv), n_rep or None,
                             setup(self.ctx).measured())

    def area_ratio(self, params: Any) -> Outcome:
        """G407 from the vertex partitions' ratios (``ratios.py``)."""
        from ..checks.geometry import AreaRatio
        from .ratios import ratio_futures

        frame, mode, fast, _ = self._args()
        p = self.ctx.parts
        futs = ratio_futures(self.client, self.path, self.ranges, p["bounds"], frame, mode,
                             fast, p["degenerate"], params.max_ratio, _WORST, self.scratch)
        try:
            summ, first = summarize_chunks(self.client, futs, {"ratio": None},
                                           ("bad", "bad_v", "worst", "worst_v", "n_inf"),
                                           self.gather)
        finally:
            self.client.cancel(futs)
        stats, hist = summ["ratio"]
        bad, bad_v, w, wv = listed(first, True, _WORST)
        return AreaRatio.outcome(params, stats, hist, bad, bad_v,
                                 sum(c["n_inf"] for c in first),
                                 worst_entries(self.ctx, w, wv), setup(self.ctx).measured())

    def overlap(self, params: Any) -> Outcome:
        """G406: the plan-view certificate from the merged boundary half-edges (projected
        coordinates, no repeated-index faces: the faces' orientation counts, the interior
        edges' counts and directions and the boundary are all partitioned); otherwise,
        or when it does not certify, the in-memory check on one worker, which reads the
        whole mesh (the pairwise search needs every face near every other)."""
        from ..checks.geometry import PlanViewOverlap
        from ..geometry.embedding import certify_embedding

        ctx, p = self.ctx, self.ctx.parts
        s = setup(ctx)
        if s.system != "geographic" and not len(p["degenerate"]):
            r = self.res
            counts = (sum(c["ccw"] for c in r), sum(c["cw"] for c in r), ctx.n_faces)
            interior_ok = p["max_count"] <= 2 and not len(p["same_way"])
            # the boundary half-edges (start, end) in edge order, as the in-memory check
            hs = _cat([q["b_p"] for q in p["res"]])
            he = _cat([q["b_q"] for q in p["res"]])
            cert = certify_embedding(ctx.mesh.vertices[:, :2], counts, hs, he, interior_ok)
            if cert.certified:
                measured = {**s.measured()}
                PlanViewOverlap._record_certificate(cert, measured)
                return Outcome(True, f"plan view is an embedding: {cert.reason}",
                               {"count": 0, **measured}, {"max_count": 0})
        return self.client.submit(_overlap_in_memory, self.path, ctx.geometry,
                                  ctx.readiness, params, pure=False).result()


def _overlap_in_memory(path: str, geometry: Any, readiness: Any, params: Any) -> Outcome:
    """G406 by the in-memory check on the whole mesh of the store (on a worker)."""
    from ..checks.geometry import PlanViewOverlap
    from ..context import MeshContext
    from .partitioned import load_trimesh

    ctx = MeshContext(load_trimesh(path), geometry=geometry, readiness=readiness)
    return PlanViewOverlap().run(ctx, params)
