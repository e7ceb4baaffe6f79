"""ADCIRC fort.14 / .grd: nodes and triangular elements (boundary sections: formats issue)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..mesh import TriMesh


def _ints(tok: list[str], path: str, line: int, what: str) -> list[int]:
    try:
        return [int(t) for t in tok]
    except ValueError:
        raise InputError(f"{what}: expected integers, got {' '.join(tok)!r}", path,
                         line) from None


def read_adcirc(path: Path) -> TriMesh:
    """Read a fort.14. Node numbers are labels; elements refer to them by label.

    Depth is positive down in ADCIRC, so ``z = -depth`` (elevation, positive up).
    """
    sp = str(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", sp) from None
    lines = text.splitlines()
    if len(lines) < 2:
        raise InputError("truncated: no NE NP line", sp, len(lines) + 1)
    head = lines[1].split()
    if len(head) < 2:
        raise InputError("expected 'NE NP' (element and node counts)", sp, 2)
    ne, np_ = _ints(head[:2], sp, 2, "NE NP")
    if ne < 0 or np_ < 0:
        raise InputError("negative element or node count", sp, 2)
    if 2 + np_ + ne > len(lines):
        raise InputError(f"declares {np_} nodes and {ne} elements but the file has only "
                         f"{len(lines)} lines", sp, 2)
    nodes = _table(lines, 2, np_, 4, sp, "node", float)
    elems = _table(lines, 2 + np_, ne, 5, sp, "element", float)
    labels = nodes[:, 0].astype(np.int64)
    order = np.argsort(labels, kind="stable")
    sl = labels[order]
    if np.any(sl[1:] == sl[:-1]):
        dup = sl[1:][sl[1:] == sl[:-1]][0]
        first = np.flatnonzero(labels == dup)[1]
        raise InputError(f"duplicate node number {dup}", sp, 3 + int(first))
    if np.any(elems[:, 1] != 3):
        bad = int(np.flatnonzero(elems[:, 1] != 3)[0])
        raise InputError(f"element {int(elems[bad, 0])} has {int(elems[bad, 1])} nodes; only "
                         "triangles are supported", sp, 3 + np_ + bad)
    conn = elems[:, 2:5].astype(np.int64)
    pos = np.searchsorted(sl, conn)
    pos = np.clip(pos, 0, len(sl) - 1)
    found = sl[pos] == conn if len(sl) else np.zeros(conn.shape, bool)
    if not np.all(found):
        r = int(np.flatnonzero(~found.all(axis=1))[0])
        missing = int(conn[r][~found[r]][0])
        raise InputError(f"element {int(elems[r, 0])} refers to node {missing}, which is not "
                         "defined", sp, 3 + np_ + r)
    faces = order[pos]
    verts = np.column_stack([nodes[:, 1], nodes[:, 2], -nodes[:, 3]])
    geographic = bool(len(verts)) and bool(np.all(np.abs(verts[:, 0]) <= 360)
                                           and np.all(np.abs(verts[:, 1]) <= 90))
    return TriMesh(verts, faces, labels, elems[:, 0].astype(np.int64), source=sp,
                   format="adcirc", coordinates="geographic" if geographic else "projected",
                   extras={"title": lines[0].strip(), "z": "-depth"})


def _table(lines: list[str], start: int, n: int, ncol: int, path: str, what: str,
           dtype: type) -> np.ndarray:
    """Parse ``n`` lines of at least ``ncol`` numeric columns, vectorised."""
    if n == 0:
        return np.zeros((0, ncol))
    block = lines[start:start + n]
    toks = [ln.split() for ln in block]
    lens = np.fromiter((len(t) for t in toks), dtype=np.int64, count=n)
    if np.any(lens < ncol):
        i = int(np.flatnonzero(lens < ncol)[0])
        raise InputError(f"{what} line has {lens[i]} fields, expected {ncol}", path,
                         start + i + 1)
    flat = [x for t in toks for x in t[:ncol]]
    try:
        arr = np.array(flat, dtype=np.float64).reshape(n, ncol)
    except ValueError:
        for i, t in enumerate(toks):
            try:
                [float(x) for x in t[:ncol]]
            except ValueError:
                raise InputError(f"{what} line has a non-numeric field: {' '.join(t)!r}",
                                 path, start + i + 1) from None
        raise
    if not np.all(np.isfinite(arr[:, :1])):
        i = int(np.flatnonzero(~np.isfinite(arr[:, 0]))[0])
        raise InputError(f"{what} number is not finite", path, start + i + 1)
    return arr
