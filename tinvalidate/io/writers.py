"""fort.14, SCHISM gr3 and SMS .2dm writers (the fixtures generator writes its coastal cases
with them).

Coordinates are written with 17 significant digits, so read -> write -> read returns the
same float64 arrays bit for bit. fort.14 depth is ``-z`` (the readers' ``z = -depth``
inverted); labels are the mesh's own (or 1..N). The boundary section is written from a
:class:`tinvalidate.boundaries.BoundaryDeclarations` (``mesh.boundaries`` by
default), with the declared NETA/NVEL as they are, so a fixture can carry wrong totals.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..boundaries import EXTRA_COLUMNS, LINKED_TYPES, BoundaryDeclarations
from ..mesh import TriMesh
from ..outputs import write_atomic

G17 = "%.17g"


def _labels(mesh: TriMesh, tags: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(node labels, element labels) to write: the mesh's own, else 1..N; element labels
    that repeat become 1..M. ``tags``: gmsh tags, which must also be unique (nodes) and
    positive, else 1..N / 1..M."""
    vl = (np.arange(1, mesh.n_vertices + 1) if mesh.vertex_labels is None
          else np.asarray(mesh.vertex_labels, np.int64))
    fl = (np.arange(1, mesh.n_faces + 1) if mesh.face_labels is None
          else np.asarray(mesh.face_labels, np.int64))

    def bad(lab: np.ndarray) -> bool:
        return len(np.unique(lab)) != len(lab) or (tags and len(lab) and int(lab.min()) < 1)
    if tags and bad(vl):
        vl = np.arange(1, mesh.n_vertices + 1)
    if bad(fl):
        fl = np.arange(1, mesh.n_faces + 1)
    return vl, fl


def _rows(fmt: str, *cols: np.ndarray) -> str:
    buf = io.StringIO()
    if all(np.issubdtype(np.asarray(c).dtype, np.integer) for c in cols):
        arr = np.column_stack(cols).astype(np.int64)
    else:  # labels below 2**53 survive the float column; "%d" prints them exactly
        arr = np.column_stack(cols).astype(np.float64)
    np.savetxt(buf, arr, fmt=fmt)
    return buf.getvalue()


def fort14_text(mesh: TriMesh, boundaries: BoundaryDeclarations | None = None,
                title: str | None = None) -> str:
    vl, fl = _labels(mesh)
    v = mesh.vertices
    out = [(title or mesh.title or "tinvalidate").replace("\n", " ") + "\n",
           f"{mesh.n_faces} {mesh.n_vertices}\n",
           _rows(f"%d {G17} {G17} {G17}", vl, v[:, 0], v[:, 1], -v[:, 2] + 0.0),
           _rows("%d 3 %d %d %d", fl, *(vl[mesh.faces[:, k]] for k in range(3)))]
    b = boundaries if boundaries is not None else mesh.boundaries
    if isinstance(b, BoundaryDeclarations):
        out.append(f"{len(b.open)} = Number of open boundaries\n")
        out.append(f"{b.neta} = Total number of open boundary nodes\n")
        for s in b.open:
            ib = "" if s.ibtype is None else f" {s.ibtype}"
            out.append(f"{len(s.nodes)}{ib} = Number of nodes for open boundary {s.number}\n")
            out.append(_rows("%d", vl[s.nodes]))
        out.append(f"{len(b.land)} = Number of land boundaries\n")
        out.append(f"{b.nvel} = Total number of land boundary nodes\n")
        for s in b.land:
            out.append(f"{len(s.nodes)} {s.ibtype} = Number of nodes for land boundary "
                       f"{s.number}\n")
            cols: list[np.ndarray] = [vl[s.nodes]]
            fmts = ["%d"]
            for name in EXTRA_COLUMNS.get(int(s.ibtype or 0), ()):
                if name == "IBCONN" and s.ibtype in LINKED_TYPES:
                    cols.append(vl[s.paired])
                    fmts.append("%d")
                else:
                    cols.append(s.values[name])
                    fmts.append(G17)
            out.append(_rows(" ".join(fmts), *cols))
        if b.generic:
            out.append(f"{len(b.generic)} = Number of generic boundaries\n")
            out.append(f"{sum(len(s.nodes) for s in b.generic)} = Total number of generic "
                       "boundary nodes\n")
            for s in b.generic:
                ib = "" if s.ibtype is None else f" {s.ibtype}"
                out.append(f"{len(s.nodes)}{ib} = Number of nodes for generic boundary "
                           f"{s.number}\n")
                out.append(_rows("%d", vl[s.nodes]))
    return "".join(out)


def write_fort14(mesh: TriMesh, path: str | Path,
                 boundaries: BoundaryDeclarations | None = None,
                 title: str | None = None) -> Path:
    """Write an ADCIRC fort.14 (triangles; the boundary section when there is one)."""
    p = Path(path)
    write_atomic(p, fort14_text(mesh, boundaries, title))
    return p


def write_gr3(mesh: TriMesh, path: str | Path,
              boundaries: BoundaryDeclarations | None = None,
              title: str | None = None) -> Path:
    """Write a SCHISM hgrid.gr3: the fort.14 layout (title, ``NE NP``, nodes with depth,
    ``JE 3 N1 N2 N3``, open and land boundary sections; SCHISM manual, hgrid.gr3)."""
    return write_fort14(mesh, path, boundaries, title)


def write_2dm(mesh: TriMesh, path: str | Path) -> Path:
    """Write an SMS .2dm (see :func:`twodm_text`)."""
    write_atomic(path, twodm_text(mesh))
    return Path(path)


def twodm_text(mesh: TriMesh) -> str:
    """An SMS .2dm: MESH2D, ND, E3T (material 1) and NS node strings from
    ``mesh.nodestrings``."""
    vl, fl = _labels(mesh)
    v = mesh.vertices
    parts = ["MESH2D\n",
             _rows("E3T %d %d %d %d 1", fl, *(vl[mesh.faces[:, k]] for k in range(3))),
             _rows(f"ND %d {G17} {G17} {G17}", vl, v[:, 0], v[:, 1], v[:, 2] + 0.0)]
    for ns in mesh.nodestrings or []:
        ids = vl[np.asarray(ns, np.int64)].tolist()
        if not ids:
            continue
        ids[-1] = -ids[-1]
        for k in range(0, len(ids), 10):
            parts.append("NS " + " ".join(str(i) for i in ids[k:k + 10]) + "\n")
    return "".join(parts)


def gmsh22_text(mesh: TriMesh) -> str:
    """A gmsh MSH 2.2 ASCII file (gmsh reference manual, "MSH file format version 2"):
    ``$PhysicalNames`` from ``mesh.gmsh_groups``, ``$Nodes`` with the mesh's node labels as
    tags, ``$Elements`` with the triangles (type 2) under their own labels and the boundary
    line elements (type 1) numbered after them, each with its physical and elementary tag
    (physical 0, entity 1 where the mesh has none). Version 2.2 whatever the input's: every
    gmsh reader (gmsh, meshio, PETSc/Firedrake, qmesh) reads it, and meshio's 4.1 writer
    needs per-node entities that a repaired mesh does not have."""
    vl, fl = _labels(mesh, tags=True)
    g = mesh.gmsh_groups
    m = mesh.n_faces
    fphys = np.zeros(m, np.int64) if g is None else g.face_physical
    fent = np.ones(m, np.int64) if g is None else g.face_entity
    v = mesh.vertices
    parts = ["$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"]
    names = [] if g is None else list(g.names)
    if names:
        parts.append(f"$PhysicalNames\n{len(names)}\n")
        for dim, tag, name in names:
            clean = name.replace('"', "'").replace("\n", " ").replace("\r", " ")
            parts.append(f'{dim} {tag} "{clean}"\n')
        parts.append("$EndPhysicalNames\n")
    bl = mesh.boundary_lines
    lines = np.zeros((0, 2), np.int64) if bl is None else np.asarray(bl.edges, np.int64)
    nl = len(lines)
    parts += [f"$Nodes\n{mesh.n_vertices}\n",
              _rows(f"%d {G17} {G17} {G17}", vl, v[:, 0], v[:, 1], v[:, 2] + 0.0),
              f"$EndNodes\n$Elements\n{m + nl}\n",
              _rows("%d 2 2 %d %d %d %d %d", fl, fphys, fent,
                    *(vl[mesh.faces[:, k]] for k in range(3)))]
    if nl:
        top = int(fl.max(initial=0))
        lphys = np.zeros(nl, np.int64) if bl.tags is None else np.asarray(bl.tags, np.int64)
        lent = np.ones(nl, np.int64) if bl.entities is None else np.asarray(bl.entities,
                                                                            np.int64)
        parts.append(_rows("%d 1 2 %d %d %d %d", top + 1 + np.arange(nl), lphys, lent,
                           vl[lines[:, 0]], vl[lines[:, 1]]))
    parts.append("$EndElements\n")
    return "".join(parts)


def ply_bytes(mesh: TriMesh, comment: str) -> bytes:
    """Binary little-endian PLY by meshio, deterministic: its timestamped comment line
    replaced by ``comment``."""
    import contextlib
    import os
    import tempfile

    import meshio

    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "m.ply")
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(
                io.StringIO()):
            meshio.write_points_cells(p, np.asarray(mesh.vertices, np.float64),
                                      [("triangle", np.asarray(mesh.faces, np.int32))],
                                      binary=True)
        raw = Path(p).read_bytes()
    end = raw.index(b"end_header\n") + len(b"end_header\n")
    head = [ln for ln in raw[:end].decode("ascii").split("\n") if ln]
    head = [f"comment {comment}" if ln.startswith("comment") else ln for ln in head]
    return ("\n".join(head) + "\n").encode("ascii") + raw[end:]
