"""benchmarks/bench_scaling.py runs end to end at a few thousand faces and prints what its
docstring promises (so the script cannot rot): a line per size and layer whose s/Mface is its
seconds over its millions of faces, and a ratio line per layer, flagged over the tolerance."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest
from conftest import ROOT

BENCH = ROOT / "benchmarks"
sys.path.insert(0, str(BENCH))
import bench_scaling  # noqa: E402

LINE = re.compile(r"^grid ([\d,]+) faces (\w+): CPU ([\d.]+) s, wall ([\d.]+) s; "
                  r"([\d.]+) CPU s/Mface, ([\d.]+) wall s/Mface \(load [\d.]+\)$")
RATIO = re.compile(r"^ratio grid (\w+) ([\d,]+)/([\d,]+) faces: CPU ([\d.]+|inf), "
                   r"wall ([\d.]+|inf)( OVER 0.0)?$")


def test_sizes_and_grid_shape():
    assert [bench_scaling.parse_size(s) for s in ("1M", "4m", "3k", "1e6", "2500")] == [
        1_000_000, 4_000_000, 3000, 1_000_000, 2500]
    with pytest.raises(Exception, match="not a size"):
        bench_scaling.parse_size("ten")
    rows, cols = bench_scaling.mesh_shape(10_000_000)
    assert (rows, cols) == (2001, 2501)  # 2 * 2000 * 2500 faces exactly


def test_ratio_flags_only_layers_over_the_tolerance(capsys):
    per = {"S": [(1_000_000, 0.10, 0.2), (4_000_000, 0.12, 0.2)],  # 1.2: within 1.25
           "M": [(1_000_000, 0.10, 0.2), (4_000_000, 0.13, 0.2)],  # 1.3: over
           "T": [(1_000_000, 0.10, 0.2)]}  # one size: no ratio
    assert bench_scaling.report_ratios("grid", per, 1.25) == 1
    out = capsys.readouterr().out.splitlines()
    assert out == ["ratio grid S 4,000,000/1,000,000 faces: CPU 1.20, wall 1.00",
                   "ratio grid M 4,000,000/1,000,000 faces: CPU 1.30, wall 1.00 OVER 1.25"]


def test_runs_at_tiny_sizes_and_its_output_parses():
    env = dict(os.environ, TINVALIDATE_NUMBA="0")  # no numba cache load in the children
    p = subprocess.run([sys.executable, str(BENCH / "bench_scaling.py"), "--sizes", "2k,6k",
                        "--repeat", "1", "--tolerance", "0"], capture_output=True, text=True,
                       env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].startswith("sizes [2000, 6000]; median of 1") and "TINVALIDATE_NUMBA=0" \
        in lines[0]
    rows = [m.groups() for m in map(LINE.match, lines) if m]  # 2*28*36 and 2*49*61 faces
    assert [(r[0], r[1]) for r in rows] == [(f, layer) for f in ("2,016", "5,978")
                                            for layer in bench_scaling.LAYERS]
    for faces, _, cpu, wall, cpu_pm, wall_pm in rows:
        mf = int(faces.replace(",", "")) / 1e6
        assert float(cpu_pm) == pytest.approx(float(cpu) / mf, abs=0.0005 / mf + 1e-4)
        assert float(wall_pm) == pytest.approx(float(wall) / mf, abs=0.0005 / mf + 1e-4)
    ratios = [m.groups() for m in map(RATIO.match, lines) if m]
    assert [r[0] for r in ratios] == list(bench_scaling.LAYERS)
    assert all(r[1:3] == ("5,978", "2,016") and r[5] for r in ratios)  # all over 0
    assert lines[-1] == "layers over the tolerance 0.0: 7"
    assert len(lines) == 1 + len(rows) + len(ratios) + 1  # nothing failed or unparsed
