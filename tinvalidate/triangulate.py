"""Grid TIN builders: the paper's four diagonal rules (section 3.2) on a regular raster."""

from __future__ import annotations

from typing import Literal

import numpy as np

Rule = Literal["main", "anti", "checkerboard", "adaptive"]
RULES: tuple[Rule, ...] = ("main", "anti", "checkerboard", "adaptive")


def grid_diagonals(z: np.ndarray, rule: Rule) -> np.ndarray:
    """Per cell, True where the main diagonal (top-left to bottom-right) is used.

    checkerboard: cells with even row + column take the main diagonal; adaptive: the
    diagonal whose two endpoints differ less in elevation, ties to main.
    """
    nr, nc = z.shape
    if rule == "main":
        return np.ones((nr - 1, nc - 1), bool)
    if rule == "anti":
        return np.zeros((nr - 1, nc - 1), bool)
    if rule == "checkerboard":
        r, c = np.indices((nr - 1, nc - 1))
        return (r + c) % 2 == 0
    if rule == "adaptive":
        zf = z.astype(np.float64)
        d_main = np.abs(zf[:-1, :-1] - zf[1:, 1:])
        d_anti = np.abs(zf[:-1, 1:] - zf[1:, :-1])
        return d_main <= d_anti
    raise ValueError(f"unknown diagonal rule {rule!r}; use one of {', '.join(RULES)}")


def grid_faces(shape: tuple[int, int], main: np.ndarray, ccw_rows_down: bool = True,
               valid: np.ndarray | None = None) -> np.ndarray:
    """Faces of a row-major grid of ``shape`` vertices, two triangles per cell.

    ``main`` (per cell) picks the diagonal. ``ccw_rows_down``: y decreases with the row
    index (row 0 at the north edge), so the windings below are counter-clockwise in plan
    view; otherwise they are reversed to stay counter-clockwise. ``valid`` (per vertex)
    drops every triangle touching an invalid (nodata) vertex.
    """
    nr, nc = shape
    idx = np.arange(nr * nc, dtype=np.int64).reshape(nr, nc)
    tl, tr = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    bl, br = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    m = main.ravel()
    # main: (tl, bl, br), (tl, br, tr); anti: (tl, bl, tr), (bl, br, tr)
    f1 = np.where(m[:, None], np.column_stack([tl, bl, br]), np.column_stack([tl, bl, tr]))
    f2 = np.where(m[:, None], np.column_stack([tl, br, tr]), np.column_stack([bl, br, tr]))
    faces = np.empty((2 * len(tl), 3), np.int64)
    faces[0::2], faces[1::2] = f1, f2
    if not ccw_rows_down:
        faces = faces[:, ::-1].copy()
    if valid is not None:
        keep = np.all(valid.ravel()[faces], axis=1)
        faces = faces[keep]
    return faces


def grid_tin(z: np.ndarray, x: np.ndarray, y: np.ndarray, rule: Rule = "main",
             stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(N, 3)`` and faces of the grid TIN of raster ``z`` (rows along ``y``).

    Cells with a non-finite ``z`` corner are left out, so nodata becomes holes.
    """
    if stride < 1:
        raise ValueError("stride must be >= 1")
    z = np.asarray(z)[::stride, ::stride]
    x = np.asarray(x, np.float64)[::stride]
    y = np.asarray(y, np.float64)[::stride]
    if z.shape != (len(y), len(x)):
        raise ValueError(f"raster shape {z.shape} does not match coordinates "
                         f"({len(y)}, {len(x)})")
    if min(z.shape) < 2:
        raise ValueError(f"raster of shape {z.shape} has no cells")
    zf = z.astype(np.float64)
    xx, yy = np.meshgrid(x, y)
    verts = np.column_stack([xx.ravel(), yy.ravel(), zf.ravel()])
    finite = np.isfinite(zf)
    zc = np.where(finite, zf, 0.0)
    rows_down = len(y) < 2 or y[1] < y[0]
    faces = grid_faces(z.shape, grid_diagonals(zc, rule), rows_down,
                       None if finite.all() else finite)
    return verts, faces
