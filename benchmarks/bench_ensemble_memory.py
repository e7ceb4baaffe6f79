"""F501 alone at real size: is the points ensemble run or skipped, how long it takes, and
how much memory it touches against the estimate its guard uses (issue 16: "the points
ensemble never skipped below 40M faces").

Builds a grid TIN (``--mesh grid``, seconds) or the coastal-like unstructured mesh of
``bench_ensemble.py`` (``--mesh unstructured``, Triangle: minutes at 40M faces) of about
``--faces`` faces, then runs the strict rules with only F501 selected, in this fresh
process, and prints F501's status and message, its time, and the process's RSS and the
machine's MemAvailable when the mesh was built, at the guard and at the end (peak RSS over
the mesh = what the ensemble and its prerequisites touched). ``--ignore-guard`` runs the
ensemble even where the estimate does not fit (to measure what it needs; the guard's
figures are printed either way). Run:
``python benchmarks/bench_ensemble_memory.py --mesh grid --faces 4e7``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def status(tag: str) -> None:
    from tinvalidate import alternatives as alt

    got = {}
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(("VmRSS", "VmHWM")):
                key, value = line.split(":")
                got[key] = int(value.split()[0]) / 2**20
    avail = alt.memory_available()
    print(f"  [{tag}] RSS {got.get('VmRSS', 0):.2f} GiB, peak {got.get('VmHWM', 0):.2f} GiB, "
          f"MemAvailable {avail / 2**30 if avail else float('nan'):.2f} GiB", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", choices=["grid", "unstructured"], default="grid")
    ap.add_argument("--faces", type=float, default=4e7)
    ap.add_argument("--ignore-guard", action="store_true")
    ap.add_argument("--whole", action="store_true",
                    help="the whole strict rule set, not F501 alone (what a full run holds "
                    "when F501's guard asks)")
    a = ap.parse_args()
    from tinvalidate import TriMesh, keep_freed_memory
    from tinvalidate import alternatives as alt
    from tinvalidate._memory import heap_free
    from tinvalidate.engine import validate

    keep_freed_memory()  # as the command line does
    t = time.perf_counter()
    if a.mesh == "grid":
        from meshgen import grid

        nc = round((a.faces / 2 * 1.25) ** 0.5) + 1
        nr = round(a.faces / 2 / (nc - 1)) + 1
        v, f = grid(nr, nc)
        mesh = TriMesh(v, f, coordinates="projected")
    else:
        from bench_ensemble import unstructured

        mesh, _ = unstructured(a.faces)
    print(f"{a.mesh}: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces, built in "
          f"{time.perf_counter() - t:.1f} s", flush=True)
    status("mesh built")
    estimate = alt.memory_needed

    def guard(n_vertices: int) -> int:
        need = estimate(n_vertices)
        avail = alt.memory_available()
        print(f"  guard: estimate {need / 2**30:.2f} GiB, available "
              f"{avail / 2**30 if avail else float('nan'):.2f} GiB + "
              f"{heap_free() / 2**30:.2f} GiB freed inside this process"
              + (" (ignored)" if a.ignore_guard else ""), flush=True)
        status("at the guard")
        return 0 if a.ignore_guard else need

    alt.memory_needed = guard
    t = time.perf_counter()
    rep = validate(mesh, "strict", select=None if a.whole else ["F501"])
    wall = time.perf_counter() - t
    f501 = next(c for layer in rep.layers for c in layer.checks if c.code == "F501")
    print(f"F501 {f501.status} in {rep.timings.get('F501', float('nan')):.1f} s (run "
          f"{wall:.1f} s): {f501.message}", flush=True)
    if a.whole:
        print("  " + ", ".join(f"{c.code} {c.status} {rep.timings.get(c.code, 0):.1f} s"
                               for layer in rep.layers for c in layer.checks), flush=True)
    status("end")


if __name__ == "__main__":
    main()
