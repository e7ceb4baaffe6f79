"""Fill numba's on-disk cache once, after installing (``python -m tinvalidate.warm``).

The numba kernels compile on first use, which costs seconds, so a run on a cold cache keeps
mid-size meshes on numpy and pandas (the first run after install costs about a warm run,
issue 22) and only large ones compile. Running this once - at install time, in a container
build or a CI cache step - compiles every kernel for the one argument type each is called
with, so later runs of any size use them. ``io`` compiles the reader's tokenizer only, ``all``
(the default) also the topology, geometry, readiness, flip and repair kernels, by validating
small meshes, clean and broken, and repairing a broken one, with the kernels forced on.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path


def _io(d: Path) -> None:
    from .io import _text, _tokenize, read_mesh

    p = d / "warm.14"
    p.write_text("warm\n2 4\n1 0 0 1.5\n2 1 0 2.5\n3 1 1 1e-3\n4 0 1 2D0\n1 3 1 2 3\n"
                 "2 3 1 3 4\n0\n0\n0\n0\n", encoding="ascii")
    q = d / "warm.2dm"
    q.write_text("MESH2D\nE3T 1 1 2 3 1\nND 1 0 0 1\nND 2 1 0 1\nND 3 0 1 1.5\n",
                 encoding="ascii")
    saved = _text.COMPILED_MIN_LINES, _text.COMPILED_MIN_BYTES
    _text.COMPILED_MIN_LINES = _text.COMPILED_MIN_BYTES = 0
    try:
        for path in (p, q):
            read_mesh(path)
    finally:
        _text.COMPILED_MIN_LINES, _text.COMPILED_MIN_BYTES = saved
    assert _tokenize.HAVE_NUMBA


def _kernels() -> None:
    import numpy as np

    from . import TriMesh, validate
    from .triangulate import grid_tin

    rng = np.random.default_rng(0)
    depth = 5.0 + np.abs(rng.normal(size=(12, 14)).cumsum(axis=1))
    v, f = grid_tin(-depth, np.arange(14) * 30.0 + 5e5, 4.5e6 - np.arange(12) * 30.0,
                    "main")
    mesh = TriMesh(v, f, coordinates="projected")
    for rules in ("strict", "adcirc"):
        validate(mesh, rules)
    # every R8xx; on coordinates float32 moves (R806's rounding groups), R806 alone (its
    # own candidate search) and on longitude/latitude
    odd = v + np.column_stack([rng.random((len(v), 2)) * 1e-3, np.zeros(len(v))])
    lonlat = v * [1e-4, 1e-4, 1.0] - [120.0, 420.0, 0.0]
    for m in (mesh, TriMesh(odd, f, coordinates="projected"),
              TriMesh(lonlat, f, coordinates="geographic")):
        validate(m, "adcirc", select=["S", "M", "T", "G", "B", "R"], dt=1.0)
        validate(m, "adcirc", select=["R806"])
    # a broken copy (a fin, a reversed face): the kernels that locate edge findings
    bad = np.concatenate([f, [[f[5, 0], f[5, 1], len(v)]]])
    bad[9] = bad[9, ::-1]
    broken = TriMesh(np.concatenate([v, v[:1] + np.array([7.0, 3.0, 0.0])]), bad,
                     coordinates="projected")
    validate(broken, "default")
    from .fixer import resolve_codes, run_repairs
    from .rules import load_rules

    run_repairs(broken, resolve_codes(None), load_rules("default").geometry)  # fix's kernels
    # a mesh this small takes the renumbered path (its locality measure is above 0.01), a
    # large well-ordered one the plain kernels (``_fast._links`` ...): compile those too
    saved = os.environ.get("TINVALIDATE_RENUMBER")
    os.environ["TINVALIDATE_RENUMBER"] = "0"
    try:
        validate(mesh, "default")
        validate(broken, "default")
        validate(mesh, "default", select=["S"])  # S103 without the fans pass
    finally:
        if saved is None:
            del os.environ["TINVALIDATE_RENUMBER"]
        else:
            os.environ["TINVALIDATE_RENUMBER"] = saved
    from .geometry.summary import smallest, summarize

    # the fused statistics passes and the smallest-k scan run from 65,537 values only: not
    # on the meshes above
    for dtype in (np.float32, np.float64):
        values = np.linspace(0.0, 1.0, 70_000, dtype=dtype)
        summarize(values)
        smallest(values, 10)


def main(argv: list[str] | None = None) -> int:
    parts = (argv if argv is not None else sys.argv[1:]) or ["all"]
    from ._fast import HAVE_NUMBA

    if not HAVE_NUMBA:
        print("numba is not installed (pip install 'tinvalidate[fast]'): nothing to compile")
        return 0
    os.environ["TINVALIDATE_NUMBA"] = "1"
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        _io(Path(d))
    if "all" in parts:
        _kernels()
    print(f"numba cache filled ({', '.join(parts)}) in {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
