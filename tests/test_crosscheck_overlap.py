"""X601 asks manifold3d for X602 while its pymeshlab child works (the two library calls of a
strict run overlap on two cores): X602 says exactly what it says alone, and manifold3d is
asked once, before pymeshlab's answer is read."""

from __future__ import annotations

import numpy as np
import pytest

from tinvalidate import TriMesh, validate
from tinvalidate.crosscheck import manifold as mfd
from tinvalidate.crosscheck import meshlab as mlab
from tinvalidate.triangulate import grid_faces

pytest.importorskip("pymeshlab")
pytest.importorskip("manifold3d")


def _holed_grid() -> TriMesh:
    """A 6 x 6-vertex grid with one cell removed: chi = 0, one hole, two boundary loops."""
    x, y = np.meshgrid(np.arange(6.0), np.arange(6.0))
    v = np.column_stack([x.ravel(), y.ravel(), np.sin(x.ravel())])
    valid = np.ones((5, 5), bool)
    valid[2, 2] = False
    f = grid_faces((6, 6), np.ones((5, 5), bool))[np.repeat(valid.ravel(), 2)]
    return TriMesh(v, f, coordinates="projected")


def _x602(report):
    (r,) = [c for layer in report.layers for c in layer.checks if c.code == "X602"]
    return r.status, r.message, r.data


def test_x602_is_asked_during_x601_and_says_the_same(monkeypatch):
    mesh = _holed_grid()
    alone = _x602(validate(mesh, "strict", select=["X602"]))
    events: list[str] = []
    real_verdict, real_result = mfd.manifold3d_verdict, mlab.PendingMeasures.result

    def verdict(proxy):
        events.append("manifold3d")
        return real_verdict(proxy)

    def result(self):
        events.append("pymeshlab read")
        return real_result(self)

    monkeypatch.setattr(mfd, "manifold3d_verdict", verdict)
    monkeypatch.setattr(mlab.PendingMeasures, "result", result)
    both = validate(mesh, "strict", select=["X601", "X602"])
    assert events == ["manifold3d", "pymeshlab read"]
    assert _x602(both) == alone
    assert alone[0] == "pass" and "genus 0" in alone[1]  # one patch with a hole: 1 - C


def test_no_overlap_when_x602_is_not_in_the_run(monkeypatch):
    events: list[str] = []
    monkeypatch.setattr(mfd, "manifold3d_verdict", lambda p: events.append("manifold3d"))
    validate(_holed_grid(), "strict", select=["X601"])
    assert events == []
