"""A strict run beside a default run on the coastal-like unstructured mesh of meshgen.py
(issue 16: strict at real size), end to end through the command line.

Writes the mesh as a fort.14 (random vertex order), then runs
``python -m tinvalidate run FILE --rules default|strict -q -o report.json`` in fresh
processes, the two rule sets alternating, ``--repeat`` times each, and prints the median
wall and CPU seconds and peak RSS of each (everything included: imports, reading, every
check, the report), the slowest checks from the report's timings, and the strict/default
ratio, and the verdict line of the last strict run (it says when the strict set was not run
in full) with the checks that did not run. ``--cache DIR`` takes the unstructured mesh from
(or builds it into) that folder as bench_core and bench_readiness do (``--vertices 5000000
--cache /tmp/order/cache``: the shared 10M-face mesh). ``--base TREE`` adds a third run to
each round, strict from another source tree (``git archive COMMIT | tar -x -C TREE``, put
first on ``PYTHONPATH``; warm its numba cache first, ``python -m tinvalidate.warm``), and
prints this tree's strict over it pair by pair. ``--boundaries`` gives the fort.14
meshgen's boundary section (an open and a mainland boundary, as a coastal grid declares), so
the boundary layer runs as on a real grid; ``--rules A,B`` compares two other rule sets
(``default,coastal``; every "strict" above is then B).
Run: ``python benchmarks/bench_strict.py [--vertices 50000] [--repeat 3] [--cache DIR]
[--base TREE] [--boundaries] [--rules default,strict]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
from meshgen import mesh_files, unstructured, write_fort14

ROOT = Path(__file__).resolve().parent.parent
LAST_LINE: dict[str, str] = {}


def _subreaper() -> None:
    """Make this process the reaper of its orphaned descendants (Linux): the cross-checks'
    forkserver outlives the run by a moment and is nobody's child then, so without this its
    children's CPU would be missing from the figures."""
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER


def fresh(argv: list[str], tree: str | None = None) -> tuple[float, float, float]:
    """(wall s, CPU s, peak RSS GiB) of one ``python -m tinvalidate ARGV`` process and all
    its descendants (CPU: their user + system seconds; peak: the largest single one);
    ``tree``: the tinvalidate of that source tree."""
    env = None
    if tree is not None:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [tree, *filter(None, [os.environ.get("PYTHONPATH")])]))
    t0 = time.perf_counter()
    # run in the tree: ``-m`` puts the working directory first on sys.path, before
    # PYTHONPATH, so from this repository's root every run would be this tree's
    p = subprocess.Popen([sys.executable, "-m", "tinvalidate", *argv], env=env,
                         cwd=tree or ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) not in (0, 1):
        raise RuntimeError(f"tinvalidate {' '.join(argv)} exited {status}")
    LAST_LINE["last"] = out.strip()
    cpu, peak = ru.ru_utime + ru.ru_stime, ru.ru_maxrss
    while True:  # descendants the run left behind (reparented here by _subreaper)
        try:
            _, _, orphan = os.wait4(-1, 0)
        except ChildProcessError:
            break
        cpu += orphan.ru_utime + orphan.ru_stime
        peak = max(peak, orphan.ru_maxrss)
    return wall, cpu, peak / 2**20


def mesh(n_vertices: int, cache: str | None) -> tuple[np.ndarray, np.ndarray]:
    """meshgen's unstructured mesh, from ``cache`` when given (as bench_readiness takes it)."""
    if cache is None:
        return unstructured(n_vertices)
    rows, cols = (2000, n_vertices // 2000) if n_vertices % 2000 == 0 else (1, n_vertices)
    vp, fp = mesh_files("unstructured", rows, cols, cache)
    return np.load(vp), np.load(fp)


def write_mesh(path: Path, a: argparse.Namespace) -> tuple[int, int, int]:
    """(vertices, faces, bytes) of the fort.14 written to ``path`` by a child process, so
    this one stays small: Linux carries a process's peak RSS across ``exec``, so every run
    this process starts would report at least the RSS this process had when it started it
    (2.8 GiB after writing the 10M-face file here, which every run's peak then showed)."""
    argv = [sys.executable, __file__, "--write-only", str(path), "--vertices",
            str(a.vertices)] + (["--cache", a.cache] if a.cache else []) + (
            ["--boundaries"] if a.boundaries else [])
    out = subprocess.run(argv, check=True, capture_output=True, text=True).stdout.split()
    nv, nf, size = (int(x) for x in out[-3:])
    return nv, nf, size


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vertices", type=int, default=50_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cache", help="folder keeping the unstructured mesh between runs")
    ap.add_argument("--base", metavar="TREE",
                    help="also run strict from this source tree, paired with this one's")
    ap.add_argument("--boundaries", action="store_true",
                    help="give the fort.14 meshgen's boundary section (an open and a mainland "
                         "boundary), so the boundary layer runs as on a real coastal grid")
    ap.add_argument("--rules", default="default,strict",
                    help="the two rule sets to compare, base first (default: default,strict)")
    ap.add_argument("--timings", type=float, metavar="S",
                    help="also print every timing of the last strict report above S seconds")
    ap.add_argument("--write-only", metavar="PATH", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.write_only:  # the child of write_mesh
        v, f = mesh(a.vertices, a.cache)
        print(len(v), len(f), write_fort14(a.write_only, v, f, boundaries=a.boundaries))
        return
    _subreaper()
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "coastal.14"
        nv, nf, size = write_mesh(path, a)
        print(f"mesh: {nv:,} vertices, {nf:,} faces, {size / 1e6:.1f} MB fort.14; "
              f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        base, other = a.rules.split(",")
        runs: dict[str, list[tuple[float, float, float]]] = {base: [], other: []}
        if a.base:
            runs[f"base {other}"] = []
        timings: dict[str, dict[str, float]] = {}
        skipped: dict[str, dict[str, str]] = {}
        for _ in range(a.repeat):
            for rules in runs:
                out = Path(d) / f"{rules.replace(' ', '-')}.json"
                runs[rules].append(fresh(["run", str(path), "--rules", rules.split()[-1],
                                          "-q", "-o", str(out)],
                                         a.base if rules == f"base {other}" else None))
                LAST_LINE[rules] = LAST_LINE.pop("last")
                report = json.loads(out.read_text())
                timings[rules] = report["timings"]
                skipped[rules] = {c["code"]: c["reason"] for layer in report["layers"]
                                  for c in layer["checks"] if c["status"] == "skipped"}
    med, cpu = {}, {}
    for rules, rs in runs.items():
        med[rules] = statistics.median(r[0] for r in rs)
        cpu[rules] = statistics.median(r[1] for r in rs)
        slow = sorted(((k, s) for k, s in timings[rules].items() if k != "total"),
                      key=lambda kv: -kv[1])[:5]
        print(f"{rules:<8} wall {med[rules]:7.2f} s  CPU "
              f"{statistics.median(r[1] for r in rs):7.2f} s  peak RSS "
              f"{statistics.median(r[2] for r in rs):.2f} GiB  (median of {a.repeat}); "
              f"slowest: {', '.join(f'{k} {s:.2f} s' for k, s in slow)}")
    print(f"{other} / {base}: {med[other] / med[base]:.1f}x wall, "
          f"{cpu[other] / cpu[base]:.1f}x CPU")
    if a.base:
        pairs = list(zip(runs[other], runs[f"base {other}"], strict=True))
        print(f"{other} / base {other}, pair by pair: wall "
              + ", ".join(f"{n[0] / b[0]:.2f}" for n, b in pairs) + "; CPU "
              + ", ".join(f"{n[1] / b[1]:.2f}" for n, b in pairs))
    print(f"{other} verdict line: {LAST_LINE[other]}")
    if a.timings is not None:
        print(f"{other} timings: " + ", ".join(
            f"{k} {s:.2f}" for k, s in timings[other].items() if s > a.timings))
    for code, why in skipped[other].items():
        print(f"{other} skipped {code}: {why}")


if __name__ == "__main__":
    main()
