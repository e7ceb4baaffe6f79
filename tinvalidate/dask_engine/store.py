"""The chunked on-disk form of one mesh (``tinvalidate convert MESH OUT.zarr``): a zarr group
with ``vertices`` (V, 3) float64, ``faces`` (F, 3) int64 positions and, when the file has
them, ``vertex_labels`` / ``face_labels``, all chunked by rows, so ``dask.array.from_zarr``
reads each array and the partitioned checks read one chunk at a time.

A fort.14 is streamed: nodes and elements are parsed a block of lines at a time
and each block is written as it is parsed, so the face table is never whole in memory (the
node-label lookup, one entry per vertex, is); its boundary sections, after the elements,
are parsed by the fort.14 reader's section parser. Other formats are read by their reader
and written chunk by chunk. The file's declarations (boundary sections, line elements,
nodestrings, expected topology, labels note, title) are kept too (``declarations.py``), so
a store validates like its file; what it does not carry is the file's line numbers and a
grid TIN's source raster. The group's attributes record the source file's name, format
and sha256.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

STORE_VERSION = 1
DEFAULT_CHUNK = 1 << 20  # rows per chunk: 24 MiB of float64 vertices, of int64 faces


def _zarr() -> Any:
    try:
        import zarr
    except ImportError as exc:
        raise InputError("a .zarr mesh store needs zarr: pip install 'tinvalidate[dask]'") \
            from exc
    return zarr


def _new_array(group: Any, name: str, n: int, width: int, dtype: str, chunk: int) -> Any:
    shape = (n, width) if width else (n,)
    chunks = (max(1, chunk), width) if width else (max(1, chunk),)
    return group.zeros(name=name, shape=shape, chunks=chunks, dtype=dtype)


def open_store(path: str | Path) -> Any:
    """The zarr group of a store written by :func:`convert` (InputError otherwise)."""
    zarr = _zarr()
    try:
        g = zarr.open_group(str(path), mode="r")
    except Exception as exc:  # zarr raises several types for a folder that is no store
        raise InputError(f"not a tinvalidate mesh store: {exc}", str(path)) from exc
    if g.attrs.get("tinvalidate_store") != STORE_VERSION:
        raise InputError("not a tinvalidate mesh store (no 'tinvalidate_store' attribute; "
                         "write one with tinvalidate convert)", str(path))
    return g


def convert(src: str, out: str | Path, chunk: int = DEFAULT_CHUNK) -> dict[str, Any]:
    """Write mesh file ``src`` to the store ``out`` chunk by chunk; its attributes."""
    from ..engine import file_sha256
    from ..io import read_mesh

    zarr = _zarr()
    if chunk < 1:
        raise InputError(f"--chunk {chunk}: rows per chunk must be at least 1")
    g = zarr.open_group(str(out), mode="w")
    from . import declarations

    if _is_fort14(src):
        attrs = _stream_fort14(src, g, chunk)
    else:
        mesh = read_mesh(src)
        attrs = {"declarations": declarations.write(g, mesh)}
        ev = mesh.coordinate_evidence
        attrs.update({"format": mesh.format, "coordinates": mesh.coordinates,
                      "crs": mesh.crs, "z": mesh.elevation,
                      "coordinate_evidence": None if ev is None else dataclasses.asdict(ev)})
        for name, arr in (("vertices", mesh.vertices), ("faces", mesh.faces),
                          ("vertex_labels", mesh.vertex_labels),
                          ("face_labels", mesh.face_labels)):
            if arr is None:
                continue
            a = np.asarray(arr)
            dtype = "float64" if name == "vertices" else "int64"
            z = _new_array(g, name, len(a), a.shape[1] if a.ndim == 2 else 0, dtype, chunk)
            for lo in range(0, len(a), chunk):
                z[lo:lo + chunk] = a[lo:lo + chunk]
    attrs.update({"tinvalidate_store": STORE_VERSION, "source": str(src),
                  "sha256": file_sha256(src), "chunk": chunk,
                  "not_carried": "the file's line numbers and source raster"})
    g.attrs.update(attrs)
    return attrs


def _is_fort14(src: str) -> bool:
    name = Path(src).name.lower()
    return Path(src).suffix.lower() in (".14", ".grd") or name.startswith(("fort.14",
                                                                          "fort.grd"))


def _block(fh: Any, n: int, k: int, what: str, src: str, line0: int) -> np.ndarray:
    """The next ``n`` lines as an (n, k) float array: exactly ``k`` numbers a line (ADCIRC
    reads the first k list-directed; a shorter line is an error, as in the reader)."""
    lines = list(itertools.islice(fh, n))
    if len(lines) < n:
        raise InputError(f"truncated: the file ends in the {what} table", src,
                         line0 + len(lines) + 1)
    try:
        rows = [ln.split()[:k] for ln in lines]  # one C-level split per line
        a = np.array(rows, dtype=np.float64)
    except ValueError:
        a = np.zeros((0, 0))
    if a.shape != (n, k):
        for j, ln in enumerate(lines):
            toks = ln.split()[:k]
            try:
                ok = len(toks) == k and np.all(np.isfinite(np.array(toks, np.float64)))
            except ValueError:
                ok = False
            if not ok:
                raise InputError(f"{what} line: expected {k} numbers, got "
                                 f"{ln.decode('utf-8', 'replace').strip()[:60]!r}", src,
                                 line0 + j + 1)
    return a


def _stream_fort14(src: str, g: Any, chunk: int) -> dict[str, Any]:
    """Nodes and elements of a fort.14, a block of ``chunk`` lines at a time."""
    try:
        fh = open(src, "rb")  # noqa: SIM115 - closed below
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", src) from exc
    with fh:
        head0 = fh.readline()
        head = fh.readline().split()
        try:
            ne, n_p = int(head[0]), int(head[1])
        except (IndexError, ValueError):
            raise InputError("expected 'NE NP' (element and node counts)", src, 2) from None
        if ne <= 0 or n_p <= 0:
            raise InputError(f"empty mesh or negative counts in 'NE NP': {ne} {n_p}", src, 2)
        size = Path(src).stat().st_size
        if ne + n_p > size // 4:  # a node or element line has at least 4 bytes
            raise InputError(f"declares {n_p} nodes and {ne} elements but the file has "
                             f"{size} bytes", src, 2)
        verts = _new_array(g, "vertices", n_p, 3, "float64", chunk)
        vlab = _new_array(g, "vertex_labels", n_p, 0, "int64", chunk)
        labels = np.empty(n_p, np.int64)
        for lo in range(0, n_p, chunk):
            n = min(chunk, n_p - lo)
            a = _block(fh, n, 4, "node", src, 2 + lo)
            if not np.all(a[:, 0] == np.round(a[:, 0])):
                j = int(np.flatnonzero(a[:, 0] != np.round(a[:, 0]))[0])
                raise InputError("node number is not an integer", src, 3 + lo + j)
            labels[lo:lo + n] = a[:, 0]
            a[:, 3] = -a[:, 3]  # z is elevation: -depth, as the in-memory reader has it
            verts[lo:lo + n] = a[:, 1:4]
            vlab[lo:lo + n] = labels[lo:lo + n]
        order = np.argsort(labels, kind="stable")
        sl = labels[order]
        if n_p > 1 and np.any(sl[1:] == sl[:-1]):
            raise InputError(f"node number {int(sl[1:][sl[1:] == sl[:-1]][0])} appears twice",
                             src)
        faces = _new_array(g, "faces", ne, 3, "int64", chunk)
        flab = _new_array(g, "face_labels", ne, 0, "int64", chunk)
        first = 3 + n_p
        for lo in range(0, ne, chunk):
            n = min(chunk, ne - lo)
            a = _block(fh, n, 5, "element", src, first - 1 + lo)
            if np.any(a[:, 1] != 3):
                j = int(np.flatnonzero(a[:, 1] != 3)[0])
                raise InputError(f"element has {a[j, 1]:g} nodes: the stream converter takes "
                                 "triangles only", src, first + lo + j)
            refs = a[:, 2:5].astype(np.int64)
            pos = np.searchsorted(sl, refs).clip(0, n_p - 1)
            found = sl[pos] == refs
            if not found.all():
                j = int(np.flatnonzero(~found.all(axis=1))[0])
                raise InputError(f"element refers to node {int(refs[~found][0])}, which is not "
                                 "in the node table", src, first + lo + j)
            faces[lo:lo + n] = order[pos]
            flab[lo:lo + n] = a[:, 0].astype(np.int64)
        title = head0.decode("utf-8", "replace").strip()
        boundaries = _tail_boundaries(fh, src, 2 + n_p + ne, sl, order)
    from . import declarations

    written = declarations.write(g, _Declared(boundaries, title))
    return {"format": "adcirc", "coordinates": "unknown", "crs": None, "z": "-depth",
            "declarations": written}


class _Declared:
    """A fort.14's declarations as ``declarations.write`` reads them off a TriMesh."""

    boundary_lines = nodestrings = expected_topology = labels = None

    def __init__(self, boundaries: Any, title: str):
        self.boundaries, self.title = boundaries, title


def _tail_boundaries(fh: Any, src: str, before: int, sl: np.ndarray,
                     order: np.ndarray) -> Any:
    """The boundary sections after the element table, parsed by the fort.14 reader's own
    section parser on a copy of the file's tail (the lines after ``before``), its line
    numbers shifted back to the file's."""
    import shutil
    import tempfile

    from ..io.adcirc import read_boundary_sections

    with tempfile.NamedTemporaryFile(suffix=".14-tail") as tmp:
        shutil.copyfileobj(fh, tmp)
        tmp.flush()
        return read_boundary_sections(tmp.name, sl, order, "adcirc", before, src)
