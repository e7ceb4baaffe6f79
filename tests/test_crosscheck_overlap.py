"""X601 asks manifold3d for X602 while its pymeshlab child works (the two library calls of a
strict run overlap on two cores): X602 says exactly what it says alone, and manifold3d is
asked once, before pymeshlab's answer is read."""

from __future__ import annotations

import pytest
from handmade import holed_grid

from tinvalidate import validate
from tinvalidate.crosscheck import manifold as mfd
from tinvalidate.crosscheck import meshlab as mlab

pytest.importorskip("pymeshlab")
pytest.importorskip("manifold3d")


def _x602(report):
    (r,) = [c for layer in report.layers for c in layer.checks if c.code == "X602"]
    return r.status, r.message, r.data


def test_x602_is_asked_during_x601_and_says_the_same(monkeypatch):
    mesh = holed_grid()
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
    validate(holed_grid(), "strict", select=["X601"])
    assert events == []
