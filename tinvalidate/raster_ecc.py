"""Sublevel Euler characteristic curves of a raster under 4- and 8-neighbour connectivity.

The binary image ``z <= h`` is read as a cubical complex in two ways (paper, 3.8):

- **4-neighbour foreground** (scikit-image ``connectivity=1``): pixels are vertices, edges
  join horizontal and vertical neighbours, a square fills each 2x2 block. A cell is present
  when all its pixels are, so its birth is the *max* of their values.
- **8-neighbour foreground** (``connectivity=2``): the union of closed pixel squares, so
  diagonal neighbours touch at a corner. A corner or side is present when any adjacent
  pixel is, so its birth is the *min* of the adjacent pixels (cells outside the image are
  never present).

Births are mapped to threshold bins once (the bin of a max/min is the max/min of the bins,
the map being monotone), and ``np.bincount`` of each cell family with a cumulative sum
gives ``chi = V - E + F`` at every threshold at once: no per-threshold pass over the image.
"""

from __future__ import annotations

import numpy as np


def _bins(z: np.ndarray, thresholds: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, int]:
    """``(levels, bin per pixel, n)``: a pixel is in the sublevel set at level ``k`` iff
    ``k >= bin``; ``bin == n`` never (non-finite, or above every threshold)."""
    z = np.asarray(z, np.float64)
    if thresholds is None:
        fin = np.isfinite(z)
        levels, inv = np.unique(z[fin], return_inverse=True)
        n = len(levels)
        b = np.full(z.shape, n, np.int64)
        b[fin] = inv.reshape(-1)
        return levels, b, n
    th = np.asarray(thresholds, np.float64)
    if th.ndim != 1:
        raise ValueError("thresholds must be one-dimensional")
    if np.any(np.diff(th) < 0):
        raise ValueError("thresholds must be ascending")
    n = len(th)
    b = np.searchsorted(th, z, side="left")  # first threshold with th >= z
    b[~np.isfinite(z)] = n
    return th, b, n


def _count(cells: list[tuple[np.ndarray, int]], n: int) -> np.ndarray:
    chi = np.zeros(n + 1, np.int64)
    for arr, sign in cells:
        chi += sign * np.bincount(arr.reshape(-1), minlength=n + 1)
    return np.cumsum(chi[:n])


def _euler4(b: np.ndarray, n: int) -> np.ndarray:
    h = np.maximum(b[:, :-1], b[:, 1:])
    v = np.maximum(b[:-1, :], b[1:, :])
    sq = np.maximum(h[:-1, :], h[1:, :])
    return _count([(b, 1), (h, -1), (v, -1), (sq, 1)], n)


def _euler8(b: np.ndarray, n: int) -> np.ndarray:
    p = np.full((b.shape[0] + 2, b.shape[1] + 2), n, b.dtype)
    p[1:-1, 1:-1] = b
    side_v = np.minimum(p[1:-1, :-1], p[1:-1, 1:])  # sides between horizontal neighbours
    side_h = np.minimum(p[:-1, 1:-1], p[1:, 1:-1])  # sides between vertical neighbours
    hmin = np.minimum(p[:, :-1], p[:, 1:])
    corner = np.minimum(hmin[:-1, :], hmin[1:, :])
    return _count([(corner, 1), (side_v, -1), (side_h, -1), (b, 1)], n)


def raster_ecc(z: np.ndarray, thresholds: np.ndarray | int | None = 401,
               connectivity: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """``(levels, chi)``: Euler characteristic of ``z <= h`` at every level.

    ``thresholds``: ascending array, a count ``n`` (``linspace(min, max, n)`` of the finite
    values) or None for the exact step function at every distinct value. ``connectivity``
    as in ``skimage.measure.euler_number``: 1 = 4-neighbour, 2 = 8-neighbour foreground.
    Non-finite pixels are never in the sublevel set.
    """
    z = np.asarray(z)
    if z.ndim != 2:
        raise ValueError(f"raster must be 2-D, got shape {z.shape}")
    if connectivity not in (1, 2):
        raise ValueError("connectivity must be 1 (4-neighbour) or 2 (8-neighbour)")
    if thresholds is not None and np.isscalar(thresholds):
        zf = np.asarray(z, np.float64)
        fin = zf[np.isfinite(zf)]
        lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (0.0, 0.0)
        thresholds = np.linspace(lo, hi, int(thresholds))  # type: ignore[arg-type]
    levels, b, n = _bins(z, thresholds)  # type: ignore[arg-type]
    b = b.astype(np.int16 if n < 2**15 - 1 else np.int32 if n < 2**31 - 1 else np.int64)
    chi = _euler4(b, n) if connectivity == 1 else _euler8(b, n)
    return levels, chi


def raster_ecc_pair(z: np.ndarray, thresholds: np.ndarray | int = 401) -> dict[str, np.ndarray]:
    """Both raster curves on one threshold set: ``{"thresholds", "raster4", "raster8"}``."""
    th, c4 = raster_ecc(z, thresholds, 1)
    _, c8 = raster_ecc(z, th, 2)
    return {"thresholds": th, "raster4": c4, "raster8": c8}
