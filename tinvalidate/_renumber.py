"""Internal vertex renumbering for locality: the topology kernels on a spatially ordered copy.

A mesh whose vertex numbers are in random spatial order (a generator's or an editor's output)
makes every gather and scatter of the topology kernels a cache miss: on a 10M-face
coastal-like mesh the edge table, fans and duplicate search ran 3-7x slower than on the same
mesh in Z-order. When a cheap test says the numbering is scattered, MeshContext renumbers the
vertices once along a Z-order (Morton) curve of their plan position and groups the faces by
their lowest new vertex (counting sorts, linear time) and runs the kernels on that copy. The
results stay in the new numbering; what a check reports is mapped back to the file's numbering
and order when asked for (counts need nothing, findings are few vertices or faces, M201's
and M203's edges get their file-order ids by counting, G406 reads this copy's edge table;
the file-order edge table is built only for the other layers' edge ids), so reports are the
same byte for byte (tests/test_renumber.py compares both paths on broken meshes and on
permuted copies).
numba only: the numpy kernels never take this path (a numpy renumbering costs more than it
saves).
"""

from __future__ import annotations

import os
from functools import cached_property

import numpy as np

from ._fast import (
    _links,
    edge_table_flat,
    frozen,
    index_dtype,
    njit,
)

# Median |f[:, 0] - f[:, 1]| / V above which renumbering pays: 0.29 on a random-order mesh,
# ~1e-2 on real ADCIRC grids, 5e-4 on a row-major grid, ~1e-6 after Z-order. Measured on the
# 10M-face unstructured mesh in Z-order with vertices shuffled within blocks (S+M+T kernels,
# CPU, paired): at 0.029 renumbered 6.4 s vs plain 7.7 s; at 0.003 5.7 s vs 5.3 s.
SCATTERED = 0.01
_SAMPLE = 65_536


def locality(faces: np.ndarray, n_vertices: int) -> float:
    """Median index span of a face's first edge over V, on at most 65536 evenly spaced faces
    (microseconds): small when neighbouring vertices have nearby numbers."""
    if len(faces) == 0 or n_vertices == 0:
        return 0.0
    step = max(1, len(faces) // _SAMPLE)
    s = faces[::step]
    return float(np.median(np.abs(s[:, 0].astype(np.int64) - s[:, 1]))) / n_vertices


def wanted(faces: np.ndarray, n_vertices: int) -> bool:
    """Whether to renumber: ``TINVALIDATE_RENUMBER`` ``1``/``0`` forces it on/off, else the
    locality test. Callers take this path with the numba kernels only."""
    env = os.environ.get("TINVALIDATE_RENUMBER")
    if env in ("0", "1"):
        return env == "1"
    return locality(faces, n_vertices) > SCATTERED


@njit(cache=True, nogil=True)
def _spread(q):  # pragma: no cover - compiled
    q = q & 0xFFFF
    q = (q | (q << 8)) & 0x00FF00FF
    q = (q | (q << 4)) & 0x0F0F0F0F
    q = (q | (q << 2)) & 0x33333333
    return (q | (q << 1)) & 0x55555555


@njit(cache=True, nogil=True)
def _morton_order(x, y, n_bits):  # pragma: no cover - compiled
    """(perm, inv): new -> old and old -> new vertex numbers, Z-order of 2^n_bits cells a
    side over the finite points' bounding box (non-finite points first), stable.

    The cell key and the vertex number share one int64 (``key << 32 | i``), ordered by
    LSD radix passes of at most 12 key bits: each pass's buckets stay in cache, where a
    counting sort over all 4^n_bits cells missed it once per vertex."""
    n = x.shape[0]
    x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
    for i in range(n):
        if np.isfinite(x[i]) and np.isfinite(y[i]):
            x0 = min(x0, x[i])
            x1 = max(x1, x[i])
            y0 = min(y0, y[i])
            y1 = max(y1, y[i])
    span = max(x1 - x0, y1 - y0)
    scale = ((1 << n_bits) - 1) / span if span > 0 and np.isfinite(span) else 0.0
    rec = np.empty(n, np.int64)
    for i in range(n):
        key = np.int64(0)
        if np.isfinite(x[i]) and np.isfinite(y[i]):
            qx = np.int64((x[i] - x0) * scale)
            qy = np.int64((y[i] - y0) * scale)
            key = _spread(qx) | (_spread(qy) << 1)
        rec[i] = (key << 32) | i
    key_bits = 2 * n_bits
    n_pass = (key_bits + 11) // 12
    tmp = np.empty(n, np.int64)
    shift = 32
    for k in range(n_pass):
        bits = (key_bits - (shift - 32) + (n_pass - k) - 1) // (n_pass - k)
        _radix_pass1(rec, tmp, shift, bits)
        rec, tmp = tmp, rec
        shift += bits
    perm = np.empty(n, np.int32)
    inv = np.empty(n, np.int32)
    low = np.int64((1 << 32) - 1)
    for p in range(n):
        i = rec[p] & low
        perm[p] = i
        inv[i] = p
    return perm, inv


@njit(cache=True, nogil=True)
def _radix_pass1(src, dst, shift, bits):  # pragma: no cover - compiled
    """One stable counting-sort pass of int64 words by ``(word >> shift) & mask``."""
    n_b = 1 << bits
    mask = n_b - 1
    cnt = np.zeros(n_b + 1, np.int64)
    for i in range(src.shape[0]):
        cnt[((src[i] >> shift) & mask) + 1] += 1
    for d in range(n_b):
        cnt[d + 1] += cnt[d]
    for i in range(src.shape[0]):
        d = (src[i] >> shift) & mask
        p = cnt[d]
        cnt[d] = p + 1
        dst[p] = src[i]


@njit(cache=True, nogil=True)
def _gather_rows(faces, inv, r_lo, r_hi, shift, rows, cnt):  # pragma: no cover - compiled
    """Rows ``r_lo:r_hi`` of ``faces`` in new vertex numbers into ``rows``, and into
    ``cnt[d + 1]`` how many of them have their lowest new vertex in run ``d``."""
    for i in range(r_lo, r_hi):
        a, b, c = inv[faces[i, 0]], inv[faces[i, 1]], inv[faces[i, 2]]
        rows[i, 0], rows[i, 1], rows[i, 2] = a, b, c
        cnt[(min(a, b, c) >> shift) + 1] += 1


@njit(cache=True, nogil=True)
def _scatter_rows(rows, r_lo, r_hi, shift, pos, out, fperm):  # pragma: no cover - compiled
    """Rows ``r_lo:r_hi`` to their runs, from positions ``pos`` (this range's start in each
    run), recording each one's old row in ``fperm``."""
    for i in range(r_lo, r_hi):
        a, b, c = rows[i, 0], rows[i, 1], rows[i, 2]
        d = min(a, b, c) >> shift
        p = pos[d]
        pos[d] = p + 1
        out[p, 0], out[p, 1], out[p, 2] = a, b, c
        fperm[p] = i


def _renumber_faces(faces: np.ndarray, inv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(new faces, fperm): faces in new vertex numbers, rows kept in their corner order,
    grouped stably by their lowest new vertex's top 12 bits (4096 runs of consecutive
    vertices: each run's faces touch a cache-sized window of every per-vertex array, which
    is all the locality the kernels need); fperm[new row] = old row. One gather pass
    through ``inv`` (the random one) writes the renumbered rows and counts the runs, one
    counting-sort pass streams them to their runs; both on ranges of rows, one thread
    each (``_threads``), a range's rows placed after the lower ranges' in every run, so
    the order is the one a single pass gives."""
    from . import _threads

    n_f = faces.shape[0]
    shift = max(0, max(1, (inv.shape[0] - 1).bit_length()) - 12)
    ranges = _threads.ranges(n_f, _threads.count(n_f))
    rows = np.empty((n_f, 3), faces.dtype)
    cnts = [np.zeros((1 << 12) + 1, np.int64) for _ in ranges]
    _threads.run(_gather_rows, [(faces, inv, lo, hi, shift, rows, c)
                                for (lo, hi), c in zip(ranges, cnts, strict=True)])
    per = np.stack([c[1:] for c in cnts])  # (ranges, runs)
    total = per.sum(axis=0)
    run_start = np.cumsum(total) - total
    below = np.cumsum(per, axis=0) - per  # this run's rows in the lower ranges
    out = np.empty((n_f, 3), faces.dtype)
    fperm = np.empty(n_f, faces.dtype)
    _threads.run(_scatter_rows, [(rows, lo, hi, shift, run_start + below[j], out, fperm)
                                 for j, (lo, hi) in enumerate(ranges)])
    return out, fperm


@njit(cache=True, nogil=True)
def _radix_pass(src, dst, shift, bits):  # pragma: no cover - compiled
    """One stable counting-sort pass of rows (key first) by ``(key >> shift) & mask``:
    2^bits buckets stay in cache, so the scatter streams instead of missing per row."""
    n_b = 1 << bits
    mask = n_b - 1
    cnt = np.zeros(n_b + 1, np.int64)
    for i in range(src.shape[0]):
        cnt[((src[i, 0] >> shift) & mask) + 1] += 1
    for d in range(n_b):
        cnt[d + 1] += cnt[d]
    for i in range(src.shape[0]):
        d = (src[i, 0] >> shift) & mask
        p = cnt[d]
        cnt[d] = p + 1
        for j in range(src.shape[1]):
            dst[p, j] = src[i, j]


@njit(cache=True, nogil=True)
def _records(edges, counts, order, first, flat, perm, fperm):  # pragma: no cover - compiled
    """The renumbered edge table as ``_edges_back``'s records, in the file's numbering: a
    16-byte record per edge (key ``lo << 32 | hi`` in old numbers; its two old half-edge
    ids and whether they run the same way, or ``-1 - i`` for the i-th fin, whose sorted old
    half-edge ids are ``fin_h[fin_start[i]:fin_start[i + 1]]``)."""
    n_e = edges.shape[0]
    rec = np.empty((n_e, 2), np.int64)
    n_fin = 0
    n_fin_h = 0
    for k in range(n_e):
        if counts[k] > 2:
            n_fin += 1
            n_fin_h += counts[k]
    fin_h = np.empty(n_fin_h, np.int64)
    fin_start = np.zeros(n_fin + 1, np.int64)
    n_fin = 0
    for k in range(n_e):
        a, b = perm[edges[k, 0]], perm[edges[k, 1]]
        rec[k, 0] = (np.int64(min(a, b)) << 32) | max(a, b)
        c = counts[k]
        i = first[k]
        h = order[i]
        f = h // 3
        h1 = 3 * np.int64(fperm[f]) + (h - 3 * f)
        if c <= 2:
            h2 = h1
            same = 0
            if c == 2:
                g = order[i + 1]
                f2 = g // 3
                h2 = 3 * np.int64(fperm[f2]) + (g - 3 * f2)
                same = flat[h] == flat[g]
            rec[k, 1] = (min(h1, h2) << 32) | max(h1, h2) | (np.int64(same) << 31)
            continue
        s0 = fin_start[n_fin]  # a fin: its old half-edge ids, sorted, aside
        for m in range(c):
            g = order[i + m]
            f2 = g // 3
            x = 3 * np.int64(fperm[f2]) + (g - 3 * f2)
            q = s0 + m - 1
            while q >= s0 and fin_h[q] > x:
                fin_h[q + 1] = fin_h[q]
                q -= 1
            fin_h[q + 1] = x
        fin_start[n_fin + 1] = s0 + c
        rec[k, 1] = -1 - n_fin
        n_fin += 1
    return rec, fin_h, fin_start


@njit(cache=True, nogil=True)
def _per_vertex_back(inv, fans, t, d, comp):  # pragma: no cover - compiled
    """fans, t(v), d(v) and the vertex components in the file's vertex order, components
    renumbered by first appearance in that order (as ``_fast._links`` numbers them)."""
    n = inv.shape[0]
    fo = np.empty(n, np.int64)
    to = np.empty(n, np.int64)
    do = np.empty(n, np.int64)
    co = np.empty(n, np.int64)
    new_id = np.full(n, -1, np.int64)
    n_seen = 0
    for v in range(n):
        u = inv[v]
        fo[v], to[v], do[v], cu = fans[u], t[u], d[u], comp[u]
        if cu < 0:
            co[v] = -1
            continue
        if new_id[cu] < 0:
            new_id[cu] = n_seen
            n_seen += 1
        co[v] = new_id[cu]
    return fo, to, do, co


@njit(cache=True, nogil=True)
def _edges_back(rec, fin_h, fin_start, flat, n_vertices):  # pragma: no cover - compiled
    """The edge table in the file's numbering from ``_records``: edges sorted by
    (lo, hi) of old numbers, half-edges as old ids ascending within each edge; and M203's
    edges (two faces that traverse it the same way), ascending old edge ids.

    Two cache-sized radix passes order the records by lo (a counting sort over V buckets
    misses the cache once per edge), then each lo's few edges are sorted by hi in place.
    ``rec`` is overwritten."""
    n_e = rec.shape[0]
    vbits = 1
    while (1 << vbits) < n_vertices:
        vbits += 1
    d1 = vbits // 2
    edges = np.empty((n_e, 2), np.int64)  # the radix passes' buffer first (memory peak)
    _radix_pass(rec, edges, 32, d1)
    _radix_pass(edges, rec, 32 + d1, vbits - d1)
    s = 0
    while s < n_e:  # runs of one lo: insertion sort by hi
        lo = rec[s, 0] >> 32
        e = s + 1
        while e < n_e and (rec[e, 0] >> 32) == lo:
            e += 1
        if e - s > 48:
            o = np.argsort(rec[s:e, 0])
            rec[s:e] = rec[s:e][o]
        else:
            for i in range(s + 1, e):
                r0, r1 = rec[i, 0], rec[i, 1]
                j = i - 1
                while j >= s and rec[j, 0] > r0:
                    rec[j + 1, 0] = rec[j, 0]
                    rec[j + 1, 1] = rec[j, 1]
                    j -= 1
                rec[j + 1, 0], rec[j + 1, 1] = r0, r1
        s = e
    counts = np.empty(n_e, np.int64)
    first = np.empty(n_e, np.int64)
    order = np.empty(flat.shape[0], flat.dtype)  # every half-edge is on one edge
    run = 0
    n_bad = 0
    low = np.int64((1 << 32) - 1)
    low31 = np.int64((1 << 31) - 1)
    for i in range(n_e):
        edges[i, 0] = rec[i, 0] >> 32
        edges[i, 1] = rec[i, 0] & low
        hh = rec[i, 1]
        first[i] = run
        if hh >= 0:
            if (hh >> 31) & 1:
                rec[n_bad, 0] = i  # rec's rows before i are done with: reuse them
                n_bad += 1
            h1, h2 = hh >> 32, hh & low31
            order[run] = h1
            if h1 == h2:
                counts[i] = 1
                run += 1
            else:
                order[run + 1] = h2
                counts[i] = 2
                run += 2
            continue
        k = -1 - hh
        c = fin_start[k + 1] - fin_start[k]
        counts[i] = c
        for j in range(c):
            order[run + j] = fin_h[fin_start[k] + j]
        run += c
    return edges, counts, order, first, rec[:n_bad, 0].copy()


@njit(cache=True, nogil=True)
def _file_lo_starts(edges, perm, n_vertices):  # pragma: no cover - compiled
    """Per file vertex ``a``, the number of edges whose lower file end is below ``a``
    (``n_vertices + 1`` entries): where the file-order edge table, sorted by (lo, hi) of
    file numbers, starts the edges of lo ``a``. One pass over the edges counts per new
    vertex (local writes), one pass over the vertices moves the counts to file numbers."""
    ups = np.zeros(n_vertices, np.int32)  # per new vertex: the edges it is the file lo of
    for e in range(edges.shape[0]):
        x, y = edges[e, 0], edges[e, 1]
        ups[x if perm[x] < perm[y] else y] += 1
    starts = np.zeros(n_vertices + 1, np.int64)
    for x in range(n_vertices):
        starts[perm[x] + 1] = ups[x]
    for a in range(n_vertices):
        starts[a + 1] += starts[a]
    return starts


@njit(cache=True, nogil=True)
def _file_edge_ids(edges, perm, inv, ks, n_vertices, starts):  # pragma: no cover - compiled
    """(file-order edge ids, ascending; their lo and hi file vertex numbers; the order that
    sorts ``ks`` so) of the renumbered edges ``ks``, without the file-order table. That
    table is sorted by (lo, hi) of file numbers, so an edge's id is the number of edges
    whose lo is smaller (``starts``, ``_file_lo_starts``) plus those with its lo and a
    smaller hi: one pass over the edges looks up only those at a query's lo."""
    m = ks.shape[0]
    qlo = np.empty(m, np.int64)
    qhi = np.empty(m, np.int64)
    for j in range(m):
        a, b = np.int64(perm[edges[ks[j], 0]]), np.int64(perm[edges[ks[j], 1]])
        qlo[j], qhi[j] = min(a, b), max(a, b)
    o = np.argsort(qlo * n_vertices + qhi)
    qlo, qhi = qlo[o], qhi[o]
    mark = np.zeros(n_vertices, np.bool_)  # new vertices that are some query's lo
    for j in range(m):
        mark[inv[qlo[j]]] = True
    ids = np.zeros(m, np.int64)
    for e in range(edges.shape[0] if m else 0):
        x, y = edges[e, 0], edges[e, 1]
        if not (mark[x] or mark[y]):
            continue
        a, b = np.int64(perm[x]), np.int64(perm[y])
        if b < a:
            x, a, b = y, b, a
        if mark[x]:  # an edge from a query's lo: count it where its hi is smaller
            for j in range(np.searchsorted(qlo, a), m):
                if qlo[j] != a:
                    break
                if b < qhi[j]:
                    ids[j] += 1
    for j in range(m):
        ids[j] += starts[qlo[j]]
    return ids, qlo, qhi, o


class Renumbering:
    """A mesh's faces in Z-order vertex numbers, the compiled kernels' results on them, and
    those results in the file's numbering, each mapped back only when asked for.

    ``perm[new] = old`` and ``inv[old] = new`` for vertices, ``fperm[new row] = old row`` for
    faces (corner order within a row kept, so corner ``3 r + s`` is old ``3 fperm[r] + s``).
    What the S, M and T layers report needs little of the mapping: counts are the same in
    either numbering, and findings are few vertices or faces (``to_file``); only the edge
    table in the file's order (edge ids, for the other layers' edge findings) costs a sort.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, n_vertices: int):
        it = index_dtype(max(n_vertices, 3 * len(faces)))
        self.n_vertices = n_vertices
        self.itype = it
        # about one cell per 2-4 vertices: cells of the counting sort stay few
        n_bits = int(min(15, max(1, np.ceil(np.log2(max(n_vertices, 2)) / 2) - 1)))
        x = frozen(vertices[:, 0], np.float64)
        y = frozen(vertices[:, 1], np.float64)
        self.perm, self.inv = _morton_order(x, y, n_bits)
        self.faces, self.fperm = _renumber_faces(frozen(faces, it), frozen(self.inv, np.int32))
        self.flat = frozen(self.faces.reshape(-1), it)

    # --- in the new numbering ------------------------------------------------------------
    @cached_property
    def table(self) -> tuple:
        """``_fast.edge_table_flat`` of the renumbered faces: (edges, counts, order, first, t, d),
        the first four in the faces' index type (int32: 240 MB fewer at 10M faces)."""
        return edge_table_flat(self.flat, self.n_vertices, np.zeros(0, self.itype))

    @cached_property
    def kernel_links(self) -> tuple:
        """``_fast._links`` of the renumbered faces (S103's copies as file rows)."""
        edges, counts, order, first, t, _ = self.table
        return _links(self.flat, edges, counts, order, first, t, self.n_vertices,
                      frozen(self.fperm, self.itype))

    def kernel_incidence(self):
        """The renumbered edge table as ``topology.EdgeIncidence`` arguments."""
        return self.table[:4]

    def to_file(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(file vertex numbers of new vertices ``ids``, ascending; the order that sorts
        them, to carry values along)."""
        old = self.perm[ids].astype(np.int64)
        o = np.argsort(old, kind="stable")
        return old[o], o

    @property
    def n_edges(self) -> int:
        return len(self.table[0])

    def sum_6k(self) -> int:
        """Sum of 6 k(v) = 6 - 3 d(v) + 2 t(v) over all vertices (the same in any numbering)."""
        t, d = self.table[4], self.table[5]
        return 6 * self.n_vertices - 3 * int(d.sum()) + 2 * int(t.sum())

    def orphans(self) -> np.ndarray:
        """File numbers (ascending) of the vertices no face uses (S104)."""
        return self.to_file(np.flatnonzero(self.table[4] == 0))[0]

    def nonmanifold_vertices(self) -> tuple[np.ndarray, np.ndarray, int]:
        """M202's (file vertex numbers, their fans, most fans at any vertex): vertices with
        several fans that are on no non-manifold edge."""
        fans = self.kernel_links[0]
        top = int(fans.max(initial=0))
        if top <= 1:
            return np.zeros(0, np.int64), np.zeros(0, fans.dtype), top
        edges, counts = self.table[:2]
        on = np.zeros(self.n_vertices, bool)
        on[edges[counts > 2].reshape(-1)] = True
        bad = np.flatnonzero((fans > 1) & ~on)
        old, o = self.to_file(bad)
        return old, fans[bad][o], top

    # --- in the file's numbering ---------------------------------------------------------
    def file_edges(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(file-order edge ids, ascending; their (lo, hi) file vertex numbers; the order
        that sorts ``ks`` so) of renumbered edges ``ks``, without building the file-order
        edge table (``_file_edge_ids``): M201's and M203's findings on a scattered mesh."""
        ids, lo, hi, o = _file_edge_ids(self.table[0], self.perm, self.inv,
                                        np.asarray(ks, np.int64), self.n_vertices,
                                        self._file_lo_starts)
        return ids, np.column_stack([lo, hi]), o

    @cached_property
    def _file_lo_starts(self) -> np.ndarray:
        """``_file_lo_starts``: one pass for every later ``file_edges`` (the boundary's,
        the declared segments', M201's, M203's)."""
        return _file_lo_starts(self.table[0], self.perm, self.n_vertices)

    @cached_property
    def _file_table(self) -> tuple:
        edges, counts, order, first = self.table[:4]
        rec, fin_h, fin_start = _records(edges, counts, order, first, self.flat,
                                         frozen(self.perm, np.int32),
                                         frozen(self.fperm, self.itype))
        return _edges_back(rec, fin_h, fin_start, self.flat, self.n_vertices)

    def incidence(self):
        """(edges, face_count, order, first) in the file's numbering, as ``_fast.edge_table``
        gives them for the original faces; sets ``inconsistent`` (M203's edge ids)."""
        edges, counts, order, first, self.inconsistent = self._file_table
        return edges, counts, order, first

    @cached_property
    def _per_vertex(self) -> tuple:
        fans, _, _, _, comp = self.kernel_links[:5]
        t, d = self.table[4], self.table[5]
        return _per_vertex_back(frozen(self.inv, np.int32), fans, t, d, comp)

    def links(self):
        """(fans per vertex, special corners, their labels, component count, vertex
        components) in the file's numbering, as ``_fast._links`` gives them."""
        _, corners, labels, n_comp, _ = self.kernel_links[:5]
        f = corners // 3
        old = 3 * self.fperm[f].astype(np.int64) + (corners - 3 * f)
        o = np.argsort(old)
        fans, _, _, comp = self._per_vertex
        return fans, old[o], labels[o], int(n_comp), comp

    def duplicate_faces(self) -> np.ndarray:
        """S103's copies (file rows, ascending), as ``_fast._links`` finds them."""
        return self.kernel_links[6]

    def vertex_counts(self) -> tuple[np.ndarray, np.ndarray]:
        """(t(v), d(v)) in the file's numbering."""
        return self._per_vertex[1], self._per_vertex[2]
