"""Statistics of per-face measures held on the workers, one array per face chunk, merged
exactly, so they are the in-memory ``summarize``'s bits: ``summarize`` depends on the
multiset of values only (``geometry.summary``). Up to ``GATHER`` values the driver gathers
them and calls ``summarize``; above, it receives only partials that add over chunks
(counts, exact sums, histograms, the digit histograms of the rank selection, whose levels
cover only the key bits that vary)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry import summary as sm

GATHER = 1 << 20  # values the driver gathers whole (4-8 MB) instead of selecting ranks


def _partial(v: np.ndarray, hist_range: tuple[float, float] | None) -> dict[str, Any]:
    if not len(v):
        return {"n": 0}
    keys = sm.sort_keys(v)
    kmin = int(keys.min())
    return {"n": len(v), "lo": float(v.min()), "hi": float(v.max()), "sum": sm.exact_sum(v),
            "hist": None if hist_range is None else sm.histogram_counts(v, *hist_range),
            "kmin": kmin, "kor": int(np.bitwise_or.reduce(keys ^ np.uint64(kmin)))}


def _first(d: dict[str, Any], ranges: dict[str, tuple[float, float] | None],
           keys: tuple[str, ...]) -> dict[str, Any]:
    """One round trip: every measure's partials and the listed fields."""
    return {"partials": {m: _partial(d["values"][m], r) for m, r in ranges.items()},
            **{k: d[k] for k in keys}}


def _values(d: dict[str, Any], name: str) -> np.ndarray:
    return d["values"][name]


def _hist(d: dict[str, Any], name: str, lo: float, hi: float) -> np.ndarray:
    return sm.histogram_counts(d["values"][name], lo, hi)


def _digits(d: dict[str, Any], name: str, groups: list[tuple[int, int]],
            bits: int) -> list[np.ndarray]:
    return sm.digit_counts(sm.sort_keys(d["values"][name]), groups, bits)


def summarize_chunks(client: Any, futures: list[Any],
                     ranges: dict[str, tuple[float, float] | None],
                     keys: tuple[str, ...] = (), gather: int = GATHER
                     ) -> tuple[dict[str, tuple[dict, dict]], list[dict[str, Any]]]:
    """``summarize`` of each measure in ``ranges`` (name -> histogram range, None: min..max)
    over the chunks ``futures`` (dicts whose ``values[name]`` holds the chunk's finite
    values), and each chunk's fields ``keys``."""
    first = client.gather([client.submit(_first, f, ranges, keys, pure=False)
                           for f in futures])
    out = {}
    for name, hr in ranges.items():
        parts = [p["partials"][name] for p in first if p["partials"][name]["n"]]
        n = sum(p["n"] for p in parts)
        if n == 0:
            out[name] = ({"count": 0}, {"counts": [], "edges": []})
            continue
        if n <= gather:
            v = np.concatenate(client.gather([client.submit(_values, f, name, pure=False)
                                              for f in futures]))
            out[name] = sm.summarize(v, hist_range=hr)
            continue
        lo, hi = min(p["lo"] for p in parts), max(p["hi"] for p in parts)
        if hr is None:
            hr = (lo, hi)
            counts = np.sum(client.gather([client.submit(_hist, f, name, *hr, pure=False)
                                           for f in futures]), axis=0)
        else:
            counts = np.sum([p["hist"] for p in parts], axis=0)
        kmin = min(p["kmin"] for p in parts)
        vary = 0
        for p in parts:
            vary |= p["kor"] | (p["kmin"] ^ kmin)

        def count(groups: list[tuple[int, int]], bits: int, name: str = name
                  ) -> list[np.ndarray]:
            per = client.gather([client.submit(_digits, f, name, groups, bits, pure=False)
                                 for f in futures])
            return [np.sum(h, axis=0) for h in zip(*per, strict=True)]

        order_stat = sm.select_ranks(count, sm.needed_ranks(n), kmin, vary)
        out[name] = sm.statistics(n, lo, hi, sum(p["sum"] for p in parts), order_stat,
                                  counts, hr)
    return out, first


def listed(first: list[dict[str, Any]], largest: bool, n_worst: int,
           dtype: Any = np.float32) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The failing faces (positions, values: worst first, as ``worst_first``) and the
    ``n_worst`` worst faces (positions, values), from the chunks' shares (in position
    order: chunk by chunk)."""
    cat = (lambda k, t: np.concatenate([g[k] for g in first]) if first  # noqa: E731
           else np.zeros(0, t))
    bad, bad_v = cat("bad", np.int64), cat("bad_v", dtype)
    ranked = sm.worst_first_of(np.arange(len(bad)), bad_v, largest)
    w, wv = cat("worst", np.int64), cat("worst_v", dtype)
    top = np.lexsort((w, -wv if largest else wv))[:n_worst]
    return bad[ranked], bad_v[ranked], w[top], wv[top]
