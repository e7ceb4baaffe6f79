"""Compiled lower-star ranks and Euler steps: the exact ECC in linear time.

numpy's path ranks the elevations with ``np.unique`` (an argsort) and counts births with
three ``np.bincount`` passes over the ranks. Both are cache-bound and grow faster than the
mesh: from 5M to 20M vertices the argsort cost 5.3x and the bincounts 6.3x
(``benchmarks/bench_scaling.py``'s ECC row, issue 16). Here an LSD radix sort of the
elevations' order-preserving bit patterns (8-bit digits; a pass whose digit is the same for
every value is skipped) orders them in a fixed number of sequential passes, and one pass adds
every vertex, edge and face into the single count of its birth rank. Same values and ranks
as ``np.unique`` (the sort is stable, so a level holding both +0.0 and -0.0 takes the sign of
its first vertex, where numpy's takes its sort's), same curve; tests/test_filtration.py
compares the two on random and tied elevations. numba only, and only where ``_fast.use_fast``
sends the topology kernels.
"""

from __future__ import annotations

import numpy as np

from ._fast import frozen, index_dtype, njit

#: 8-bit digits: each pass writes to 256 places at once, which the caches and the TLB hold.
#: 11-bit digits (2048 places, 3 fewer passes) are as fast at 0.5M keys and twice as slow
#: from 5M on: 81 / 218 / 219 ns per key at 0.5M / 5M / 20M grid elevations against 81 /
#: 101 / 93 with 8 bits (``python benchmarks/bench_radix.py``; 9 and 10 bits in between, 7
#: slower)
DIGIT_BITS = 8


@njit(cache=True, nogil=True)
def _keys(bits):  # pragma: no cover - compiled
    """Order-preserving unsigned keys of float64 bit patterns (negatives reversed below the
    positives); ``bits`` is ``(z + 0.0).view(uint64)``, so both zeros share one key."""
    top = np.uint64(1) << np.uint64(63)
    key = np.empty(bits.shape[0], np.uint64)
    for i in range(bits.shape[0]):
        b = bits[i]
        key[i] = ~b if b & top else b | top
    return key


@njit(cache=True, nogil=True)
def _radix_order(key, idx, digit_bits):  # pragma: no cover - compiled
    """``key`` sorted ascending with the original positions in ``idx`` (filled here; its
    dtype is the index type), stably, by LSD radix passes of ``digit_bits`` bits."""
    n = key.shape[0]
    radix = 1 << digit_bits
    mask = np.uint64(radix - 1)
    n_pass = (64 + digit_bits - 1) // digit_bits
    hist = np.zeros((n_pass, radix), np.int64)
    for i in range(n):
        k = key[i]
        idx[i] = i
        for p in range(n_pass):
            hist[p, (k >> np.uint64(p * digit_bits)) & mask] += 1
    key = key.copy()
    key2 = np.empty(n, np.uint64)
    idx2 = np.empty_like(idx)
    off = np.empty(radix, np.int64)
    flipped = False
    for p in range(n_pass):
        h = hist[p]
        if h.max() == n:  # one digit for every value: this pass changes no order
            continue
        s = 0
        for d in range(radix):
            off[d] = s
            s += h[d]
        shift = np.uint64(p * digit_bits)
        src_k, dst_k = (key2, key) if flipped else (key, key2)
        src_i, dst_i = (idx2, idx) if flipped else (idx, idx2)
        for j in range(n):
            k = src_k[j]
            q = off[(k >> shift) & mask]
            off[(k >> shift) & mask] = q + 1
            dst_k[q] = k
            dst_i[q] = src_i[j]
        flipped = not flipped
    if flipped:
        idx[:] = idx2
        return key2
    return key


@njit(cache=True, nogil=True)
def _ranks_of(key, idx, z, rank):  # pragma: no cover - compiled
    """Distinct values ascending (a level's first vertex's ``z``) and every entry's rank."""
    n = key.shape[0]
    values = np.empty(n, np.float64)
    r = -1
    for j in range(n):
        if j == 0 or key[j] != key[j - 1]:
            r += 1
            values[r] = z[idx[j]]
        rank[idx[j]] = r
    return values[:r + 1].copy()


@njit(cache=True, nogil=True)
def _euler_deltas(key, edges, faces):  # pragma: no cover - compiled
    """Per vertex: 1, minus the edges and plus the faces whose highest end (by key; a tie
    goes to either, which is born at the same level) it is. Scatters in mesh order."""
    delta = np.ones(key.shape[0], np.int64)
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        delta[a if key[a] >= key[b] else b] -= 1
    for f in range(faces.shape[0]):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        m = a if key[a] >= key[b] else b
        delta[m if key[m] >= key[c] else c] += 1
    return delta


@njit(cache=True, nogil=True)
def _euler_curve(key, idx, z, delta):  # pragma: no cover - compiled
    """(values, chi): chi after each distinct level, the running sum of the deltas in
    ascending order read at each level's last vertex."""
    n = key.shape[0]
    values = np.empty(n, np.float64)
    chi = np.empty(n, np.int64)
    r = -1
    s = 0
    for j in range(n):
        if j == 0 or key[j] != key[j - 1]:
            r += 1
            values[r] = z[idx[j]]
        s += delta[idx[j]]
        chi[r] = s
    return values[:r + 1].copy(), chi[:r + 1].copy()


def _sorted(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(z, keys in vertex order, sorted keys, positions) of finite elevations."""
    z = frozen(np.asarray(z, np.float64).reshape(-1), np.float64)
    key = _keys(frozen((z + 0.0).view(np.uint64), np.uint64))
    idx = np.empty(len(z), index_dtype(len(z)))
    return z, key, _radix_order(key, idx, DIGIT_BITS), idx


def finite_ranks(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(z, return_inverse=True)`` for finite ``z`` (ranks in the index type)."""
    z, _, key, idx = _sorted(z)
    rank = np.empty(len(z), idx.dtype)
    return _ranks_of(key, idx, z, rank), rank


def sorted_elevations(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                               np.ndarray]:
    """What :func:`ecc_steps` sorts finite elevations ``z`` into (any triangulation of the
    same vertices can reuse it)."""
    return _sorted(z)


def ecc_steps(z: np.ndarray, edges: np.ndarray, faces: np.ndarray,
              sorted_z: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The exact ECC ``(values, chi)`` of finite vertex elevations ``z``: an edge is born at
    its higher end's level, a face at its highest corner's (``filtration.ecc_exact``).
    ``sorted_z``: :func:`sorted_elevations` of ``z``, if already made."""
    z, key, skey, idx = _sorted(z) if sorted_z is None else sorted_z
    it = index_dtype(max(len(z), 3 * len(faces)))
    delta = _euler_deltas(key, frozen(edges, np.int64), frozen(faces, it))
    return _euler_curve(skey, idx, z, delta)
