"""Internal vertex renumbering for locality: the topology kernels on a spatially ordered copy.

A mesh whose vertex numbers are in random spatial order (a generator's or an editor's output)
makes every gather and scatter of the topology kernels a cache miss: on a 10M-face
coastal-like mesh the edge table, fans and duplicate search ran 3-7x slower than on the same
mesh in Z-order. When a cheap test says the numbering is scattered, MeshContext renumbers the
vertices once along a Z-order (Morton) curve of their plan position and the faces by their
lowest new vertex (two counting sorts, linear time), runs the kernels on that copy and maps
every result back to the file's numbering and order, so reports are the same byte for byte
(tests/test_renumber.py compares both paths on broken meshes and on permuted copies).
numba only: the numpy kernels never take this path (a numpy renumbering costs more than it
saves).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ._fast import _edge_table, _links, frozen, index_dtype, njit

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
    side over the finite points' bounding box (non-finite points first), stable."""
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
    n_cells = 1 << (2 * n_bits)
    cnt = np.zeros(n_cells + 1, np.int64)
    key = np.zeros(n, np.int64)
    for i in range(n):
        if np.isfinite(x[i]) and np.isfinite(y[i]):
            qx = np.int64((x[i] - x0) * scale)
            qy = np.int64((y[i] - y0) * scale)
            key[i] = _spread(qx) | (_spread(qy) << 1)
        cnt[key[i] + 1] += 1
    for k in range(n_cells):
        cnt[k + 1] += cnt[k]
    perm = np.empty(n, np.int32)
    inv = np.empty(n, np.int32)
    for i in range(n):
        p = cnt[key[i]]
        cnt[key[i]] = p + 1
        perm[p] = i
        inv[i] = p
    return perm, inv


@njit(cache=True, nogil=True)
def _renumber_faces(faces, inv):  # pragma: no cover - compiled
    """(new faces, fperm): faces in new vertex numbers, rows kept in their corner order,
    sorted stably by lowest new vertex; fperm[new row] = old row. One gather pass through
    ``inv`` (the random one) makes a record per face (key ``lowest << 32 | old row``; the
    three new vertices), two cache-sized radix passes order them."""
    n_f = faces.shape[0]
    n_v = inv.shape[0]
    rec = np.empty((n_f, 3), np.int64)
    for i in range(n_f):
        a, b, c = inv[faces[i, 0]], inv[faces[i, 1]], inv[faces[i, 2]]
        rec[i, 0] = (np.int64(min(a, b, c)) << 32) | i
        rec[i, 1] = (np.int64(a) << 32) | b
        rec[i, 2] = c
    vbits = 1
    while (1 << vbits) < n_v:
        vbits += 1
    d1 = vbits // 2
    tmp = np.empty_like(rec)
    _radix_pass(rec, tmp, 32, d1)
    _radix_pass(tmp, rec, 32 + d1, vbits - d1)
    out = np.empty((n_f, 3), faces.dtype)
    fperm = np.empty(n_f, faces.dtype)
    low = np.int64((1 << 32) - 1)
    for p in range(n_f):
        fperm[p] = rec[p, 0] & low
        out[p, 0], out[p, 1], out[p, 2] = rec[p, 1] >> 32, rec[p, 1] & low, rec[p, 2]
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
def _edges_back(edges_n, counts_n, hid_n, first_n, flat_n, perm, fperm,
                n_vertices):  # pragma: no cover - compiled
    """The edge table of the new numbering in the file's: edges sorted by (lo, hi) of old
    numbers, half-edges as old ids ascending within each edge; and M203's edges (two faces
    that traverse it the same way), ascending old edge ids.

    One sequential pass over the new table makes a 16-byte record per edge (key
    ``lo << 32 | hi`` in old numbers; its two old half-edge ids, or a pointer back for a
    fin); two cache-sized radix passes order them by lo (a counting sort over V buckets
    misses the cache once per edge), then each lo's few edges are sorted by hi in place."""
    n_e = edges_n.shape[0]
    rec = np.empty((n_e, 2), np.int64)
    for k in range(n_e):
        a, b = perm[edges_n[k, 0]], perm[edges_n[k, 1]]
        c = counts_n[k]
        if c <= 2:
            s0 = first_n[k]
            h = hid_n[s0]
            f = h // 3
            h1 = 3 * np.int64(fperm[f]) + (h - 3 * f)
            h2 = h1
            same = 0
            if c == 2:
                h = hid_n[s0 + 1]
                f = h // 3
                h2 = 3 * np.int64(fperm[f]) + (h - 3 * f)
                same = flat_n[hid_n[s0]] == flat_n[h]
            hh = (min(h1, h2) << 32) | max(h1, h2) | (np.int64(same) << 31)
        else:
            hh = -1 - k
        rec[k, 0] = (np.int64(min(a, b)) << 32) | max(a, b)
        rec[k, 1] = hh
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
    order = np.empty(hid_n.shape[0], hid_n.dtype)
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
        k = -1 - hh  # a fin: gather and sort its half-edges
        c = counts_n[k]
        counts[i] = c
        s0 = first_n[k]
        for j in range(c):
            h = hid_n[s0 + j]
            f = h // 3
            h1 = 3 * np.int64(fperm[f]) + (h - 3 * f)
            m = run + j - 1
            while m >= run and order[m] > h1:
                order[m + 1] = order[m]
                m -= 1
            order[m + 1] = h1
        run += c
    return edges, counts, order, first, rec[:n_bad, 0].copy()


@njit(cache=True, nogil=True)
def _fans_back(fans_n, corners_n, labels_n, inv, fperm):  # pragma: no cover - compiled
    """Fans per old vertex, and the old corner ids (ascending) at vertices with other than
    one fan with their fan labels (labels only compare equal or not)."""
    n_v = inv.shape[0]
    per = np.empty(n_v, np.int64)
    for v in range(n_v):
        per[v] = fans_n[inv[v]]
    corners = np.empty(corners_n.shape[0], np.int64)
    for i in range(corners_n.shape[0]):
        c = corners_n[i]
        f = c // 3
        corners[i] = 3 * np.int64(fperm[f]) + (c - 3 * f)
    o = np.argsort(corners)
    return per, corners[o], labels_n[o]


@njit(cache=True, nogil=True)
def _components_back(comp_n, inv):  # pragma: no cover - compiled
    """Component per old vertex, renumbered by first appearance in old vertex order."""
    n_v = inv.shape[0]
    new_id = np.full(n_v + 1, -1, np.int64)
    out = np.empty(n_v, np.int64)
    k = 0
    for v in range(n_v):
        c = comp_n[inv[v]]
        if c < 0:
            out[v] = -1
            continue
        if new_id[c] < 0:
            new_id[c] = k
            k += 1
        out[v] = new_id[c]
    return out


@njit(cache=True, nogil=True)
def _counts_back(t_n, d_n, inv):  # pragma: no cover - compiled
    """t(v) and d(v) of the old vertices from the new ones' (one pass through ``inv``)."""
    n_v = inv.shape[0]
    t = np.empty(n_v, np.int64)
    d = np.empty(n_v, np.int64)
    for v in range(n_v):
        u = inv[v]
        t[v] = t_n[u]
        d[v] = d_n[u]
    return t, d


@dataclass(frozen=True)
class _NewTable:
    edges: np.ndarray
    counts: np.ndarray
    order: np.ndarray
    first: np.ndarray
    t: np.ndarray
    d: np.ndarray


class Renumbering:
    """A mesh's faces in Z-order vertex numbers, and the kernels' results mapped back.

    ``perm[new] = old`` and ``inv[old] = new`` for vertices, ``fperm[new row] = old row`` for
    faces (corner order within a row kept, so corner ``3 r + s`` is old ``3 fperm[r] + s``).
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
        self._pending = {"incidence", "links", "counts"}

    def _done(self, name: str) -> None:
        """Drop the renumbered edge table once every result made from it is out."""
        self._pending.discard(name)
        if not self._pending:
            self.__dict__.pop("table", None)

    @cached_property
    def table(self) -> _NewTable:
        """The edge table of the renumbered faces (the same kernel as the plain path)."""
        return _NewTable(*_edge_table(self.flat, self.n_vertices))

    def incidence(self):
        """(edges, face_count, order, first) in the file's numbering, as ``_fast.edge_table``
        gives them for the original faces; sets ``inconsistent`` (M203's edge ids)."""
        t = self.table
        edges, counts, order, first, self.inconsistent = _edges_back(
            frozen(t.edges, np.int64), frozen(t.counts, np.int64), frozen(t.order, self.itype),
            frozen(t.first, np.int64), self.flat, frozen(self.perm, np.int32),
            frozen(self.fperm, self.itype), self.n_vertices)
        self._done("incidence")
        return edges, counts, order, first

    def links(self):
        """(fans per vertex, special corners, their labels, component count, vertex
        components) in the file's numbering: ``_fast._links`` on the renumbered table."""
        t = self.table
        fans_n, corners_n, labels_n, n_comp, comp_n, _ = _links(
            self.flat, frozen(t.edges, np.int64), frozen(t.counts, np.int64),
            frozen(t.order, self.itype), frozen(t.first, np.int64), frozen(t.t, np.int64),
            self.n_vertices)
        self._done("links")
        inv = frozen(self.inv, np.int32)
        fans, corners, labels = _fans_back(fans_n, corners_n, labels_n, inv,
                                           frozen(self.fperm, self.itype))
        return fans, corners, labels, int(n_comp), _components_back(comp_n, inv)

    def vertex_counts(self) -> tuple[np.ndarray, np.ndarray]:
        """(t(v), d(v)) in the file's numbering."""
        t = self.table
        out = _counts_back(frozen(t.t, np.int64), frozen(t.d, np.int64),
                           frozen(self.inv, np.int32))
        self._done("counts")
        return out
