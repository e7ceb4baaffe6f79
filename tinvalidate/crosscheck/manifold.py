"""manifold3d on the skirted proxy, and what it must say if our counts are right."""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..context import MeshContext
from ..mesh import TriMesh
from .common import _next_in_face, as_context, degenerate_face_mask, spatial_order
from .proxy import SkirtedProxy, _reduced_context

MANIFOLD3D_BYTES_PER_FACE = 430


@dataclass(frozen=True)
class Manifold3dModel:
    """What manifold3d must say about the proxy if our counts are right."""

    status: str  # "NoError" or "NotManifold"
    genus: int | float | None  # None where manifold3d's own pairing decides it
    unbalanced_edges: np.ndarray  # edge ids (of the reduced mesh) it cannot pair
    nonmanifold_edges: int
    degenerate_faces: int
    reduced: MeshContext = field(repr=False)


def manifold3d_model(mesh: TriMesh | MeshContext) -> Manifold3dModel:
    """manifold3d's semantics on the proxy: drop faces that repeat a vertex; ``NoError`` iff
    every edge used by two or more faces is used equally often in each direction (boundary
    edges are balanced by their wall); then its genus ``1 - chi/2`` is computed on the
    proxy after pinched vertices are split: ``chi = (fans) - E + F + L`` with one vertex
    per fan, our boundary loops L, and the +L of the skirt. The genus is left ``None`` when
    some edge has more than two faces (how manifold3d pairs them is its own choice).
    """
    ctx, k = _reduced_context(as_context(mesh))
    if ctx.n_faces == 0:
        return Manifold3dModel("NoError", 1, np.zeros(0, np.int64), 0, k, ctx)
    # M203's and M201's edges (on the renumbered path without the file-order edge table
    # unless an edge has more than two faces: only then are the half-edges' signs counted)
    bad = [ctx.inconsistent_edges]  # two faces running the edge the same way
    many = ctx.nonmanifold_edges[0]
    n_nm = len(many)
    if n_nm:
        flat = ctx.faces.reshape(-1)
        inc = ctx.incidence
        cnt = inc.face_count
        n = cnt[many]
        pos = np.repeat(inc.first[many], n) + (np.arange(int(n.sum()))
                                              - np.repeat(np.cumsum(n) - n, n))
        h = inc.order[pos]
        sign = np.where(flat[h] < flat[_next_in_face(h)], 1, -1)
        net = np.add.reduceat(sign, np.cumsum(n) - n)
        bad.append(many[net != 0])
    unbalanced = np.sort(np.concatenate(bad))
    status = "NoError" if len(unbalanced) == 0 else "NotManifold"
    genus: int | float | None = None
    if status == "NoError" and n_nm == 0:
        # one vertex per fan: a used vertex has one, M202's vertices (every vertex of
        # several fans, with no non-manifold edge) have their extra ones
        fans = (ctx.n_vertices - len(ctx.orphan_vertices)
                + int(ctx.nonmanifold_vertices[1].sum()) - len(ctx.nonmanifold_vertices[0]))
        chi = fans - ctx.n_edges + ctx.n_faces + ctx.boundary_summary.n_loops
        genus = 1 - chi // 2 if chi % 2 == 0 else 1 - chi / 2
    return Manifold3dModel(status, genus, unbalanced, n_nm, k, ctx)


@dataclass(frozen=True)
class Manifold3dVerdict:
    """What manifold3d said about the proxy.

    ``raised`` holds manifold3d's own message when it refused the mesh with an exception
    (manifold3d 4.x raises ``ManifoldError`` where 3.x returned a status); ``status`` is then
    the status that message stands for.
    """

    status: str
    genus: int | None
    num_vert: int
    num_tri: int
    proxy_faces: int
    seconds: float
    raised: str | None = None

    def as_dict(self) -> dict[str, Any]:
        out = {"status": self.status, "genus": self.genus, "num_vert": self.num_vert,
               "num_tri": self.num_tri, "proxy_faces": self.proxy_faces}
        if self.raised is not None:
            out["raised"] = self.raised
        return out


def manifold3d_status_of_error(message: str, names: list[str]) -> str:
    """The ``manifold3d.Error`` member a ``ManifoldError`` message stands for.

    manifold3d 4.x words its exceptions after the status names ("Not manifold" for
    ``NotManifold``, "Non finite vertex" for ``NonFiniteVertex``); the match ignores case,
    spaces and punctuation. An unknown wording is returned as it is, so it is shown (and
    disagrees with the expected status) rather than guessed.
    """
    def key(text: str) -> str:
        return re.sub(r"[^a-z]", "", text.lower())

    wanted = key(message)
    for name in names:
        if key(name) == wanted:
            return name
    return message.strip() or "Error"


def manifold3d_verdict(proxy: SkirtedProxy) -> Manifold3dVerdict:
    """Build ``Manifold(Mesh64(proxy))`` and read its status and genus.

    manifold3d 3.x reports a refused mesh through ``status()``; 4.x raises
    ``manifold3d.ManifoldError`` from the constructor. Both are its verdict: the exception's
    message is mapped to the status it names and kept in ``raised``.

    Raises ImportError when manifold3d is missing.
    """
    t0 = time.perf_counter()
    return verdict_on_input(manifold3d_input(proxy), proxy.n_faces, t0)


def manifold3d_input(proxy: SkirtedProxy) -> Any:
    """``manifold3d.Mesh64`` of the proxy in :func:`spatial_order`, its numpy copies freed
    on return: a caller that then drops the proxy (a fresh child, its only owner) hands
    manifold3d's constructor 0.74 GB more of already touched memory at 10M faces, which
    measured 3.7 s against 8.1 s there (system time 1.0 s against 9.8 s: past the memory
    the host still backs, a first touch costs 7-11 s per GiB, ``tinvalidate._memory``)."""
    import manifold3d

    verts, faces = spatial_order(proxy.vertices, proxy.faces)
    return manifold3d.Mesh64(verts, faces)


def verdict_on_input(mesh: Any, proxy_faces: int, t0: float) -> Manifold3dVerdict:
    """:func:`manifold3d_verdict` on its :func:`manifold3d_input` (``t0``: when the call
    began, for ``seconds``)."""
    import manifold3d

    error_type = getattr(manifold3d, "ManifoldError", None)
    try:
        m = manifold3d.Manifold(mesh)
    except Exception as exc:  # manifold3d >= 4 raises its verdict
        if error_type is None or not isinstance(exc, error_type):
            raise
        names = list(getattr(manifold3d.Error, "__members__", {}))
        raw = str(exc)
        return Manifold3dVerdict(manifold3d_status_of_error(raw, names), None, 0, 0,
                                 proxy_faces, time.perf_counter() - t0, raised=raw)
    st = m.status()
    name = getattr(st, "name", str(st).split(".")[-1])
    ok = name == "NoError"
    out = Manifold3dVerdict(name, int(m.genus()) if ok else None, int(m.num_vert()),
                            int(m.num_tri()), proxy_faces, time.perf_counter() - t0)
    del m
    return out


def our_manifold_verdict(mesh: TriMesh | MeshContext) -> dict[str, Any]:
    """Our own verdict as M201-M203 define it, on the mesh as given."""
    ctx = as_context(mesh)
    n_nm_e = len(ctx.nonmanifold_edges[0])
    deg = int(np.count_nonzero(degenerate_face_mask(ctx.faces))) if ctx.n_faces else 0
    nm_v = len(ctx.nonmanifold_vertices[0])
    inconsistent = len(ctx.inconsistent_edges)
    return {"manifold": n_nm_e == 0 and nm_v == 0 and inconsistent == 0,
            "nonmanifold_edges": n_nm_e, "nonmanifold_vertices": nm_v,
            "inconsistent_edges": inconsistent, "degenerate_faces": deg}
