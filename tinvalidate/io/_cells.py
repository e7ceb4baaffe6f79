"""What the table readers (fort.14/gr3, 2dm, Triangle, UGRID) share: the file's node labels
to positions, whole-number tests, mid-side nodes of quadratic elements, quad splitting."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ._text import first_bad_row


def label_index(labels: np.ndarray, path: str, line_of_row: np.ndarray,
                what: str = "node number") -> tuple[np.ndarray, np.ndarray]:
    """(sorted labels, positions in sort order); a duplicate label is an InputError at the
    line (``line_of_row``, 1-based) of its second definition."""
    if len(labels) < 2 or bool((labels[1:] > labels[:-1]).all()):  # the usual 1..N
        return labels, np.arange(len(labels))
    order = np.argsort(labels, kind="stable")
    sl = labels[order]
    dup = first_bad_row(sl[1:] == sl[:-1])
    if dup is not None:
        lab = sl[dup + 1]
        where = np.flatnonzero(labels == lab)
        raise InputError(f"duplicate {what} {lab} (first defined at line "
                         f"{int(line_of_row[where[0]])})", path, int(line_of_row[where[1]]))
    return sl, order


def lookup(labels_sorted: np.ndarray, order: np.ndarray, refs: np.ndarray) -> tuple[
        np.ndarray, np.ndarray]:
    """Positions of node labels ``refs`` and a mask of the ones that exist (``labels_sorted``
    unique, as ``label_index`` gives them). Costs O(len(refs)) on consecutive labels and
    never O(labels) for a few refs (a boundary segment of a 5M-node mesh)."""
    if len(labels_sorted) == 0:
        return np.zeros(refs.shape, np.int64), np.zeros(refs.shape, bool)
    lo, span = int(labels_sorted[0]), int(labels_sorted[-1]) - int(labels_sorted[0]) + 1
    if span == len(labels_sorted):  # unique and consecutive: label lo + i is sl[i]
        r = refs - lo
        found = (r >= 0) & (r < span)
        return np.where(found, order[np.where(found, r, 0)], 0), found
    if span <= 4 * len(labels_sorted) + 1024 and 8 * refs.size >= span:
        # dense labels and refs enough to pay for the table: one gather, no binary search
        table = np.full(span, -1, np.int64)
        table[labels_sorted - lo] = order
        r = refs - lo
        inside = (r >= 0) & (r < span)
        pos = table[np.where(inside, r, 0)]
        found = inside & (pos >= 0)
        return np.where(found, pos, 0), found
    pos = np.clip(np.searchsorted(labels_sorted, refs), 0, len(labels_sorted) - 1)
    found = labels_sorted[pos] == refs
    return order[pos], found


def integral(a: np.ndarray) -> np.ndarray:
    """Mask of the values that are whole numbers a label or index can be."""
    return (np.abs(a) < 2**62) & (a == np.round(a))  # NaN and inf fail the first test


def drop_midside(n: int, faces: np.ndarray, mids: np.ndarray) -> np.ndarray | None:
    """Keep-mask of vertices for quadratic elements: nodes used only as mid-side nodes
    (never as a corner) are not vertices of the linear mesh that is validated; None when
    nothing is dropped."""
    corner = np.zeros(n, bool)
    corner[faces.reshape(-1)] = True
    mid = np.zeros(n, bool)
    mid[mids.reshape(-1)] = True
    drop = mid & ~corner
    return ~drop if drop.any() else None


def split_quads(vertices: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Two triangles per quad ``(a, b, c, d)`` along its shorter diagonal (plan view),
    keeping the quad's winding: ``a-c`` gives (a, b, c), (a, c, d); ``b-d`` (a, b, d),
    (b, c, d)."""
    xy = vertices[:, :2]
    ac = np.hypot(*(xy[quads[:, 0]] - xy[quads[:, 2]]).T)
    bd = np.hypot(*(xy[quads[:, 1]] - xy[quads[:, 3]]).T)
    use_ac = (ac <= bd)[:, None]
    t1 = np.where(use_ac, quads[:, [0, 1, 2]], quads[:, [0, 1, 3]])
    t2 = np.where(use_ac, quads[:, [0, 2, 3]], quads[:, [1, 2, 3]])
    out = np.empty((2 * len(quads), 3), np.int64)
    out[0::2], out[1::2] = t1, t2
    return out
