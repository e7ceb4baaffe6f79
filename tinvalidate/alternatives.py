"""Alternative triangulations of an arbitrary TIN's own points, for ECC ensembles.

A raster source has its four diagonal rules; an arbitrary TIN has no such family, so the
ensemble is built from the same vertices (same elevations) with other connectivity. An
alternative is only an alternative if it triangulates the same domain: it must have the
mesh's boundary edges and its Euler characteristic, else it is refused (reported, never
counted). The members, all in the plan view (``plan_view``):

- ``delaunay``: the constrained Delaunay triangulation of the mesh's used points with its
  boundary edges as segments (Shewchuk's Triangle, ``triangle`` package, switches ``pcYY``:
  the convex hull is triangulated, no Steiner point may be added), restricted to the
  mesh's domain by a parity flood fill across the segments (exact, needs no hole points);
- ``lawson``: the mesh itself with every non-Delaunay interior edge flipped (Lawson);
- ``adaptive``: the constrained Delaunay triangulation with every near-co-circular quad
  (both diagonals Delaunay within ``cocircular_rtol``) given the diagonal whose endpoints
  differ less in elevation: the raster ``adaptive`` rule, where the points leave the
  choice open (every cell of a grid TIN). More extreme choices (the diagonal with the
  lower or higher top in every cell) span far more than the raster rules do (width 80 on
  the fixture mesh coordinate-sliver.14, built on Jacksboro stride 4, whose four raster
  rules span 22) and are not used: F501's limits are calibrated on those rules.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _flip
from ._fast import _xy_hash, index_dtype, njit
from .context import MeshContext
from .mesh import TriMesh
from .topology import EdgeIncidence

# memory the points ensemble needs beyond what the run holds when F501's guard asks, when
# the curves are measured as the alternatives are built (F501/F502): Triangle's structures
# and output, one alternative's faces and edge table beside the next one's flips, the ECC
# temporaries, on the plain path the file-order edge table. Measured with
# ``benchmarks/bench_ensemble_memory.py`` (peak RSS over RSS at the guard, plus what was
# free in the heap there, which the ensemble reused): 10.47 GiB (562 B per vertex) for F501
# alone on the 40M-face grid TIN, 8.04 GiB in the whole strict run on it (its edge table
# built before), 494 B per vertex at 10M faces, 369 at 4M unstructured, 0.31 GiB at 1M
# unstructured (mostly fixed costs); the estimate is 16 % above the largest at 40M faces
BYTES_PER_VERTEX = 640
FIXED_BYTES = 256 * 2**20


class NoPlanViewError(Exception):
    """The mesh cannot be put in one plane (a global grid covering every longitude)."""


@dataclass
class Alternative:
    """One alternative triangulation and how it was obtained; ``refused`` says why it is
    not an alternative (then ``mesh`` is None or the refused triangulation)."""

    name: str
    context: MeshContext | None  # on the renumbered vertices ``vertex_ids``
    note: str
    refused: str | None = None
    vertex_ids: np.ndarray | None = None  # mesh vertex of each context vertex
    source: TriMesh | None = None  # the mesh it is an alternative of
    value: Any = None  # ``measure(context)`` when point_alternatives was given one

    @property
    def mesh(self) -> TriMesh | None:
        """The alternative on the mesh's own vertices and numbering."""
        if self.context is None or self.vertex_ids is None or self.source is None:
            return None if self.context is None else self.context.mesh
        m = self.source
        return TriMesh(m.vertices, self.vertex_ids[self.context.mesh.faces], m.vertex_labels,
                       None, m.source, m.format, m.coordinates, m.crs)


@dataclass
class PointsEnsemble:
    """Accepted and refused alternatives, and the plan view they were built in."""

    plan: str
    members: list[Alternative] = field(default_factory=list)
    refused: list[Alternative] = field(default_factory=list)

    def note(self) -> str:
        out = "; ".join(f"{a.name}: {a.note}" for a in self.members)
        if self.refused:
            out += ("; refused: " + "; ".join(f"{a.name} ({a.refused})" for a in self.refused))
        return f"{out} (plan view: {self.plan})"


def memory_needed(n_vertices: int) -> int:
    """Bytes the points ensemble needs beyond what the run holds, a conservative estimate."""
    return FIXED_BYTES + BYTES_PER_VERTEX * n_vertices


def memory_available() -> int | None:
    """MemAvailable from /proc/meminfo in bytes (None where there is none)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def plan_view(vertices: np.ndarray, faces: np.ndarray, system: str) -> tuple[np.ndarray, str]:
    """(N, 2) plan coordinates to triangulate in, and how they were framed.

    Projected: x, y as given. Geographic: the geometry layer's plan map
    (``geometry.frames.corner_plan_coordinates``): raw longitude/latitude, longitudes
    starting at a meridian no face crosses (``geometry.frames.longitude_cut``), so a mesh
    across the antimeridian is one piece. Degrees are not rescaled: meshes built in degrees
    are Delaunay in degrees
    (shinnecock_inlet.14: 32 faces differ from the constrained Delaunay triangulation in
    raw degrees, 650 with longitude scaled by the cosine of the latitude). A mesh whose
    faces cover every longitude has no such plane: ``NoPlanViewError``.
    """
    from .geometry.frames import longitude_cut

    xy = np.asarray(vertices[:, :2], dtype=np.float64)
    if system != "geographic":
        return xy, "projected coordinates as given"
    cut = longitude_cut(xy[:, 0], faces)
    if cut is None:
        raise NoPlanViewError("the mesh covers every longitude (a global grid), so it has no "
                         "plan view to triangulate its points in")
    out = np.column_stack([np.mod(xy[:, 0] - cut, 360.0), xy[:, 1]])
    return out, f"longitude/latitude from the meridian {cut:.6g} (crossed by no face)"


def topology_of(ctx: MeshContext) -> tuple[int, np.ndarray]:
    """(chi = V - E + F with all vertices, sorted ``lo * V + hi`` keys of the edges with
    exactly one face), for a context without a renumbered copy (the alternatives', and the
    mesh's on the plain path; :func:`point_alternatives` reads a renumbered one's table)."""
    b = ctx.edges[ctx.edge_face_count == 1].astype(np.int64)
    return ctx.chi, np.sort(b[:, 0] * ctx.n_vertices + b[:, 1])


_MISSING = "{:,} boundary edges pass through another vertex in plan view (Triangle " \
    "splits them there)"
_BOTH = ("a boundary edge has the mesh's domain on both sides or on neither (the boundary "
         "does not enclose a plan domain)")
_APART = "the faces of the hull triangulation are not all connected"


@njit(cache=True, nogil=True)
def _is_seg(ptr, adj, a, b):  # pragma: no cover - compiled
    hit = False
    for i in range(ptr[a], ptr[a + 1]):
        hit |= adj[i] == b
    return hit


@njit(cache=True, nogil=True)
def _fill_kernel(tri, nb, ptr, adj):  # pragma: no cover - compiled
    """Parity flood fill: (inside per triangle, status 0 ok / 1 conflict / 2 unreached /
    3 a segment is no edge, twice the count of distinct segments found)."""
    T = tri.shape[0]
    side = np.full(T, -1, np.int8)
    found2 = 0
    for t in range(T):
        for k in range(3):
            if _is_seg(ptr, adj, tri[t, (k + 1) % 3], tri[t, (k + 2) % 3]):
                found2 += 2 if nb[t, k] < 0 else 1
    if found2 != adj.shape[0]:  # adj holds each segment twice
        return side, 3, found2
    stack = np.empty(T, np.int64)
    top = 0
    for t in range(T):
        for k in range(3):
            if nb[t, k] < 0:
                par = 1 if _is_seg(ptr, adj, tri[t, (k + 1) % 3], tri[t, (k + 2) % 3]) else 0
                if side[t] < 0:
                    side[t] = par
                    stack[top] = t
                    top += 1
                elif side[t] != par:
                    return side, 1, found2
    while top > 0:
        top -= 1
        t = stack[top]
        for k in range(3):
            u = nb[t, k]
            if u < 0:
                continue
            par = side[t] ^ (1 if _is_seg(ptr, adj, tri[t, (k + 1) % 3],
                                          tri[t, (k + 2) % 3]) else 0)
            if side[u] < 0:
                side[u] = par
                stack[top] = u
                top += 1
            elif side[u] != par:
                return side, 1, found2
    for t in range(T):
        if side[t] < 0:
            return side, 2, found2
    return side, 0, found2


def _inside(tri: np.ndarray, nb: np.ndarray, segs: np.ndarray, n_pts: int) -> tuple[
        np.ndarray | None, str]:
    """Which triangles of Triangle's hull triangulation lie in the mesh's domain: crossing
    a segment toggles inside/outside, the hull's exterior is outside. Compiled flood fill
    where the flips are compiled (``_flip.use_kernel``: numba is loaded for them anyway),
    else connected components (scipy) of the non-segment adjacency and their parity across
    segments."""
    s = np.unique(np.sort(segs.astype(np.int64), axis=1), axis=0)
    if _flip.use_kernel(len(tri)):
        both = np.concatenate([s, s[:, ::-1]])
        both = both[np.lexsort((both[:, 1], both[:, 0]))]
        ptr = np.zeros(n_pts + 1, np.int64)
        np.add.at(ptr, both[:, 0] + 1, 1)
        side, status, found2 = _fill_kernel(tri, nb, np.cumsum(ptr), both[:, 1].copy())
        if status == 3:
            return None, _MISSING.format(len(s) - found2 // 2)
        if status:
            return None, _BOTH if status == 1 else _APART
        return side == 1, ""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, shortest_path

    T = len(tri)
    tri, nb = tri.astype(np.int64), nb.astype(np.int64)  # keys below are int64 products
    seg_keys = s[:, 0] * n_pts + s[:, 1]
    # side k of triangle t: the edge opposite corner k, neighbour nb[t, k] (-1: the hull)
    a, b = tri[:, [1, 2, 0]].reshape(-1), tri[:, [2, 0, 1]].reshape(-1)
    key = np.minimum(a, b) * n_pts + np.maximum(a, b)
    pos = np.clip(np.searchsorted(seg_keys, key), 0, len(seg_keys) - 1)
    is_seg = seg_keys[pos] == key
    missing = len(seg_keys) - len(np.unique(key[is_seg]))
    if missing:
        return None, _MISSING.format(missing)
    t_of = np.repeat(np.arange(T), 3)
    other = nb.reshape(-1)
    other = np.where(other < 0, T, other)  # node T: the exterior of the hull
    free = ~is_seg
    g = coo_matrix((np.ones(np.count_nonzero(free)), (t_of[free], other[free])),
                   shape=(T + 1, T + 1))
    _, region = connected_components(g, directed=False)
    ra, rb = region[t_of[is_seg]], region[other[is_seg]]
    R = int(region.max()) + 1
    rg = coo_matrix((np.ones(len(ra)), (ra, rb)), shape=(R, R)).tocsr()
    dist = shortest_path(rg, directed=False, unweighted=True, indices=region[T])
    if not np.isfinite(dist).all():
        return None, _APART
    inside = (dist.astype(np.int64) % 2 == 1)[region]
    if np.any(inside[t_of[is_seg]] == inside[other[is_seg]]):
        return None, _BOTH
    return inside[:T], ""


@contextmanager
def c_output_to(lines: list[str]) -> Iterator[None]:
    """File descriptors 1 and 2 into a temporary file while the block runs, its lines then
    appended to ``lines``: Triangle prints its internal errors ("Internal error in
    segmentintersection(): ...") with C's printf before it raises, which would land inside a
    report written to standard output (``-f json``) and in CI logs unescaped."""
    import sys
    import tempfile

    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile() as tmp:
        try:
            os.dup2(tmp.fileno(), 1)
            os.dup2(tmp.fileno(), 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            tmp.seek(0)
            text = tmp.read(4096).decode("utf-8", "replace").split("Please report", 1)[0]
            lines += [" ".join(text.split())[:300]] if text.strip() else []


@njit(cache=True, nogil=True)
def _repeats_kernel(bx, by):  # pragma: no cover - compiled
    """(points whose (x, y) bit patterns an earlier point has, table slots probed): open
    addressing on a table of at least twice the points, a hit confirmed on both
    coordinates. The slot comes from ``_fast._xy_hash``: a multiply-and-xor of the two
    patterns kept the zero low bits a lattice's coordinates share, so a 10M-face grid TIN's
    5M points (whole-metre coordinates) fell into a few thousand slots and the pass took
    23.4 s, against 0.2 s now."""
    n = bx.shape[0]
    size = 1
    while size < 2 * n:
        size *= 2
    mask = np.uint64(size - 1)
    slot = np.full(size, -1, np.int64)
    repeats = 0
    probes = 0
    for i in range(n):
        j = _xy_hash(bx[i], by[i]) & mask
        while True:
            probes += 1
            k = slot[j]
            if k < 0:
                slot[j] = i
                break
            if bx[k] == bx[i] and by[k] == by[i]:
                repeats += 1
                break
            j = (j + np.uint64(1)) & mask
    return repeats, probes


def repeated_points(pts: np.ndarray, compiled: bool | None = None) -> int:
    """How many of the finite (P, 2) ``pts`` repeat an earlier one exactly (0.0 and -0.0
    are one place): a hash pass where the flips are compiled (``_flip.use_kernel``; the 5M
    points of a 10M-face mesh in 0.2-0.3 s, against 2.5 s (unstructured) and 0.5-0.6 s (a
    grid, already in order) for numpy's lexsort and compare), else the sort."""
    if len(pts) < 2:
        return 0
    if compiled if compiled is not None else _flip.use_kernel(2 * len(pts)):
        bits = np.ascontiguousarray(pts + 0.0, np.float64).view(np.uint64)
        return int(_repeats_kernel(np.ascontiguousarray(bits[:, 0]),
                                   np.ascontiguousarray(bits[:, 1]))[0])
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    return int(np.count_nonzero(np.all(pts[order[1:]] == pts[order[:-1]], axis=1)))


def crossing_segments(pts: np.ndarray, segs: np.ndarray) -> int:
    """Pairs of segments that cross (their interiors meet in a point), by GEOS's robust
    predicates; touching at an end, or overlapping along a line between input points (which
    Triangle splits at those points, refused later with its own reason), is not crossing.

    Triangle must split crossing segments at computed intersection points, and with nearly
    coincident points that splitting loops forever (the fuzz corpus found an STL whose
    plan projection hung ``tinvalidate run --rules strict`` inside ``triangle.triangulate``,
    which cannot be interrupted); the refusal it would reach anyway comes first instead.
    """
    import shapely

    if len(segs) < 2:
        return 0
    lines = shapely.linestrings(pts[segs])
    a, b = shapely.STRtree(lines).query(lines, predicate="crosses")
    return int(np.count_nonzero(a < b))


def constrained_delaunay(xy: np.ndarray, faces: np.ndarray, n_vertices: int,
                         boundary: np.ndarray) -> tuple[np.ndarray | None, str]:
    """(faces or None, note or reason): the constrained Delaunay triangulation of the used
    points with ``boundary`` (B, 2) as segments, restricted to the side of the segments the
    mesh lies on.

    Triangle triangulates the convex hull (``c``) of the points; crossing the segments
    toggles inside/outside, starting outside the hull, so every face is classified by a
    flood fill over the faces' adjacency (components of the non-segment adjacency, then
    the parity of their distance across segments). Refused when Triangle had to add a
    point (segments that cross or pass through a vertex), dropped one (points that
    coincide in plan view) or when a segment has inside on both or neither side (the
    boundary does not enclose a plan domain: the mesh is not a plan embedding).
    """
    import triangle

    it = index_dtype(n_vertices)
    used = np.flatnonzero(np.bincount(faces.reshape(-1), minlength=n_vertices) > 0).astype(
        it)
    loc = np.full(n_vertices, -1, it)
    loc[used] = np.arange(len(used))
    pts = xy[used]
    segs = loc[boundary].astype(np.int32)
    if not np.isfinite(pts).all():
        return None, "some points have non-finite plan coordinates"
    # Triangle drops repeated points and then crashes on a segment that names the dropped
    # copy, so they are found here first (exact equality in plan view)
    repeats = repeated_points(pts)
    if repeats:
        return None, (f"{repeats:,} points coincide with another in plan view "
                      "(a triangulation of the points has one vertex for each place)")
    crossing = crossing_segments(pts, segs)
    if crossing:
        return None, (f"{crossing:,} pair{'s' if crossing != 1 else ''} of boundary edges "
                      "cross in plan view (a triangulation of the points cannot keep them "
                      "all)")
    try:
        with c_output_to(said := []):
            out = triangle.triangulate({"vertices": pts, "segments": segs}, "pcYYnQ")
    except Exception as exc:  # Triangle reports degenerate input by raising
        what = f": {said[0]}" if said else ""
        return None, f"Triangle failed ({type(exc).__name__}: {exc}{what})"
    if "triangles" not in out or len(out["triangles"]) == 0:
        return None, "Triangle returned no triangle (the points are collinear)"
    n_out = len(out["vertices"])
    if n_out != len(pts):
        return None, (f"Triangle needed {n_out - len(pts)} Steiner points: boundary edges "
                      "cross each other or pass through a vertex in plan view")
    # Triangle's int32 arrays as they come (an int64 copy of both is 96 B per vertex)
    tri = np.ascontiguousarray(out["triangles"], np.int32)
    nb = np.ascontiguousarray(out["neighbors"], np.int32)
    del out
    n_used = np.count_nonzero(np.bincount(tri.reshape(-1), minlength=len(pts)))
    if n_used != len(pts):
        return None, f"Triangle left {len(pts) - n_used:,} points out"
    inside, why = _inside(tri, nb, segs, len(pts))
    if inside is None:
        return None, why
    res = used[tri[inside]]
    return res, f"constrained Delaunay (Triangle) with the {len(boundary):,} boundary edges " \
                "as segments"


def _check(alt: Alternative, chi: int, bkeys: np.ndarray) -> Alternative:
    """Refuse ``alt`` when its chi or its boundary edges differ from the mesh's."""
    if alt.refused is not None or alt.context is None:
        return alt
    c, b = topology_of(alt.context)
    if c != chi:
        alt.refused = f"its chi {c} differs from the mesh's {chi}"
    elif not np.array_equal(b, bkeys):
        alt.refused = (f"its {len(b):,} boundary edges are not the mesh's {len(bkeys):,} "
                       f"({len(np.setxor1d(b, bkeys)):,} differ)")
    return alt


def z_order(xy: np.ndarray) -> np.ndarray:
    """Permutation sorting points along a Morton (Z-order) curve of a 2^16 x 2^16 grid over
    their bounding box: neighbours in the plane get nearby numbers, so the edge tables and
    ECCs of the alternatives gather from nearby memory (3-5x faster than random order)."""
    if len(xy) == 0:
        return np.zeros(0, np.int64)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    q = np.clip(((xy - lo) / span * 65535.0), 0, 65535).astype(np.uint64)

    def spread(v: np.ndarray) -> np.ndarray:
        v = (v | (v << np.uint64(8))) & np.uint64(0x00FF00FF)
        v = (v | (v << np.uint64(4))) & np.uint64(0x0F0F0F0F)
        v = (v | (v << np.uint64(2))) & np.uint64(0x33333333)
        return (v | (v << np.uint64(1))) & np.uint64(0x55555555)

    return np.argsort(spread(q[:, 0]) | (spread(q[:, 1]) << np.uint64(1)), kind="stable")


def point_alternatives(mesh: TriMesh | MeshContext, system: str = "projected",
                       rtol: float = 1e-9, cocircular_rtol: float = 1e-6,
                       measure: Callable[[MeshContext], Any] | None = None) -> PointsEnsemble:
    """The alternatives used for an arbitrary TIN (see the module docstring), each checked
    against the mesh's chi and boundary edges. Raises ``NoPlanViewError`` for a mesh
    without a plan view.

    The alternatives are built on the vertices renumbered along a Z-order curve (same
    vertex set, so the same chi and the same ECC, which does not depend on numbering): the
    S/M/T layers' copy where the context has one (``MeshContext.renumbering``: its edge
    table gives the mesh's boundary and the Lawson flips' twins, no file-order table),
    else used vertices first, orphans after; each keeps its ``MeshContext`` there, and
    ``Alternative.mesh`` gives it back in the mesh's own numbering. With ``measure``, each
    accepted alternative gets ``value = measure(context)`` as soon as it is built and its
    context is dropped once nothing is built from it (at most two alive: less memory).
    """
    ctx = mesh if isinstance(mesh, MeshContext) else MeshContext(mesh)
    mesh = ctx.mesh
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    n = mesh.n_vertices
    xy, plan = plan_view(mesh.vertices, faces, system)
    r = ctx.renumbering
    if r is not None:  # the S/M/T layers' Z-order copy and its edge table serve as they are
        ids = r.perm.astype(np.int64)
        renumbered = r.faces
        edges, counts = r.table[:2]
        boundary = np.sort(edges[counts == 1].astype(np.int64), axis=1)
        chi = ctx.chi
        del edges, counts
    else:
        used_mask = np.bincount(faces.reshape(-1), minlength=n) > 0
        used = np.flatnonzero(used_mask)
        ids = np.concatenate([used[z_order(xy[used])], np.flatnonzero(~used_mask)])
        inv = np.empty(n, index_dtype(n))
        inv[ids] = np.arange(n)
        renumbered = inv[faces]
        chi, bkeys0 = topology_of(ctx)
        boundary = np.sort(inv[np.column_stack([bkeys0 // n, bkeys0 % n])].astype(np.int64),
                           axis=1)
        del used_mask, used, bkeys0
    verts = mesh.vertices[ids]
    xyz = np.column_stack([xy[ids], verts[:, 2]])
    bkeys = np.sort(boundary[:, 0] * n + boundary[:, 1])

    shared: dict[str, Any] = {}  # elevation sorts of ``verts``, made once for every member

    def make(name: str, f: np.ndarray | None, note: str, refused: str | None = None
             ) -> Alternative:
        c = None if f is None else MeshContext(TriMesh(
            verts, f, None, None, mesh.source, mesh.format, mesh.coordinates, mesh.crs),
            spatial_order=True)
        if c is not None:
            c.adopt_vertex_entries(shared)
        a = _check(Alternative(name, c, note, refused, ids, mesh), chi, bkeys)
        if measure is not None and a.refused is None and a.context is not None:
            a.value = measure(a.context)
            shared.update(a.context.vertex_entries())
        return a

    def done(a: Alternative) -> None:
        if measure is not None:
            a.context = None

    def adaptive(start: Alternative) -> Alternative | None:
        if start.refused is not None or start.context is None:
            return None
        f, inc = start.context.mesh.faces, start.context.incidence
        done(start)  # measured: its caches go now, its faces and edge table after the flips
        f2, k, ex = _flip.flip(f, n, xyz, _flip.ADAPTIVE, cocircular_rtol, inc=inc)
        del f, inc
        a = make("adaptive", f2, f"{start.name} with {k:,} near-co-circular quads given the "
                 "diagonal of smaller elevation difference"
                 + (" (flip budget exhausted)" if ex else ""))
        done(a)
        return a

    cdt, why = constrained_delaunay(xyz[:, :2], renumbered, n, boundary)
    dl = make("delaunay", cdt, why, None if cdt is not None else why)
    del cdt
    ad = adaptive(dl)
    # Lawson on the mesh where its edge table is already built: the renumbered copy (flips
    # on nearby memory: 3.5 s -> 0.5 s at 10M faces), else the mesh as numbered. Where
    # flips are degenerate (collinear or co-circular points) their count, as any flip
    # order's, follows the numbering: fixture zero-area-face.2dm flips 3 edges as numbered,
    # 4 on a renumbered copy, to the same curves
    if r is not None:
        lw, flips, exhausted = _flip.flip(renumbered, n, xyz, _flip.DELAUNAY, rtol,
                                          inc=EdgeIncidence(*r.kernel_incidence()))
    else:
        lw, flips, exhausted = _flip.flip(faces, n, np.column_stack(
            [xy, mesh.vertices[:, 2]]), _flip.DELAUNAY, rtol, inc=ctx.incidence)
        lw = inv[lw]
    del renumbered
    la = make("lawson", lw, f"the mesh with {flips:,} non-Delaunay edges flipped"
              + (" (flip budget exhausted)" if exhausted else ""))
    del lw
    if ad is None:
        ad = adaptive(la)
    done(la)
    ens = PointsEnsemble(plan)
    for a in (dl, la, ad):
        if a is not None:
            (ens.members if a.refused is None else ens.refused).append(a)
    return ens
