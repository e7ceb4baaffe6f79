"""One mesh store validated partition by partition on a Dask cluster, with the in-memory
engine's Engine (prerequisites, severities, targets' consequences, finding listings and
the report), so the report is the in-memory engine's byte for byte (timings aside).

Partitioned here (:data:`PARTITIONED`): S101, S102 and S106 per chunk; the rest by vertex
partition, each partition given every face around its vertices (a face goes to the
partitions of its vertices): S103 (face keys), M201 (edge-face counts) and M203
(orientation twins) by the partition of the lowest vertex; S104, M202 (fans) and T301
(t(v), d(v) and the integer sum of 6 k(v), additive over partitions) per vertex;
T302-T304 and M204 from components and boundary loops merged on the driver
(``merge.py``), through the in-memory checks themselves; G401-G405 per face chunk
(``geometry.py``, statistics merged exactly by ``summaries.py``), G407 across the edges
each vertex partition owns (``ratios.py``), G406's certificate on the driver from the
merged boundary (the in-memory G406 on one worker where it does not certify). The
lower-star ECC (``thresholds=``) is counted in the same pass. The driver holds what is one
entry per vertex (coordinates, labels, the merged component of each vertex) and the
boundary edges, never the face table (except to decide the expected topology from a
file's boundary declarations).

Not partitioned: F5xx, R8xx, B7xx, S105, T305 and the cross-checks (and G401-G405, G407
in the mean-latitude frame). A rule set selecting any of them is validated by the
in-memory engine on one worker, from the whole mesh read out of the store (with the
file's declarations), and the reason is logged (``tinvalidate.dask``), when the whole mesh
fits the smallest worker's memory limit by :data:`IN_MEMORY_BYTES_PER_FACE`; above that
the partitioned checks run partitioned and those checks are reported as not run here
(``CannotRun``, named by the verdict line), instead of a worker killed for its memory.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import time
from functools import cached_property
from typing import Any

import numpy as np

from ..checks.base import CannotRun, Check, Outcome
from ..context import MeshContext
from ..mesh import CoordinateEvidence, TriMesh
from ..report import Report
from . import declarations, kernels, merge
from .geometry import FacePass
from .store import open_store

log = logging.getLogger("tinvalidate.dask")

PARTITIONED = ("S101", "S102", "S103", "S104", "S106", "M201", "M202", "M203", "M204", "T301",
               "T302", "T303", "T304", "G401", "G402", "G403", "G404", "G405", "G406", "G407")


class _Rows:
    """Rows of a zarr array read on demand (a listed finding's face, a sampled face)."""

    def __init__(self, arr: Any):
        self.arr = arr
        self.shape = tuple(arr.shape)

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, key: Any) -> np.ndarray:
        if isinstance(key, np.ndarray):  # rows at positions: each chunk read once
            flat = np.flatnonzero(key) if key.dtype == bool else key.reshape(-1)
            u, inv = np.unique(flat.astype(np.int64), return_inverse=True)
            if not len(u):
                return np.zeros((0, *self.shape[1:]), self.arr.dtype)
            return np.asarray(self.arr.oindex[u])[inv.reshape(-1)]
        return np.asarray(self.arr[key])

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        # the whole table (what a caller converting it needs), read at once, not row by row
        return np.asarray(self.arr[:], dtype)


class StoreMesh:
    """What the Engine and the finding listings read of a TriMesh, from a store: vertices
    and their labels in memory, faces and face labels on disk."""

    def __init__(self, group: Any):
        a = group.attrs
        self.vertices = np.asarray(group["vertices"][:])
        self.faces = _Rows(group["faces"])
        self.vertex_labels = (np.asarray(group["vertex_labels"][:])
                              if "vertex_labels" in group else None)
        self.face_labels = _Rows(group["face_labels"]) if "face_labels" in group else None
        self.source, self.format = a.get("source"), a.get("format")
        self.coordinates, self.crs = a.get("coordinates") or "unknown", a.get("crs")
        self.elevation: str | None = a.get("z") or None
        ev = a.get("coordinate_evidence")  # what the file's reader found (units, CRS)
        self.coordinate_evidence = None if not ev else CoordinateEvidence(**ev)
        self.extras: dict[str, Any] = {}
        # the file's declarations (boundary sections, line elements, nodestrings, expected
        # topology, labels note, title); a store keeps no source raster or file lines
        self.boundaries = self.boundary_lines = self.nodestrings = None
        self.expected_topology = self.labels = self.title = None
        self.raster = self.lines = self.gmsh_groups = None
        self.__dict__.update(declarations.read(group))

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    # the file labels of positions, as TriMesh gives them (one definition)
    vertex_label = TriMesh.vertex_label
    face_label = TriMesh.face_label


def load_trimesh(path: str) -> Any:
    """The whole mesh of a store in memory (the fallback for checks not partitioned)."""
    g = open_store(path)
    sm = StoreMesh(g)
    return TriMesh(sm.vertices, np.asarray(g["faces"][:]), sm.vertex_labels,
                   None if sm.face_labels is None else np.asarray(g["face_labels"][:]),
                   sm.source, sm.format, sm.coordinates, sm.crs, elevation=sm.elevation,
                   coordinate_evidence=sm.coordinate_evidence,
                   **declarations.read(g))


class _Edges:
    """The unique edges the checks and listings name (the listed findings', the boundary
    edges): global edge index (an int or an array of them) -> (lo, hi)."""

    def __init__(self, index: np.ndarray, lo: np.ndarray, hi: np.ndarray):
        o = np.argsort(index, kind="stable")
        self.index, self.lohi = index[o], np.column_stack([lo[o], hi[o]])

    def __getitem__(self, i: Any) -> np.ndarray:
        at = np.searchsorted(self.index, i)
        if not np.all(self.index[np.clip(at, 0, len(self.index) - 1)] == i):
            raise KeyError(f"edge {i} is not held on the driver")
        return self.lohi[at]


# the checks whose in-memory run derives the edge table (the summary then shows E and chi)
_EDGE_CHECKS = {"M201", "M202", "M203", "M204", "T301", "T302", "T303", "T304", "G406",
                "G407"}


class StoreContext(MeshContext):
    """A MeshContext whose derived quantities come from the partitions."""

    def __init__(self, mesh: StoreMesh, parts: dict[str, Any], **settings: Any):
        super().__init__(mesh, None, **settings)  # type: ignore[arg-type]
        self.parts = parts
        self.__dict__["index_valid"] = parts["index_valid"]
        # S102 gates what reads this; the store has the degenerate faces' list, not a mask
        self.__dict__["repeated_index"] = np.array([len(parts["degenerate"]) > 0])
        if "sum_k" in parts:  # the merged integer sum of 6 k(v), not a per-vertex array
            self.__dict__["sum_k"] = parts["sum_k"]
        self.ran: set[str] = set()
        self._edge_lookup: tuple[bool, _Edges] | None = None

    renumbering = None  # the partitions' kernels see the store's numbering

    def computed(self, name: str) -> bool:
        """As in memory: the edge table once a check that derives it ran, sum k once T301
        ran; components and boundary once a check read them (they are merged lazily)."""
        if name == "incidence":
            return bool(self.ran & _EDGE_CHECKS)
        if name == "six_k":
            return "T301" in self.ran
        return super().computed(name)

    @property
    def edges(self) -> Any:  # type: ignore[override]
        key = "boundary" in self.__dict__
        if self._edge_lookup is None or self._edge_lookup[0] != key:
            self._edge_lookup = (key, self._held_edges())
        return self._edge_lookup[1]

    def _held_edges(self) -> _Edges:
        p = self.parts
        index = [p["fin"], p["same_way"]]
        lo, hi = [p["fin_lo"], p["same_lo"]], [p["fin_hi"], p["same_hi"]]
        if "boundary" in self.__dict__:
            index.append(self.boundary.edges)
            lo.append(self._boundary_ends[0])
            hi.append(self._boundary_ends[1])
        return _Edges(np.concatenate(index), np.concatenate(lo), np.concatenate(hi))

    @property
    def n_edges(self) -> int:  # type: ignore[override]
        return self.parts["n_edges"]

    @cached_property
    def _components(self) -> tuple[int, np.ndarray]:  # type: ignore[override]
        n, vc, *self._component_faces = merge.components(self.parts["res"], self.n_vertices)
        return n, vc

    @cached_property
    def boundary(self) -> Any:  # type: ignore[override]
        b, *self._boundary_ends = merge.boundary(self.parts["res"], self.parts["edge_offsets"],
                                                 self.n_vertices)
        return b

    @cached_property
    def boundary_sides(self) -> Any:  # type: ignore[override]
        b = self.boundary
        return merge.sides(b, *self._boundary_ends[2:])

    def cached(self, name: str, compute: Any) -> Any:
        """The component and loop tables from the merged pieces, through the in-memory
        functions (checks.topology); everything else as in memory."""
        if name not in self._cache and name == "topology.components":
            from ..checks.topology import component_table_from

            _ = self.n_components
            self._cache[name] = component_table_from(self, *self._component_faces)
        elif name not in self._cache and name == "topology.loops":
            from ..checks.topology import loop_table

            b = self.boundary
            self._cache[name] = loop_table(merge.loop_view(
                b, *self._boundary_ends[2:], self.mesh.vertices, self.vertex_component))
        return super().cached(name, compute)


def _ranges(n: int, size: int) -> list[tuple[int, int]]:
    return [(lo, min(n, lo + size)) for lo in range(0, n, max(1, size))] or [(0, 0)]


def _threshold_grid(vertices: Any, n: int, chunk: int) -> np.ndarray:
    """``filtration.threshold_grid`` for ``n`` thresholds (linspace over the finite z
    range), with z read a chunk at a time (the driver never holds the coordinates twice)."""
    if n < 1:
        raise ValueError("the number of thresholds must be >= 1")
    lo, hi = np.inf, -np.inf
    for a in range(0, vertices.shape[0], chunk):
        z = np.asarray(vertices[a:a + chunk, 2], np.float64)
        z = z[np.isfinite(z)]
        if len(z):
            lo, hi = min(lo, float(z.min())), max(hi, float(z.max()))
    return np.zeros(0) if lo > hi else np.linspace(lo, hi, n)


def compute_partitions(client: Any, path: str, chunk: int | None = None,
                       vertex_partitions: int | None = None,
                       scratch: str | None = None,
                       thresholds: int | np.ndarray | None = None) -> dict[str, Any]:
    """Every partitioned quantity of the store, merged; ``chunk`` rows per face/vertex task
    (default: the store's chunk), ``vertex_partitions`` (default: V / chunk); ``scratch``:
    a directory every worker reads and writes, to shuffle the faces through disk (the
    workers' memory then holds one task's faces at a time; removed afterwards);
    ``thresholds`` (a count, as ``filtration.threshold_grid`` takes it, or an array): the
    lower-star ECC there too, ``out["ecc"] = (thresholds, chi)``, equal to
    ``filtration.ecc``."""
    from fractions import Fraction

    from dask import delayed

    g = open_store(path)
    n_v, n_f = int(g["vertices"].shape[0]), int(g["faces"].shape[0])
    chunk = chunk or int(g.attrs.get("chunk") or g["faces"].chunks[0])
    n_part = vertex_partitions or max(1, -(-n_v // chunk))
    bounds = np.unique(np.linspace(0, n_v, n_part + 1).astype(np.int64))
    fr, vr = _ranges(n_f, chunk), _ranges(n_v, chunk)
    struct = [delayed(kernels.face_chunk_structure)(path, a, b, n_v) for a, b in fr]
    finite = [delayed(kernels.vertex_chunk_finite)(path, a, b) for a, b in vr]
    st, fin = client.compute([struct, finite], sync=True)
    cat = (lambda xs: np.concatenate(xs) if xs else np.zeros(0, np.int64))  # noqa: E731
    out: dict[str, Any] = {
        "out_of_range": cat([s["out_of_range"] for s in st]),
        "worst": cat([s["worst"] for s in st]), "degenerate": cat([s["degenerate"] for s in st]),
        "non_finite": cat(fin)}
    out["index_valid"] = len(out["out_of_range"]) == 0
    if not out["index_valid"]:
        return out  # every other check needs valid indices: the gates skip them
    n_p = len(bounds) - 1
    if scratch is not None:
        scratch = tempfile.mkdtemp(prefix="tinvalidate-shuffle-", dir=scratch)
    scat = [delayed(kernels.face_chunk_scatter, nout=n_p)(path, a, b, bounds, scratch)
            for a, b in fr]
    # each task's inputs are its own shares only (a vertex partition never gets all faces)
    ecc = None
    if thresholds is not None:
        from ..filtration import threshold_grid

        grid = (_threshold_grid(g["vertices"], int(thresholds), chunk)
                if np.isscalar(thresholds) else threshold_grid(None, thresholds))
        th_order = np.argsort(grid, kind="stable")
        ecc = (path, grid[th_order])
    parts = [delayed(kernels.vertex_partition)([s[r] for s in scat], r, bounds, ecc)
             for r in range(n_p)]
    try:
        res = client.compute(parts, sync=True)
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    offsets = np.cumsum([0] + [e["n_edges"] for e in res])
    out.update({
        "n_edges": int(offsets[-1]),
        "fin": cat([e["fin"] + off for e, off in zip(res, offsets, strict=False)]),
        "fin_count": cat([e["fin_count"] for e in res]),
        "fin_lo": cat([e["fin_lo"] for e in res]), "fin_hi": cat([e["fin_hi"] for e in res]),
        "same_way": cat([e["same_way"] + off for e, off in zip(res, offsets, strict=False)]),
        "same_lo": cat([e["same_lo"] for e in res]),
        "same_hi": cat([e["same_hi"] for e in res]),
        "max_count": max([e["max_count"] for e in res], default=0),
        "duplicates": np.sort(cat([e["duplicates"] for e in res])),
        "orphans": cat([v["orphans"] for v in res]),
        "sum_k": Fraction(sum(v["six_k"] for v in res), 6),
        "fan_vertices": cat([v["fan_vertices"] for v in res]),
        "fans": cat([v["fans"] for v in res]),
        "max_fans": max([v["max_fans"] for v in res], default=0),
        # the pieces merge.py joins when read; the vertex partitions (G407 shuffles again)
        "res": res, "edge_offsets": offsets, "bounds": bounds})
    if ecc is not None:
        chi = np.zeros(len(grid), np.int64)
        chi[th_order] = np.cumsum(np.sum([v["ecc_hist"] for v in res], axis=0))[:len(grid)]
        out["ecc"] = (grid, chi)
    return out


def _outcomes(ctx: StoreContext, checks: dict[str, type[Check]],
              faces: Any) -> dict[str, Any]:
    """The partitioned checks' outcomes, each from its check's own outcome builder (one
    source for the messages) or, for T301, the in-memory check itself."""
    p, c = ctx.parts, checks
    return {
        "S101": lambda _p: c["S101"].outcome(p["out_of_range"], p["worst"] if len(p["worst"])
                                          else None, ctx.n_vertices),
        "S102": lambda _p: c["S102"].outcome(p["degenerate"]),
        "S103": lambda _p: c["S103"].outcome(p["duplicates"]),
        "S104": lambda _p: c["S104"].outcome(p["orphans"]),
        "S106": lambda _p: c["S106"].outcome(p["non_finite"]),
        "M201": lambda _p: c["M201"].outcome(p["fin"], p["fin_count"], p["max_count"]),
        "M202": lambda _p: c["M202"].outcome(p["fan_vertices"], p["fans"], p["max_fans"]),
        "M203": lambda _p: c["M203"].outcome(p["same_way"]),
        "G404": faces.zero_area, "G405": faces.inverted,
        **{code: (lambda p, code=code: faces.shape(c[code](), p))
           for code in ("G401", "G402", "G403")},
        "G406": faces.overlap, "G407": faces.area_ratio,
        # these are the in-memory checks themselves, on the merged quantities of the context
        **{code: None for code in ("M204", "T301", "T302", "T303", "T304")},
    }


def validate_store(client: Any, path: str, rules: Any = "default", *,
                   reference: Any = None, expected: Any = None, select: list[str] | None = None,
                   ignore: list[str] | None = None, max_findings: int | None = None,
                   geometry: dict[str, Any] | None = None,
                   dt: float | None = None, chunk: int | None = None,
                   vertex_partitions: int | None = None, scratch: str | None = None,
                   parts: dict[str, Any] | None = None) -> Report:
    """Validate the store at ``path`` (see the module docstring for what is partitioned);
    ``parts``: :func:`compute_partitions` of it, when already computed."""
    from ..checks.registry import all_checks
    from ..coordinates import coordinates_of
    from ..engine import Engine, resolve_expectation, resolved_rules, validate
    from ..expected import ExpectedTopology

    t0 = time.perf_counter()
    rs = resolved_rules(rules, select, ignore, max_findings, geometry, dt)
    engine = Engine(rs)
    needed = _closure(set(rs.enabled_checks()), engine.checks)
    rest = sorted(needed - set(PARTITIONED))
    mean_lat = rs.geometry is not None and rs.geometry.frame == "mean-latitude" and bool(
        needed & {"G401", "G402", "G403", "G404", "G405", "G407"})  # a mean over used vertices
    cannot: dict[str, str] = {}  # code -> why it cannot run here
    if rest or reference is not None or mean_lat:
        why = (f"checks {', '.join(rest)} are not partitioned" if rest else
               "a reference mesh (T305) is not partitioned" if reference is not None else
               "G401-G405, G407 in the mean-latitude frame are not partitioned")
        n_faces = int(open_store(path)["faces"].shape[0])
        limit = _worker_memory_limit(client)
        if limit is None or n_faces * IN_MEMORY_BYTES_PER_FACE <= limit:
            log.warning("%s: %s; validating the whole mesh in memory on one worker", path, why)
            mesh = client.submit(load_trimesh, path, pure=False)
            return client.submit(validate, mesh, rules, reference=reference, expected=expected,
                                 select=select, ignore=ignore, max_findings=max_findings,
                                 geometry=geometry, dt=dt, pure=False).result()
        reason = (f"not partitioned, and the whole mesh ({n_faces:,} faces, about "
                  f"{n_faces * IN_MEMORY_BYTES_PER_FACE / 2**30:.1f} GiB in memory) does not "
                  f"fit one worker's memory limit ({limit / 2**30:.1f} GiB)")
        # T305 without a reference mesh skips itself as in memory (it does not apply)
        codes = [c for c in rest if c != "T305"] + (["T305"] if reference is not None else []) + (
            ["G401", "G402", "G403", "G404", "G405", "G407"] if mean_lat else [])
        cannot = {c: reason for c in codes}
        log.warning("%s: %s; the partitioned checks run, %s cannot run here", path, why,
                    ", ".join(sorted(cannot)))
    if parts is None:
        parts = compute_partitions(client, path, chunk, vertex_partitions, scratch)
    t1 = time.perf_counter()
    mesh = StoreMesh(open_store(path))
    if isinstance(expected, dict):
        expected = ExpectedTopology(**expected)
    ctx = StoreContext(mesh, parts, geometry=rs.geometry, readiness=rs.readiness,
                       expected=resolve_expectation(rs, mesh, expected))  # type: ignore[arg-type]
    coordinates_of(ctx)
    engine.checks = dict(engine.checks)  # the registry's dict is shared: replace in a copy
    n_f = mesh.n_faces
    ranges = _ranges(n_f, chunk or int(open_store(path).attrs.get("chunk") or n_f or 1))
    faces = FacePass(client, path, ctx, ranges,
                     rs.params_for("G404").min_area if "G404" in needed else 0.0, scratch)
    outcomes = _outcomes(ctx, all_checks(), faces)
    for code in PARTITIONED:
        engine.checks[code] = _partitioned(engine.checks[code], outcomes[code], ctx)
    for code, reason in cannot.items():
        if code in engine.checks:
            engine.checks[code] = _cannot_run(engine.checks[code], reason)
    timings = {"read": 0.0, "partitions": t1 - t0, "setup": time.perf_counter() - t1}
    return engine.run(ctx, t0, timings)


def _closure(codes: set[str], checks: dict[str, type[Check]]) -> set[str]:
    """The codes with every prerequisite they run as a gate."""
    todo, out = list(codes), set()
    while todo:
        c = todo.pop()
        if c in out or c not in checks:
            continue
        out.add(c)
        todo.extend(checks[c].requires)
    return out


#: the in-memory engine's peak memory per face under the strict rules (bench_strict at 10M
#: unstructured faces: 5.87 GiB, about 630 B a face): the fallback for checks that are not
#: partitioned runs only where the whole mesh fits one worker by this estimate
IN_MEMORY_BYTES_PER_FACE = 640


def _worker_memory_limit(client: Any) -> int | None:
    """The smallest memory limit (bytes) of the cluster's workers; None when unlimited."""
    limits = [int(w.get("memory_limit") or 0)
              for w in client.scheduler_info().get("workers", {}).values()]
    return None if not limits or not all(limits) else min(limits)


def _cannot_run(cls: type[Check], reason: str) -> type[Check]:
    """``cls`` reporting that it cannot run on this store (``reason``)."""
    def run(self: Check, _ctx: MeshContext, params: Any) -> Outcome:
        raise CannotRun(reason)

    return type(cls.__name__, (cls,), {"run": run})


def _partitioned(cls: type[Check], outcome: Any, ctx: StoreContext) -> type[Check]:
    """``cls`` with its ``run`` answered from the partitions (``outcome``, or when None the
    in-memory ``run`` on the store context)."""
    def run(self: Check, _ctx: MeshContext, params: Any) -> Outcome:
        ctx.ran.add(cls.code)
        return cls.run(self, ctx, params) if outcome is None else outcome(params)

    return type(cls.__name__, (cls,), {"run": run})
