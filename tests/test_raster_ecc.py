"""Raster 4/8-neighbour sublevel ECCs against skimage.measure.euler_number at every threshold."""

from __future__ import annotations

import numpy as np
import pytest

from tinvalidate.raster_ecc import raster_ecc, raster_ecc_pair

skimage_measure = pytest.importorskip("skimage.measure")


def _sk(z, th, conn):
    return [int(skimage_measure.euler_number(z <= h, connectivity=conn)) for h in th]


@pytest.mark.parametrize("seed", range(25))
@pytest.mark.parametrize("conn", [1, 2])
def test_random_rasters_match_skimage(seed, conn):
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 12)), int(rng.integers(1, 12)))
    z = rng.integers(0, 6, shape).astype(float)
    if seed % 3 == 0:
        z[rng.random(shape) < 0.15] = np.nan  # nodata: never in the sublevel set
    th = np.arange(-1.0, 7.0, 0.5)
    levels, chi = raster_ecc(z, th, conn)
    assert levels.tolist() == th.tolist()
    assert chi.tolist() == _sk(z, th, conn)
    exact_levels, exact = raster_ecc(z, None, conn)  # every distinct value
    assert exact_levels.tolist() == sorted(set(z[np.isfinite(z)].tolist()))
    assert exact.tolist() == _sk(z, exact_levels, conn)


def test_hand_made_patterns():
    # a diagonal pair: two 4-components, one 8-component
    z = np.array([[0, 1], [1, 0]], float)
    assert raster_ecc(z, [0], 1)[1].tolist() == [2]
    assert raster_ecc(z, [0], 2)[1].tolist() == [1]
    # a ring of lows around a high centre: one loop under 8- and 4-connectivity
    ring = np.zeros((3, 3))
    ring[1, 1] = 9
    assert raster_ecc(ring, [0, 9], 1)[1].tolist() == [0, 1]
    assert raster_ecc(ring, [0, 9], 2)[1].tolist() == [0, 1]
    # a diamond of lows: 4 separate pixels under 4-connectivity, a loop under 8
    d = np.full((3, 3), 5.0)
    d[0, 1] = d[1, 0] = d[1, 2] = d[2, 1] = 0
    assert raster_ecc(d, [0], 1)[1].tolist() == [4]
    assert raster_ecc(d, [0], 2)[1].tolist() == [0]


def test_many_thresholds_on_a_real_sample():
    from tinvalidate.samples import sample_raster

    z = sample_raster("topobathy")[0][::3, ::3].astype(float)
    p = raster_ecc_pair(z, 60)
    assert p["thresholds"].tolist() == np.linspace(z.min(), z.max(), 60).tolist()
    assert p["raster4"].tolist() == _sk(z, p["thresholds"], 1)
    assert p["raster8"].tolist() == _sk(z, p["thresholds"], 2)


def test_bad_arguments():
    with pytest.raises(ValueError, match="2-D"):
        raster_ecc(np.zeros(4), 3)
    with pytest.raises(ValueError, match="connectivity"):
        raster_ecc(np.zeros((2, 2)), 3, 4)
    with pytest.raises(ValueError, match="ascending"):
        raster_ecc(np.zeros((2, 2)), [1.0, 0.0])
