"""The paper's filtration numbers (sections 4.2-4.4, 4.8), reproduced from matplotlib's sample
data: 401 thresholds over the analysed (strided) array's own min..max, sublevel sets z <= h."""

from __future__ import annotations

import numpy as np
import pytest

from tinvalidate import TriMesh
from tinvalidate import filtration as fl
from tinvalidate.raster_ecc import raster_ecc_pair
from tinvalidate.samples import sample_raster
from tinvalidate.triangulate import grid_tin


@pytest.fixture(scope="module")
def jacksboro():
    return sample_raster("jacksboro")


@pytest.fixture(scope="module")
def topobathy():
    return sample_raster("topobathy")


def _check_envelope(env, mean, mx, at):
    assert round(env.mean, 2) == mean
    assert env.max == mx
    assert round(env.argmax, 2) == at


def test_jacksboro_stride2_envelope(jacksboro):
    z, x, y = jacksboro
    env = fl.grid_ensemble(z, x, y, 2, 401)
    assert env.thresholds[0] == z[::2, ::2].min() and env.thresholds[-1] == z[::2, ::2].max()
    _check_envelope(env, 6.44, 25, 351.99)
    assert env.max / z[::2, ::2].size * 1e4 == pytest.approx(7.20, abs=0.005)
    mad = env.pairwise_mad()
    assert round(mad["main-checkerboard"], 2) == 2.77  # the smallest pair
    assert round(mad["main-anti"], 2) == 4.71  # the largest pair
    assert min(mad.values()) == mad["main-checkerboard"]
    assert max(mad.values()) == mad["main-anti"]
    assert all(int(c[-1]) == 1 for c in env.members.values())


def test_topobathy_envelope(topobathy):
    z, x, y = topobathy
    env = fl.grid_ensemble(z, x, y, 1, 401)
    _check_envelope(env, 4.27, 20, 456.84)
    assert env.max / z.size * 1e4 == pytest.approx(18.32, abs=0.005)
    mad = env.pairwise_mad()
    assert round(mad["main-checkerboard"], 2) == 2.01
    assert round(mad["checkerboard-adaptive"], 2) == 3.03
    assert min(mad.values()) == mad["main-checkerboard"]
    assert max(mad.values()) == mad["checkerboard-adaptive"]


@pytest.mark.parametrize("name,stride,d48,m48,tin4,tin8", [
    ("jacksboro", 2, 26.84, 80, 14.02, 12.82),
    ("topobathy", 1, 19.80, 70, 11.12, 8.67),
])
def test_raster_4_vs_8(name, stride, d48, m48, tin4, tin8):
    z, x, y = sample_raster(name)
    zs = np.asarray(z, float)[::stride, ::stride]
    p = raster_ecc_pair(zs, 401)
    d = np.abs(p["raster4"] - p["raster8"])
    assert round(float(d.mean()), 2) == d48 and int(d.max()) == m48
    tin = fl.ecc(TriMesh(*grid_tin(z, x, y, "adaptive", stride)), p["thresholds"])
    assert round(float(np.abs(tin - p["raster4"]).mean()), 2) == tin4
    assert round(float(np.abs(tin - p["raster8"]).mean()), 2) == tin8


@pytest.mark.parametrize("name,table", [
    ("jacksboro", [(1, 138632, 0.00, 0.00), (2, 34744, 3.94, 3.31), (4, 8686, 18.76, 15.77),
                   (8, 2193, 58.40, 46.95)]),
    ("topobathy", [(1, 10920, 0.00, 0.00), (2, 2760, 13.78, 9.42), (4, 690, 46.31, 34.69),
                   (8, 180, 107.07, 80.68)]),
])
def test_table3_resolution_sensitivity(name, table):
    z, x, y = sample_raster(name)
    res = fl.resolution_sensitivity(z, x, y, (1, 2, 4, 8), "adaptive", 401)
    assert res["thresholds"][0] == z.min() and res["thresholds"][-1] == z.max()
    got = [(r["stride"], r["vertices"], round(r["rmse_1e4"], 2), round(r["mae_1e4"], 2))
           for r in res["table"]]
    assert got == table


@pytest.mark.parametrize("name,stride,rule,changed,rmse,mx", [
    ("jacksboro", 2, "main", 38.97, 0.1229, 1 / 3),
    ("jacksboro", 2, "checkerboard", 97.12, 0.3535, 2 / 3),
    ("topobathy", 1, "main", 48.86, 0.1433, 1 / 3),
    ("topobathy", 1, "checkerboard", 95.66, 0.3633, 2 / 3),
])
def test_local_curvature_sensitivity(name, stride, rule, changed, rmse, mx):
    z, x, y = sample_raster(name)
    a = TriMesh(*grid_tin(z, x, y, rule, stride))
    b = TriMesh(*grid_tin(z, x, y, "adaptive", stride))
    s = fl.curvature_sensitivity(a, b)
    assert round(s["changed_percent"], 2) == changed
    assert round(s["rmse"], 4) == rmse
    assert s["max_abs"] == pytest.approx(mx)
