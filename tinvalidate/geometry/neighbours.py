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


def neighbour_area_ratio(area: np.ndarray, twins: Iterable[tuple[np.ndarray, np.ndarray]],
                         scattered: bool = False) -> np.ndarray:
    """Largest area ratio (>= 1) of each face to a face across one of its interior edges.

    ``twins`` yields the two half-edges (``3 f + side``) of interior edges in chunks.
    Faces with zero area next to a nonzero one get ``inf``; faces without neighbours 1.
    ``scattered`` (faces in random spatial order): the compiled path deals the edges into
    cache-sized buckets first (``_ratio_dealt``); the same values either way.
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
            if not scattered:
                _ratio_kernel(a_k, frozen(he1, it), frozen(he2, it), best)
                continue
            for c in range(0, len(he1), _DEAL_EDGES):
                _ratio_dealt(a_k, frozen(he1[c:c + _DEAL_EDGES], it),
                             frozen(he2[c:c + _DEAL_EDGES], it), best)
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


_DEAL_EDGES = 1 << 22  # edges per call of the dealing kernel (6 arrays of 16 MB)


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


@njit(cache=True, nogil=True)
def _bucket_starts(keys, shift, n_b):  # pragma: no cover - compiled
    cnt = np.zeros(n_b + 1, np.int64)
    for i in range(keys.shape[0]):
        cnt[(keys[i] // 3 >> shift) + 1] += 1
    for k in range(n_b):
        cnt[k + 1] += cnt[k]
    return cnt


@njit(cache=True, nogil=True)
def _ratio_dealt(a, he1, he2, best):  # pragma: no cover - compiled; compared with numpy
    """``best[f] = max(best[f], ratio)`` for the two faces of every edge, without a random
    access per edge: on a mesh in random face order each of the four (two area reads, two
    updates) misses the cache. The edges are dealt three times into 256 buckets of face
    ranges (sequential streams): by the first face, where its area is read within the
    bucket's cache-sized range; by the second, where the ratio is formed and the second
    face updated; by the first again, which is updated. Same arithmetic per edge, and a
    maximum does not depend on the order: the same values. On the 10M-face random-order
    mesh 0.50 s against 0.70 s for the direct loop (paired, same process)."""
    m = best.shape[0]
    n = he1.shape[0]
    shift, n_b = bucket_shift(m)
    s1 = _bucket_starts(he1, shift, n_b)
    s2 = _bucket_starts(he2, shift, n_b)
    f1_by1 = np.empty(n, np.int32)
    f2_by1 = np.empty(n, np.int32)
    pos = s1.copy()
    for j in range(n):
        f1 = he1[j] // 3
        p = pos[f1 >> shift]
        pos[f1 >> shift] = p + 1
        f1_by1[p] = f1
        f2_by1[p] = he2[j] // 3
    f1_by2 = np.empty(n, np.int32)
    f2_by2 = np.empty(n, np.int32)
    a1_by2 = np.empty(n, a.dtype)
    pos[:] = s2
    for j in range(n):
        f2 = f2_by1[j]
        p = pos[f2 >> shift]
        pos[f2 >> shift] = p + 1
        f1_by2[p] = f1_by1[j]
        f2_by2[p] = f2
        a1_by2[p] = a[f1_by1[j]]
    r_by1 = np.empty(n, best.dtype)
    pos[:] = s1
    for j in range(n):
        f1, f2 = f1_by2[j], f2_by2[j]
        r = _ratio(a1_by2[j], a[f2])
        if r > best[f2]:
            best[f2] = r
        p = pos[f1 >> shift]
        pos[f1 >> shift] = p + 1
        f1_by1[p] = f1
        r_by1[p] = r
    for j in range(n):
        f1 = f1_by1[j]
        if r_by1[j] > best[f1]:
            best[f1] = r_by1[j]


def interior_consistent(flat_faces: np.ndarray,
                        twins: Iterable[tuple[np.ndarray, np.ndarray]]) -> bool:
    """Whether the two faces of every interior edge traverse it in opposite directions."""
    from .._fast import HAVE_NUMBA, use_fast

    if HAVE_NUMBA and use_fast(len(flat_faces) // 3):  # one loop, stops at the first
        flat = frozen(flat_faces, flat_faces.dtype)
        return not any(_same_way(flat, frozen(h1, h1.dtype), frozen(h2, h2.dtype))
                       for h1, h2 in twins)
    return not any((flat_faces[h1] == flat_faces[h2]).any() for h1, h2 in twins)


@njit(cache=True, nogil=True)
def _same_way(flat, h1, h2):  # pragma: no cover - compiled; compared with numpy
    """Whether some pair's half-edges start at the same vertex (run the same way)."""
    for j in range(h1.shape[0]):  # noqa: SIM110 - a compiled loop, no generator
        if flat[h1[j]] == flat[h2[j]]:
            return True
    return False
