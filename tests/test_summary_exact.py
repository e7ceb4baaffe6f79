"""The statistics of geometry.summary depend on the multiset of values only: the mean is
the correctly rounded mean (oracle: the exact rational sum in Python integers, divided
once), the rank selection of the partitioned engine finds np.sort's order statistics,
and per-partition partials merge to the whole's."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from tinvalidate.geometry import summary as sm


def _exact_total(values: list[float]) -> int:
    """Oracle: the sum in units of 2**-1074, from float.as_integer_ratio (plain Python)."""
    total = 0
    for x in values:
        num, den = float(x).as_integer_ratio()
        total += num * ((1 << 1074) // den)
    return total


def _mean_oracle(values: list[float]) -> float:
    return float(Fraction(_exact_total(values), len(values) << 1074))


_RNG = np.random.default_rng(20)
CASES = {
    "single": np.array([0.1]),
    "subnormals": np.array([5e-324, 1e-310, 3e-320, 2.5e-308]),
    "mixed-magnitudes": np.array([1e300, 1.0, 1e-300, 3.0, 1e16, 7e-5]),
    "cancellation": np.array([1e300, 1.0, -1e300, 1e-300]),
    "positives": _RNG.random(5000) * 10.0 ** _RNG.integers(-300, 300, 5000),
    "signed": _RNG.standard_normal(5000) * 10.0 ** _RNG.integers(-30, 30, 5000),
    "float32": (_RNG.random(20000) * 180).astype(np.float32),
    "float32-extremes": np.array([1e-45, 1.2e-38, 3.4e38, 1.0, -2.5], np.float32),
}


@pytest.mark.parametrize("numba", ["0", "1"])
@pytest.mark.parametrize("name", list(CASES))
def test_exact_sum_and_mean_equal_the_rational_oracle(monkeypatch, name, numba):
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    v = CASES[name]
    total = sm.exact_sum(v)
    assert total == _exact_total(v.tolist())
    assert sm.exact_mean(total, len(v)) == _mean_oracle(v.tolist())
    # math.fsum is the correctly rounded sum; divided by n it is rounded twice, so it can
    # only differ from the exact mean by the second rounding
    if np.all(np.isfinite(v)) and abs(math.fsum(v.tolist())) < 1e308:
        assert abs(sm.exact_mean(total, len(v)) - math.fsum(v.tolist()) / len(v)) <= \
            math.ulp(sm.exact_mean(total, len(v)))


def test_the_mean_of_a_million_values_is_the_same_in_any_order_and_split():
    rng = np.random.default_rng(5)
    v = rng.random(1_000_000) * 10.0 ** rng.integers(-8, 8, 1_000_000)
    want = _mean_oracle(v.tolist())
    means = set()
    for seed in range(3):
        w = v[np.random.default_rng(seed).permutation(len(v))]
        means.add(sm.exact_mean(sm.exact_sum(w), len(w)))
        parts = np.array_split(w, 7 + seed)
        means.add(sm.exact_mean(sum(sm.exact_sum(p) for p in parts), len(w)))
    assert means == {want}
    # summarize reports this mean
    assert sm.summarize(v)[0]["mean"] == want


@pytest.mark.parametrize("name", ["positives", "signed", "float32", "subnormals",
                                  "single"])
def test_rank_selection_over_partitions_equals_sorting(name):
    v = CASES[name]
    ks = sm.needed_ranks(len(v))
    parts = [sm.sort_keys(p) for p in np.array_split(v, min(5, len(v)))]

    def count(groups, bits):
        per = [sm.digit_counts(p, groups, bits) for p in parts]
        return [np.sum(h, axis=0) for h in zip(*per, strict=True)]

    s = np.sort(v.astype(np.float64))
    kmin = int(min(p.min() for p in parts))
    vary = 0
    for p in parts:
        vary |= int(np.bitwise_or.reduce(p ^ np.uint64(kmin)))
    for bits in (3, 8, 11):  # every key bit, or only the varying ones
        assert sm.select_ranks(count, ks, bits=bits) == {k: float(s[k]) for k in ks}
        assert sm.select_ranks(count, ks, kmin, vary, bits) == {k: float(s[k]) for k in ks}
    if name in ("positives", "subnormals"):
        return  # summarize's 64-bin histogram over 1e-300..1e300 is not the point here
    st, _ = sm.summarize(v)
    assert {p: st[f"p{p}"] for p in sm.PERCENTILES} == {
        p: float(np.percentile(v.astype(np.float64), p)) for p in sm.PERCENTILES}


def test_rank_selection_of_equal_values():
    keys = sm.sort_keys(np.full(5, 45.0))
    got = sm.select_ranks(lambda g, b: sm.digit_counts(keys, g, b), [0, 4], int(keys[0]), 0)
    assert got == {0: 45.0, 4: 45.0}


def test_rank_selection_orders_signed_zeros_and_ties():
    v = np.array([0.0, -0.0, 2.0, 2.0, -1.5, 2.0, -1e-320])
    keys = sm.sort_keys(v)
    got = sm.select_ranks(lambda g, b: sm.digit_counts(keys, g, b), list(range(len(v))))
    assert [got[k] for k in range(len(v))] == [-1.5, -1e-320, -0.0, 0.0, 2.0, 2.0, 2.0]
    assert math.copysign(1.0, got[2]) == -1.0


def test_smallest_breaks_ties_by_position_and_merges_over_partitions():
    key = np.array([3.0, 1.0, np.nan, 1.0, 0.5, 1.0, 9.0, 1.0, np.inf])
    assert sm.smallest(key, 4).tolist() == [4, 1, 3, 5]
    parts = [(0, 4), (4, 7), (7, 9)]
    merged = np.concatenate([sm.smallest(key[a:b], 4) + a for a, b in parts])
    merged = merged[np.lexsort((merged, key[merged]))][:4]
    assert merged.tolist() == [4, 1, 3, 5]
    assert sm.smallest(key, 9)[-2:].tolist() == [8, 2]  # inf, then NaN last


_F32 = {  # float32 measures above the compiled paths' 65536 values, crowded and spread
    "spread": (_RNG.gamma(4.0, 10.0, 300_000)).astype(np.float32),
    "two-values": np.where(np.arange(200_001) % 3, 45.0, 45.000004).astype(np.float32),
    "crowded-ones": np.maximum(1.0, _RNG.lognormal(0.0, 0.05, 250_000)).astype(np.float32),
    "signed": (_RNG.standard_normal(100_000) * 10.0 ** _RNG.integers(-40, 30, 100_000)
               ).astype(np.float32),
}


@pytest.mark.parametrize("name", list(_F32))
def test_compiled_float32_percentiles_and_histogram_equal_numpy(monkeypatch, name):
    v = _F32[name]
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    fast = sm.summarize(v, hist_range=(0.0, 60.0))
    fast_own = sm.summarize(v)
    s = np.sort(v.astype(np.float64))
    ks = sm.needed_ranks(len(v))
    assert sm._order_stats(v, ks, float(v.min()), float(v.max())) == {k: float(s[k])
                                                                        for k in ks}
    assert {p: fast[0][f"p{p}"] for p in sm.PERCENTILES} == {
        p: float(np.percentile(v.astype(np.float64), p)) for p in sm.PERCENTILES}
    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
    assert sm.summarize(v, hist_range=(0.0, 60.0)) == fast
    assert sm.summarize(v) == fast_own
    for lo, hi in ((0.0, 60.0), (180.0 / 7, 200.0 / 3), (45.0, 45.0), (-1e-3, 1e-3)):
        want = sm.histogram_counts(v, lo, hi)
        monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
        assert sm.histogram_counts(v, lo, hi).tolist() == want.tolist()
        assert sm.histogram_counts(v.astype(np.float64), lo, hi).tolist() == \
            np.bincount(sm._bins(v.astype(np.float64), lo, 64 / ((hi if hi > lo else lo + 1)
                                                             - lo), 64), minlength=64).tolist()
        monkeypatch.setenv("TINVALIDATE_NUMBA", "0")


@pytest.mark.parametrize("numba", ["0", "1"])
def test_smallest_on_ties_infinities_and_nans_is_the_same_on_both_paths(monkeypatch, numba):
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    key = np.array([3.0, 1.0, np.nan, 1.0, 0.5, 1.0, 9.0, 1.0, np.inf, -np.inf, -0.0, 0.0])
    assert sm.smallest(key, 6).tolist() == [9, 10, 11, 4, 1, 3]  # -inf, zeros, 0.5, 1.0s
    assert sm.smallest(key, 12)[-3:].tolist() == [6, 8, 2]  # 9, inf, then NaN last
    assert sm.smallest(key.astype(np.float32), 7).tolist() == [9, 10, 11, 4, 1, 3, 5]
    assert sm.smallest(np.full(100_000, 45.0, np.float32), 10).tolist() == list(range(10))
    assert sm.smallest(-np.arange(100_000.0), 3).tolist() == [99_999, 99_998, 99_997]
    nan_only = sm.smallest(np.array([np.nan, 2.0, np.nan]), 3)
    assert nan_only[0] == 1 and sorted(nan_only[1:].tolist()) == [0, 2]


@pytest.mark.parametrize("value", [45.0, 1.0, -2.5, 0.0, 1e-40, 60.0, 75.0])
def test_summary_of_one_repeated_float32_value_is_the_numpy_paths(monkeypatch, value):
    v = np.full(100_000, value, np.float32)
    if value == 0.0:
        v[::3] = -0.0  # signed zeros: one value to min/max
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    fast = sm.summarize(v, hist_range=(0.0, 60.0)), sm.summarize(v)
    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
    assert (sm.summarize(v, hist_range=(0.0, 60.0)), sm.summarize(v)) == fast
    assert fast[0][0]["mean"] == float(np.float32(value))


def test_histogram_precision_follows_numpy_promotion(monkeypatch):
    """A float32 measure binned against a numpy float64 range is binned in float64 by the
    numpy path (NEP 50: numpy scalars are not weak); the compiled paths do the same."""
    v = (np.random.default_rng(9).random(2_000_000) * 60).astype(np.float32)
    lo, hi = np.float64(1.0) / 3, np.float64(59.9)
    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
    want = sm.histogram_counts(v, lo, hi), sm.summarize(v, hist_range=(lo, hi))
    if np.result_type(v, lo) != np.result_type(v, float(lo)):  # numpy >= 2 (NEP 50)
        assert want[0].tolist() != sm.histogram_counts(v, float(lo), float(hi)).tolist()
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    assert sm.histogram_counts(v, lo, hi).tolist() == want[0].tolist()
    assert sm.summarize(v, hist_range=(lo, hi)) == want[1]


_F64 = {
    "normal": _RNG.standard_normal(200_000),
    "nan-and-inf": np.where(_RNG.random(200_000) < 0.1, np.nan,
                            np.where(_RNG.random(200_000) < 0.01, -np.inf,
                                     _RNG.standard_normal(200_000))),
    "crowded-ones": np.concatenate([np.ones(300_000), _RNG.random(1000) + 1.0]),
    "wide": np.exp(_RNG.standard_normal(100_000) * 50),
    "subnormal-and-one": np.concatenate([_RNG.random(100_000) * 1e-310, [1.0]]),
    "ties": np.repeat(_RNG.random(700), 100),
    "one-value": np.full(100_000, 2.5),
    "signed-zeros": np.concatenate([np.zeros(50_000), -np.zeros(50_000), _RNG.random(50_000)]),
    "all-nan": np.full(70_000, np.nan),
}


@pytest.mark.parametrize("name", list(_F64))
def test_compiled_float64_summary_equals_numpy_and_sorting(monkeypatch, name):
    """The two-pass compiled float64 summary (``_summarize_f64``) against the numpy path and
    np.percentile / np.sort / the exact rational mean of the finite values."""
    v = _F64[name]
    finite = v[np.isfinite(v)]
    monkeypatch.setenv("TINVALIDATE_NUMBA", "1")
    fast = [sm.summarize(v, hist_range=hr) for hr in (None, (0.0, 1.0), (5.0, 5.0))]
    monkeypatch.setenv("TINVALIDATE_NUMBA", "0")
    assert [sm.summarize(v, hist_range=hr) for hr in (None, (0.0, 1.0), (5.0, 5.0))] == fast
    compiled = sm._summarize_f64(v, 64, sm.PERCENTILES, (0.0, 1.0))
    assert (compiled is None) == (name == "signed-zeros")  # -0.0: the numpy path's
    if compiled is not None:
        assert compiled == fast[1]
    stats = fast[1][0]
    assert stats["count"] == len(finite)
    if len(finite):
        assert {p: stats[f"p{p}"] for p in sm.PERCENTILES} == {
            p: float(np.percentile(finite, p)) for p in sm.PERCENTILES}
        assert stats["mean"] == _mean_oracle(finite.tolist())
        assert (stats["min"], stats["max"]) == (float(finite.min()), float(finite.max()))
        t = np.clip((finite - 0.0) * 64.0, 0, 63).astype(np.int64)
        assert fast[1][1]["counts"] == np.bincount(t, minlength=64).tolist()


@pytest.mark.parametrize("numba", ["0", "1"])
def test_histogram_over_a_range_of_a_few_subnormals(monkeypatch, numba):
    """``bins / (hi - lo)`` overflows to inf when the range is a few subnormals, and
    ``(lo - lo) * inf`` is NaN: the values at ``lo`` go to the first bin, those above it to
    the last (the limit of ever narrower bins), on both paths. It raised ValueError on the
    numpy path and indexed ``counts[int(NaN)]`` in the compiled one."""
    monkeypatch.setenv("TINVALIDATE_NUMBA", numba)
    v = np.array([0.0, 5e-324, 1e-323, 0.0] * 20000)  # 80,000 values: the compiled path too
    counts = sm.histogram_counts(v, 0.0, 1e-323)
    assert counts[0] == 40000 and counts[63] == 40000 and counts.sum() == len(v)
    stats, hist = sm.summarize(v)
    assert (stats["count"], stats["min"], stats["max"]) == (80000, 0.0, 1e-323)
    assert sum(hist["counts"]) == 80000
