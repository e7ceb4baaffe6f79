"""Optional numba kernels for the topology hot paths (``pip install tinvalidate[fast]``).

Same answers as the numpy kernels in ``topology.py`` (tests compare them on random broken
meshes), in linear time: a counting sort of half-edges by their lower vertex replaces the
global sort, and union-find over corners and vertices replaces pointer doubling and the
sparse-graph search. Used for large meshes only (``use_fast``), so small runs never pay
numba's import and cache-load time.
"""

from __future__ import annotations

import bisect
import os
from importlib.util import find_spec
from typing import Any

import numpy as np

# Measured (S+M+T+G, CPU): at 1M faces numpy 1.5 s vs numba 1.5 s on a random-order
# unstructured mesh and 0.9 vs 0.45 s on a grid, where importing numba and loading its
# cache costs ~0.5-0.9 s more; at 4M faces (grid) numpy 5.0 s vs numba 2.2 s.
FAST_MIN_FACES = 2_000_000
# Compiling the kernels costs 10-14 s CPU once (numba's on-disk cache then has them), which
# one run only wins back at tens of millions of faces: with a cold cache, runs below this
# size stay on numpy rather than pay it (the first run after install costs a warm run).
COLD_COMPILE_FACES = 5_000_000

# numba costs 0.4 s to import: find it without importing it (the kernels compile, and
# import numba, on their first call, which only large meshes make)
HAVE_NUMBA = find_spec("numba") is not None


class LazyKernel:
    """A function that becomes ``numba.njit(**options)(fn)`` on its first call.

    Kernels that call other kernels find them through the module's globals at compile
    time, so compiling one first replaces the lazy helpers it names by their dispatchers.
    Without numba the plain Python function runs (only tests do that, on tiny inputs).
    """

    def __init__(self, fn: Any, options: dict[str, Any]):
        self.py_func = fn
        self.options = options
        self.dispatcher: Any = None
        self.__name__ = fn.__name__
        self.__doc__ = fn.__doc__

    def compile(self) -> Any:
        """The numba dispatcher (it compiles a variant on the first call with new types)."""
        if self.dispatcher is None:
            if not HAVE_NUMBA:
                self.dispatcher = self.py_func
                return self.dispatcher
            import numba

            g = self.py_func.__globals__
            for name in self.py_func.__code__.co_names:
                if isinstance(g.get(name), LazyKernel):
                    g[name] = g[name].compile()
            self.dispatcher = numba.njit(**self.options)(self.py_func)
        return self.dispatcher

    def __call__(self, *args: Any) -> Any:
        try:
            return (self.dispatcher or self.compile())(*args)
        except RuntimeError as exc:
            # numba writes a cache index before its data file, so a process can read an entry
            # another numba (another LLVM) wrote, mid-rewrite: compile afresh, uncached
            if "LLVM bitcode" not in str(exc) or not self.options.get("cache"):
                raise
            self.options = {**self.options, "cache": False}
            self.dispatcher = None
            return self.compile()(*args)


def njit(*args: Any, **options: Any) -> Any:
    """``numba.njit`` that neither imports numba nor compiles until the first call."""
    if args and callable(args[0]):
        return LazyKernel(args[0], options)
    return lambda fn: LazyKernel(fn, options)


def use_fast(n_faces: int) -> bool:
    """numba kernels for meshes of at least FAST_MIN_FACES faces when they are in numba's
    cache (else from COLD_COMPILE_FACES, which compiles and caches them), unless
    ``TINVALIDATE_NUMBA`` says otherwise (``1`` forces them, ``0`` turns them off)."""
    env = os.environ.get("TINVALIDATE_NUMBA")
    if env == "0" or not HAVE_NUMBA:
        return False
    if env == "1" or n_faces >= COLD_COMPILE_FACES:
        return True
    return n_faces >= FAST_MIN_FACES and kernels_cached()


_CACHED: list[bool] = []


def kernels_cached() -> bool:
    """Whether numba's on-disk cache holds the edge-table kernel (the first every run
    needs; the others are compiled in the same runs) for this source and machine.
    Decided once per process, so one mesh never mixes the two kinds of kernels."""
    if not _CACHED:
        try:  # numba's cache index (private API, stable since numba 0.49); doubt = warm
            index = _bucket_counts.compile()._cache._cache_file._load_index()
            _CACHED.append(bool(index))
        except Exception:  # pragma: no cover - another numba layout
            _CACHED.append(True)
    return _CACHED[0]


def index_dtype(n: int) -> type:
    """The one integer type kernels see for indices below ``n``."""
    return np.int32 if n < 2**31 - 1 else np.int64


def frozen(a: Any, dtype: Any) -> np.ndarray:
    """``a`` as a read-only C-contiguous ``dtype`` array (a view when it already is one).

    numba compiles (and caches) one variant per argument type, writable and read-only
    arrays included; handing every kernel read-only arrays of one dtype per argument
    keeps it at one variant per kernel whoever calls it."""
    a = np.ascontiguousarray(a, dtype=dtype)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


@njit(cache=True, nogil=True)
def _bucket_counts(flat, v_lo, v_hi, cnt, t):  # pragma: no cover - compiled
    """One range's share of the counting sort of half-edges by lower vertex: into
    ``cnt[lo + 1]`` the half-edges whose lower vertex ``lo`` is in ``[v_lo, v_hi)``, into
    ``t`` the corners at the range's vertices (threads on disjoint ranges write disjoint
    entries)."""
    for h0 in range(0, flat.shape[0], 3):  # per face: no modulo in the loop
        a, b, c = flat[h0], flat[h0 + 1], flat[h0 + 2]
        lo = min(a, b)
        if v_lo <= lo < v_hi:
            cnt[lo + 1] += 1
        lo = min(b, c)
        if v_lo <= lo < v_hi:
            cnt[lo + 1] += 1
        lo = min(c, a)
        if v_lo <= lo < v_hi:
            cnt[lo + 1] += 1
        if v_lo <= a < v_hi:
            t[a] += 1
        if v_lo <= b < v_hi:
            t[b] += 1
        if v_lo <= c < v_hi:
            t[c] += 1


@njit(cache=True, nogil=True)
def _bucket_fill(flat, v_lo, v_hi, cnt, pos, hi, hid):  # pragma: no cover - compiled
    """The range's half-edges into their buckets ``cnt[v]:cnt[v + 1]`` (``cnt`` summed;
    ``pos`` a copy of it the pass uses up: allocated by the caller, as a thread's own
    allocations would stay in a malloc arena of its own), each bucket sorted stably by
    higher vertex ``hi`` with the half-edge ids ``hid`` alongside; returns the range's
    number of distinct edges."""
    for h0 in range(0, flat.shape[0], 3):
        for s in range(3):
            a = flat[h0 + s]
            b = flat[h0 + (s + 1 if s < 2 else 0)]
            lo = min(a, b)
            if lo < v_lo or lo >= v_hi:
                continue
            p = pos[lo]
            hi[p] = max(a, b)
            hid[p] = h0 + s
            pos[lo] = p + 1
    # stable insertion sort of each bucket by hi (buckets hold the few edges of one vertex),
    # counting the bucket's distinct edges as it goes
    n_e = 0
    for v in range(v_lo, v_hi):
        s, e = cnt[v], cnt[v + 1]
        if e - s > 48:
            o = np.argsort(hi[s:e], kind="mergesort")
            hi[s:e] = hi[s:e][o]
            hid[s:e] = hid[s:e][o]
        else:
            for i in range(s + 1, e):
                x, y = hi[i], hid[i]
                j = i - 1
                while j >= s and hi[j] > x:
                    hi[j + 1] = hi[j]
                    hid[j + 1] = hid[j]
                    j -= 1
                hi[j + 1] = x
                hid[j + 1] = y
        for i in range(s, e):
            if i == s or hi[i] != hi[i - 1]:
                n_e += 1
    return n_e


@njit(cache=True, nogil=True)
def _emit_edges(cnt, hi, v_lo, v_hi, k, edges, first, counts, d, cross):  # pragma: no cover
    """The range's distinct edges from its sorted buckets, from edge id ``k`` on: (lo, hi),
    first position, face count; d(v) counted at both ends inside the range, the edges whose
    higher end is beyond it (another range's: few, on a mesh numbered in space) listed in
    ``cross``; returns how many."""
    n_cross = 0
    for v in range(v_lo, v_hi):
        e = cnt[v + 1]
        i = cnt[v]
        while i < e:
            w = hi[i]
            j = i + 1
            while j < e and hi[j] == w:
                j += 1
            edges[k, 0] = v
            edges[k, 1] = w
            first[k] = i
            counts[k] = j - i
            d[v] += 1
            if w < v_hi:
                d[w] += 1
            else:
                cross[n_cross] = k
                n_cross += 1
            k += 1
            i = j
    return n_cross


def edge_table_flat(flat: np.ndarray, n_vertices: int, like: np.ndarray):
    """(edges, counts, hid, first, t, d) of the half-edges ``flat`` (corner ``3 f + s`` runs
    from ``flat[3 f + s]`` to the next corner of face ``f``): unique edges sorted by
    (lo, hi), their face counts, half-edge ids grouped by edge (ascending within one), each
    edge's first position; per vertex t(v) (corners) and d(v) (unique edges, a self-loop
    twice), counted in the same passes. ``edges``, ``counts`` and ``first`` have the dtype
    of the empty array ``like`` (int64 for ``EdgeIncidence``; int32 halves them for the
    renumbered path's internal table).

    A counting sort by lower vertex in linear time, on ranges of vertices one thread each
    (``_threads``): every range's pass reads all the faces and writes its own buckets, so
    the table is the same for any number of ranges."""
    from . import _threads

    ranges = _threads.ranges(n_vertices, _threads.count(len(flat) // 3))
    cnt = np.zeros(n_vertices + 1, np.int64)
    t = np.zeros(n_vertices, np.int64)
    _threads.run(_bucket_counts, [(flat, lo, hi, cnt, t) for lo, hi in ranges])
    np.cumsum(cnt, out=cnt)
    hi = np.empty(flat.shape[0], flat.dtype)  # int32 faces: half the memory to touch
    hid = np.empty(flat.shape[0], flat.dtype)
    pos = cnt[:-1].copy()
    n_es = _threads.run(_bucket_fill, [(flat, lo, vh, cnt, pos, hi, hid) for lo, vh in ranges])
    del pos
    n_e = int(sum(n_es))
    edges = np.empty((n_e, 2), like.dtype)
    first = np.empty(n_e, like.dtype)
    counts = np.empty(n_e, like.dtype)
    d = np.zeros(n_vertices, np.int64)
    starts = np.cumsum([0, *n_es])
    crosses = [np.empty(n if i < len(ranges) - 1 else 0, np.int64)  # untouched but the few
               for i, n in enumerate(n_es)]
    n_cross = _threads.run(_emit_edges, [
        (cnt, hi, lo, vh, int(starts[i]), edges, first, counts, d, crosses[i])
        for i, (lo, vh) in enumerate(ranges)])
    for c, n in zip(crosses, n_cross, strict=True):
        np.add.at(d, edges[c[:n], 1], 1)
    return edges, counts, hid, first, t, d


@njit(cache=True, nogil=True)
def _find(parent, x):  # pragma: no cover - compiled
    root = x
    while parent[root] != root:
        root = parent[root]
    while parent[x] != root:
        nxt = parent[x]
        parent[x] = root
        x = nxt
    return root


@njit(cache=True, nogil=True)
def _union(parent, a, b):  # pragma: no cover - compiled
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra != rb:
        if ra < rb:
            parent[rb] = ra
        else:
            parent[ra] = rb


@njit(cache=True, nogil=True)
def _corner_of(flat, f, v):  # pragma: no cover - compiled
    """The first corner of face ``f`` at vertex ``v`` (its last when none is), in
    arithmetic rather than branches: on a mesh in no regular order the branches were a
    misprediction per call."""
    base = 3 * f
    c0 = np.int64(flat[base] != v)
    c1 = np.int64(flat[base + 1] != v)
    return base + c0 * (1 + c1)


@njit(cache=True, nogil=True)
def _join(parent, a, b):  # pragma: no cover - compiled
    """``_union`` that says whether it joined two sets."""
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra == rb:
        return False
    if ra < rb:
        parent[rb] = ra
    else:
        parent[ra] = rb
    return True


@njit(cache=True, nogil=True)
def _singletons(flat, n_vertices):  # pragma: no cover - compiled
    """The union-find forests the fan and component passes start from: every corner of
    ``flat`` its own root, every vertex its own root (both in the faces' dtype: int32
    halves them), no joins."""
    parent = np.empty(flat.shape[0], flat.dtype)
    for c in range(flat.shape[0]):
        parent[c] = c
    vparent = np.empty(n_vertices, flat.dtype)
    for v in range(n_vertices):
        vparent[v] = v
    return parent, vparent, np.zeros(n_vertices, np.int64)


@njit(cache=True, nogil=True)
def _corner_sum(flat, f):  # pragma: no cover - compiled
    base = 3 * f
    return np.int64(flat[base]) + np.int64(flat[base + 1]) + np.int64(flat[base + 2])


@njit(cache=True, nogil=True)
def _fin_copies(flat, hs, ids, a, b, dup):  # pragma: no cover - compiled
    """Marks in ``dup`` the copies among the faces of half-edges ``hs`` (all on edge
    (a, b)): each such face is {a, b, x} with x = its corner sum - a - b, so faces with
    equal x are one vertex set; in each set every face but the least id (``ids[face]``,
    or the face itself when ``ids`` is empty) is a copy."""
    c = hs.shape[0]
    key = np.empty(c, np.int64)
    fid = np.empty(c, np.int64)
    for m in range(c):
        f = hs[m] // 3
        key[m] = _corner_sum(flat, f) - a - b
        fid[m] = f if ids.shape[0] == 0 else ids[f]
    o = np.argsort(key)
    k = 0
    while k < c:
        m = k
        least = fid[o[k]]
        while m + 1 < c and key[o[m + 1]] == key[o[k]]:
            m += 1
            least = min(least, fid[o[m]])
        for j in range(k, m + 1):
            if fid[o[j]] != least:
                dup[fid[o[j]]] = True
        k = m + 1


@njit(cache=True, nogil=True)
def _links_part(flat, edges, counts, order, first, v_lo, v_hi, e_lo, e_hi, ids, parent,
                vparent, joins, dup, marked):  # pragma: no cover - compiled
    """One vertex range's share of ``_links``, over its edges ``e_lo:e_hi`` (those whose
    lower vertex is in the range): the fan joins at its vertices (a corner only ever joins
    corners at its own vertex) and the vertex unions, for the edges whose higher end ``b``
    is in the range too; the copies it sees into ``dup``. The edges left for later go to
    ``marked[e_lo:]``, one entry each, ``e << 2`` with bit 1 for a same-way edge and bit 0
    for one across ranges (``_links_finish`` joins those); returns how many."""
    n_marked = e_lo
    renumbered = ids.shape[0] != 0
    for e in range(e_lo, e_hi):
        a, b = edges[e, 0], edges[e, 1]
        inside = b < v_hi
        mark = np.int64(0)
        if inside:
            _union(vparent, a, b)
        else:
            mark = np.int64(1)
        if counts[e] == 2:
            h1 = order[first[e]]
            h2 = order[first[e] + 1]
            if flat[h1] == flat[h2]:
                mark |= 2
            f1 = h1 // 3
            f2 = h2 // 3
            if f1 != f2 and _corner_sum(flat, f1) == _corner_sum(flat, f2):
                if renumbered:
                    dup[max(ids[f1], ids[f2])] = True
                else:
                    dup[max(f1, f2)] = True
            if _join(parent, _corner_of(flat, f1, a), _corner_of(flat, f2, a)):
                joins[a] += 1
            if inside and _join(parent, _corner_of(flat, f1, b), _corner_of(flat, f2, b)):
                joins[b] += 1
        elif counts[e] > 2:
            _fin_copies(flat, order[first[e]:first[e] + counts[e]], ids, a, b, dup)
        if mark:
            marked[n_marked] = (np.int64(e) << 2) | mark
            n_marked += 1
    return n_marked - e_lo


@njit(cache=True, nogil=True)
def _links_finish(flat, edges, counts, order, first, cross, t, parent, vparent,
                  joins):  # pragma: no cover - compiled
    """``_links``'s last pass, after every range's: the joins at the higher end of the
    edges across ranges (few, on a mesh numbered in space) and their vertex unions, then
    fans, components and the corners at vertices with other than one fan."""
    n_vertices = t.shape[0]
    for i in range(cross.shape[0]):
        e = cross[i]
        b = edges[e, 1]
        _union(vparent, edges[e, 0], b)
        if counts[e] == 2:
            h1 = order[first[e]]
            h2 = order[first[e] + 1]
            if _join(parent, _corner_of(flat, h1 // 3, b), _corner_of(flat, h2 // 3, b)):
                joins[b] += 1
    fans = joins  # fans = t - joins, in place (40 MB fewer at 5M vertices)
    comp = np.full(n_vertices, -1, np.int64)
    n_comp = 0
    n_sp = 0  # corners at vertices with other than one fan (none on a clean mesh)
    for v in range(n_vertices):
        fans[v] = t[v] - joins[v]
        if t[v] == 0:
            continue
        if fans[v] != 1:
            n_sp += t[v]
        # a set's root is its least vertex (_union), a used one, numbered before v unless
        # it is v: no table of root ids
        r = _find(vparent, v)
        if r == v:
            comp[v] = n_comp
            n_comp += 1
        else:
            comp[v] = comp[r]
    corners = np.empty(n_sp, np.int64)
    labels = np.empty(n_sp, flat.dtype)
    n_sp = 0
    for c in range(flat.shape[0] if corners.shape[0] else 0):
        if fans[flat[c]] != 1:
            corners[n_sp] = c
            labels[n_sp] = _find(parent, c)
            n_sp += 1
    return fans, corners, labels, n_comp, comp


def _links(flat, edges, counts, order, first, t, n_vertices, ids):
    """One pass over the edge table for everything the manifold and topology layers need
    of the vertex links: (fans per vertex, corners at vertices with other than one fan
    (ascending) and their fan labels, the number of face components and each vertex's
    component (-1 for an unused one), the edges whose two faces traverse them the same way
    (ascending), the faces that repeat an earlier face's vertex set (S103, ascending)).

    Copies: two faces with one vertex set share all their edges, and two faces on one edge
    (a, b) are one set when their corner sums are equal (the third vertex is the sum less
    a and b); on an edge with more faces, ``_fin_copies`` groups them by that vertex.
    Fans: union-find of corners across edges with exactly two faces, any orientation; a
    vertex's corners start as t(v) sets and every join of two of them removes one, so
    fans = t(v) - joins(v) with no second pass finding every corner's root. Components:
    union-find of vertices across every edge, numbered by first appearance in vertex
    order among vertices with a face. ``ids`` numbers the faces for S103 when they are a
    reordering of the file's (``ids[row]`` = file row; empty: the rows are the file's), so
    the least file row of a set is the one kept.

    The pass runs on ranges of vertices, one thread each (``_threads``): a corner joins
    only corners at its own vertex, and a union-find whose roots are each set's least
    member ends with the same roots in any order of unions, so the answer is the same for
    any number of ranges."""
    from . import _threads

    ranges = _threads.ranges(n_vertices, _threads.count(len(flat) // 3))
    lows = edges[:, 0]  # sorted: bisect reads 25 of them, searchsorted would copy them all
    bounds = [bisect.bisect_left(lows, lo) for lo, _ in ranges] + [len(lows)]
    parent, vparent, joins = _singletons(flat, n_vertices)
    dup = np.zeros(len(flat) // 3, np.bool_)
    marked = np.empty(len(lows), np.int64)  # untouched but the few entries written
    got = _threads.run(_links_part, [
        (flat, edges, counts, order, first, lo, vh, int(bounds[i]), int(bounds[i + 1]), ids,
         parent, vparent, joins, dup, marked) for i, (lo, vh) in enumerate(ranges)])
    marked = np.concatenate([marked[bounds[i]:bounds[i] + n] for i, n in enumerate(got)])
    same = marked[(marked & 2) != 0] >> 2
    cross = marked[(marked & 1) != 0] >> 2
    del marked
    fans, corners, labels, n_comp, comp = _links_finish(flat, edges, counts, order, first,
                                                        cross, t, parent, vparent, joins)
    return fans, corners, labels, n_comp, comp, same, np.flatnonzero(dup)


@njit(cache=True, nogil=True)
def _components(edges, used, n_vertices):  # pragma: no cover - compiled
    parent = np.arange(n_vertices)
    for e in range(edges.shape[0]):
        _union(parent, edges[e, 0], edges[e, 1])
    comp = np.full(n_vertices, -1, np.int64)
    root_id = np.full(n_vertices, -1, np.int64)
    n = 0
    for v in range(n_vertices):
        if not used[v]:
            continue
        r = _find(parent, v)
        if root_id[r] < 0:
            root_id[r] = n
            n += 1
        comp[v] = root_id[r]
    return n, comp


def edge_table(faces: np.ndarray, n_vertices: int):
    """(edges, face_count, order, first) exactly as ``topology.edge_incidence`` gives them,
    then t(v) and d(v)."""
    it = index_dtype(max(n_vertices, 3 * len(faces)))
    return edge_table_flat(frozen(faces, it).reshape(-1), n_vertices, np.zeros(0, np.int64))


def links(faces: np.ndarray, edges, counts, order, first, t, n_vertices: int):
    """``_links`` on any caller's arrays (one compiled variant)."""
    it = index_dtype(max(n_vertices, 3 * len(faces)))
    return _links(frozen(faces, it).reshape(-1), frozen(edges, np.int64),
                  frozen(counts, np.int64), frozen(order, it), frozen(first, np.int64),
                  frozen(t, np.int64), n_vertices, frozen(np.zeros(0, it), it))


def components(edges: np.ndarray, faces: np.ndarray, n_vertices: int):
    used = np.zeros(n_vertices, bool)
    used[faces.reshape(-1)] = True
    return _components(frozen(edges, np.int64), frozen(used, np.bool_), n_vertices)


@njit(cache=True, nogil=True)
def _min_max(flat, lo, hi):  # pragma: no cover - compiled
    """(smallest, largest) of ``flat[lo:hi]`` (not empty)."""
    a = flat[lo]
    b = flat[lo]
    for i in range(lo, hi):
        a = min(a, flat[i])
        b = max(b, flat[i])
    return a, b


def index_range(faces: np.ndarray) -> tuple[int, int] | None:
    """(smallest, largest) index of int32 or int64 ``faces`` (not empty) in one pass (numpy
    takes two), on ranges of rows one thread each; None for another dtype."""
    from . import _threads

    if faces.dtype not in (np.int32, np.int64):
        return None
    flat = frozen(faces.reshape(-1), faces.dtype)
    parts = _threads.run(_min_max, [
        (flat, 3 * lo, 3 * hi)
        for lo, hi in _threads.ranges(len(faces), _threads.count(len(faces)))])
    return int(min(p[0] for p in parts)), int(max(p[1] for p in parts))


@njit(cache=True, nogil=True)
def _repeated_index(faces, lo, hi, out):  # pragma: no cover - compiled
    for i in range(lo, hi):
        a, b, c = faces[i, 0], faces[i, 1], faces[i, 2]
        out[i] = (a == b) | (b == c) | (a == c)


def repeated_index(faces: np.ndarray) -> np.ndarray:
    """Mask of the faces naming one vertex twice, in one pass (numpy's takes five), on
    ranges of rows one thread each."""
    from . import _threads

    f = frozen(faces, np.int32 if faces.dtype == np.int32 else np.int64)
    out = np.empty(len(f), np.bool_)
    _threads.run(_repeated_index, [
        (f, lo, hi, out) for lo, hi in _threads.ranges(len(f), _threads.count(len(f)))])
    return out


@njit(cache=True, nogil=True)
def _duplicate_faces(faces, ids, n_vertices):  # pragma: no cover - compiled
    """Mask over ``ids`` (each row's face number) of the copies: every face whose vertex set
    equals one with a smaller number (rows may come in any order)."""
    n = faces.shape[0]
    lo = np.empty(n, np.int64)
    mid = np.empty(n, np.int64)
    hi = np.empty(n, np.int64)
    cnt = np.zeros(n_vertices + 1, np.int64)
    for i in range(n):
        a, b, c = faces[i, 0], faces[i, 1], faces[i, 2]
        if a > b:
            a, b = b, a
        if b > c:
            b, c = c, b
        if a > b:
            a, b = b, a
        lo[i], mid[i], hi[i] = a, b, c
        cnt[a + 1] += 1
    for v in range(n_vertices):
        cnt[v + 1] += cnt[v]
    pos = cnt[:-1].copy()
    fid = np.empty(n, np.int64)
    for i in range(n):
        fid[pos[lo[i]]] = i
        pos[lo[i]] += 1
    dup = np.zeros(n, np.bool_)
    for v in range(n_vertices):
        s, e = cnt[v], cnt[v + 1]
        if e - s > 64:  # a big fan: sort the bucket by (mid, hi); in each run keep the least id
            rows = fid[s:e]
            key = mid[rows] * n_vertices + hi[rows]
            o = np.argsort(key, kind="mergesort")
            k = 0
            while k < e - s:
                m = k
                least = ids[rows[o[k]]]
                while m + 1 < e - s and key[o[m + 1]] == key[o[k]]:
                    m += 1
                    least = min(least, ids[rows[o[m]]])
                for j in range(k, m + 1):
                    if ids[rows[o[j]]] != least:
                        dup[ids[rows[o[j]]]] = True
                k = m + 1
            continue
        for i in range(s + 1, e):  # buckets are tiny: compare pairwise within
            fi = fid[i]
            for j in range(s, i):
                fj = fid[j]
                if mid[fi] == mid[fj] and hi[fi] == hi[fj] and not dup[ids[fj]]:
                    # the one face of the set not yet marked is its least id so far
                    dup[max(ids[fi], ids[fj])] = True
                    break
    return np.flatnonzero(dup)


def duplicate_faces(faces: np.ndarray, n_vertices: int,
                    ids: np.ndarray | None = None) -> np.ndarray:
    """Positions of faces whose vertex set equals an earlier face's; ``ids`` numbers the rows
    when they are a reordering of the file's faces (the renumbered path)."""
    it = index_dtype(max(n_vertices, len(faces)))
    if ids is None:
        ids = np.arange(len(faces), dtype=it)
    return _duplicate_faces(frozen(faces, it), frozen(ids, it), n_vertices)


@njit(cache=True, nogil=True)
def _inconsistent_edges(flat, counts, order, first):  # pragma: no cover - compiled
    n = 0
    out = np.empty(counts.shape[0], np.int64)
    for e in range(counts.shape[0]):
        if counts[e] == 2 and flat[order[first[e]]] == flat[order[first[e] + 1]]:
            out[n] = e
            n += 1
    return out[:n]


def inconsistent_edges(faces: np.ndarray, inc, n_vertices: int) -> np.ndarray:
    """Edges with two faces that both traverse them in the same direction (sorted ids)."""
    it = index_dtype(max(n_vertices, 3 * len(faces)))
    return _inconsistent_edges(frozen(faces, it).reshape(-1), frozen(inc.face_count, np.int64),
                               frozen(inc.order, it), frozen(inc.first, np.int64))


@njit(cache=True, nogil=True)
def _fmix(h):  # pragma: no cover - compiled
    """MurmurHash3's 64-bit finaliser: every input bit reaches the low bits a table uses."""
    h ^= h >> np.uint64(33)
    h *= np.uint64(0xFF51AFD7ED558CCD)
    h ^= h >> np.uint64(33)
    h *= np.uint64(0xC4CEB9FE1A85EC53)
    return h ^ (h >> np.uint64(33))


@njit(cache=True, nogil=True)
def _xy_hash(bx, by):  # pragma: no cover - compiled
    """A point's hash from the bit patterns of its x and y: every bit of both reaches every
    bit of the hash (a lattice's coordinates share their low bits, all zero)."""
    return _fmix(_fmix(bx) ^ by)


@njit(cache=True, nogil=True)
def _xy_words(bits, ibits, lo, hi, out):  # pragma: no cover - compiled
    """Per point of rows ``lo:hi`` one uint64 into ``out``: a hash of its (x, y) bits
    (``bits``, the coordinates seen as uint64; -0.0 taken as 0.0) in the high bits, its row
    in the low ``ibits``, so one plain sort puts rows whose hashes tie next to each other
    (MurmurHash3's finaliser mixes)."""
    neg0 = np.uint64(1) << np.uint64(63)
    sh = np.uint64(ibits)
    for i in range(lo, hi):
        bx, by = bits[i, 0], bits[i, 1]
        if bx == neg0:
            bx = np.uint64(0)
        if by == neg0:
            by = np.uint64(0)
        h = _xy_hash(bx, by)
        out[i] = ((h >> sh) << sh) | np.uint64(i)


@njit(cache=True, nogil=True)
def _tied_rows(words, ibits):  # pragma: no cover - compiled
    """The rows (ascending) of sorted ``words`` whose high bits tie with a neighbour's."""
    sh = np.uint64(ibits)
    low = (np.uint64(1) << sh) - np.uint64(1)
    n = words.shape[0]
    tied = np.zeros(n, np.bool_)
    n_t = 0
    for p in range(1, n):
        if (words[p] >> sh) == (words[p - 1] >> sh):
            for q in (p - 1, p):
                r = words[q] & low
                if not tied[r]:
                    tied[r] = True
                    n_t += 1
    out = np.empty(n_t, np.int64)
    k = 0
    for r in range(n if n_t else 0):
        if tied[r]:
            out[k] = r
            k += 1
    return out


def xy_candidates(vertices: np.ndarray) -> np.ndarray:
    """Rows (ascending) that may share their plan-view (x, y) with another row: a superset
    of S105's coincident vertices (equal points hash equal), by one compiled hashing pass
    and one uint64 sort, without the (N, 2) copies and hash temporaries of numpy."""
    v = frozen(vertices, np.float64)
    ibits = max(1, (len(v) - 1).bit_length())
    from . import _threads

    bits = frozen(v.view(np.uint64), np.uint64)
    words = np.empty(len(v), np.uint64)
    _threads.run(_xy_words, [(bits, ibits, lo, hi, words) for lo, hi in
                             _threads.ranges(len(v), _threads.count(2 * len(v)))])  # 2V: about F
    words.sort()
    return _tied_rows(frozen(words, np.uint64), ibits)
