"""G404 (zero area) and G405 (orientation) of a store, a face chunk at a time: the per-face
measures are the in-memory engine's (``geometry.measures.face_geometry`` in the frame the
run resolved, numba or numpy as the in-memory engine picks for the whole mesh), their
counts add over chunks, and the outcomes are the checks' own builders. Run when the check
runs (after its gates), once for both."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..checks.base import Outcome
from ..checks.geometry import InvertedFace, ZeroArea, setup
from . import kernels


def _cat(xs: list[np.ndarray], dtype: Any = np.int64) -> np.ndarray:
    return np.concatenate(xs) if xs else np.zeros(0, dtype)


class FacePass:
    """The chunk results of one store, computed on first use."""

    def __init__(self, client: Any, path: str, ctx: Any, ranges: list[tuple[int, int]],
                 min_area: float):
        self.client, self.path, self.ctx, self.ranges = client, path, ctx, ranges
        self.min_area = min_area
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
