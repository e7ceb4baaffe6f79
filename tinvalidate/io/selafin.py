"""TELEMAC SELAFIN / Serafin geometry files (``.slf``): the 2-D triangle mesh and its bottom.

The file is Fortran sequential binary: every record is its payload between two 4-byte
length markers, big-endian by TELEMAC's convention (little-endian files are recognised by
the title record's markers, as TELEMAC's own ``parserSELAFIN.getEndianFromChar`` does).
The records (TELEMAC's hermes/bief writer; also MDAL's mdal_selafin.cpp, GDAL's Selafin
driver, the R package telemac's ``read_slf_header``):

1. TITLE, 80 characters; the last 8 say ``SERAFIN`` (single precision) or ``SERAFIND``;
2. NBV1 NBV2, the numbers of variables;
3. NBV1 + NBV2 records of 32 characters (16 name, 16 unit);
4. IPARAM, 10 integers: IPARAM(3)/(4) the origin of the coordinates, IPARAM(7) the number
   of planes of a 3-D mesh, IPARAM(8)/(9) set in a parallel sub-domain (then IPOBO holds
   KNOLG, the global node numbers), IPARAM(10) = 1: a DATE record of 6 integers follows;
5. NELEM NPOIN NDP 1;
6. IKLE, NELEM * NDP node numbers (1-based), element by element;
7. IPOBO, NPOIN integers: the boundary numbering of each node, 0 inside;
8. X and Y, NPOIN reals each (float32, float64 for SERAFIND; the precision is taken from
   the X record's length, as ``getFloatTypeFromFloat`` does);
9. per time step: the time (one real), then NBV1 + NBV2 records of NPOIN reals.

z is the variable ``BOTTOM`` (``FOND`` in French files, ``BOTTOM LEVEL``) at the first time
step, else 0 (``elevation`` says which). Only 2-D meshes of triangles (NDP = 3) are
validated; quadrilaterals (NDP = 4) are split with ``--split-quads``; 3-D prism meshes are
refused. Nodes are numbered by position (TELEMAC's node numbers are 1..NPOIN), elements
likewise. Coordinates are used as stored (TELEMAC computes on them; the origin IPARAM(3)/(4)
is only noted in ``extras``). Every count is checked against the file's size before
anything is read, and every record's two markers against each other and the count: a bad
record is an input error naming the record and its byte offset.

The boundary conditions file (``.cli``, TELEMAC's CONLIM) beside the ``.slf`` with the same
stem is read with it; see :func:`read_cli`.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO

import numpy as np

from ..errors import InputError
from ..mesh import TriMesh
from ._cells import integral, split_quads
from ._guard import require_regular
from ._text import LineFile

BOTTOM_NAMES = ("BOTTOM", "FOND", "BOTTOM LEVEL")
DOUBLE_TAGS = ("SERAFIND", "SELAFIND")


def looks_like_selafin(head: bytes) -> bool:
    """The first record is the 80-character title (markers 80 before and after it, either
    byte order) and the second is NBV1 NBV2 (marker 8), as MDAL's canReadMesh tests."""
    if len(head) < 92:
        return False
    for e in (">", "<"):
        a, b, c = struct.unpack(e + "i", head[:4]), struct.unpack(e + "i", head[84:88]), \
            struct.unpack(e + "i", head[88:92])
        if a == b == (80,) and c == (8,):
            return True
    return False


class _Records:
    """Fortran records of one file: each read is checked against the file size first."""

    def __init__(self, fh: BinaryIO, size: int, path: str, endian: str):
        self.fh, self.size, self.path, self.e = fh, size, path, endian
        self.pos = 0
        self.n = 0

    def fail(self, what: str, problem: str, at: int | None = None) -> InputError:
        return InputError(f"record {self.n} ({what}) at byte {self.pos if at is None else at}:"
                          f" {problem}", self.path)

    def marker(self, at: int, what: str) -> int:
        if at + 4 > self.size:
            raise self.fail(what, f"the file ends at byte {self.size}, before the record's "
                            "length marker (truncated?)", at)
        self.fh.seek(at)
        return struct.unpack(self.e + "i", self.fh.read(4))[0]

    def next(self, what: str, lengths: tuple[int, ...], read: bool = True) -> bytes | int:
        """The payload of the next record (its length one of ``lengths``), or its length
        only (``read=False``: the record is skipped)."""
        self.n += 1
        head = self.marker(self.pos, what)
        if head not in lengths:
            want = " or ".join(str(n) for n in lengths)
            raise self.fail(what, f"record length marker {head}, expected {want} bytes")
        if self.pos + 8 + head > self.size:
            raise self.fail(what, f"declares {head} bytes but the file ends at byte "
                            f"{self.size} (truncated?)")
        tail = self.marker(self.pos + 4 + head, what)
        if tail != head:
            raise self.fail(what, f"the closing length marker is {tail}, the opening one "
                            f"{head} (corrupt record)")
        self.fh.seek(self.pos + 4)
        data = self.fh.read(head) if read else head
        self.pos += 8 + head
        return data

    def ints(self, what: str, n: int) -> np.ndarray:
        return np.frombuffer(self.next(what, (4 * n,)), self.e + "i4").astype(np.int64)


def _text(raw: bytes) -> str:
    return raw.decode("latin-1").strip()


def read_selafin(path: Path, want_split: bool = False) -> TriMesh:
    sp = str(path)
    size = require_regular(path)
    with open(path, "rb") as fh:
        first = fh.read(4)
        if len(first) < 4:
            raise InputError(f"not a SELAFIN file: {size} bytes, too short for the title "
                             "record", sp)
        endian = ">" if struct.unpack(">i", first)[0] == 80 else \
            "<" if struct.unpack("<i", first)[0] == 80 else None
        if endian is None:
            raise InputError("not a SELAFIN file: record 1 (TITLE) at byte 0: the length "
                             f"marker is {struct.unpack('>i', first)[0]} big-endian, not 80",
                             sp)
        r = _Records(fh, size, sp, endian)
        title_raw = r.next("TITLE", (80,))
        nbv1, nbv2 = (int(v) for v in r.ints("NBV1 NBV2", 2))
        if nbv1 < 0 or nbv2 < 0 or (nbv1 + nbv2) * 40 > size - r.pos:
            raise r.fail("NBV1 NBV2", f"{nbv1} + {nbv2} variables, but the file has only "
                         f"{size - r.pos} bytes left for their 40-byte name records",
                         r.pos - 16)
        names = [_text(r.next("variable name", (32,))[:16]) for _ in range(nbv1 + nbv2)]
        iparam = r.ints("IPARAM", 10)
        date = [int(v) for v in r.ints("DATE", 6)] if iparam[9] == 1 else None
        nelem, npoin, ndp, _one = (int(v) for v in r.ints("NELEM NPOIN NDP 1", 4))
        at = r.pos - 24
        for what, v in (("NELEM", nelem), ("NPOIN", npoin), ("NDP", ndp)):
            if v < 0:
                raise r.fail("NELEM NPOIN NDP 1", f"{what} = {v} is negative", at)
        nplan = int(iparam[6])
        if nplan > 1:
            raise r.fail("NELEM NPOIN NDP 1", f"a 3-D mesh: IPARAM(7) = {nplan} planes, NDP "
                         f"= {ndp} (prisms); only 2-D triangle meshes are validated", at)
        if ndp not in (3, 4):
            raise r.fail("NELEM NPOIN NDP 1", f"NDP = {ndp} nodes per element; only "
                         "triangles (NDP = 3) and quadrilaterals (NDP = 4, with "
                         "--split-quads) are supported", at)
        if ndp == 4 and not want_split:
            raise r.fail("NELEM NPOIN NDP 1", f"NDP = 4: {nelem} quadrilaterals; use "
                         "--split-quads to split each along its shorter diagonal", at)
        if nelem == 0 or npoin == 0:
            raise r.fail("NELEM NPOIN NDP 1", f"empty mesh: NELEM = {nelem}, NPOIN = {npoin}",
                         at)
        need = 8 + 4 * nelem * ndp + 8 + 4 * npoin + 2 * (8 + 4 * npoin)
        if need > size - r.pos:
            raise r.fail("NELEM NPOIN NDP 1", f"NELEM = {nelem}, NPOIN = {npoin}, NDP = {ndp} "
                         f"need at least {need} more bytes, the file has {size - r.pos} "
                         "(truncated or corrupt header?)", at)
        ikle_at = r.pos
        ikle = r.ints("IKLE", nelem * ndp).reshape(nelem, ndp)
        bad = np.flatnonzero(((ikle < 1) | (ikle > npoin)).any(axis=1))
        if len(bad):
            i = int(bad[0])
            n = int(ikle[i][(ikle[i] < 1) | (ikle[i] > npoin)][0])
            raise r.fail("IKLE", f"element {i + 1} refers to node {n} but the mesh has "
                         f"nodes 1..{npoin}", ikle_at)
        ipobo = r.ints("IPOBO", npoin)
        x_at = r.pos
        fsize = (r.marker(r.pos, "X") // npoin) if r.marker(r.pos, "X") in (
            4 * npoin, 8 * npoin) else 4
        ftype = f"{endian}f{fsize}"
        x = np.frombuffer(r.next("X", (4 * npoin, 8 * npoin)), ftype)
        y_at = r.pos
        y = np.frombuffer(r.next("Y", (fsize * npoin,)), ftype)
        for what, a, at in (("X", x, x_at), ("Y", y, y_at)):
            bad = np.flatnonzero(~np.isfinite(a))
            if len(bad):
                raise InputError(f"record {r.n - (what == 'X')} ({what}) at byte {at}: node "
                                 f"{int(bad[0]) + 1} has {what.lower()} = {a[bad[0]]}", sp)
        z, elevation = _bottom(r, names, npoin, fsize, ftype)
    quads = ndp == 4
    verts = np.column_stack([x.astype(np.float64), y.astype(np.float64), z])
    faces = ikle - 1
    labels = np.arange(1, nelem + 1, dtype=np.int64)
    if quads:
        faces, labels = split_quads(verts, faces), np.repeat(labels, 2)
    tag = _text(title_raw[72:])
    extras: dict = {"precision": "double" if fsize == 8 else "single",
                    "endian": "big" if endian == ">" else "little",
                    "variables": names, "boundary_nodes": int(np.count_nonzero(ipobo))}
    if (tag.upper() in DOUBLE_TAGS) != (fsize == 8):  # the record's length decides
        extras["precision_tag"] = f"title says {tag!r}, the X record holds {fsize}-byte reals"
    if quads:
        extras["quads_split"] = nelem
    if int(iparam[2]) or int(iparam[3]):
        extras["origin"] = [int(iparam[2]), int(iparam[3])]
    if int(iparam[7]) or int(iparam[8]):
        extras["subdomain"] = "IPARAM(8)/(9) set: a parallel sub-domain (IPOBO holds KNOLG)"
    if date is not None:
        extras["date"] = date
    cli = path.with_suffix(".cli")
    if cli.is_file():
        if "subdomain" in extras:
            extras["cli"] = f"{cli.name} not read: a sub-domain's CONLIM has parallel parts"
        else:
            extras["cli"] = read_cli(cli, ipobo)
    return TriMesh(verts, faces, np.arange(1, npoin + 1, dtype=np.int64), labels, source=sp,
                   format="selafin", title=_text(title_raw[:72]), elevation=elevation,
                   extras=extras)


def _bottom(r: _Records, names: list[str], npoin: int, fsize: int,
            ftype: str) -> tuple[np.ndarray, str]:
    """z from the first time step's BOTTOM/FOND record, else zeros; the rest of the file must
    be whole time steps (a cut-short file is refused, whichever variable it cuts)."""
    nvar = len(names)
    step = 8 + fsize + nvar * (8 + fsize * npoin)
    left = r.size - r.pos
    if left % step:
        raise InputError(f"after record {r.n} (Y) at byte {r.pos}: {left} bytes are not whole "
                         f"time steps of {step} bytes ({nvar} variables of {npoin} values; "
                         "truncated?)", r.path)
    which = next((i for i, n in enumerate(names) if n.upper() in BOTTOM_NAMES), None)
    if not left:
        if which is not None:
            raise InputError(f"after record {r.n} (Y) at byte {r.pos}: the file declares the "
                             f"variable {names[which]} but has no time step holding it", r.path)
        return np.zeros(npoin), "none: no BOTTOM/FOND variable, z = 0"
    r.next("time", (fsize,), read=False)
    z = None
    for i, name in enumerate(names):
        data = r.next(f"variable {name or i + 1} at the first time step", (fsize * npoin,),
                      read=i == which)
        if i == which:
            at = r.pos - 4 - fsize * npoin
            z = np.frombuffer(data, ftype).astype(np.float64)
            bad = np.flatnonzero(~np.isfinite(z))
            if len(bad):
                raise r.fail(f"variable {name} at the first time step", f"node "
                             f"{int(bad[0]) + 1} has {name} = {z[bad[0]]}", at)
    if z is None:
        return np.zeros(npoin), "none: no BOTTOM/FOND variable, z = 0"
    return z, f"{names[which]} (first time step)"


CLI_COLUMNS = ("LIHBOR", "LIUBOR", "LIVBOR", "HBOR", "UBOR", "VBOR", "AUBOR", "LITBOR",
               "TBOR", "ATBOR", "BTBOR", "N", "K")
_CLI_INTS = (0, 1, 2, 7, 11, 12)  # read as integers by LECLIM's list-directed READ


def read_cli(path: Path, ipobo: np.ndarray) -> dict:
    """Check a TELEMAC boundary conditions file against its mesh, as TELEMAC reads it.

    One line per boundary node, 13 columns LIHBOR LIUBOR LIVBOR HBOR UBOR VBOR AUBOR LITBOR
    TBOR ATBOR BTBOR N K (N the node number in the mesh, K its boundary rank; more columns,
    the parallel ones, are ignored). TELEMAC takes the number of boundary nodes NPTFR from the
    geometry (the non-zero entries of IPOBO) and reads exactly NPTFR lines: a line it cannot
    read or fewer lines than NPTFR make it stop (bief ``LECLIM``: "READING ERROR IN THE
    BOUNDARY CONDITIONS FILE AT LINE n", "ERROR IN THE BOUNDARY CONDITIONS FILE, n LINES
    INSTEAD OF m REQUESTED", ``CALL PLANTE(1)``); lines after the NPTFR-th are not read
    (counted in ``ignored_lines``). Column N becomes the mesh's boundary node numbering
    (``MESH%NBOR``): a node number outside 1..NPOIN, or a node IPOBO does not put on the
    boundary, gives TELEMAC boundary conditions on a node that has no boundary, and a node
    listed twice leaves another boundary node without a line (NPTFR distinct boundary nodes
    are then exactly the mesh's boundary nodes; the boundary is IPOBO's). So all of
    these are input errors of the file pair, at the ``.cli`` line (as a Triangle ``.ele``
    naming a vertex its ``.node`` lacks is), not findings: TELEMAC does not run on them.
    """
    sp = str(path)
    nptfr = int(np.count_nonzero(ipobo))
    with LineFile(path) as lf:
        length = lf.ends - lf.starts
        maybe_blank = np.flatnonzero(length <= 2)
        blank = np.zeros(lf.n_lines, bool)
        blank[maybe_blank] = [not lf.text(int(i)).strip() for i in maybe_blank]
        rows = np.flatnonzero(~blank)
        if len(rows) < nptfr:
            raise InputError(f"{len(rows)} boundary node lines, the mesh has NPTFR = {nptfr} "
                             "boundary nodes (IPOBO): TELEMAC stops (LECLIM: 'ERROR IN THE "
                             f"BOUNDARY CONDITIONS FILE, {len(rows)} LINES INSTEAD OF {nptfr} "
                             "REQUESTED')", sp, max(lf.n_lines, 1))
        vals, _ = lf.table(0, 0, 13, 13, "boundary node", b"", lines=rows[:nptfr])
    ints = vals[:, _CLI_INTS]
    bad = np.flatnonzero(~integral(ints).all(axis=1))
    if len(bad):
        col = CLI_COLUMNS[_CLI_INTS[int(np.argmin(integral(ints[bad[0]])))]]
        raise InputError(f"column {col} is not an integer: TELEMAC stops (LECLIM: 'READING "
                         "ERROR IN THE BOUNDARY CONDITIONS FILE')", sp, int(rows[bad[0]]) + 1)
    node = vals[:, 11].astype(np.int64)
    off = np.flatnonzero((node < 1) | (node > len(ipobo)))
    if len(off):
        raise InputError(f"boundary node {int(node[off[0]])} (column N) is not a node of the "
                         f"mesh (1..{len(ipobo)})", sp, int(rows[off[0]]) + 1)
    inside = np.flatnonzero(ipobo[node - 1] == 0)
    if len(inside):
        raise InputError(f"node {int(node[inside[0]])} (column N) is not on the mesh "
                         "boundary (IPOBO = 0): TELEMAC would impose this line's boundary "
                         "conditions on an interior node", sp, int(rows[inside[0]]) + 1)
    _, first = np.unique(node, return_index=True)
    if len(first) < len(node):
        dup = int(np.setdiff1d(np.arange(len(node)), first)[0])
        raise InputError(f"node {int(node[dup])} (column N) is listed twice (first at line "
                         f"{int(rows[int(np.flatnonzero(node == node[dup])[0])]) + 1}): "
                         f"then some of the {nptfr} boundary nodes have no line", sp,
                         int(rows[dup]) + 1)
    lihbor = vals[:, 0].astype(np.int64)
    return {"file": path.name, "boundary_nodes": nptfr,
            "solid_nodes": int(np.count_nonzero(lihbor == 2)),
            "liquid_nodes": int(np.count_nonzero(lihbor != 2)),
            "ignored_lines": int(len(rows) - nptfr)}
