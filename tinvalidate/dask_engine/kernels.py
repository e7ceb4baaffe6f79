"""Per-partition kernels of the partitioned checks (each runs as one Dask task on a worker,
reading its rows of the store itself). Faces are split into row chunks; vertices into
ranges of positions ("vertex partitions"); every face goes to the partition of each of its
vertices, so a partition sees every face around its vertices: an edge belongs to the
partition of its lowest vertex, a face key too, and the partitions' results concatenate
in the in-memory engine's order (edges sorted by (lo, hi), faces by position)."""

from __future__ import annotations

from typing import Any

import numpy as np


def _faces(path: str, lo: int, hi: int) -> np.ndarray:
    from .store import open_store

    return np.asarray(open_store(path)["faces"][lo:hi], dtype=np.int64)


def _split(keys_lo: np.ndarray, bounds: np.ndarray, *cols: np.ndarray) -> list[tuple]:
    """Rows grouped by the vertex partition of ``keys_lo`` (bounds: partition starts + V)."""
    part = np.searchsorted(bounds, keys_lo, side="right") - 1
    order = np.argsort(part, kind="stable")
    cuts = np.searchsorted(part[order], np.arange(len(bounds)))
    return [tuple(c[order[cuts[q]:cuts[q + 1]]] for c in cols) for q in range(len(bounds) - 1)]


def face_chunk_structure(path: str, lo: int, hi: int, n_vertices: int) -> dict[str, Any]:
    """S101 and S102 on faces ``lo:hi`` (global positions)."""
    f = _faces(path, lo, hi)
    bad = np.flatnonzero(np.any((f < 0) | (f >= n_vertices), axis=1))
    degen = np.flatnonzero((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2]))
    return {"out_of_range": bad + lo, "worst": f[bad].max(axis=1) if len(bad) else
            np.zeros(0, np.int64), "degenerate": degen + lo}


def face_chunk_scatter(path: str, lo: int, hi: int, bounds: np.ndarray,
                       scratch: str | None = None) -> list[Any]:
    """Faces ``lo:hi`` cut for the vertex partitions: each face with its position goes to
    the partition of every one of its vertices (at most three), so a partition holds every
    face around each of its vertices. With ``scratch`` (a directory every worker reads),
    each share is written there (raw int64 rows) and only its file name and row count stay in
    memory (a shuffle through disk: a worker never holds other tasks' shares)."""
    f = _faces(path, lo, hi)
    part = np.searchsorted(bounds, f, side="right") - 1
    first = np.ones(f.shape, bool)  # a face goes to each of its partitions once
    first[:, 1] = part[:, 1] != part[:, 0]
    first[:, 2] = (part[:, 2] != part[:, 0]) & (part[:, 2] != part[:, 1])
    row = np.broadcast_to(np.arange(len(f))[:, None], f.shape)[first]
    out = _split(f[first], bounds, f[row], row + np.int64(lo))
    if scratch is None:
        return [(q[0], q[1]) for q in out]
    names: list[Any] = []
    for q, (fq, pq) in enumerate(out):
        if len(pq) == 0:
            names.append(None)
            continue
        name = f"{scratch}/{q}-{lo}.i64"  # raw int64 rows (np.load's header parse is not
        np.column_stack([fq, pq]).astype(np.int64).tofile(name)  # thread-safe on 3.11)
        names.append((name, len(pq)))
    return names


def _share(s: Any) -> tuple[np.ndarray, np.ndarray]:
    """A share as (faces, positions): in memory, or read from its scratch file."""
    if isinstance(s, tuple) and len(s) == 2 and isinstance(s[0], str):
        a = np.fromfile(s[0], np.int64).reshape(-1, 4)
        if len(a) != s[1]:
            raise RuntimeError(f"shuffle file {s[0]} has {len(a)} rows, {s[1]} written "
                               "(is the scratch directory shared by every worker?)")
        return a[:, :3], a[:, 3]
    return s


def vertex_partition(shares: list[tuple], r: int, bounds: np.ndarray,
                     ecc: tuple[str, np.ndarray] | None = None) -> dict[str, Any]:
    """Vertex partition ``r`` from every face around its vertices: its unique edges (those
    whose low end is in ``r``, in the in-memory order: sorted by (lo, hi)) with their face
    counts (M201) and same-way twins (M203), its duplicate faces (keyed by their lowest
    vertex, S103), and per vertex t(v) (orphans, S104), d(v) (the partial sum of
    6 k(v) = 6 - 3 d + 2 t, exact integers, T301) and fans (M202); its local components
    and boundary ends, which the driver merges (``merge.py``: T302-T304, M204). With
    ``ecc`` (the store's path, ascending thresholds): its share of the lower-star ECC."""
    from .. import topology as topo

    v0, v1 = int(bounds[r]), int(bounds[r + 1])
    n = v1 - v0
    got = [_share(s) for s in shares if s is not None]
    f = np.concatenate([s[0] for s in got]) if got else np.zeros((0, 3), np.int64)
    pos = np.concatenate([s[1] for s in got]) if got else np.zeros(0, np.int64)
    del got
    uniq, inv = np.unique(f, return_inverse=True)  # local ids keep the global order
    sub = inv.reshape(-1, 3)
    n_loc = len(uniq)
    inc = topo.edge_incidence(sub, n_loc)
    own = np.zeros(n_loc, bool)
    own[(uniq >= v0) & (uniq < v1)] = True
    at = uniq[own] - v0  # own local vertices -> partition offsets
    mine = own[inc.edges[:, 0]] if len(inc.edges) else np.zeros(0, bool)
    e_lo, e_hi = uniq[inc.edges[mine, 0]], uniq[inc.edges[mine, 1]]
    count = inc.face_count[mine]
    fin = np.flatnonzero(count > 2)
    e2, h1, h2 = topo.twin_pairs(inc)
    flat = sub.reshape(-1)
    same_all = np.zeros(len(inc.edges), bool)
    same_all[e2[flat[h1] == flat[h2]]] = True
    same = np.flatnonzero(same_all[mine])
    # duplicates: the faces whose lowest vertex is in r, sorted triples, by position
    s = np.sort(f, axis=1)
    keyed = (s[:, 0] >= v0) & (s[:, 0] < v1)
    s, kp = s[keyed], pos[keyed]
    order = np.lexsort((kp, s[:, 2], s[:, 1], s[:, 0]))
    s, kp = s[order], kp[order]
    dup = np.zeros(len(order), bool)
    if len(order) > 1:
        dup[1:] = np.all(s[1:] == s[:-1], axis=1)
    t_loc = topo.vertex_face_counts(sub, n_loc)
    t = np.zeros(n, np.int64)
    t[at] = t_loc[own]
    d = np.zeros(n, np.int64)
    d[at] = topo.vertex_degrees(inc.edges, n_loc)[own]
    fan = topo.vertex_fans(sub, inc, n_loc, t_loc)
    fans = np.zeros(n, np.int64)
    fans[at] = fan.per_vertex[own]
    nonman = np.zeros(n_loc, bool)
    nonman[inc.edges[inc.face_count > 2].reshape(-1)] = True
    on_fin = np.zeros(n, bool)
    on_fin[at] = nonman[own]
    pinch = np.flatnonzero((fans > 1) & ~on_fin)
    return {"n_edges": len(e_lo), "fin": fin, "fin_count": count[fin], "fin_lo": e_lo[fin],
            "fin_hi": e_hi[fin], "max_count": int(count.max(initial=0)),
            "same_way": same, "same_lo": e_lo[same], "same_hi": e_hi[same],
            "duplicates": np.sort(kp[dup]),
            "six_k": int(6 * n - 3 * int(d.sum()) + 2 * int(t.sum())),
            "orphans": np.flatnonzero(t == 0) + v0,
            "fan_vertices": pinch + v0, "fans": fans[pinch], "max_fans": int(fans.max(initial=0)),
            **({} if ecc is None else {"ecc_hist": _ecc_hist(
                ecc, uniq, (v0, v1), inc.edges[mine], sub[keyed])}),
            **_components(sub, pos, inc, uniq, own, n, at),
            **_boundary(sub, inc, fan, uniq, own, np.cumsum(mine) - 1)}


def _ecc_hist(ecc: tuple[str, np.ndarray], uniq: np.ndarray, own: tuple[int, int],
              edges: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertices - edges + faces born at each threshold (``hist[j]``: births in
    ``(th[j-1], th[j]]``; births above the last in ``hist[n]``) over the cells this
    partition owns: its vertices ``own`` (a range: orphans too), its edges (low end
    here), its face keys (lowest vertex here). A birth is the largest z of the cell's
    vertices, never for a non-finite one (``filtration.lower_star``'s ranks). Exact
    integers that add over partitions."""
    from .store import open_store

    path, th = ecc
    arr = open_store(path)["vertices"]
    z = np.asarray(arr.oindex[uniq, 2], np.float64)
    z[~np.isfinite(z)] = np.inf  # never born
    zv = np.asarray(arr[own[0]:own[1], 2], np.float64)
    n = len(th)
    hist = np.zeros(n + 1, np.int64)
    for born, sign in ((zv, 1), (z[edges].max(axis=1) if len(edges) else z[:0], -1),
                       (z[faces].max(axis=1) if len(faces) else z[:0], 1)):
        at = np.searchsorted(th, born[np.isfinite(born)], side="left")
        hist += sign * np.bincount(at, minlength=n + 1)
    return hist


def _components(sub: np.ndarray, pos: np.ndarray, inc: Any, uniq: np.ndarray,
                own: np.ndarray, n: int, at: np.ndarray) -> dict[str, Any]:
    """The local mesh's components (faces joined through shared vertices; numbered by their
    smallest vertex), what the driver merges them with: each own vertex's local component,
    each halo vertex's (global id, local component), and per local component its faces
    whose first vertex is own (count, first position: each face counted once)."""
    from .. import topology as topo

    k, comp = topo.face_components(inc.edges, sub, len(uniq))
    own_comp = np.full(n, -1, np.int64)
    own_comp[at] = comp[own]
    f0 = own[sub[:, 0]]
    fc = comp[sub[f0, 0]]
    first = np.full(k, np.iinfo(np.int64).max, np.int64)
    np.minimum.at(first, fc, pos[f0])
    return {"n_comp": int(k), "own_comp": own_comp, "halo_v": uniq[~own],
            "halo_comp": comp[~own], "comp_count": np.bincount(fc, minlength=k),
            "comp_first": first}


def _boundary(sub: np.ndarray, inc: Any, fan: Any, uniq: np.ndarray, own: np.ndarray,
              rank: np.ndarray) -> dict[str, Any]:
    """Boundary edges (one face side) whose low end is own: their rank among the
    partition's edges and their half-edge's start and end (global ids); and every end of a
    boundary edge at an own vertex: the edge (lo, hi), whether the end is the half-edge's
    start, and its fan (a dense id in this partition; the fans around an own vertex are
    exact here)."""
    flat = sub.reshape(-1)
    bed = np.flatnonzero(inc.face_count == 1)
    h = inc.order[inc.first[bed]]
    after = h - h % 3 + (h % 3 + 1) % 3  # the corner at the half-edge's end
    lo, hi = uniq[inc.edges[bed, 0]], uniq[inc.edges[bed, 1]]
    mine = own[inc.edges[bed, 0]]
    corners = np.concatenate([h, after])
    keep = own[flat[corners]]
    _, fan_id = np.unique(fan.label(corners[keep], flat), return_inverse=True)
    both = np.concatenate([np.ones(len(bed), bool), np.zeros(len(bed), bool)])
    return {"b_rank": rank[bed[mine]], "b_lo": lo[mine], "b_hi": hi[mine],
            "b_p": uniq[flat[h[mine]]], "b_q": uniq[flat[after[mine]]],
            "end_lo": np.concatenate([lo, lo])[keep], "end_hi": np.concatenate([hi, hi])[keep],
            "end_is_p": both[keep], "end_fan": fan_id.reshape(-1).astype(np.int64),
            "n_fans": int(fan_id.max(initial=-1)) + 1}


def vertex_chunk_finite(path: str, lo: int, hi: int) -> np.ndarray:
    """S106 on vertices ``lo:hi``: positions with a NaN or infinite coordinate."""
    from .store import open_store

    v = np.asarray(open_store(path)["vertices"][lo:hi])
    return np.flatnonzero(~np.all(np.isfinite(v), axis=1)) + lo


def face_chunk_geometry(path: str, lo: int, hi: int, frame: Any, mode: str, fast: bool,
                        min_area: float, sign: int | None = None) -> dict[str, Any]:
    """G404 and G405 on faces ``lo:hi``: ``geometry.measures.face_geometry`` of the chunk
    (per face, so the values are the whole mesh's; ``fast`` as the in-memory engine picks it
    for the whole mesh), its zero-area faces (repeated-index faces are S102's) and
    orientation counts, and the positions of the faces of orientation ``sign`` (default:
    the chunk's rarer one, which the findings usually are) with their signed areas."""
    from ..geometry.measures import face_geometry
    from .store import open_store

    f = _faces(path, lo, hi)
    uniq, inv = np.unique(f, return_inverse=True)
    v = np.asarray(open_store(path)["vertices"].oindex[uniq, :], np.float64)
    g = face_geometry(v, inv.reshape(-1, 3), frame, mode, fast=fast)  # type: ignore[arg-type]
    rep = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    zero = g.orient == 0
    if min_area > 0:
        zero |= np.abs(g.area) <= min_area
    zero &= ~rep
    ccw, cw = int(np.count_nonzero(g.orient > 0)), int(np.count_nonzero(g.orient < 0))
    if sign is None:
        sign = -1 if cw <= ccw else 1
    odd = np.flatnonzero(g.orient == sign)
    return {"zero": np.flatnonzero(zero) + lo, "zero_area": np.abs(g.area[zero]),
            "exact": int(g.exact_evaluations), "wrapped": int(g.wrapped_faces),
            "ccw": ccw, "cw": cw, "sign": sign, "odd": odd + lo, "odd_area": g.area[odd]}


def _worst_of(values: np.ndarray, largest: bool, exclude: np.ndarray | None, n: int,
              lo: int) -> dict[str, np.ndarray]:
    """The chunk's share of a check's ``worst`` list: its ``n`` worst faces by (measure,
    position) as ``checks.geometry._worst`` orders them (``exclude``: faces left out)."""
    from ..geometry.summary import smallest

    m = values if exclude is None else np.where(exclude, -np.inf if largest else np.inf,
                                                values)
    w = smallest(-m if largest else m, n)
    return {"worst": w + lo, "worst_v": m[w]}


def _measure_share(values: np.ndarray, keep: np.ndarray | None) -> np.ndarray:
    """The values a summary counts: finite, outside ``keep`` left out."""
    v = values if keep is None else values[keep]
    return v[np.isfinite(v)]


def face_chunk_shape(path: str, lo: int, hi: int, frame: Any, mode: str, fast: bool,
                     measures: tuple[str, ...], largest: bool, limit: float,
                     n_worst: int) -> dict[str, Any]:
    """G401-G403 on faces ``lo:hi``: the chunk's finite values of each of ``measures`` (the
    first is the check's, the rest summarised beside it) without the repeated-index faces
    (S102's), its faces beyond ``limit`` with their values and its share of the worst
    list. Kept on the worker: the driver asks for partial sums and histograms of it."""
    from ..geometry.measures import face_geometry
    from .store import open_store

    f = _faces(path, lo, hi)
    uniq, inv = np.unique(f, return_inverse=True)
    v = np.asarray(open_store(path)["vertices"].oindex[uniq, :], np.float64)
    g = face_geometry(v, inv.reshape(-1, 3), frame, mode, fast=fast)  # type: ignore[arg-type]
    rep = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    values = getattr(g, measures[0])
    bad = np.flatnonzero((values > limit if largest else values < limit) & ~rep)
    keep = ~rep if rep.any() else None
    return {"values": {m: _measure_share(getattr(g, m), keep) for m in measures},
            "bad": bad + lo, "bad_v": values[bad],
            **_worst_of(values, largest, rep if rep.any() else None, n_worst, lo)}
