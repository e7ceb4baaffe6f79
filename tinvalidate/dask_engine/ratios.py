"""G407 (neighbour area ratio) of a store: a face's ratio is the largest over its interior
edges, and an edge's two faces meet in the vertex partition of its low end (which holds
every face around its vertices), so each partition measures the areas of its faces
(``geometry.measures.face_geometry``, per face: the whole mesh's values) and the ratios
across the edges it owns (``geometry.neighbours.neighbour_area_ratio``, the in-memory
kernel); the per-face maxima of the partitions' ratios, cut by face chunk, are reduced
chunk by chunk on the workers, and summarised like G401-G403 (``summaries.py``)."""

from __future__ import annotations

import shutil
import tempfile
from typing import Any

import numpy as np

from . import kernels


def partition_ratios(shares: list[tuple], r: int, bounds: np.ndarray, path: str,
                     frame: Any, mode: str, fast: bool, chunk_starts: np.ndarray
                     ) -> list[tuple[np.ndarray, np.ndarray]]:
    """Vertex partition ``r``'s ratios: per face chunk (``chunk_starts``: each chunk's
    first position and then the face count), the positions and largest ratios (> 1) of
    the faces next to an interior edge whose low end is in ``r``."""
    from .. import topology as topo
    from ..geometry.measures import face_geometry
    from ..geometry.neighbours import neighbour_area_ratio
    from .store import open_store

    v0, v1 = int(bounds[r]), int(bounds[r + 1])
    got = [kernels._share(s) for s in shares if s is not None]
    f = np.concatenate([s[0] for s in got]) if got else np.zeros((0, 3), np.int64)
    pos = np.concatenate([s[1] for s in got]) if got else np.zeros(0, np.int64)
    del got
    uniq, inv = np.unique(f, return_inverse=True)
    sub = inv.reshape(-1, 3)
    inc = topo.edge_incidence(sub, len(uniq))
    e2, h1, h2 = topo.twin_pairs(inc)
    lo_end = uniq[inc.edges[e2, 0]] if len(e2) else np.zeros(0, np.int64)
    mine = (lo_end >= v0) & (lo_end < v1)
    v = np.asarray(open_store(path)["vertices"].oindex[uniq, :], np.float64) if len(uniq) \
        else np.zeros((0, 3))
    g = face_geometry(v, sub, frame, mode, fast=fast)  # type: ignore[arg-type]
    best = np.asarray(neighbour_area_ratio(g.area, [(h1[mine], h2[mine])]))
    hit = np.flatnonzero(best != 1)
    p, val = pos[hit], best[hit]
    order = np.argsort(p, kind="stable")
    p, val = p[order], val[order]
    cuts = np.searchsorted(p, chunk_starts)
    return [(p[cuts[c]:cuts[c + 1]], val[cuts[c]:cuts[c + 1]])
            for c in range(len(chunk_starts) - 1)]


def chunk_ratios(lo: int, hi: int, shares: list[tuple[np.ndarray, np.ndarray]],
                 repeated: np.ndarray, max_ratio: float, n_worst: int) -> dict[str, Any]:
    """Faces ``lo:hi``'s ratios (1 without an interior edge, 1 for repeated-index faces as
    in memory) from the partitions' shares, and what G407 lists of them."""
    ratio = np.ones(hi - lo, np.float32)
    for p, val in shares:  # a face is once in a partition's share
        if len(p):
            ratio[p - lo] = np.maximum(ratio[p - lo], val)
    ratio[repeated - lo] = 1.0
    bad = np.flatnonzero(ratio > max_ratio)
    return {"values": {"ratio": ratio[np.isfinite(ratio)]}, "bad": bad + lo,
            "bad_v": ratio[bad], "n_inf": int(np.count_nonzero(np.isinf(ratio))),
            **kernels._worst_of(ratio, True, None, n_worst, lo)}


def ratio_futures(client: Any, path: str, ranges: list[tuple[int, int]], bounds: np.ndarray,
                  frame: Any, mode: str, fast: bool, repeated: np.ndarray, max_ratio: float,
                  n_worst: int, scratch: str | None = None) -> list[Any]:
    """Futures of :func:`chunk_ratios` for every face chunk (held on the workers); the
    faces are shuffled to the vertex partitions again (through ``scratch`` when given)."""
    from dask import delayed

    n_p, n_c = len(bounds) - 1, len(ranges)
    starts = np.array([a for a, _ in ranges] + [ranges[-1][1]], np.int64)
    if scratch is not None:
        scratch = tempfile.mkdtemp(prefix="tinvalidate-ratios-", dir=scratch)
    try:
        scat = [delayed(kernels.face_chunk_scatter, nout=n_p)(path, a, b, bounds, scratch)
                for a, b in ranges]
        parts = [delayed(partition_ratios, nout=n_c)([s[r] for s in scat], r, bounds, path,
                                                     frame, mode, fast, starts)
                 for r in range(n_p)]
        cuts = np.searchsorted(repeated, starts)
        chunks = [delayed(chunk_ratios)(a, b, [p[c] for p in parts],
                                        repeated[cuts[c]:cuts[c + 1]], max_ratio, n_worst)
                  for c, (a, b) in enumerate(ranges)]
        futs = client.compute(chunks)
        client.gather(client.map(len, futs, pure=False))  # done: the shuffle may go
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    return futs
