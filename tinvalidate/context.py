"""Everything derived from a TriMesh, computed once on first use and shared by all checks."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from functools import cached_property
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from . import _fast
from . import topology as topo
from .mesh import TriMesh

if TYPE_CHECKING:
    from ._renumber import Renumbering
    from .expected import ResolvedExpectation
    from .rules import GeometryOptions, ReadinessOptions

T = TypeVar("T")


class MeshContext:
    """Lazily derived, cached views of one mesh, and the run's settings the checks read.

    ``expected`` is the resolved intended topology (T30x; the default disk when not given),
    ``geometry`` and ``readiness`` the rule set's options (None: their defaults);
    ``spatial_order=True`` says the vertices are numbered in spatial order already (the
    points ensemble's alternatives), so no internal renumbering is made.
    Topology properties assume valid indices (the engine runs S101 before any of them);
    a check never recomputes what another already needed.
    """

    def __init__(self, mesh: TriMesh, reference: TriMesh | None = None, *,
                 expected: ResolvedExpectation | None = None,
                 geometry: GeometryOptions | None = None,
                 readiness: ReadinessOptions | None = None, spatial_order: bool = False):
        self.mesh = mesh
        self.spatial_order = spatial_order
        self.reference = reference
        if expected is None:
            from .expected import ResolvedExpectation

            expected = ResolvedExpectation.resolve(None, "default")
        self.expected: ResolvedExpectation = expected
        self.geometry = geometry
        self.readiness = readiness
        self._cache: dict[str, Any] = {}
        # what the renumbered path's answers stand for (``computed``): the properties the
        # file-order path would have derived to give them
        self._stands_for: set[str] = set()
        # file-order edge ids located without the file-order table, and their ends
        self._edge_ends: tuple[np.ndarray, np.ndarray] = (np.zeros(0, np.int64),
                                                          np.zeros((0, 2), np.int64))

    def computed(self, name: str) -> bool:
        """Whether property ``name`` (or a :meth:`cached` entry) has been computed already:
        the report summary shows only what the checks derived and never computes more.
        An answer the renumbered path gave without the file-order edge table or components
        counts them as computed (``_stands_for``), as the file-order path derives them for
        it; sum k stands for the 6 k array it is the sum of."""
        if name in self.__dict__ or name in self._cache or name in self._stands_for:
            return True
        return name == "six_k" and "sum_k" in self.__dict__

    #: :meth:`cached` entries that depend on the vertices alone, not on the faces
    VERTEX_ENTRIES = ("filtration.z_sorted", "filtration.vertex_ranks")

    def vertex_entries(self) -> dict[str, Any]:
        """The :data:`VERTEX_ENTRIES` computed so far, for :meth:`adopt_vertex_entries`."""
        return {k: self._cache[k] for k in self.VERTEX_ENTRIES if k in self._cache}

    def adopt_vertex_entries(self, entries: dict[str, Any]) -> None:
        """Take ``entries`` (:meth:`vertex_entries` of a context on the same vertex array):
        alternative triangulations of one point set sort their elevations once."""
        for k, v in entries.items():
            if k in self.VERTEX_ENTRIES:
                self._cache.setdefault(k, v)

    def cached(self, name: str, compute: Callable[[], T]) -> T:
        """Memoise ``compute()`` under ``name``: how layer modules share derived data (plan-view
        geometry, births, ...) without each adding a property here."""
        if name not in self._cache:
            self._cache[name] = compute()
        return self._cache[name]

    # --- sizes -------------------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        return self.mesh.n_vertices

    @property
    def n_faces(self) -> int:
        return self.mesh.n_faces

    @cached_property
    def faces(self) -> np.ndarray:
        """Faces in the smallest safe integer type (int32 halves memory below 2^31)."""
        f = self.mesh.faces
        if self.n_vertices < 2**31 - 1 and f.size and self._index_range[0] >= 0:
            return f.astype(np.int32)
        return f

    # --- structure ---------------------------------------------------------------------
    @cached_property
    def _index_range(self) -> tuple[int, int]:
        """(smallest, largest) face index, one pass each (0, 0 without faces)."""
        f = self.mesh.faces
        if not f.size:
            return (0, 0)
        fast = _fast.index_range(f) if _fast.use_fast(len(f)) else None
        return fast if fast is not None else (int(f.min()), int(f.max()))

    @cached_property
    def index_valid(self) -> bool:
        lo, hi = self._index_range
        return self.mesh.faces.size == 0 or (lo >= 0 and hi < self.n_vertices)

    @cached_property
    def repeated_index(self) -> np.ndarray:
        """Mask of the faces with a repeated vertex index (S102)."""
        return topo.repeated_index(self.faces)

    @cached_property
    def renumbering(self) -> Renumbering | None:
        """The faces in a spatial vertex order the compiled kernels run on, when the file's
        numbering is scattered (``_renumber``); their results come back in the file's
        numbering, so nothing else sees it. None: the kernels run on the faces as read."""
        f = self.faces
        if (self.spatial_order or not self.index_valid or not _fast.use_fast(len(f))
                or max(self.n_vertices, 3 * len(f)) >= 2**31 - 1):
            return None
        from . import _renumber

        if not _renumber.wanted(f, self.n_vertices):
            return None
        return _renumber.Renumbering(self.mesh.vertices, f, self.n_vertices)

    # --- edges -------------------------------------------------------------------------
    @cached_property
    def incidence(self) -> topo.EdgeIncidence:
        r = self.renumbering
        if r is not None:
            return topo.EdgeIncidence(*r.incidence())
        return topo.edge_incidence(self.faces, self.n_vertices)

    @property
    def edges(self) -> np.ndarray:
        return self.incidence.edges

    @property
    def edge_face_count(self) -> np.ndarray:
        return self.incidence.face_count

    @property
    def n_edges(self) -> int:
        r = self.renumbering
        if r is None:
            return len(self.incidence.edges)
        self._stands_for.add("incidence")
        return r.n_edges

    @cached_property
    def nonmanifold_edges(self) -> tuple[np.ndarray, np.ndarray, int]:
        """M201's (edge ids, their face counts, the most faces on any edge); on the
        renumbered path the file-order edge table is built only when there are some."""
        r = self.renumbering
        if r is not None:
            self._stands_for.add("incidence")
        top = int((r.table[1] if r is not None else self.edge_face_count).max(initial=0))
        if top <= 2:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), top
        if r is not None and "incidence" not in self.__dict__:
            ks = np.flatnonzero(r.table[1] > 2)
            ids, _, o = self._located_edges(ks)
            return ids, r.table[1][ks][o].astype(np.int64), top
        cnt = self.edge_face_count
        bad = np.flatnonzero(cnt > 2)
        return bad, cnt[bad], top

    def _located_edges(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``Renumbering.file_edges`` of renumbered edges ``ks`` (M201's, M203's), their
        ends kept for :meth:`edge_vertices`: edge findings without the file-order table."""
        ids, ends, o = self.renumbering.file_edges(ks)
        kid, kends = self._edge_ends
        allid = np.concatenate([kid, ids])
        keep = np.unique(allid, return_index=True)[1]
        self._edge_ends = (allid[keep], np.concatenate([kends, ends])[keep])
        return ids, ends, o

    def find_edges(self, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(file-order edge ids, face counts) of the (P, 2) file vertex pairs ``pairs``
        (any order within a pair), -1 and 0 where the two vertices share no edge: the
        boundary layer's declared segments, on the renumbered path without the file-order
        edge table (the pairs found there are located as :meth:`edge_vertices` knows)."""
        p = np.asarray(pairs, np.int64).reshape(-1, 2)
        lo, hi = p.min(axis=1), p.max(axis=1)
        n = max(self.n_vertices, 1)
        r = self.renumbering
        on_file_table = r is None or "incidence" in self.__dict__
        if on_file_table:
            edges, counts = self.edges, self.edge_face_count
        else:
            self._stands_for.add("incidence")
            edges, counts = r.table[:2]
            lo, hi = np.minimum(r.inv[lo], r.inv[hi]), np.maximum(r.inv[lo], r.inv[hi])
        keys = edges[:, 0].astype(np.int64) * n + edges[:, 1]
        want = lo.astype(np.int64) * n + hi
        pos = np.minimum(np.searchsorted(keys, want), max(len(keys) - 1, 0))
        found = keys[pos] == want if len(keys) else np.zeros(len(want), bool)
        del keys
        ids = np.where(found, pos, -1)
        face_counts = np.where(found, counts[pos] if len(counts) else 0, 0).astype(np.int64)
        if not on_file_table and found.any():
            at = np.flatnonzero(found)
            file_ids, _, o = self._located_edges(pos[at])
            ids[at[o]] = file_ids
        return ids, face_counts

    def edge_vertices(self, ids: np.ndarray) -> np.ndarray:
        """(K, 2) file vertex numbers of file-order edge ids ``ids``: from the edges M201 and
        M203 located on the renumbered path when the file-order table is not built (and
        every id is one of them), else from that table."""
        ids = np.asarray(ids, np.int64)
        kid, kends = self._edge_ends
        if "incidence" not in self.__dict__ and len(kid):
            pos = np.minimum(np.searchsorted(kid, ids), len(kid) - 1)
            if np.array_equal(kid[pos], ids):
                return kends[pos]
        return self.edges[ids]

    @cached_property
    def _vertex_counts(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(t(v), d(v)) as the compiled edge table counts them (None on the numpy path)."""
        r = self.renumbering
        if r is not None:
            return r.vertex_counts()
        if not _fast.use_fast(self.n_faces):
            return None
        return topo.kernel_vertex_counts(self.incidence)

    @cached_property
    def degree(self) -> np.ndarray:
        """d(v): incident unique edges."""
        counts = self._vertex_counts
        if counts is not None:
            return counts[1]
        return topo.vertex_degrees(self.edges, self.n_vertices)

    @cached_property
    def face_count(self) -> np.ndarray:
        """t(v): incident faces."""
        counts = self._vertex_counts
        if counts is not None:
            return counts[0]
        return topo.vertex_face_counts(self.faces, self.n_vertices)

    # --- Euler accounting (exact) -------------------------------------------------------
    @cached_property
    def six_k(self) -> np.ndarray:
        """6 k(v) = 6 - 3 d(v) + 2 t(v), exact integers (one array, updated in place)."""
        k = self.degree * -3
        k += 6
        k += self.face_count
        k += self.face_count
        return k

    @cached_property
    def orphan_vertices(self) -> np.ndarray:
        """Vertices no face uses (S104), ascending."""
        r = self.renumbering
        if r is not None and "face_count" not in self.__dict__:
            self._stands_for.add("incidence")  # the plain kernels count t(v) with the edges
            return r.orphans()
        return np.flatnonzero(self.face_count == 0)

    @cached_property
    def sum_k(self) -> Fraction:
        """Sum of k(v) = sum of (6 - 3 d(v) + 2 t(v)) / 6, from the sums of d and t (the same
        in any numbering; no per-vertex array)."""
        if "six_k" in self.__dict__:
            return Fraction(int(self.six_k.sum()), 6)
        r = self.renumbering
        if r is not None:
            return Fraction(r.sum_6k(), 6)
        six = 6 * self.n_vertices - 3 * int(self.degree.sum()) + 2 * int(self.face_count.sum())
        return Fraction(six, 6)

    @cached_property
    def chi(self) -> int:
        return self.n_vertices - self.n_edges + self.n_faces

    # --- fans, boundary, components ----------------------------------------------------
    def _fans_pass(self, renumbered: Callable[[Any], Any], part: slice | int) -> Any:
        """One result of the compiled fans pass (``_fast._links``; on the renumbered copy
        ``renumbered(self.renumbering)``), None on the numpy path or without faces."""
        if not self.n_faces:
            return None
        r = self.renumbering
        if r is not None:
            return renumbered(r)
        if not _fast.use_fast(self.n_faces):
            return None
        return topo.kernel_links(self.faces, self.incidence, self.n_vertices)[part]

    @cached_property
    def _links(self) -> tuple | None:
        """The compiled fans-and-components pass (``_fast._links``), None on the numpy path:
        (fans, special corners, their labels, component count, vertex components)."""
        return self._fans_pass(lambda r: r.links(), slice(0, 5))

    @cached_property
    def duplicate_faces(self) -> np.ndarray | None:
        """S103's copies (positions, ascending) as the compiled fans pass finds them on its
        way (``_fast._links``); None on the numpy path."""
        return self._fans_pass(lambda r: r.duplicate_faces(), 6)

    @cached_property
    def fans(self) -> topo.Fans:
        links = self._links
        if links is not None:
            return topo.Fans(*links[:3], self.n_vertices)
        return topo.vertex_fans(self.faces, self.incidence, self.n_vertices, self.face_count)

    @property
    def fans_per_vertex(self) -> np.ndarray:
        """Fans of faces around each vertex (1 for a manifold vertex, 0 for an orphan)."""
        return self.fans.per_vertex

    @cached_property
    def nonmanifold_vertices(self) -> tuple[np.ndarray, np.ndarray, int]:
        """M202's (vertices with several fans on no non-manifold edge, ascending; their
        fans; the most fans at any vertex)."""
        r = self.renumbering
        if r is not None:
            self._stands_for.add("incidence")
            return r.nonmanifold_vertices()
        fans = self.fans_per_vertex
        top = int(fans.max(initial=0))
        if top <= 1:
            return np.zeros(0, np.int64), np.zeros(0, fans.dtype), top
        bad = np.flatnonzero((fans > 1) & ~self.on_nonmanifold_edge)
        return bad, fans[bad], top

    @cached_property
    def on_nonmanifold_edge(self) -> np.ndarray:
        bad = self.edges[self.edge_face_count > 2]
        out = np.zeros(self.n_vertices, bool)
        out[bad.reshape(-1)] = True
        return out

    @cached_property
    def _kernel_boundary(self) -> topo.BoundaryLoops:
        """The boundary loops traced on the renumbered copy, its boundary edges taken in the
        file's edge order (so loops are numbered as in the file): ``edges`` are renumbered
        edge ids, ``vertex_boundary_degree`` is per new vertex."""
        r = self.renumbering
        edges, counts = r.table[:2]
        inc = topo.EdgeIncidence(*r.kernel_incidence())
        fans = topo.Fans(*r.kernel_links[:3], self.n_vertices)
        bedges = np.flatnonzero(counts == 1)
        ends = r.perm[edges[bedges]].astype(np.int64)
        key = ends.min(axis=1) * self.n_vertices + ends.max(axis=1)
        bedges = bedges[np.argsort(key)]
        return topo.boundary_loops(r.faces, inc, fans, self.n_vertices, bedges)

    @cached_property
    def boundary(self) -> topo.BoundaryLoops:
        r = self.renumbering
        if r is None:
            return topo.boundary_loops(self.faces, self.incidence, self.fans, self.n_vertices)
        kb = self._kernel_boundary
        # located: B709's and the renderers' boundary edges need no file-order table either
        located, _, o = self._located_edges(kb.edges)
        ids = np.empty_like(located)
        ids[o] = located  # kb.edges run in file edge order already: o is the identity
        self._stands_for.add("incidence")
        return topo.BoundaryLoops(ids, kb.loop_of_edge, kb.n_loops, kb.closed,
                                  kb.vertex_boundary_degree[r.inv])

    @cached_property
    def boundary_summary(self) -> topo.BoundarySummary:
        """What M204, T303, T304 and the report summary read of the boundary: counts, loops
        that do not close, pinched vertices; on the renumbered path without the file-order
        edge table."""
        r = self.renumbering
        if r is not None:
            self._stands_for.add("incidence")
        b = self.boundary if r is None else self._kernel_boundary
        deg = b.vertex_boundary_degree
        bad = np.flatnonzero(deg > 2)
        pinched, o = (bad, slice(None)) if r is None else r.to_file(bad)
        return topo.BoundarySummary(len(b.edges), b.n_loops, b.closed, pinched, deg[bad][o],
                                    int(np.count_nonzero(deg)))

    @cached_property
    def boundary_sides(self) -> topo.BoundarySides:
        """Each boundary edge's side (from and to vertex in face orientation, its loop) in
        ascending file edge order (G406's certificate, B706's loop areas); on the
        renumbered path from its edge table, without the file-order one."""
        r = self.renumbering
        if r is None:
            b, inc = self.boundary, self.incidence
            return topo.boundary_sides(self.faces.reshape(-1), inc.order, inc.first,
                                       b.edges, b.loop_of_edge, b.n_loops)
        self._stands_for.update(("incidence", "boundary"))  # what the plain path builds
        kb = self._kernel_boundary
        _, _, order, first = r.table[:4]
        return topo.boundary_sides(r.flat, order, first, kb.edges, kb.loop_of_edge,
                                   kb.n_loops, r.perm, r.fperm)

    @cached_property
    def boundary_vertices(self) -> np.ndarray:
        """(V,) bool: the vertices on an edge with exactly one face (R805's boundary nodes),
        from the traced boundary when a check traced it, else from the edge table (on the
        renumbered path its own, not the file-order one)."""
        if self.computed("boundary"):
            return self.boundary.vertex_boundary_degree > 0
        r = self.renumbering
        if r is None or "incidence" in self.__dict__:
            edges, counts, to_file = self.edges, self.edge_face_count, None
        else:
            edges, counts, to_file = r.table[0], r.table[1], r.inv
        out = np.zeros(self.n_vertices, bool)
        out[edges[counts == 1].reshape(-1)] = True
        return out if to_file is None else out[to_file]

    @property
    def boundary_edges(self) -> np.ndarray:
        """(B, 2) vertex positions of the edges with exactly one face."""
        return self.edge_vertices(self.boundary.edges)

    @cached_property
    def _components(self) -> tuple[int, np.ndarray]:
        links = self._links
        if links is not None:
            return int(links[3]), links[4]
        return topo.face_components(self.edges, self.faces, self.n_vertices)

    @cached_property
    def inconsistent_edges(self) -> np.ndarray:
        """Edges with two faces that traverse them the same way (ascending ids, M203)."""
        r = self.renumbering
        if r is not None:
            if not len(r.kernel_links[5]):
                self._stands_for.add("incidence")
                return np.zeros(0, np.int64)
            if "incidence" in self.__dict__:
                return r.inconsistent
            self._stands_for.add("incidence")
            return self._located_edges(r.kernel_links[5])[0]
        inc = self.incidence
        if _fast.use_fast(self.n_faces) and self.n_faces:
            return topo.kernel_links(self.faces, inc, self.n_vertices)[5]
        e2, h1, h2 = topo.twin_pairs(inc)
        flat = self.faces.reshape(-1)
        return np.sort(e2[flat[h1] == flat[h2]])

    @property
    def n_components(self) -> int:
        if "_components" not in self.__dict__ and self.renumbering is not None:
            self._stands_for.add("_components")
            return int(self.renumbering.kernel_links[3])
        return self._components[0]

    @property
    def vertex_component(self) -> np.ndarray:
        return self._components[1]

    @cached_property
    def components_with_boundary(self) -> int:
        r = self.renumbering
        if r is not None:  # a count: the same in the new numbering
            self._stands_for.update(("_components", "incidence"))
            kb = self._kernel_boundary
            if kb.n_loops == 0:
                return 0
            return len(np.unique(r.kernel_links[4][r.table[0][kb.edges, 0]]))
        b = self.boundary
        if b.n_loops == 0:
            return 0
        comp = self.vertex_component[self.boundary_edges[:, 0]]
        return len(np.unique(comp))

    @cached_property
    def n_holes(self) -> int:
        """Boundary loops beyond one per component that has a boundary."""
        return self.boundary_summary.n_loops - self.components_with_boundary

