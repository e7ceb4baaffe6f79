"""The file's own node and element tags of a gmsh .msh, which meshio reads and drops.

meshio maps gmsh's node tags to 0-based positions and discards the element tags, so a
finding would name position 0 where gmsh (and the modeller's tools) call the node 1, or an
element 2281. This pass reads the tags of ASCII .msh files, format 2.2 and 4.1 (gmsh
reference manual, "MSH file format": v2 ``$Nodes`` lines ``node-tag x y z`` and
``$Elements`` lines ``elm-number elm-type number-of-tags <tags> node-number-list``; v4.1
entity blocks of node tags then coordinates, and of ``elementTag nodeTag...`` lines;
element type 2 is the 3-node triangle; binary files hold the same records as int32 (2.2)
or size_t (4.1) arrays), in the order meshio stores points and triangles. Other versions,
big-endian files or anything unexpected give None: the reader then falls back to
positions (and says so in ``TriMesh.labels``). ASCII files also give the line of each node
(v4.1: its coordinate line) and triangle, for reports that point at the line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

TRIANGLE = 2


class _TagError(Exception):
    pass


class _ShortElementError(Exception):
    """A triangle line of fewer than a tag and three nodes: meshio reads the block's numbers
    regardless of lines, so every triangle after it would be misread."""

    def __init__(self, row: int):
        self.row = row


def _section(lines: list[str], name: str) -> int:
    try:
        return lines.index(name)
    except ValueError:
        raise _TagError(name) from None


def _ints(line: str) -> list[int]:
    try:
        return [int(t) for t in line.split()]
    except ValueError:
        raise _TagError(line) from None


Tags = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]


def _v2(lines: list[str]) -> Tags:
    i = _section(lines, "$Nodes")
    n = _ints(lines[i + 1])[0]
    body = lines[i + 2:i + 2 + n]
    if len(body) != n:
        raise _TagError("nodes")
    node_tags = np.array([int(s.split(None, 1)[0]) for s in body], np.int64)
    j = _section(lines, "$Elements")
    m = _ints(lines[j + 1])[0]
    tags, nodes, rows = [], [], []
    for r, s in enumerate(lines[j + 2:j + 2 + m], start=j + 2):
        p = _ints(s)
        if len(p) > 2 and p[1] == TRIANGLE:
            k = 3 + p[2]
            tags.append(p[0])
            nodes.append(p[k:k + 3])
            rows.append(r)
    return (node_tags, np.array(tags, np.int64), np.array(nodes, np.int64).reshape(-1, 3),
            np.arange(i + 2, i + 2 + n), np.array(rows, np.int64))


def _v41(lines: list[str]) -> Tags:
    i = _section(lines, "$Nodes")
    n_blocks = _ints(lines[i + 1])[0]
    pos = i + 2
    node_tags: list[int] = []
    node_rows: list[np.ndarray] = []
    for _ in range(n_blocks):
        _dim, _ent, _par, k = _ints(lines[pos])
        node_tags += [int(s) for s in lines[pos + 1:pos + 1 + k]]
        node_rows.append(np.arange(pos + 1 + k, pos + 1 + 2 * k))  # the coordinate lines
        pos += 1 + 2 * k
    j = _section(lines, "$Elements")
    n_blocks = _ints(lines[j + 1])[0]
    pos = j + 2
    tags, nodes, tri_rows = [], [], []
    for _ in range(n_blocks):
        _dim, _ent, etype, k = _ints(lines[pos])
        if etype == TRIANGLE:
            rows = [_ints(s) for s in lines[pos + 1:pos + 1 + k]]
            short = [r for r, p in enumerate(rows) if len(p) < 4]
            if short:
                raise _ShortElementError(pos + 1 + short[0])
            tags += [r[0] for r in rows]
            nodes += [r[1:4] for r in rows]
            tri_rows.append(np.arange(pos + 1, pos + 1 + k))
        pos += 1 + k
    cat = (lambda a: np.concatenate(a) if a else np.zeros(0, np.int64))  # noqa: E731
    return (np.array(node_tags, np.int64), np.array(tags, np.int64),
            np.array(nodes, np.int64).reshape(-1, 3), cat(node_rows), cat(tri_rows))


def _nodes_per_element(etype: int) -> int:
    """Nodes of a gmsh element type (meshio's tables)."""
    from meshio._common import num_nodes_per_cell
    from meshio.gmsh.common import _gmsh_to_meshio_type

    try:
        return int(num_nodes_per_cell[_gmsh_to_meshio_type[etype]])
    except KeyError:
        raise _TagError(f"element type {etype}") from None


class _Buf:
    """Bounds-checked reads from the bytes of a binary section."""

    def __init__(self, data: bytes, pos: int):
        self.data, self.pos = data, pos

    def take(self, dtype: str, count: int) -> np.ndarray:
        dt = np.dtype(dtype)
        end = self.pos + dt.itemsize * count
        if count < 0 or end > len(self.data):
            raise _TagError("truncated")
        out = np.frombuffer(self.data, dt, count, self.pos)
        self.pos = end
        return out


def _after(data: bytes, name: bytes) -> int:
    i = data.find(b"\n" + name + b"\n")
    if i < 0:
        raise _TagError(name.decode())
    j = i + len(name) + 2
    return j


def _v2_binary(data: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pos = _after(data, b"$Nodes")
    eol = data.index(b"\n", pos)
    n = int(data[pos:eol])
    nodes = _Buf(data, eol + 1).take("<i4,<f8,<f8,<f8", n)
    node_tags = nodes["f0"].astype(np.int64)
    pos = _after(data, b"$Elements")
    eol = data.index(b"\n", pos)
    remaining = int(data[pos:eol])
    b = _Buf(data, eol + 1)
    tags, conn = [], []
    while remaining > 0:
        etype, count, ntags = (int(t) for t in b.take("<i4", 3))
        if count <= 0 or count > remaining:
            raise _TagError("element block")
        npe = _nodes_per_element(etype)
        rows = b.take("<i4", count * (1 + ntags + npe)).reshape(count, -1)
        if etype == TRIANGLE:
            tags.append(rows[:, 0])
            conn.append(rows[:, 1 + ntags:])
        remaining -= count
    return (node_tags, np.concatenate(tags).astype(np.int64) if tags else np.zeros(0, np.int64),
            np.concatenate(conn).astype(np.int64) if conn else np.zeros((0, 3), np.int64))


def _v41_binary(data: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    b = _Buf(data, _after(data, b"$Nodes"))
    n_blocks = int(b.take("<u8", 4)[0])
    node_tags = []
    for _ in range(n_blocks):
        _dim, _ent, par = (int(t) for t in b.take("<i4", 3))
        k = int(b.take("<u8", 1)[0])
        node_tags.append(b.take("<u8", k))
        b.take("<f8", k * (3 + (1 if par else 0)))  # parametric: one more per node (curves)
    b = _Buf(data, _after(data, b"$Elements"))
    n_blocks = int(b.take("<u8", 4)[0])
    tags, conn = [], []
    for _ in range(n_blocks):
        _dim, _ent, etype = (int(t) for t in b.take("<i4", 3))
        k = int(b.take("<u8", 1)[0])
        npe = _nodes_per_element(etype)
        rows = b.take("<u8", k * (1 + npe)).reshape(k, 1 + npe)
        if etype == TRIANGLE:
            tags.append(rows[:, 0])
            conn.append(rows[:, 1:])
    cat = np.concatenate
    return (cat(node_tags).astype(np.int64) if node_tags else np.zeros(0, np.int64),
            cat(tags).astype(np.int64) if tags else np.zeros(0, np.int64),
            cat(conn).astype(np.int64) if conn else np.zeros((0, 3), np.int64))


def read_tags(path: Path) -> Tags | None:
    """(node tags in file order, triangle element tags and their node tags in file order,
    0-based lines of the nodes and of the triangles, None for binary files) of a .msh 2.2 or
    4.1 (ASCII, or binary little-endian with 8-byte sizes), else None; InputError at a 4.1
    triangle line too short for its tag and nodes (meshio misreads every triangle after it)."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
        if not data.startswith(b"$MeshFormat"):
            return None
        fmt = data.split(b"\n", 2)[1].split()
        if len(fmt) < 3:
            return None
        version, binary = fmt[0].decode("ascii"), fmt[1] == b"1"
        if binary:
            if fmt[2] != b"8":
                return None
            # the one int after the format line says the byte order: 1 as written
            at = data.index(b"\n", data.index(b"\n") + 1) + 1
            if np.frombuffer(data, "<i4", 1, at)[0] != 1:
                return None
            got = (_v2_binary(data) if version.startswith("2.") else
                   _v41_binary(data) if version == "4.1" else None)
            return None if got is None else (*got, None, None)
        lines = [s.strip() for s in data.decode("ascii").splitlines()]
        if version.startswith("2."):
            return _v2(lines)
        if version == "4.1":
            return _v41(lines)
    except _ShortElementError as exc:
        from ..errors import InputError

        raise InputError("a triangle element line needs its tag and 3 node tags (gmsh 4.1 "
                         "$Elements)", str(path), exc.row + 1) from None
    except (_TagError, IndexError, ValueError, OverflowError, UnicodeDecodeError, OSError):
        return None  # OverflowError: a tag beyond int64 (the fuzz corpus had one: was exit 3)
    return None


def labels_for(path: Path, n_points: int, faces: np.ndarray) -> Tags | None:
    """(vertex labels, face labels, 0-based vertex lines, face lines; lines None for binary)
    for meshio's points and triangle ``faces`` of a .msh, or None when the tags cannot be
    read or do not line up with what meshio read."""
    got = read_tags(path)
    if got is None:
        return None
    node_tags, tri_tags, tri_nodes, node_rows, tri_rows = got
    if len(node_tags) != n_points or len(tri_tags) != len(faces):
        return None
    order = np.argsort(node_tags, kind="stable")
    sorted_tags = node_tags[order]
    if len(sorted_tags) > 1 and (np.diff(sorted_tags) == 0).any():
        return None
    at = np.searchsorted(sorted_tags, tri_nodes)
    at = np.minimum(at, len(sorted_tags) - 1)
    if len(tri_nodes) and not (sorted_tags[at] == tri_nodes).all():
        return None
    tri_pos = order[at]
    if np.array_equal(tri_pos, faces):
        return node_tags, tri_tags, node_rows, tri_rows
    # meshio grouped the triangles differently: match rows by their sorted corner triple
    key_m = np.sort(faces, axis=1)
    key_t = np.sort(tri_pos, axis=1)
    om = np.lexsort(key_m.T[::-1])
    ot = np.lexsort(key_t.T[::-1])
    if not np.array_equal(key_m[om], key_t[ot]):
        return None
    face_labels = np.empty(len(faces), np.int64)
    face_labels[om] = tri_tags[ot]
    face_rows = None
    if tri_rows is not None:
        face_rows = np.empty(len(faces), np.int64)
        face_rows[om] = tri_rows[ot]
    return node_tags, face_labels, node_rows, face_rows
