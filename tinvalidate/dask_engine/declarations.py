"""What a mesh file declares besides its triangles, kept in its store so that a store
validates like its file: fort.14/gr3 boundary sections (``TriMesh.boundaries``), line
elements (``boundary_lines``), 2dm nodestrings, a raster's expected topology, the labels
note, the title and gmsh's physical groups (tags per triangle, ``$PhysicalNames``). Arrays
go in the group ``declarations`` (node lists concatenated), the rest in its attributes
(JSON)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..boundaries import BoundaryDeclarations, BoundarySegment
from ..mesh import BoundaryLines, GmshGroups

_SCALARS = ("neta", "nvel", "neta_line", "nvel_line", "trailing_line", "dialect",
            "last_section", "trailing_lines", "trailing_text")


def _put(group: Any, name: str, a: np.ndarray) -> None:
    a = np.ascontiguousarray(a)
    z = group.zeros(name=name, shape=a.shape, chunks=tuple(max(1, s) for s in a.shape),
                    dtype=a.dtype)
    if a.size:
        z[...] = a


def _cat(parts: list[np.ndarray], dtype: Any) -> np.ndarray:
    return np.concatenate([np.asarray(p, dtype) for p in parts]) if parts else \
        np.zeros(0, dtype)


def write(g: Any, mesh: Any) -> list[str]:
    """Write ``mesh``'s declarations into store group ``g``; the names of those written."""
    d = g.require_group("declarations")
    meta: dict[str, Any] = {}
    b: BoundaryDeclarations | None = mesh.boundaries
    if b is not None:
        segs = b.segments
        meta["boundaries"] = {
            **{k: getattr(b, k) for k in _SCALARS},
            "segments": [{"kind": s.kind, "number": s.number, "ibtype": s.ibtype,
                          "line": s.line, "n": len(s.nodes), "paired": s.paired is not None,
                          "values": [[k, str(np.asarray(v).dtype)] for k, v in
                                     s.values.items()]} for s in segs]}
        _put(d, "boundary_nodes", _cat([s.nodes for s in segs], np.int64))
        _put(d, "boundary_paired", _cat([s.paired for s in segs if s.paired is not None],
                                        np.int64))
        _put(d, "boundary_values", _cat([s.values[k] for s in segs for k in s.values],
                                        np.float64))
    if mesh.boundary_lines is not None:
        bl = mesh.boundary_lines
        meta["boundary_lines"] = {"what": bl.what, "tags": bl.tags is not None,
                                  "entities": bl.entities is not None}
        _put(d, "line_edges", np.asarray(bl.edges, np.int64).reshape(-1, 2))
        if bl.tags is not None:
            _put(d, "line_tags", np.asarray(bl.tags))
        if bl.entities is not None:
            _put(d, "line_entities", np.asarray(bl.entities))
    gg: GmshGroups | None = getattr(mesh, "gmsh_groups", None)
    if gg is not None:
        meta["gmsh_groups"] = [[int(dim), int(tag), str(name)] for dim, tag, name in gg.names]
        _put(d, "face_physical", np.asarray(gg.face_physical))
        _put(d, "face_entity", np.asarray(gg.face_entity))
    if mesh.nodestrings is not None:
        meta["nodestrings"] = [len(s) for s in mesh.nodestrings]
        _put(d, "nodestrings", _cat(mesh.nodestrings, np.int64))
    for k in ("expected_topology", "labels", "title"):
        if getattr(mesh, k) is not None:
            meta[k] = getattr(mesh, k)
    d.attrs.update(meta)
    return sorted(meta)


def _split(a: np.ndarray, lengths: list[int]) -> list[np.ndarray]:
    return np.split(a, np.cumsum(lengths)[:-1]) if lengths else []


def read(g: Any) -> dict[str, Any]:
    """The declarations of store group ``g`` as TriMesh keyword arguments (none: {})."""
    if "declarations" not in g:
        return {}
    d = g["declarations"]
    meta = dict(d.attrs)
    out: dict[str, Any] = {k: meta[k] for k in ("expected_topology", "labels", "title")
                           if k in meta}
    if "boundaries" in meta:
        m = meta["boundaries"]
        segs = m["segments"]
        nodes = _split(np.asarray(d["boundary_nodes"][...]), [s["n"] for s in segs])
        paired = iter(_split(np.asarray(d["boundary_paired"][...]),
                             [s["n"] for s in segs if s["paired"]]))
        vals = iter(_split(np.asarray(d["boundary_values"][...]),
                           [s["n"] for s in segs for _ in s["values"]]))
        parts: dict[str, list[BoundarySegment]] = {"open": [], "land": [], "generic": []}
        for s, nd in zip(segs, nodes, strict=True):
            parts[s["kind"]].append(BoundarySegment(
                s["kind"], s["number"], s["ibtype"], nd, s["line"],
                next(paired) if s["paired"] else None,
                {k: next(vals).astype(dt) for k, dt in s["values"]}))
        out["boundaries"] = BoundaryDeclarations(
            parts["open"], parts["land"], m["neta"], m["nvel"], m["neta_line"],
            m["nvel_line"], m["trailing_line"], parts["generic"], m["dialect"],
            m["last_section"], m["trailing_lines"], m["trailing_text"])
    if "boundary_lines" in meta:
        m = meta["boundary_lines"]
        out["boundary_lines"] = BoundaryLines(
            np.asarray(d["line_edges"][...]), m["what"],
            np.asarray(d["line_tags"][...]) if m["tags"] else None,
            np.asarray(d["line_entities"][...]) if m.get("entities") else None)
    if "gmsh_groups" in meta:
        out["gmsh_groups"] = GmshGroups(
            np.asarray(d["face_physical"][...]), np.asarray(d["face_entity"][...]),
            tuple((int(dim), int(tag), str(name)) for dim, tag, name in meta["gmsh_groups"]))
    if "nodestrings" in meta:
        out["nodestrings"] = _split(np.asarray(d["nodestrings"][...]), meta["nodestrings"])
    return out
