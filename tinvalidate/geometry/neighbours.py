"""Measures across interior edges: area ratios of neighbouring faces, orientation agreement."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from .._fast import frozen, index_dtype, njit

_CHUNK_EDGES = 1 << 20


def twin_chunks(face_count: np.ndarray, first: np.ndarray, order: np.ndarray,
                chunk: int = _CHUNK_EDGES) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """The two half-edges of every edge with exactly two face sides, a chunk of edges at a
    time (the whole-mesh arrays would be 15 M entries each at 10 M faces)."""
    for c in range(0, len(face_count), chunk):
        e = np.flatnonzero(face_count[c:c + chunk] == 2)
        if len(e):
            pos = first[c + e]
            yield order[pos], order[pos + 1]


def neighbour_area_ratio(area: np.ndarray, twins: Iterable[tuple[np.ndarray, np.ndarray]]
                         ) -> np.ndarray:
    """Largest area ratio (>= 1) of each face to a face across one of its interior edges.

    ``twins`` yields the two half-edges (``3 f + side``) of interior edges in chunks.
    Faces with zero area next to a nonzero one get ``inf``; faces without neighbours 1.
    On a mesh in random face order G407 passes the renumbered copy's faces and edges
    (nearby memory).
    """
    from .._fast import HAVE_NUMBA, use_fast

    a = np.abs(area)
    fast = HAVE_NUMBA and use_fast(len(area))
    best = np.ones(len(area), np.float32) if fast else None
    if fast:  # one argument type per kernel argument: one compiled variant
        a_k, it = frozen(a, a.dtype), index_dtype(3 * len(area))
    slot = None if fast else np.ones(3 * len(area), np.float32)
    for he1, he2 in twins:
        if fast:
            _ratio_kernel(a_k, frozen(he1, it), frozen(he2, it), best)
            continue
        a1, a2 = a[he1 // 3], a[he2 // 3]
        hi = np.maximum(a1, a2)
        lo = np.minimum(a1, a2, out=a1)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.divide(hi, lo, out=a2)
        r[hi == 0] = 1.0
        slot[he1] = r
        slot[he2] = r
    if fast:
        return best
    out = np.maximum(slot[0::3], slot[1::3])
    return np.maximum(out, slot[2::3], out=out)


@njit(cache=True, nogil=True)
def _ratio(a1, a2):  # pragma: no cover - compiled
    hi, lo = max(a1, a2), min(a1, a2)
    return 1.0 if hi == 0 else (np.inf if lo == 0 else hi / lo)


@njit(cache=True, nogil=True)
def _ratio_kernel(a, he1, he2, best):  # pragma: no cover - compiled; compared with numpy
    for j in range(he1.shape[0]):
        f1, f2 = he1[j] // 3, he2[j] // 3
        r = _ratio(a[f1], a[f2])
        if r > best[f1]:
            best[f1] = r
        if r > best[f2]:
            best[f2] = r


@njit(cache=True, nogil=True)
def bucket_shift(m):  # pragma: no cover - compiled
    """(shift, buckets): destination ranges of ``2**shift`` rows, about 256 of them over
    ``m`` rows, for the cache-friendly two-pass scatters of the per-face arrays."""
    bits = 1
    while (1 << bits) < m:
        bits += 1
    shift = max(0, bits - 8)
    return shift, (m >> shift) + 1


@njit(cache=True, nogil=True)
def destination_buckets(fperm):  # pragma: no cover - compiled
    """(shift, start of each destination bucket) for the two-pass scatters of rows ``j`` to
    ``fperm[j]``: ``start[k]`` is the first slot of the rows bound for ``k << shift`` on."""
    m = fperm.shape[0]
    shift, n_b = bucket_shift(m)
    cnt = np.zeros(n_b + 1, np.int64)
    for j in range(m):
        cnt[(fperm[j] >> shift) + 1] += 1
    for k in range(n_b):
        cnt[k + 1] += cnt[k]
    return shift, cnt
