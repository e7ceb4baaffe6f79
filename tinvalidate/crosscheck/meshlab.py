"""pymeshlab's ``get_topological_measures`` and what it must return if our counts are right."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..context import MeshContext
from ..mesh import TriMesh
from .common import (
    ChildCall,
    SharedArrays,
    as_context,
    child_time_limit,
    degenerate_face_mask,
    fresh_children,
    shared_mesh,
    spatial_order,
)

#: Keys of ``MeshSet.get_topological_measures()`` we model (checked on pymeshlab 2025.7).
MESHLAB_KEYS: tuple[str, ...] = (
    "vertices_number", "edges_number", "faces_number", "unreferenced_vertices",
    "boundary_edges", "connected_components_number", "non_two_manifold_edges",
    "non_two_manifold_vertices", "incident_faces_on_non_two_manifold_edges",
    "incident_faces_on_non_two_manifold_vertices", "is_mesh_two_manifold", "number_holes",
    "genus")


#: Keys that do not depend on MeshLab's face-face topology (still exact with degenerate faces).
TOPOLOGY_FREE_KEYS: tuple[str, ...] = (
    "vertices_number", "edges_number", "faces_number", "unreferenced_vertices")


#: Peak memory per face on top of the gate's own data, measured at 10M faces on this machine
#: (``benchmarks/bench_crosscheck.py --memory``): used only to word the size-guard message.
PYMESHLAB_BYTES_PER_FACE = 250


def _py(x: Any) -> Any:
    return x.item() if isinstance(x, np.generic) else x


def _ctrunc_div(a: int, b: int) -> int:
    """C/C++ integer division (truncates towards zero), as vcg's ``MeshGenus`` computes."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


def edge_connected_components(ctx: MeshContext) -> int:
    """Components of faces joined across shared edges (MeshLab's face-face adjacency).

    Every edge joins all of its faces, a non-manifold one included (vcg links them in one
    ring). Where no vertex has more than one fan, faces meeting at a vertex are joined
    through its fan, so this equals the vertex-connected count (T302) and that cached value
    is reused.
    """
    def compute() -> int:
        if ctx.n_faces == 0:
            return 0
        if ctx.nonmanifold_vertices[2] <= 1:  # the most fans at any vertex (M202's)
            return ctx.n_components
        inc = ctx.incidence
        o = inc.order
        # consecutive half-edges in ``order`` lie on the same edge unless an edge starts
        same = np.ones(len(o) - 1, bool)
        starts = inc.first[1:]
        same[starts - 1] = False
        a, b = o[:-1][same] // 3, o[1:][same] // 3
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        g = coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(ctx.n_faces, ctx.n_faces))
        return int(connected_components(g, directed=False)[0])
    return ctx.cached("crosscheck.edge_components", compute)


def meshlab_model(mesh: TriMesh | MeshContext) -> dict[str, Any]:
    """What ``get_topological_measures`` must return if our counts are right.

    Keys are MeshLab's; a value is ``None`` where MeshLab's answer is undefined and so not
    modelled (every key except :data:`TOPOLOGY_FREE_KEYS` on a mesh with faces that repeat a
    vertex). Needs valid indices (S101).
    """
    ctx = as_context(mesh)
    v, f, e = ctx.n_vertices, ctx.n_faces, ctx.n_edges
    unref = len(ctx.orphan_vertices)
    out: dict[str, Any] = dict.fromkeys(MESHLAB_KEYS)
    out.update(vertices_number=v, edges_number=e, faces_number=f, unreferenced_vertices=unref)
    if f and degenerate_face_mask(ctx.faces).any():
        return out
    # what the S/M/T checks report (on the renumbered path without the file-order tables,
    # which cost 15.9 s here at 10M faces before): the counts the report rests on
    nm_edges = ctx.nonmanifold_edges[0]
    n_nm_e = len(nm_edges)
    nm_verts = ctx.nonmanifold_vertices[0]
    n_nm_v = len(nm_verts)
    faces_on_nm_e = _faces_on_edges(ctx, nm_edges) if n_nm_e else 0
    faces_on_nm_v = 0
    if n_nm_v:
        nm_vert = np.zeros(v, bool)
        nm_vert[nm_verts] = True
        faces_on_nm_v = int(np.count_nonzero(nm_vert[ctx.faces].any(axis=1)))
    comps = edge_connected_components(ctx)
    manifold = n_nm_e == 0 and n_nm_v == 0
    bs = ctx.boundary_summary
    holes = bs.n_loops if manifold else -1
    genus = (-_ctrunc_div(v - unref + f - e + holes - 2 * comps, 2) if manifold else -1)
    out.update(boundary_edges=bs.n_edges,
               connected_components_number=comps, non_two_manifold_edges=n_nm_e,
               non_two_manifold_vertices=n_nm_v,
               incident_faces_on_non_two_manifold_edges=faces_on_nm_e,
               incident_faces_on_non_two_manifold_vertices=faces_on_nm_v,
               is_mesh_two_manifold=manifold, number_holes=holes, genus=genus)
    return out


def _faces_on_edges(ctx: MeshContext, edge_ids: np.ndarray) -> int:
    """Distinct faces with a side on one of ``edge_ids`` (the half-edges of an edge are a
    contiguous run of ``incidence.order``)."""
    inc = ctx.incidence
    n = inc.face_count[edge_ids]
    starts = np.repeat(inc.first[edge_ids], n)
    ramp = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    return len(np.unique(inc.order[starts + ramp] // 3))


def _pymeshlab_here(vertices: np.ndarray, faces: np.ndarray) -> dict[str, Any]:
    import pymeshlab

    vertices, faces = spatial_order(vertices, np.asarray(faces).reshape(-1, 3))
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int32).reshape(-1, 3)
    del vertices, faces
    ms = pymeshlab.MeshSet()
    mesh = pymeshlab.Mesh(vertex_matrix=v, face_matrix=f)
    del v, f  # pymeshlab has its copy: their memory is reused by the set's and the measures'
    ms.add_mesh(mesh)  # copied into the set
    del mesh
    d = ms.get_topological_measures()
    return {k: _py(val) for k, val in sorted(d.items())}


def _pymeshlab_on_shared(mesh: SharedArrays) -> dict[str, Any]:
    """:func:`_pymeshlab_here` on a :func:`shared_mesh` (what a fresh child is sent)."""
    return _pymeshlab_here(mesh["vertices"], mesh["faces"])


class PendingMeasures(ChildCall):
    """A pymeshlab call running in a child process; :meth:`result` waits for it.

    Starting it first and computing our own counts meanwhile overlaps the two on a
    multi-core machine. A fresh child is sent the mesh as :attr:`shared` (X602's child
    maps the same copy).
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        import pymeshlab  # noqa: F401 - fail here, fast, when missing; loaded once for forks

        n = len(np.asarray(faces).reshape(-1, 3))
        fresh = fresh_children(n)
        self.shared = shared_mesh(vertices, faces) if fresh else None
        if self.shared is not None:
            fn, args = _pymeshlab_on_shared, (self.shared,)
        else:
            fn, args = _pymeshlab_here, (vertices, faces)
        super().__init__(fn, args, "pymeshlab", fresh=fresh, time_limit=child_time_limit(n))


def pymeshlab_measures(vertices: np.ndarray, faces: np.ndarray,
                       isolate: bool = True) -> dict[str, Any]:
    """pymeshlab's ``get_topological_measures`` on the raw arrays: no merging, no cleaning.

    Each call runs in a fresh child process (forked where the platform allows, so the
    arrays are not copied): pymeshlab 2025.7 leaks three face user-bits per call (vcg's
    ``CountNonManifoldEdgeFF`` never frees them), and from the fifth call in one process
    ``non_two_manifold_edges`` counts face sides instead of edges (a fin reads 3, not 1).
    A crash inside MeshLab then costs the check, not the run. ``isolate=False`` calls it
    in this process. Raises ImportError when pymeshlab is missing, RuntimeError when the
    child fails.
    """
    if not isolate:
        return _pymeshlab_here(vertices, faces)
    return start_pymeshlab(vertices, faces).result()


def start_pymeshlab(vertices: np.ndarray, faces: np.ndarray) -> PendingMeasures:
    """Start :func:`pymeshlab_measures` in a child process and return at once."""
    return PendingMeasures(vertices, faces)


@dataclass(frozen=True)
class Mismatch:
    key: str
    ours: Any
    theirs: Any


def compare_measures(ours: dict[str, Any], theirs: dict[str, Any]) -> list[Mismatch]:
    """Every modelled key (value not ``None``) whose pymeshlab value differs or is missing."""
    out = []
    for k in MESHLAB_KEYS:
        if ours.get(k) is None:
            continue
        t = theirs.get(k, "<missing>")
        if isinstance(ours[k], bool) or isinstance(t, bool):
            same = bool(ours[k]) == bool(t) if not isinstance(t, str) else False
        else:
            same = t == ours[k]
        if not same:
            out.append(Mismatch(k, ours[k], t))
    return out
