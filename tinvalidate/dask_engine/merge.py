"""The driver's merge of the vertex partitions' components and boundary ends into what the
in-memory engine derives (``MeshContext._components``, ``MeshContext.boundary``), through
the in-memory kernels themselves wherever they can run on the merged pieces: the boundary
loops are ``topology.boundary_loops`` run on the boundary half-edges as a mesh of their
own, the loop table ``checks.topology.loop_table`` on the same view."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace
from typing import Any

import numpy as np

from .. import topology as topo


def _cat(xs: list[np.ndarray], dtype: Any = np.int64) -> np.ndarray:
    return np.concatenate(xs).astype(dtype, copy=False) if xs else np.zeros(0, dtype)


def components(res: list[dict[str, Any]], n_vertices: int) -> tuple[
        int, np.ndarray, np.ndarray, np.ndarray]:
    """(count, vertex component, faces per component, first face per component): the local
    components joined by union-find across the halo vertices (each halo vertex is in one
    local component of its own partition), numbered by their smallest vertex as
    ``topology.face_components`` numbers them (orphans -1)."""
    off = np.cumsum([0] + [r["n_comp"] for r in res])
    own = _cat([np.where(r["own_comp"] >= 0, r["own_comp"] + o, -1)
                for r, o in zip(res, off, strict=False)])
    a = _cat([r["halo_comp"] + o for r, o in zip(res, off, strict=False)])
    b = own[_cat([r["halo_v"] for r in res])]
    _, node = topo.connected_labels(int(off[-1]), a, b)
    used = own >= 0
    lv = node[own[used]]
    labels, first_v = np.unique(lv, return_index=True)
    rank = np.empty(len(labels), np.int64)
    rank[np.argsort(first_v, kind="stable")] = np.arange(len(labels))  # by smallest vertex
    vc = np.full(n_vertices, -1, np.int64)
    vc[used] = rank[np.searchsorted(labels, lv)]
    node_comp = rank[np.searchsorted(labels, node)]
    count = np.zeros(len(labels), np.int64)
    np.add.at(count, node_comp, _cat([r["comp_count"] for r in res]))
    first = np.full(len(labels), np.iinfo(np.int64).max, np.int64)
    np.minimum.at(first, node_comp, _cat([r["comp_first"] for r in res]))
    return len(labels), vc, count, first


def boundary(res: list[dict[str, Any]], edge_offsets: np.ndarray, n_vertices: int) -> tuple[
        topo.BoundaryLoops, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(boundary loops with global unique-edge ids, each boundary edge's lo, hi and its
    half-edge's start p and end q)."""
    ids = _cat([r["b_rank"] + o for r, o in zip(res, edge_offsets, strict=False)])
    lo, hi = _cat([r["b_lo"] for r in res]), _cat([r["b_hi"] for r in res])
    p, q = _cat([r["b_p"] for r in res]), _cat([r["b_q"] for r in res])
    nb = len(ids)
    if n_vertices > 3_000_000_000:  # lo * V + hi must fit in int64
        raise ValueError(f"{n_vertices} vertices: the boundary merge keys edges as "
                         "lo * V + hi in int64 (at most 3e9 vertices)")
    key = lo * np.int64(n_vertices) + hi  # sorted: the edges are in (lo, hi) order
    e_at = np.searchsorted(key, _cat([r["end_lo"] for r in res]) * np.int64(n_vertices)
                           + _cat([r["end_hi"] for r in res]))
    f_off = np.cumsum([0] + [r["n_fans"] for r in res])
    fan = _cat([r["end_fan"] + o for r, o in zip(res, f_off, strict=False)])
    is_p = _cat([r["end_is_p"] for r in res], bool)
    fan_p = np.full(nb, -1, np.int64)
    fan_q = np.full(nb, -1, np.int64)
    fan_p[e_at[is_p]] = fan[is_p]
    fan_q[e_at[~is_p]] = fan[~is_p]
    # the boundary half-edges as faces (p, q, p) of their own: corner 3j is edge j's
    # start, 3j + 1 its end, each labelled with its fan
    fans = SimpleNamespace(label=lambda c, _flat: np.where(c % 3 == 0, fan_p[c // 3],
                                                            fan_q[c // 3]))
    inc = topo.EdgeIncidence(np.column_stack([lo, hi]), np.ones(nb, np.int64),
                             np.arange(3 * nb, dtype=np.int64), 3 * np.arange(nb, dtype=np.int64))
    loops = topo.boundary_loops(np.column_stack([p, q, p]), inc, fans, n_vertices)
    return dataclasses.replace(loops, edges=ids), lo, hi, p, q


def sides(b: topo.BoundaryLoops, p: np.ndarray, q: np.ndarray) -> Any:
    """What ``MeshContext.boundary_sides`` gives of each boundary edge (its half-edge's
    start and end, its loop), from the merged pieces; no half-edge ids (no face table)."""
    return SimpleNamespace(start=p, end=q, loop_of_edge=b.loop_of_edge, n_loops=b.n_loops)


def loop_view(b: topo.BoundaryLoops, p: np.ndarray, q: np.ndarray, vertices: np.ndarray,
              vertex_component: np.ndarray) -> Any:
    """What ``checks.topology.loop_table`` reads of a context: the boundary's sides, the
    vertices and their components."""
    return SimpleNamespace(boundary_sides=sides(b, p, q),
                           mesh=SimpleNamespace(vertices=vertices),
                           vertex_component=vertex_component,
                           cached=lambda _name, compute: compute())
