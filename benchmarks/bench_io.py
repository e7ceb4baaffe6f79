"""Reader speed on a 1-million-node fort.14 (and the same mesh as .2dm), beside
``np.loadtxt`` on the node table alone as the "loadtxt-class" yardstick (issue: formats).

Writes the files with tinvalidate's writers into a temporary folder (write time printed
too), then reads each ``--repeat`` times in this process and prints the median, the peak
RSS growth and the throughput. Also times the fail-fast path (2e9 declared elements in a
tiny file). The compiled tokenizer (numba, ``tinvalidate[fast]``), pandas' C tokenizer and
the numpy fallback (``TINVALIDATE_FAST_READ=0``) alternate in the same run. Run:
``python benchmarks/bench_io.py [--nodes 1000000] [--mesh grid|unstructured]``
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def build(n_nodes: int):
    from tinvalidate import TriMesh
    from tinvalidate.boundaries import BoundaryDeclarations, BoundarySegment
    from tinvalidate.triangulate import grid_faces

    side = round(float(np.sqrt(n_nodes)))
    x, y = np.meshgrid(np.linspace(-80, -70, side), np.linspace(30, 40, side)[::-1])
    v = np.column_stack([x.ravel(), y.ravel(), 5 + np.sin(x.ravel()) * 3])
    f = grid_faces((side, side), np.ones((side - 1, side - 1), bool))
    idx = np.arange(side * side).reshape(side, side)
    east = idx[:, -1][::-1]  # south to north
    ring = np.concatenate([idx[0, ::-1], idx[1:, 0], idx[-1, 1:]])  # north, west, south
    open_ = BoundarySegment("open", 1, None, east, 0)
    land = BoundarySegment("land", 1, 20, ring, 0)
    decl = BoundaryDeclarations([open_], [land], len(east), len(ring), 0, 0)
    return TriMesh(v, f, boundaries=decl)


def islands(side: int, n_holes: int):
    """A grid with ``n_holes`` single-cell holes, half declared as islands (IBTYPE 21), half
    as closed mainland rings (IBTYPE 20, classified by point-in-polygon)."""
    from tinvalidate import TriMesh
    from tinvalidate.boundaries import BoundaryDeclarations, BoundarySegment
    from tinvalidate.triangulate import grid_faces

    x, y = np.meshgrid(np.arange(side, dtype=float), np.arange(side, dtype=float)[::-1])
    v = np.column_stack([x.ravel(), y.ravel(), np.zeros(side * side)])
    k = int(np.ceil(np.sqrt(n_holes)))
    step = (side - 2) // (k + 1)
    rows = cols = 1 + step * np.arange(1, k + 1)
    cells = np.array([(r, c) for r in rows for c in cols][:n_holes])
    valid = np.ones((side - 1, side - 1), bool)
    valid[cells[:, 0], cells[:, 1]] = False
    f = grid_faces((side, side), np.ones((side - 1, side - 1), bool))
    f = f[np.repeat(valid.ravel(), 2)]
    idx = np.arange(side * side).reshape(side, side)
    ring = np.concatenate([idx[0, ::-1], idx[1:, 0], idx[-1, 1:], idx[-2:0:-1, -1]])
    segs = [BoundarySegment("land", 1, 20, np.append(ring, ring[0]), 0)]
    for j, (r, c) in enumerate(cells):
        hole = np.array([idx[r, c], idx[r + 1, c], idx[r + 1, c + 1], idx[r, c + 1]])
        segs.append(BoundarySegment("land", j + 2, 21 if j % 2 else 20,
                                    hole if j % 2 else np.append(hole, hole[0]), 0))
    decl = BoundaryDeclarations([], segs, 0, sum(len(s.nodes) for s in segs), 0, 0)
    return TriMesh(v, f, boundaries=decl)


# the compiled tokenizer (numba), pandas' C tokenizer (the fast path before it), and the
# numpy byte-mask fallback: (name, TINVALIDATE_FAST_READ, compiled tokenizer on)
PATHS = (("compiled", "1", True), ("pandas", "1", False), ("fallback", "0", False))


def timed(fn, repeat: int) -> tuple[float, float, object]:
    """Median wall and CPU seconds (CPU is what the reader costs on a busy machine)."""
    ts, cs, out = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    return statistics.median(ts), statistics.median(cs), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mesh", choices=["grid", "unstructured"], default="grid")
    a = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)
    from tinvalidate.io import read_mesh
    from tinvalidate.io.writers import write_2dm, write_fort14

    if a.mesh == "grid":
        mesh = build(a.nodes)
    else:  # the coastal-like generator of meshgen.py, random vertex order, 12 digits
        from meshgen import unstructured

        from tinvalidate import TriMesh

        v, f = unstructured(a.nodes)
        mesh = TriMesh(np.round(v, 4), f)
    print(f"load average at start: {os.getloadavg()[0]:.1f} (2 cores)")
    print(f"mesh: {mesh.n_vertices:,} nodes, {mesh.n_faces:,} elements")
    with tempfile.TemporaryDirectory() as d:
        p14, p2dm = Path(d) / "fort.14", Path(d) / "mesh.2dm"
        t0 = time.perf_counter()
        write_fort14(mesh, p14)
        print(f"write fort.14: {time.perf_counter() - t0:.2f} s "
              f"({p14.stat().st_size / 1e6:.0f} MB)")
        t0 = time.perf_counter()
        write_2dm(mesh, p2dm)
        print(f"write .2dm:    {time.perf_counter() - t0:.2f} s "
              f"({p2dm.stat().st_size / 1e6:.0f} MB)")
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        from tinvalidate.io import _text

        lines_min, bytes_min = _text.COMPILED_MIN_LINES, _text.COMPILED_MIN_BYTES
        read_mesh(p14)  # warm-up: imports (numba, pandas) and page cache
        _text.COMPILED_MIN_LINES = 1 << 62
        read_mesh(p14)
        _text.COMPILED_MIN_LINES = lines_min
        for name, p in (("fort.14", p14), (".2dm", p2dm)):
            mb = p.stat().st_size / 1e6
            runs: dict[str, list[tuple[float, float]]] = {k: [] for k, _, _ in PATHS}
            for _ in range(a.repeat):  # the paths alternate, so load hits all alike
                for path_name, env, compiled in PATHS:
                    os.environ["TINVALIDATE_FAST_READ"] = env
                    _text.COMPILED_MIN_LINES = lines_min if compiled else 1 << 62
                    _text.COMPILED_MIN_BYTES = bytes_min if compiled else 1 << 62
                    t, c, m = timed(lambda p=p: read_mesh(p), 1)
                    runs[path_name].append((t, c))
                    assert np.array_equal(m.faces, mesh.faces)
                    assert np.array_equal(m.vertices[:, :2], mesh.vertices[:, :2])
            os.environ.pop("TINVALIDATE_FAST_READ")
            for path_name, tc in runs.items():
                t = statistics.median(x[0] for x in tc)
                c = statistics.median(x[1] for x in tc)
                print(f"read {name:8s} {path_name:8s} {t:6.2f} s wall ({mb / t:4.0f} MB/s), "
                      f"{c:6.2f} s CPU ({mb / c:4.0f} MB/s), median of {a.repeat}")
        rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(f"peak RSS growth while reading: {(rss1 - rss0) / 1024:.0f} MB")
        n = mesh.n_vertices
        t, c, _ = timed(lambda: np.loadtxt(p14, skiprows=2, max_rows=n, comments="!"), 1)
        print(f"np.loadtxt, node table only: {t:.2f} s wall, {c:.2f} s CPU (yardstick)")
        from tinvalidate.boundaries import expectation_from_boundaries
        from tinvalidate.engine import validate

        isl = islands(1000, 2000)
        t, c, exp = timed(lambda: expectation_from_boundaries(isl), 1)
        print(f"expectation from 2,001 declared rings (1,000 by point-in-polygon) on "
              f"{isl.n_vertices:,} nodes: {t:.2f} s wall, {c:.2f} s CPU -> {exp}")
        t, c, rep = timed(lambda: validate(isl, "strict", select=["B"]), 1)
        print(f"B701-B706 on it: {t:.2f} s wall, {c:.2f} s CPU; "
              f"{rep.verdict}, B timings {dict(list(rep.timings.items())[:8])}")
        tiny = Path(d) / "huge.14"
        tiny.write_text("huge\n2000000000 1500000000\n1 0 0 0\n")
        from tinvalidate.errors import InputError

        t0 = time.perf_counter()
        try:
            read_mesh(tiny)
        except InputError as exc:
            print(f"fail-fast on 2e9 declared elements: {1e3 * (time.perf_counter() - t0):.2f}"
                  f" ms: {exc.one_line()}")


if __name__ == "__main__":
    main()
