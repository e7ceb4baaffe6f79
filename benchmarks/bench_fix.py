"""``fix`` against validation on one grid TIN with 1% defects (issue 19: fixed in less
than 5x the cost of validating it).

The mesh: a grid TIN of about ``--faces`` faces, then 1% defects spread over it by a
seeded choice: 0.4% of the faces reversed (M203/G405), 0.3% duplicated (S103), and
orphan nodes for 0.3% of the face count (S104). None of them makes a later check skip,
so the validation it is compared with does its full work. Timed, in one process, after
a warm-up on a small mesh with the numba kernels forced (so no compilation is timed):
``validate`` alone (twice, before and after the rest; the faster counts), and the fix
pipeline (validate before,
the repairs, validate after: what ``tinvalidate fix`` computes); writing the output
file is timed separately (text formatting, not repair). ``--cpu`` times process CPU
instead of wall time (steadier when other jobs share the cores). Run:

    MALLOC_TRIM_THRESHOLD_=68719476736 python benchmarks/bench_fix.py --faces 10000000
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def defective_grid(n_faces: int, seed: int = 19) -> tuple[np.ndarray, np.ndarray, dict]:
    from tinvalidate.triangulate import grid_faces

    side = int(np.sqrt(n_faces / 2)) + 1
    x = np.arange(side, dtype=float)
    xx, yy = np.meshgrid(x, x[::-1])
    z = np.sin(xx / 50) + np.cos(yy / 70)
    v = np.column_stack([xx.ravel(), yy.ravel(), z.ravel()])
    f = grid_faces((side, side), np.ones((side - 1, side - 1), bool)).astype(np.int64)
    rng = np.random.default_rng(seed)
    m = len(f)
    pick = rng.permutation(m)
    n_rev, n_dup, n_orph = int(0.004 * m), int(0.003 * m), int(0.003 * m)
    rev = pick[:n_rev]
    f[rev] = f[rev][:, [0, 2, 1]]
    dup = pick[n_rev:n_rev + n_dup]
    f = np.vstack([f, f[dup]])
    orph = np.column_stack([rng.uniform(0, side - 1, n_orph) + 0.5,
                            rng.uniform(0, side - 1, n_orph) + 0.25, np.zeros(n_orph)])
    v = np.vstack([v, orph])
    return v, f, {"reversed": n_rev, "duplicated": n_dup, "orphans": n_orph}


def run(n_faces: int, cpu: bool = False) -> dict:
    from tinvalidate import TriMesh
    from tinvalidate.commands.fix import worse_checks
    from tinvalidate.engine import validate
    from tinvalidate.fixer import ORDER, run_repairs
    from tinvalidate.io.writers import fort14_text
    from tinvalidate.rules import load_rules

    rs = load_rules("default")
    v, f, made = defective_grid(n_faces)
    mesh = TriMesh(v, f, coordinates="projected")
    clock = time.process_time if cpu else time.perf_counter
    t0 = clock()
    plain = validate(mesh, rs)
    t_validate = clock() - t0
    mesh = TriMesh(v, f, coordinates="projected")  # a fresh mesh: nothing cached
    t0 = clock()
    before = validate(mesh, rs)
    t1 = clock()
    passed = {c.code for c in before.all_checks() if c.status == "pass"}
    res = run_repairs(mesh, list(ORDER), rs.geometry, passed=passed)
    t2 = clock()
    after = validate(res.mesh, rs)
    t3 = clock()
    worse = worse_checks(before, after)
    t4 = clock()
    text = fort14_text(res.mesh)
    t_write = clock() - t4
    t5 = clock()  # validation once more: the smaller of the two is the reference
    validate(TriMesh(v, f, coordinates="projected"), rs)
    t_validate = min(t_validate, clock() - t5)
    counts = {r.code: r.count for r in res.repairs if r.applied}
    assert counts == {"S103": made["duplicated"], "M203": made["reversed"],
                      "S104": made["orphans"]}, counts
    assert after.ok and not worse and plain.verdict == "FAIL"
    t_fix = t3 - t0
    return {"clock": "process CPU time" if cpu else "wall time", "faces": len(f),
            "vertices": len(v), "defects": made,
            "validate_s": round(t_validate, 3), "fix_s": round(t_fix, 3),
            "fix_parts_s": {"validate_before": round(t1 - t0, 3),
                            "repairs": round(t2 - t1, 3),
                            "validate_after": round(t3 - t2, 3)},
            "ratio_fix_to_validate": round(t_fix / t_validate, 2),
            "write_fort14_s": round(t_write, 3), "fort14_bytes": len(text)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=int, default=10_000_000)
    ap.add_argument("--cpu", action="store_true", help="Time process CPU (all threads) "
                    "instead of wall time: steadier on a shared machine.")
    a = ap.parse_args()
    from tinvalidate import keep_freed_memory

    keep_freed_memory()  # as the command line does (README: Performance, Memory)
    os.environ["TINVALIDATE_NUMBA"] = "1"  # warm-up: imports, every numba kernel compiled
    run(20_000, a.cpu)
    del os.environ["TINVALIDATE_NUMBA"]
    print(json.dumps(run(a.faces, a.cpu), indent=2))


if __name__ == "__main__":
    main()
