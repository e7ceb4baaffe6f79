"""Generic formats through meshio (ply, obj, off, stl, vtk, vtu, ...); triangles only."""

from __future__ import annotations

import contextlib
import io
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..mesh import BoundaryLines, GmshGroups, TriMesh
from ..source_lines import RecordLines, SourceLines
from ._guard import check_off_header, check_ply_header, require_regular
from .surface_lines import PLAIN_TEXT, plain_text_lines


def read_meshio(path: Path) -> TriMesh:
    import meshio

    size = require_regular(path)
    suffix = path.suffix.lower()
    if suffix == ".ply":
        check_ply_header(path, size)
    elif suffix == ".off":
        check_off_header(path, size)

    said = io.StringIO()
    try:
        # meshio prints its reader's complaint and calls exit(1) on a malformed file
        with warnings.catch_warnings(), contextlib.redirect_stdout(said), \
                contextlib.redirect_stderr(said):
            warnings.simplefilter("ignore")
            m = meshio.read(str(path))
    except (Exception, SystemExit) as exc:
        text = [ln.strip() for ln in said.getvalue().splitlines() if ln.strip()]
        msg = (text[0] if text else str(exc).strip().splitlines()[0] if str(exc).strip()
               else type(exc).__name__)
        raise InputError(f"cannot read as {path.suffix or 'mesh'}: {msg}", str(path)) from None
    others = sorted({c.type for c in m.cells if c.type not in ("triangle", "vertex", "line")})
    if others:
        raise InputError(f"only triangle meshes are supported; found cell types "
                         f"{', '.join(others)}", str(path))
    tris = [np.asarray(c.data) for c in m.cells if c.type == "triangle"]
    for t in tris:  # OBJ indices past int64 arrive as floats (or objects): not indices
        if t.ndim != 2 or t.shape[1] != 3:  # a PLY face list shorter than its count says
            raise InputError(f"a triangle block has shape {t.shape}, not (n, 3): a face "
                             "lists fewer or more vertices than its count", str(path))
        if t.dtype.kind not in "iu" and not (
                t.dtype.kind == "f" and np.all(np.abs(t) < 2**62) and np.all(t == np.trunc(t))):
            raise InputError("face vertex indices are not integers in range", str(path))
    faces = np.concatenate(tris).astype(np.int64) if tris else np.zeros((0, 3), np.int64)
    pts = np.asarray(m.points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise InputError(f"points have shape {pts.shape}; expected (N, 2) or (N, 3)", str(path))
    vlab = flab = labels = None
    src_lines = None
    if path.suffix.lower() == ".msh":
        from .gmsh_labels import labels_for

        tags = labels_for(path, len(pts), faces)
        if tags is None:
            labels = "positions: the gmsh node/element tags could not be read"
        else:
            vlab, flab, vrows, frows = tags
            labels = "gmsh node and element tags"
            if vrows is not None and frows is not None:
                src_lines = SourceLines(RecordLines.of(vrows, str(path)),
                                        RecordLines.of(frows, str(path)))
    if src_lines is None and suffix in PLAIN_TEXT:
        src_lines = plain_text_lines(path, suffix, len(pts), len(faces))
    return TriMesh(pts, faces, vlab, flab, source=str(path),
                   format=path.suffix.lstrip(".").lower(), coordinates="unknown",
                   labels=labels, boundary_lines=_boundary_lines(m, len(pts)), lines=src_lines,
                   gmsh_groups=_gmsh_groups(m, len(faces)) if suffix == ".msh" else None)


def _block_tags(m, key: str, kind: str) -> np.ndarray | None:
    """meshio's per-block ``gmsh:physical``/``gmsh:geometrical`` of the ``kind`` cells, in
    the order the reader concatenates them (None when absent)."""
    data = m.cell_data.get(key)
    idx = [i for i, c in enumerate(m.cells) if c.type == kind]
    if data is None or not idx:
        return None
    return np.concatenate([np.asarray(data[i]).ravel() for i in idx]).astype(np.int64)


def _gmsh_groups(m, n_faces: int) -> GmshGroups | None:
    """The triangles' physical and elementary tags and the physical names (gmsh only)."""
    phys = _block_tags(m, "gmsh:physical", "triangle")
    ent = _block_tags(m, "gmsh:geometrical", "triangle")
    names = []
    for k, v in (m.field_data or {}).items():  # meshio: name -> [tag, dim]
        a = np.asarray(v).ravel()
        if a.size == 2 and a.dtype.kind in "iu":
            names.append((int(a[1]), int(a[0]), str(k)))
    names.sort()
    if phys is None and ent is None and not names:
        return None
    zero = np.zeros(n_faces, np.int64)
    phys = zero if phys is None or len(phys) != n_faces else phys
    ent = zero if ent is None or len(ent) != n_faces else ent
    return GmshGroups(phys, ent, tuple(names))


def _boundary_lines(m, n_points: int) -> BoundaryLines | None:
    """The file's line elements (gmsh boundary elements, with their physical tags): how a
    gmsh mesh declares its boundary curves. None when there are none."""
    idx = [i for i, c in enumerate(m.cells) if c.type == "line"]
    if not idx:
        return None
    edges = np.concatenate([np.asarray(m.cells[i].data, np.int64) for i in idx])
    if edges.ndim != 2 or edges.shape[1] != 2 or edges.min() < 0 or edges.max() >= n_points:
        return None
    return BoundaryLines(edges, "gmsh line elements", _block_tags(m, "gmsh:physical", "line"),
                         _block_tags(m, "gmsh:geometrical", "line"))
