"""ADCIRC ``fort.14`` / ``.grd`` and SCHISM ``hgrid.gr3`` / ``.gr3``: nodes, elements and
the boundary sections.

Layout (ADCIRC fort.14 manual): title; ``NE NP``; NP lines ``JN X Y DP``; NE lines
``JE NHY N1 N2 N3`` (SCHISM also ``JE 4 N1 N2 N3 N4``); then optionally ``NOPE``, ``NETA``
and NOPE open segments (``NVDLL [IBTYPEE]`` and NVDLL node lines), ``NBOU``, ``NVEL`` and
NBOU land segments (``NVELL IBTYPE`` and NVELL lines whose columns depend on IBTYPE, as
ADCIRC's ``read14`` in adcirc/adcirc ``src/mesh.F`` reads them: node only; 3/13/23 ``node
BARLANHT BARLANCFSP``; 4/24/64 ``node IBCONN BARINHT BARINCFSB BARINCFSP``; 5/25 those plus
``PIPEHT PIPECOEF PIPEDIAM``; 94 ``node partner``; a type ADCIRC rejects is read as a node
list and reported by B707), then optionally generic boundaries (a count, a total, per
boundary a node count and its nodes). A SCHISM gr3 land header may carry the node count
alone: SCHISM's own reader (schism-dev/schism ``grid_subs.F90``) reads only that number
(the island flag after it is optional), and its node lines are node numbers only. Lines
after the last section are kept as ``trailing_line`` for B702 to report. Text after ``!``
or ``=`` on a line is a comment. Node numbers are labels, elements and boundaries refer
to them.

Depth is positive down in both formats, so the mesh gets ``z = -depth`` (elevation,
positive up) and ``TriMesh.elevation = "-depth"`` says so.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..boundaries import EXTRA_COLUMNS, LINKED_TYPES, BoundaryDeclarations, BoundarySegment
from ..errors import InputError
from ..mesh import TriMesh
from ..source_lines import RecordLines, SourceLines
from . import _text
from ._cells import integral as _integral
from ._cells import label_index as _label_index
from ._cells import lookup, split_quads
from ._text import LineFile, first_bad_row


def read_adcirc(path: Path, split_quads_: bool = False, fmt: str = "adcirc") -> TriMesh:
    """Read a fort.14 / gr3 (see the module docstring); every defect is an InputError."""
    with LineFile(path) as lf:
        return _read(lf, split_quads_, fmt)


def _read(lf: LineFile, want_split: bool, fmt: str) -> TriMesh:
    sp = lf.path
    if lf.n_lines == 0 or lf.blank_from(0) is None:
        raise InputError("empty file: no title line and no 'NE NP' line", sp, 1)
    if lf.n_lines < 2:
        raise InputError("truncated: file ends after the title; expected 'NE NP'", sp, 2)
    ne, n_p = lf.ints(1, 2, "'NE NP' (element and node counts)")
    if ne < 0 or n_p < 0:
        raise InputError(f"negative count in 'NE NP': {ne} {n_p}", sp, 2)
    if ne == 0 or n_p == 0:
        raise InputError(f"empty mesh: declares {ne} elements and {n_p} nodes", sp, 2)
    avail = lf.n_lines - 2
    if n_p + ne > avail:
        raise InputError(f"declares {n_p} nodes and {ne} elements ({n_p + ne} lines) but "
                         f"only {avail} lines follow the header: truncated file or wrong "
                         "counts", sp, 2)
    body = _compiled_body(lf, n_p, ne) or _body(lf, n_p, ne, want_split)
    verts, labels, sl, order, elabels, pos, quad = body
    e0 = 2 + n_p
    if quad.any():
        tri = pos[~quad, :3]
        qs = split_quads(verts, pos[quad])
        faces = np.vstack([tri, qs])
        flab = np.concatenate([elabels[~quad], np.repeat(elabels[quad], 2)])
        frows = e0 + np.concatenate([np.flatnonzero(~quad), np.repeat(np.flatnonzero(quad), 2)])
        face_lines = RecordLines.of(frows, sp)
    else:
        faces, flab = pos[:, :3], elabels
        face_lines = RecordLines(ne, e0 + 1, None, sp)  # element i on line e0 + 1 + i
    bline = e0 + ne
    decl = _boundaries(lf, bline, sl, order, fmt)
    lines = SourceLines(RecordLines(n_p, 3, None, sp), face_lines)  # node i: line 3 + i
    return TriMesh(verts, faces, labels, flab, source=sp, format=fmt,
                   coordinates="unknown",  # ICS is in fort.15, not here
                   extras={"quads_split": int(quad.sum())}, boundaries=decl,
                   title=lf.text(0).strip(), elevation="-depth", lines=lines)


def _compiled_body(lf: LineFile, n_p: int, ne: int) -> tuple | None:
    """The node and element tables through the compiled tokenizer (io/_tokenize.py) when
    the file is large and its body is the usual one; None sends it down ``_body``."""
    if n_p + ne < _text.COMPILED_MIN_LINES or os.environ.get("TINVALIDATE_FAST_READ") == "0":
        return None
    from ._tokenize import fort14_body

    got = fort14_body(lf.buf, lf.starts, lf.ends, 2, n_p, ne)
    if got is None:
        return None
    verts, label0, elabels, pos = got
    labels = np.arange(label0, label0 + n_p, dtype=np.int64)  # sorted, positions in order
    return verts, labels, labels, np.arange(n_p), elabels, pos, np.zeros(ne, bool)


def _body(lf: LineFile, n_p: int, ne: int, want_split: bool) -> tuple:
    """Vertices (x, y, -depth), labels, sorted labels and their order, element labels,
    corner positions and the quad mask, read by the general table path (every defect an
    InputError)."""
    sp = lf.path
    nodes, _ = lf.table(2, n_p, 4, 4, "node")
    bad = first_bad_row(~_integral(nodes[:, 0]))
    if bad is not None:
        raise InputError(f"node number {lf.fields(2 + bad)[0]!r} is not an integer", sp,
                         3 + bad)
    bad = first_bad_row(~np.all(np.isfinite(nodes[:, 1:4]), axis=1))
    if bad is not None:
        raise InputError(f"node {int(nodes[bad, 0])} has a non-finite coordinate or depth",
                         sp, 3 + bad)
    labels = nodes[:, 0].astype(np.int64)
    try:
        sl, order = _label_index(labels, sp, 3 + np.arange(n_p))
    except InputError as exc:
        tok = lf.fields((exc.line or 1) - 1)
        looks_element = len(tok) == 5 and all(t.lstrip("-").isdigit() for t in tok)
        hint = (f": an element line? NP on line 2 declares {n_p} nodes" if looks_element
                else "")
        raise InputError(exc.message + hint, sp, exc.line) from None
    e0 = 2 + n_p
    try:
        elems, counts = lf.table(e0, ne, 5, 6, "element", integer=True)
    except InputError as exc:
        hint = (f" (a node line? NP on line 2 declares {n_p} nodes)" if exc.line == e0 + 1
                else f" (NE on line 2 declares {ne} elements: fewer in the file?)")
        raise InputError(exc.message + hint, sp, exc.line) from None
    any_quad = bool((elems[:, 1] == 4).any())
    if any_quad:
        cols_needed = np.where(elems[:, 1] == 4, 6, 5)
        ok_int = np.all(_integral(np.where(np.arange(6) < cols_needed[:, None], elems, 0)),
                        axis=1)
    else:  # triangles only (the usual file): no (NE, 6) temporaries
        ok_int = np.all(_integral(elems[:, :5]), axis=1)
    bad = first_bad_row(~ok_int)
    if bad is not None:
        hint = (f" (a node line? NP on line 2 declares {n_p} nodes)" if bad == 0 else "")
        raise InputError(f"element line has a non-integer field: "
                         f"{lf.text(e0 + bad).strip()!r}{hint}", sp, e0 + bad + 1)
    nhy = elems[:, 1].astype(np.int64)
    bad = first_bad_row((nhy != 3) & (nhy != 4))
    if bad is not None:
        raise InputError(f"element {int(elems[bad, 0])} has {nhy[bad]} nodes; only "
                         "triangles (3) and, split on request, quadrilaterals (4) are "
                         "supported", sp, e0 + bad + 1)
    bad = first_bad_row((nhy == 4) & (counts < 6))
    if bad is not None:
        raise InputError(f"element {int(elems[bad, 0])} declares 4 nodes but lists "
                         f"{counts[bad] - 2}", sp, e0 + bad + 1)
    quad = nhy == 4
    if quad.any() and not want_split:
        i = int(np.flatnonzero(quad)[0])
        raise InputError(f"element {int(elems[i, 0])} is a quadrilateral ({int(quad.sum())} "
                         "in the file); only triangles are validated: use --split-quads to "
                         "split each along its shorter diagonal", sp, e0 + i + 1)
    if any_quad:
        conn = np.where(quad[:, None], elems[:, 2:6], np.column_stack(
            [elems[:, 2:5], elems[:, 2]])).astype(np.int64)
    else:
        conn = elems[:, 2:5].astype(np.int64)
    pos, found = lookup(sl, order, conn)
    bad = first_bad_row(~found.all(axis=1))
    if bad is not None:
        missing = int(conn[bad][~found[bad]][0])
        raise InputError(f"element {int(elems[bad, 0])} refers to node {missing}, which is "
                         "not defined", sp, e0 + bad + 1)
    elabels = elems[:, 0].astype(np.int64)
    verts = np.empty((n_p, 3))
    verts[:, :2] = nodes[:, 1:3]
    np.negative(nodes[:, 3], out=verts[:, 2])
    return verts, labels, sl, order, elabels, pos, quad


def _section_head(lf: LineFile, i: int, count: str, total: str,
                  kind: str) -> tuple[int, int, int, int]:
    """A boundary section's two count lines (NOPE and NETA, or NBOU and NVEL): the count, the
    total, the total's line number and the index of the first segment line."""
    n = _count_line(lf, i, f"{count} (number of {kind} boundaries)")
    total_line = i + 1
    tot = _count_line(lf, i + 1, f"{total} (total {kind} boundary nodes)")
    i += 2
    if n > lf.n_lines - i:
        raise InputError(f"{count} declares {n} {kind} boundaries but only {lf.n_lines - i} "
                         "lines follow", lf.path, total_line)
    return n, tot, total_line, i


def _count_line(lf: LineFile, i: int, what: str) -> int:
    (n,) = lf.ints(i, 1, what)
    k = len(lf.fields(i))
    if k >= 4:
        raise InputError(f"expected {what}, got a line of {k} fields "
                         f"{lf.text(i).strip()!r}: more elements or nodes in the file than "
                         "'NE NP' (line 2) declares?", lf.path, i + 1)
    if n < 0:
        raise InputError(f"{what} is negative ({n})", lf.path, i + 1)
    return n


def _fail_fast(lf: LineFile, i: int, n: int, what: str, header: int) -> None:
    if i + n > lf.n_lines:
        raise InputError(f"{what} declares {n} nodes but only {max(lf.n_lines - i, 0)} lines "
                         "follow: truncated file or wrong count", lf.path, header + 1)


def _boundaries(lf: LineFile, i: int, sl: np.ndarray, order: np.ndarray,
                fmt: str = "adcirc") -> BoundaryDeclarations | None:
    """Parse the open, land and generic sections from line ``i``; None when the file ends
    first."""
    sp = lf.path
    schism = fmt == "schism"
    i = lf.blank_from(i) if i < lf.n_lines else None
    if i is None:
        return None
    nope, neta, neta_line, i = _section_head(lf, i, "NOPE", "NETA", "open")
    opens = []
    for k in range(nope):
        (n,) = lf.ints(i, 1, f"NVDLL of open boundary {k + 1}")
        tok = lf.fields(i)
        ib = int(tok[1]) if len(tok) > 1 and tok[1].lstrip("-").isdigit() else None
        if n <= 0:  # an empty segment declares no boundary (and the coastal checks need one)
            raise InputError(f"open boundary {k + 1} has {'no' if n == 0 else 'a negative'} "
                             "node count (NVDLL must be at least 1)", sp, i + 1)
        _fail_fast(lf, i + 1, n, f"open boundary {k + 1}", i)
        nodes = _segment_nodes(lf, i + 1, n, 1, f"open boundary {k + 1}", sl, order)[0]
        opens.append(BoundarySegment("open", k + 1, ib, nodes, i + 1))
        i += 1 + n
    if lf.blank_from(i) is None:
        raise InputError("truncated: file ends where NBOU (number of land boundaries) was "
                         "expected", sp, lf.n_lines + 1)
    nbou, nvel, nvel_line, i = _section_head(lf, i, "NBOU", "NVEL", "land")
    lands = []
    for k in range(nbou):
        what = f"'NVELL IBTYPE' of land boundary {k + 1}"
        if schism:  # SCHISM reads the node count only; the island flag is optional
            (n,) = lf.ints(i, 1, f"the node count of land boundary {k + 1}")
            tok = lf.fields(i)
            ib = int(tok[1]) if len(tok) > 1 and tok[1].lstrip("-").isdigit() else None
        else:
            n, ib = lf.ints(i, 2, what)
        if n <= 0:
            raise InputError(f"land boundary {k + 1} has {'no' if n == 0 else 'a negative'} "
                             "node count (NVELL must be at least 1)", sp, i + 1)
        _fail_fast(lf, i + 1, n, f"land boundary {k + 1}", i)
        extra = () if schism or ib is None else EXTRA_COLUMNS.get(ib, ())
        nodes, vals = _segment_nodes(lf, i + 1, n, 1 + len(extra), f"land boundary {k + 1} "
                                     f"(IBTYPE {ib})", sl, order)
        values = {name: vals[:, j + 1] for j, name in enumerate(extra)}
        paired = None
        if not schism and ib in LINKED_TYPES:
            refs = vals[:, 1]
            paired = _resolve(lf, i + 1, refs, f"land boundary {k + 1} IBCONN", sl, order)
            values.pop("IBCONN")
        lands.append(BoundarySegment("land", k + 1, ib, nodes, i + 1, paired, values))
        i += 1 + n
    generic, last, rest = _generic(lf, i, sl, order)
    trailing = 0 if rest is None else int(lf.n_lines - rest)
    text = "" if rest is None else lf.text(rest).strip()
    text = text[:60] + ("..." if len(text) > 60 else "")
    return BoundaryDeclarations(opens, lands, neta, nvel, neta_line + 1, nvel_line + 1,
                                None if rest is None else rest + 1, generic,
                                "schism" if schism else "adcirc", last, trailing, text)


def _generic(lf: LineFile, i: int, sl: np.ndarray, order: np.ndarray) -> tuple[
        list[BoundarySegment], str, int | None]:
    """The optional generic boundaries after the land section: ``(segments, name of the
    last section read, first non-blank line after it or None)``. Lines that do not parse as
    that section are left as trailing data (reported by B702), never an error."""
    rest = lf.blank_from(i)
    if rest is None:
        return [], "land boundaries", None
    try:
        tok0 = lf.fields(rest)
        if len(tok0) < 1 or rest + 1 >= lf.n_lines or len(lf.fields(rest + 1)) < 1:
            raise InputError("not a generic section", lf.path, rest + 1)
        (ngen,) = lf.ints(rest, 1, "number of generic boundaries")
        (total,) = lf.ints(rest + 1, 1, "total generic boundary nodes")
        if ngen < 0 or total < 0 or len(tok0) > 3 or ngen > lf.n_lines - rest:
            raise InputError("not a generic section", lf.path, rest + 1)
        j, segs = rest + 2, []
        for k in range(ngen):
            (n,) = lf.ints(j, 1, f"node count of generic boundary {k + 1}")
            if n < 0 or j + 1 + n > lf.n_lines:
                raise InputError("not a generic section", lf.path, j + 1)
            tok = lf.fields(j)
            ib = int(tok[1]) if len(tok) > 1 and tok[1].lstrip("-").isdigit() else None
            nodes = _segment_nodes(lf, j + 1, n, 1, f"generic boundary {k + 1}", sl,
                                   order)[0]
            segs.append(BoundarySegment("generic", k + 1, ib, nodes, j + 1))
            j += 1 + n
    except InputError:
        return [], "land boundaries", rest
    return segs, "generic boundaries", lf.blank_from(j)


def _segment_nodes(lf: LineFile, first: int, n: int, ncols: int, what: str,
                   sl: np.ndarray, order: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    vals, _ = lf.table(first, n, ncols, ncols, f"{what} node")
    bad = first_bad_row(~np.all(np.isfinite(vals), axis=1))
    if bad is not None:
        raise InputError(f"{what}: non-finite value", lf.path, first + bad + 1)
    return _resolve(lf, first, vals[:, 0], what, sl, order), vals


def _resolve(lf: LineFile, first: int, refs: np.ndarray, what: str, sl: np.ndarray,
             order: np.ndarray) -> np.ndarray:
    bad = first_bad_row(~_integral(refs))
    if bad is not None:
        raise InputError(f"{what}: node number {lf.fields(first + bad)[0]!r} is not an "
                         "integer", lf.path, first + bad + 1)
    r = refs.astype(np.int64)
    pos, found = lookup(sl, order, r)
    bad = first_bad_row(~found)
    if bad is not None:
        raise InputError(f"{what} refers to node {r[bad]}, which is not defined", lf.path,
                         first + bad + 1)
    return pos


def read_boundary_sections(path: str | Path, sorted_labels: np.ndarray, order: np.ndarray,
                           fmt: str = "adcirc", line_offset: int = 0,
                           source: str | None = None) -> BoundaryDeclarations | None:
    """The boundary sections (open, land, generic) of a file that holds only them (the
    lines after a fort.14/gr3's element table, for a reader that streamed the tables:
    ``dask_engine.store``), parsed as :func:`read_adcirc` parses them; node labels resolve
    through ``sorted_labels`` (the node numbers, sorted) and ``order`` (their positions).
    Line numbers, in the result and in an InputError, are shifted by ``line_offset`` and
    name ``source`` (default ``path``). None when there are no sections."""
    import dataclasses

    try:
        with LineFile(Path(path)) as lf:
            b = _boundaries(lf, 0, sorted_labels, order, fmt)
    except InputError as exc:
        raise InputError(exc.message, source or exc.path, None if exc.line is None else
                         exc.line + line_offset) from None
    if b is None or not line_offset:
        return b

    def seg(s: BoundarySegment) -> BoundarySegment:
        return dataclasses.replace(s, line=s.line + line_offset)

    return dataclasses.replace(
        b, open=[seg(s) for s in b.open], land=[seg(s) for s in b.land],
        generic=[seg(s) for s in b.generic], neta_line=b.neta_line + line_offset,
        nvel_line=b.nvel_line + line_offset,
        trailing_line=None if b.trailing_line is None else b.trailing_line + line_offset)
