"""Summaries of per-face measures: exact percentiles and histograms without sorting, the
correctly rounded mean, and worst-first orderings of findings.

Every statistic is a function of the multiset of values only, never of their order or of
how they are split: the partitioned engine (``dask_engine``) adds per-partition partials
(counts, exact sums, histograms of sort-key digits) and gets the in-memory engine's bits.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._fast import njit
from . import CHUNK as _CHUNK

PERCENTILES = (1, 5, 50, 95, 99)


def _bins(v: np.ndarray, lo: float, scale: float, n: int) -> np.ndarray:
    """Bin of each value; ``scale`` is inf for a range of a few subnormals, where
    ``(lo - lo) * inf`` is NaN: such a position is the first bin (as in ``_count_bin``)."""
    t = v - lo
    if np.isfinite(scale):
        t *= scale
    else:
        with np.errstate(invalid="ignore"):
            t *= scale
        t[np.isnan(t)] = 0
    np.clip(t, 0, n - 1, out=t)
    return t.astype(np.int32)


def _order_stats(v: np.ndarray, ks: list[int], lo: float, hi: float, fine: int = 4096,
                 depth: int = 0) -> dict[int, float]:
    """Exact order statistics ``sorted(v)[k]`` for the ranks ``ks`` without sorting ``v``.

    A fine histogram over ``lo..hi`` (the range of ``v``) locates each rank's bin; only
    the values in those bins are kept and refined the same way (a partition once they are
    few, a constant once they are all equal). Chunked, so temporaries stay small.
    """
    if hi <= lo:
        return {k: float(lo) for k in ks}
    from .._fast import use_fast

    if depth == 0 and v.dtype == np.float32 and len(v) > 65536 and use_fast(len(v)):
        return _order_stats_f32(v, ks)
    scale = fine / (hi - lo)  # inf for a range of a few subnormals: partition those
    if len(v) <= 65536 or depth >= 6 or not np.isfinite(scale):
        part = np.partition(v, ks)
        return {k: float(part[k]) for k in ks}
    counts = np.zeros(fine, np.int64)
    for c in range(0, len(v), _CHUNK):
        counts += np.bincount(_bins(v[c:c + _CHUNK], lo, scale, fine), minlength=fine)
    cum = np.cumsum(counts)
    kb = np.searchsorted(cum, np.asarray(ks), side="right")
    targets = np.unique(kb)
    lut = np.full(fine, -1, np.int32)
    lut[targets] = np.arange(len(targets), dtype=np.int32)
    parts: list[list[np.ndarray]] = [[] for _ in targets]
    for c in range(0, len(v), _CHUNK):
        chunk = v[c:c + _CHUNK]
        which = lut[_bins(chunk, lo, scale, fine)]
        sel = which >= 0
        if sel.any():
            vals, w = chunk[sel], which[sel]
            for t in np.unique(w).tolist():
                parts[t].append(vals[w == t])
    out: dict[int, float] = {}
    for t, bb in enumerate(targets.tolist()):
        sub = np.concatenate(parts[t])
        before = int(cum[bb - 1]) if bb > 0 else 0
        sub_ks = [k - before for k, kbin in zip(ks, kb.tolist(), strict=True) if kbin == bb]
        res = _order_stats(sub, sub_ks, float(sub.min()), float(sub.max()), fine, depth + 1)
        out.update({k + before: val for k, val in res.items()})
    return out


def _order_stats_f32(v: np.ndarray, ks: list[int], hist: np.ndarray | None = None
                     ) -> dict[int, float]:
    """``_order_stats`` of finite float32 values by radix selection on their 32-bit sort
    keys: one pass counts the keys' high 16 bits, a second the low 16 bits of the keys in
    the ranks' high bins. Two streaming passes whatever the distribution (the bin
    refinement above re-reads every value of a crowded bin, e.g. the ratio 1.0 of half
    the faces of a grid), and exact, so the values found are the same."""
    bits = np.ascontiguousarray(v).view(np.int32)
    if hist is None:  # else counted already (``_fused_f32``)
        hist = np.zeros(1 << 16, np.int64)
        _key_high_counts(bits, hist)
    cum = np.cumsum(hist)
    kk = np.asarray(ks, np.int64)
    d1 = np.searchsorted(cum, kk, side="right")
    rest = kk - np.where(d1 > 0, cum[np.maximum(d1 - 1, 0)], 0)
    targets = np.unique(d1)
    lut = np.full(1 << 16, -1, np.int64)
    lut[targets] = np.arange(len(targets))
    low = np.zeros((len(targets), 1 << 16), np.int64)
    _key_low_counts(bits, lut, low)
    keys = np.empty(len(kk), np.int64)
    for i in range(len(kk)):
        c2 = np.cumsum(low[lut[d1[i]]])
        keys[i] = (int(d1[i]) << 16) | int(np.searchsorted(c2, rest[i], side="right"))
    b = np.where(keys >= 1 << 31, keys & 0x7FFFFFFF, ~keys & 0xFFFFFFFF).astype(np.uint32)
    vals = b.view(np.float32)
    return {k: float(x) for k, x in zip(ks, vals.tolist(), strict=True)}


@njit(cache=True, nogil=True)
def _f32_key(b):  # pragma: no cover - compiled
    """The 32-bit sort key (ordered as the float values) of float32 bits ``b``."""
    u = np.int64(b)
    return ~u if u < 0 else u | 0x80000000


@njit(cache=True, nogil=True)
def _key_high_counts(bits, hist):  # pragma: no cover - compiled; tested against sorting
    for i in range(bits.shape[0]):
        hist[_f32_key(bits[i]) >> 16] += 1


@njit(cache=True, nogil=True)
def _key_low_counts(bits, lut, low):  # pragma: no cover - compiled; tested against sorting
    for i in range(bits.shape[0]):
        k = _f32_key(bits[i])
        s = lut[k >> 16]
        if s >= 0:
            low[s, k & 0xFFFF] += 1


# sums are kept as integers in units of the smallest subnormal, 2**-1074
_UNIT_EXP = 1074


def exact_sum(v: np.ndarray) -> int:
    """The exact sum of the finite float32/float64 values ``v`` as an integer ``N`` (the
    sum is ``N * 2**-1074``): each value is its integer mantissa times a power of two, the
    mantissas are added per exponent (``np.bincount``, exact: each block's partial sums stay
    below 2**53) and the per-exponent totals joined in Python integers. Additive: the sum
    over parts is the sum of the parts' ``N``."""
    f32 = v.dtype == np.float32
    if f32:  # 24-bit mantissas, 8-bit exponents: one bincount per block
        n_exp, frac, unit = 256, 23, 149
    else:
        n_exp, frac, unit = 2048, 52, _UNIT_EXP
    acc_hi = np.zeros(n_exp, np.int64)
    acc_lo = np.zeros(n_exp, np.int64)
    from .._fast import use_fast

    if use_fast(len(v)):  # the same integer arithmetic, one compiled loop
        _exp_sums(np.ascontiguousarray(v).view(np.int32 if f32 else np.int64), frac, n_exp,
                  acc_hi, acc_lo)
    else:
        _exp_sums_numpy(v, f32, frac, n_exp, acc_hi, acc_lo)
    return _joined(acc_hi, acc_lo, unit)


def _joined(acc_hi: np.ndarray, acc_lo: np.ndarray, unit: int) -> int:
    """The exact sum from the per-exponent mantissa totals (``exact_sum``'s units)."""
    total = 0
    for ex in np.flatnonzero(acc_hi | acc_lo).tolist():
        # a value is mantissa * 2**(max(ex, 1) - 1 - unit)
        total += ((int(acc_hi[ex]) << 26) + int(acc_lo[ex])) << (max(ex, 1) - 1)
    return total << (_UNIT_EXP - unit)


def _exp_sums_numpy(v: np.ndarray, f32: bool, frac: int, n_exp: int, acc_hi: np.ndarray,
                    acc_lo: np.ndarray) -> None:
    for c in range(0, len(v), _CHUNK):
        bits = np.ascontiguousarray(v[c:c + _CHUNK]).view(np.int32 if f32 else np.int64
                                                           ).astype(np.int64)
        e = (bits >> frac) & (n_exp - 1)
        mant = (bits & ((1 << frac) - 1)) | ((e != 0).astype(np.int64) << frac)
        mant = np.where(bits < 0, -mant, mant)
        # halves below 2**27 (floor shift, so hi * 2**26 + lo == mant): block sums exact
        hi, lo = mant >> 26, mant & ((1 << 26) - 1)
        acc_hi += np.bincount(e, hi.astype(np.float64), n_exp).astype(np.int64)
        acc_lo += np.bincount(e, lo.astype(np.float64), n_exp).astype(np.int64)


@njit(cache=True, nogil=True)
def _exp_sums(bits, frac, n_exp, acc_hi, acc_lo):  # pragma: no cover - compiled; tested
    mask = (np.int64(1) << frac) - 1
    for i in range(bits.shape[0]):
        b = np.int64(bits[i])
        e = (b >> frac) & (n_exp - 1)
        m = b & mask
        if e != 0:
            m |= np.int64(1) << frac
        if b < 0:
            m = -m
        acc_hi[e] += m >> 26
        acc_lo[e] += m & 0x3FFFFFF


def exact_mean(total: int, n: int) -> float:
    """The correctly rounded mean of ``n`` values whose :func:`exact_sum` is ``total``
    (one rounding: Python's integer true division is correctly rounded)."""
    return total / (n << _UNIT_EXP)


def sort_keys(v: np.ndarray) -> np.ndarray:
    """uint64 keys ordered as the float values ``v`` (finite; -0.0 just below 0.0)."""
    b = np.asarray(v, np.float64).view(np.uint64)
    return np.where(b >> np.uint64(63), ~b, b | np.uint64(1 << 63))


def _key_value(key: int) -> float:
    b = key & ~(1 << 63) if key >> 63 else ~key & ((1 << 64) - 1)
    return float(np.array(b, np.uint64).view(np.float64))


def digit_counts(keys: np.ndarray, groups: list[tuple[int, int]], bits: int
                 ) -> list[np.ndarray]:
    """For each group ``(prefix, shift)``: the histogram of ``(key >> shift) & (2**bits -
    1)`` over the keys with ``key >> (shift + bits) == prefix``. Counts add over
    partitions."""
    out = []
    for prefix, shift in groups:
        k = keys[(keys >> np.uint64(shift + bits)) == np.uint64(prefix)] \
            if shift + bits < 64 else keys
        d = (k >> np.uint64(shift)) & np.uint64((1 << bits) - 1)
        out.append(np.bincount(d.astype(np.int64), minlength=1 << bits))
    return out


def select_ranks(count: Any, ks: list[int], kmin: int = 0, vary: int = (1 << 64) - 1,
                 bits: int = 11) -> dict[int, float]:
    """Exact order statistics ``sorted(v)[k]`` of values spread over partitions, by radix
    selection on their :func:`sort_keys`: ``count(groups, bits)`` returns
    :func:`digit_counts` summed over the partitions. Only the key bits in ``vary`` (the OR
    of every key XOR ``kmin``, the smallest key) differ between values, so the digits run
    from its highest set bit down to its lowest: a few rounds of ``2**bits``-bin histograms,
    one per distinct prefix. The values found are those ``_order_stats`` finds in memory."""
    if vary == 0:
        return {k: _key_value(kmin) for k in ks}
    top = vary.bit_length()  # bits at and above ``top`` are kmin's
    low = (vary & -vary).bit_length() - 1  # bits below ``low`` are kmin's too
    shift = max(low, top - bits)
    state = {k: (kmin >> top << (top - shift) if top < 64 else 0, k) for k in ks}
    width = top - shift
    while True:
        groups = sorted({(p >> width, shift) for p, _ in state.values()})
        hists = dict(zip(groups, count(groups, width), strict=True))
        for k, (p, r) in state.items():
            cum = np.cumsum(hists[(p >> width, shift)])
            d = int(np.searchsorted(cum, r, side="right"))
            state[k] = (p | d, r - (int(cum[d - 1]) if d else 0))
        if shift == low:
            break
        width = min(bits, shift - low)
        shift -= width
        state = {k: (p << width, r) for k, (p, r) in state.items()}
    tail = kmin & ((1 << low) - 1)
    return {k: _key_value((p << low) | tail) for k, (p, _) in state.items()}


def needed_ranks(n: int, percentiles: tuple[int, ...] = PERCENTILES) -> list[int]:
    """The order statistics the linear-interpolation percentiles of ``n`` values read."""
    ranks = [p / 100.0 * (n - 1) for p in percentiles]
    return sorted({int(np.floor(r)) for r in ranks} | {min(int(np.floor(r)) + 1, n - 1)
                                                        for r in ranks})


def histogram_counts(v: np.ndarray, lo: float, hi: float, bins: int = 64) -> np.ndarray:
    """Counts of ``v`` in ``bins`` equal bins over ``lo..hi`` (outside: the end bins);
    additive over partitions. ``hi <= lo`` is widened to ``lo + 1`` as in :func:`summarize`."""
    if hi <= lo:
        hi = lo + 1.0
    counts = np.zeros(bins, np.int64)
    from .._fast import use_fast

    if v.dtype in (np.float32, np.float64) and use_fast(len(v)):
        t = np.result_type(v, lo).type  # the precision of ``_bins``'s (v - lo) * scale
        _bin_counts(np.ascontiguousarray(v), t(lo), t(bins / (hi - lo)), counts)
        return counts
    for c in range(0, len(v), _CHUNK):
        counts += np.bincount(_bins(v[c:c + _CHUNK], lo, bins / (hi - lo), bins),
                              minlength=bins)
    return counts


@njit(inline="always")
def _count_bin(counts, t, top):  # pragma: no cover - compiled
    """One value at bin position ``t``: ``_bins``'s clip to the end bins and truncation; a
    NaN position (``0 * inf`` on a range of a few subnormals) is the first bin, never an
    index."""
    if t > top:
        counts[top] += 1
    elif t >= 0:
        counts[int(t)] += 1
    else:
        counts[0] += 1


@njit(cache=True, nogil=True)
def _bin_counts(v, lo, scale, counts):  # pragma: no cover - compiled; tested against numpy
    """``histogram_counts`` in one loop: ``_bins``'s arithmetic, clip and truncation."""
    top = counts.shape[0] - 1
    for i in range(v.shape[0]):
        _count_bin(counts, (v[i] - lo) * scale, top)


def statistics(n: int, lo: float, hi: float, total: int, order_stat: dict[int, float],
               counts: np.ndarray, hist_range: tuple[float, float],
               percentiles: tuple[int, ...] = PERCENTILES) -> tuple[dict, dict]:
    """:func:`summarize`'s (statistics, histogram) from its parts: count, min, max, the
    exact sum, the order statistics :func:`needed_ranks` names and the histogram counts
    over ``hist_range``."""
    stats = {"count": n, "min": lo, "max": hi, "mean": exact_mean(total, n)}
    for p in percentiles:
        r = p / 100.0 * (n - 1)
        k = int(np.floor(r))
        frac = r - k
        a, b_ = order_stat[k], order_stat[min(k + 1, n - 1)]
        stats[f"p{p}"] = float(a + (b_ - a) * frac) if frac else float(a)
    hlo, hhi = hist_range
    if hhi <= hlo:
        hhi = hlo + 1.0
    edges = np.linspace(hlo, hhi, len(counts) + 1)
    return stats, {"counts": counts.tolist(), "edges": edges.tolist()}


def summarize(values: np.ndarray, bins: int = 64, percentiles: tuple[int, ...] = PERCENTILES,
              hist_range: tuple[float, float] | None = None) -> tuple[dict, dict]:
    """(statistics, histogram) of ``values`` (non-finite values ignored).

    Statistics: count, min, max, the correctly rounded mean (:func:`exact_sum`: the same
    bits in any order and any partition) and the percentiles, equal to ``np.percentile``
    (linear interpolation) of the values, found by ``_order_stats`` instead of sorting
    10 M values. Histogram: ``bins`` counts and ``bins + 1`` edges over ``hist_range``
    (default min..max); values outside the range are counted in the end bins.
    """
    from .._fast import use_fast

    v = values
    if v.dtype == np.float64 and v.size > 65536 and use_fast(v.size):
        fused = _summarize_f64(v, bins, percentiles, hist_range)
        if fused is not None:
            return fused
    if v.size and not np.isfinite(float(v.min()) + float(v.max())):
        v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return {"count": 0}, {"counts": [], "edges": []}
    lo, hi = float(v.min()), float(v.max())
    hr = hist_range if hist_range is not None else (lo, hi)
    if v.dtype == np.float32 and n > 65536 and use_fast(n):
        return statistics(n, lo, hi, *_fused_f32(v, needed_ranks(n, percentiles), lo, hi, hr,
                                                 bins), hr, percentiles)
    return statistics(n, lo, hi, exact_sum(v), _order_stats(v, needed_ranks(n, percentiles),
                                                              lo, hi),
                      histogram_counts(v, hr[0], hr[1], bins), hr, percentiles)


def _summarize_f64(values: np.ndarray, bins: int, percentiles: tuple[int, ...],
                   hist_range: tuple[float, float] | None) -> tuple[dict, dict] | None:
    """``summarize`` of float64 values in two compiled streaming passes (the numpy path
    makes a finite copy, two reductions, a sum pass, a histogram pass and several order
    statistics passes): the finite count and range, the exact sum and the counts of the
    sort keys' high 16 bits, then the histogram and the values in the ranks' high bins,
    whose order statistics are found as ``_order_stats`` finds them (exact, so the same
    values). None (the numpy path) when the values hold a -0.0, whose key sorts it apart
    from 0.0 where the numpy path's partitions do not, or span too little for bins."""
    v = np.ascontiguousarray(values)
    bits = v.view(np.int64)
    acc_hi = np.zeros(2048, np.int64)
    acc_lo = np.zeros(2048, np.int64)
    high = np.zeros(1 << 16, np.int64)
    n, lo, hi, neg_zero = _range_sums_keys(v, bits, acc_hi, acc_lo, high)
    if neg_zero:
        return None
    if n == 0:
        return {"count": 0}, {"counts": [], "edges": []}
    lo, hi = float(lo), float(hi)
    hr = hist_range if hist_range is not None else (lo, hi)
    hlo, hhi = hr
    if hhi <= hlo:
        hhi = hlo + 1.0
    scale = bins / (hhi - hlo)
    if not np.isfinite(scale):  # a range of a few subnormals: the numpy path's business
        return None
    ks = needed_ranks(n, percentiles)
    total = _joined(acc_hi, acc_lo, _UNIT_EXP)
    counts = np.zeros(bins, np.int64)
    t = np.result_type(v, hlo).type  # the precision of ``_bins``'s (v - lo) * scale
    if hi <= lo:  # one value n times: its bin, n times
        _bin_counts(np.array([lo]), t(hlo), t(scale), counts)
        return statistics(n, lo, hi, total, {k: lo for k in ks}, counts * n, hr, percentiles)
    cum = np.cumsum(high)
    kk = np.asarray(ks, np.int64)
    d1 = np.searchsorted(cum, kk, side="right")
    targets = np.unique(d1)
    lut = np.full(1 << 16, -1, np.int64)
    lut[targets] = np.arange(len(targets))
    starts = np.zeros(len(targets) + 1, np.int64)
    np.cumsum(high[targets], out=starts[1:])
    gathered = np.empty(int(starts[-1]))
    _bins_and_gather(v, bits, t(hlo), t(scale), counts, lut, starts[:-1].copy(), gathered)
    order_stat: dict[int, float] = {}
    for t_i, b in enumerate(targets.tolist()):
        sub = gathered[starts[t_i]:starts[t_i + 1]]
        before = int(cum[b - 1]) if b > 0 else 0
        sub_ks = [k - before for k, kb in zip(ks, d1.tolist(), strict=True) if kb == b]
        res = _order_stats(sub, sub_ks, float(sub.min()), float(sub.max()), depth=1)
        order_stat.update({k + before: val for k, val in res.items()})
    return statistics(n, lo, hi, total, order_stat, counts, hr, percentiles)


@njit(cache=True, nogil=True)
def _f64_key_high(b):  # pragma: no cover - compiled
    """The high 16 bits of ``sort_keys``'s 64-bit key of float64 bits ``b``."""
    k = ~b if b < 0 else b | np.int64(-0x8000000000000000)
    return (k >> 48) & 0xFFFF


@njit(cache=True, nogil=True)
def _range_sums_keys(v, bits, acc_hi, acc_lo, high
                     ):  # pragma: no cover - compiled; tested against the numpy path
    """Over the finite values: their count, min and max, whether a -0.0 occurs,
    ``_exp_sums`` (float64: 52 fraction bits, 2048 exponents) and the counts of the sort
    keys' high 16 bits, in one loop."""
    n = 0
    lo, hi = np.inf, -np.inf
    neg_zero = False
    nz = np.int64(-0x8000000000000000)  # the bits of -0.0
    mask = (np.int64(1) << 52) - 1
    for i in range(v.shape[0]):
        x = v[i]
        if not np.isfinite(x):
            continue
        n += 1
        lo = min(lo, x)
        hi = max(hi, x)
        b = bits[i]
        if b == nz:
            neg_zero = True
        e = (b >> 52) & 2047
        m = b & mask
        if e != 0:
            m |= np.int64(1) << 52
        if b < 0:
            m = -m
        acc_hi[e] += m >> 26
        acc_lo[e] += m & 0x3FFFFFF
        high[_f64_key_high(b)] += 1
    return n, lo, hi, neg_zero


@njit(cache=True, nogil=True)
def _bins_and_gather(v, bits, lo, scale, counts, lut, pos, out
                     ):  # pragma: no cover - compiled; tested against the numpy path
    """``_bin_counts`` of the finite values, and those whose key's high bits ``lut`` maps
    to a group gathered (in position order) at ``pos[group]`` onwards, in one loop."""
    top = counts.shape[0] - 1
    for i in range(v.shape[0]):
        x = v[i]
        if not np.isfinite(x):
            continue
        _count_bin(counts, (x - lo) * scale, top)
        g = lut[_f64_key_high(bits[i])]
        if g >= 0:
            out[pos[g]] = x
            pos[g] += 1


def _fused_f32(v: np.ndarray, ks: list[int], lo: float, hi: float,
               hr: tuple[float, float], bins: int) -> tuple[int, dict[int, float], np.ndarray]:
    """(exact sum, order statistics, histogram counts) of finite float32 values, as
    ``exact_sum``, ``_order_stats`` and ``histogram_counts`` give them, with the sum, the
    histogram and the sort keys' high-digit counts taken in one compiled pass."""
    hlo, hhi = hr
    if hhi <= hlo:
        hhi = hlo + 1.0
    if hi <= lo:  # one value n times (a grid's congruent faces): its sum and bin, n times
        one = v[:1]
        counts = histogram_counts(one, hlo, hhi, bins) * len(v)
        return exact_sum(one) * len(v), {k: float(lo) for k in ks}, counts
    v = np.ascontiguousarray(v)
    counts = np.zeros(bins, np.int64)
    acc_hi = np.zeros(256, np.int64)
    acc_lo = np.zeros(256, np.int64)
    keys = np.zeros(1 << 16, np.int64)
    t = np.result_type(v, hlo).type  # the precision of ``_bins``'s (v - lo) * scale
    _fused_pass(v, v.view(np.int32), t(hlo), t(bins / (hhi - hlo)), counts, acc_hi, acc_lo,
                keys)
    return _joined(acc_hi, acc_lo, 149), _order_stats_f32(v, ks, keys), counts


@njit(cache=True, nogil=True)
def _fused_pass(v, bits, lo, scale, counts, acc_hi, acc_lo, keys
                ):  # pragma: no cover - compiled; tested against the separate passes
    """``_bin_counts``, ``_exp_sums`` (float32: 23 fraction bits, 256 exponents) and
    ``_key_high_counts`` in one loop."""
    top = counts.shape[0] - 1
    for i in range(v.shape[0]):
        _count_bin(counts, (v[i] - lo) * scale, top)
        b = np.int64(bits[i])
        e = (b >> 23) & 255
        m = b & 0x7FFFFF
        if e != 0:
            m |= 0x800000
        if b < 0:
            m = -m
        acc_hi[e] += m >> 26
        acc_lo[e] += m & 0x3FFFFFF
        keys[_f32_key(bits[i]) >> 16] += 1


def worst_first(candidates: np.ndarray, measure: np.ndarray, largest: bool = False,
                head: int = 1000) -> np.ndarray:
    """``candidates`` (face positions) reordered worst first: fully sorted by ``measure``
    when there are few, else the ``head`` worst sorted, then the rest in index order."""
    if len(candidates) == 0:
        return candidates
    return worst_first_of(candidates, measure[candidates], largest, head)


def worst_first_of(candidates: np.ndarray, key: np.ndarray, largest: bool = False,
                   head: int = 1000) -> np.ndarray:
    """:func:`worst_first` given the candidates' own measures ``key``."""
    if len(candidates) == 0:
        return candidates
    if largest:
        key = -key
    if len(candidates) <= max(head, 200_000):
        return candidates[np.argsort(key, kind="stable")]
    part = np.argpartition(key, head)[:head]
    part = part[np.argsort(key[part], kind="stable")]
    rest = np.ones(len(candidates), bool)
    rest[part] = False
    return np.concatenate([candidates[part], candidates[rest]])


def smallest(key: np.ndarray, n: int) -> np.ndarray:
    """Positions of the ``n`` smallest ``key`` values, ties by position (NaN last; among
    NaNs the choice is arbitrary), sorted by (key, position). Per-partition results merge:
    the smallest of the partitions' smallest are the whole's."""
    n = min(n, len(key))
    if n == 0:
        return np.zeros(0, np.int64)
    from .._fast import use_fast

    if key.dtype in (np.float32, np.float64) and n <= 64 and use_fast(len(key)):
        out = np.empty(n, np.int64)
        _smallest_scan(np.ascontiguousarray(key), out)
        return out
    idx = np.argpartition(key, n - 1)[:n] if len(key) > n else np.arange(len(key))
    kth = key[idx].max()
    if len(key) > n and not np.isnan(kth):
        # argpartition picks among ties at the cut arbitrarily (and differently across
        # numpy versions): take every face beyond the cut, then the first tied ones
        beyond = np.flatnonzero(key < kth)
        idx = np.concatenate([beyond, np.flatnonzero(key == kth)[:n - len(beyond)]])
    return idx[np.lexsort((idx, key[idx]))]


@njit(cache=True, nogil=True)
def _smallest_scan(key, out):  # pragma: no cover - compiled; tested against the numpy path
    """``smallest`` in one pass: the ``len(out)`` first positions in (key, position) order
    kept sorted by insertion (a later position never displaces an equal key), NaNs after
    the numbers by position."""
    n = out.shape[0]
    best = np.empty(n, key.dtype)
    k = 0
    n_nan = 0
    for i in range(key.shape[0]):
        x = key[i]
        if x != x:
            n_nan += 1
            continue
        if k == n and not x < best[n - 1]:
            continue
        j = k if k < n else n - 1
        while j > 0 and best[j - 1] > x:
            best[j] = best[j - 1]
            out[j] = out[j - 1]
            j -= 1
        best[j] = x
        out[j] = i
        if k < n:
            k += 1
    if k < n:  # fewer numbers than wanted: NaNs by position
        for i in range(key.shape[0]):
            if k == n:
                break
            if key[i] != key[i]:
                out[k] = i
                k += 1
