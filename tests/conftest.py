"""Shared test helpers: tiny hand-made meshes and the CLI entry point."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"


def run_cli(*args: str, cwd: Path | None = None, input: str | None = None):
    """Run the real entry point in a subprocess: (exit code, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "tinvalidate", *args], capture_output=True,
                       text=True, cwd=cwd, input=input, timeout=600)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture
def realdata() -> Path:
    if not REALDATA.is_dir():
        pytest.skip(f"real ADCIRC grids not found at {REALDATA}")
    return REALDATA


def grid_mesh(nr: int, nc: int, rule: str = "main"):
    from tinvalidate import TriMesh
    from tinvalidate.triangulate import grid_tin

    z = np.arange(nr * nc, dtype=float).reshape(nr, nc) % 7
    v, f = grid_tin(z, np.arange(nc, dtype=float), np.arange(nr, dtype=float)[::-1], rule)
    return TriMesh(v, f)
