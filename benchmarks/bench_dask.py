"""The Dask engine on a large grid TIN written chunk by chunk to a zarr store (never whole
in memory), beside the in-memory engine on the same store (issue 20).

Checks: the partitioned ones (tinvalidate.dask_engine.partitioned.PARTITIONED: S101-S104,
S106, M201-M204, T301-T304, G401-G407; or --checks, e.g. without G4 for the structure and
topology alone) and the lower-star ECC at 401 thresholds, on both engines (the dask engine
computes the ECC in the same partition pass; the in-memory engine with filtration.ecc);
``same_report`` says whether the two reports are equal byte for byte (timings aside).
F5xx are not partitioned and not run. Reports wall time, faces/s,
CPU seconds (the workers' since their restart plus the driver's) and peak memory (the
driver's and each worker's ru_maxrss, MiB); the in-memory engine runs in its own subprocess
(its peak is its own) and only up to --memory-max faces. Run e.g.:

    nice -n 10 python benchmarks/bench_dask.py --faces 1e7 4e7 2e8 --workers 2 \
        --memory-limit 4GB --dir /tmp/bench-dask --scratch /tmp/bench-dask --delete
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def write_grid_store(out: Path, n_faces: float, chunk: int) -> tuple[int, int]:
    """A (nr x nc)-vertex grid TIN, about ``n_faces`` faces, written a band of rows at a time."""
    import zarr

    from tinvalidate.dask_engine.store import STORE_VERSION, _new_array

    nc = int(np.sqrt(n_faces / 2)) + 1
    nr = int(n_faces / (2 * (nc - 1))) + 1
    n_v, n_f = nr * nc, 2 * (nr - 1) * (nc - 1)
    g = zarr.open_group(str(out), mode="w")
    verts = _new_array(g, "vertices", n_v, 3, "float64", chunk)
    faces = _new_array(g, "faces", n_f, 3, "int64", chunk)
    rows = max(1, chunk // nc)  # vertex rows per band: one chunk of vertices
    for r0 in range(0, nr, rows):
        r = np.arange(r0, min(nr, r0 + rows))
        yy, xx = np.meshgrid(r.astype(float), np.arange(nc, dtype=float), indexing="ij")
        zz = np.sin(xx / 50.0) * np.cos(yy / 70.0) * 100.0
        verts[r0 * nc:(r[-1] + 1) * nc] = np.column_stack([xx.ravel(), yy.ravel(), zz.ravel()])
    cells = nc - 1
    for r0 in range(0, nr - 1, rows):
        r = np.arange(r0, min(nr - 1, r0 + rows))
        i = (r[:, None] * nc + np.arange(cells)[None, :]).ravel()
        tri = np.empty((2 * len(i), 3), np.int64)
        tri[0::2] = np.column_stack([i, i + 1, i + nc + 1])
        tri[1::2] = np.column_stack([i, i + nc + 1, i + nc])
        faces[2 * r0 * cells:2 * r0 * cells + len(tri)] = tri
    g.attrs.update({"tinvalidate_store": STORE_VERSION, "source": str(out), "format": "grid",
                    "sha256": None, "chunk": chunk, "coordinates": "projected", "crs": None,
                    "z": None, "not_carried": "(written by the benchmark)"})
    return n_v, n_f


def _maxrss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _cpu_s() -> float:
    """This process's CPU seconds (user + system): on a shared machine the honest cost."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


IN_MEMORY = """
import hashlib, json, resource, sys, time
import numpy as np
from tinvalidate import filtration as fl
from tinvalidate.dask_engine.partitioned import load_trimesh
from tinvalidate.engine import validate
t0 = time.perf_counter()
m = load_trimesh(sys.argv[1])
r = validate(m, select=sys.argv[2].split(","))
digest = hashlib.sha256(r.to_json(timings=False).encode()).hexdigest()
chi = fl.ecc(m, 401)
u = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"seconds": time.perf_counter() - t0, "ok": r.ok, "ecc_sum": int(chi.sum()),
                  "digest": digest,
                  "cpu_s": u.ru_utime + u.ru_stime, "peak_mib": u.ru_maxrss / 1024}))
"""


def _dask_run(client: Any, store: Path, n_f: int, checks: list[str],
              scratch: str | None) -> dict:
    """The dask engine on ``store`` with fresh workers (each size's peak is its own)."""
    from tinvalidate.dask_engine.partitioned import compute_partitions, validate_store

    client.restart()
    t0, c0 = time.perf_counter(), _cpu_s()
    parts = compute_partitions(client, str(store), scratch=scratch, thresholds=401)
    rep = validate_store(client, str(store), "default", select=checks, parts=parts,
                         scratch=scratch)
    wall = time.perf_counter() - t0
    peaks = sorted(client.run(_maxrss_mib).values())
    cpu = sum(client.run(_cpu_s).values()) + _cpu_s() - c0
    return {"dask_s": round(wall, 1), "dask_faces_per_s": round(n_f / wall),
            "dask_cpu_s": round(cpu, 1), "worker_peak_mib": [round(p) for p in peaks],
            "driver_peak_mib": round(_maxrss_mib()), "ok": rep.ok,
            "ecc_sum": int(parts["ecc"][1].sum()),
            "digest": hashlib.sha256(rep.to_json(timings=False).encode()).hexdigest(),
            "load_avg": [round(x, 1) for x in os.getloadavg()]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--faces", type=float, nargs="+", default=[2e6])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory-limit", default="3GB")
    ap.add_argument("--chunk", type=int, default=1 << 21)
    ap.add_argument("--memory-max", type=float, default=40e6)
    ap.add_argument("--dir", default="/tmp/tinvalidate-bench-dask")
    ap.add_argument("--reuse", action="store_true", help="keep a store written before")
    ap.add_argument("--scratch", default=None,
                    help="shuffle the faces through this directory (shared by the workers)")
    ap.add_argument("--delete", action="store_true", help="delete each store after its run")
    ap.add_argument("--memory-only", action="store_true",
                    help="only the in-memory engine (on the store written here)")
    ap.add_argument("--checks", default=None,
                    help="comma-separated codes (default: every partitioned check)")
    a = ap.parse_args()

    from tinvalidate.dask_engine.cluster import client_for
    from tinvalidate.dask_engine.partitioned import PARTITIONED

    checks = a.checks.split(",") if a.checks else list(PARTITIONED)
    Path(a.dir).mkdir(parents=True, exist_ok=True)
    rows = []
    with client_for(workers=a.workers, memory_limit=a.memory_limit) as client:
        for n in a.faces:
            store = Path(a.dir) / f"grid-{int(n)}.zarr"
            t0 = time.perf_counter()
            if a.reuse and store.is_dir():
                import zarr

                g = zarr.open_group(str(store), mode="r")
                n_v, n_f = int(g["vertices"].shape[0]), int(g["faces"].shape[0])
            else:
                n_v, n_f = write_grid_store(store, n, a.chunk)
            t_write = time.perf_counter() - t0
            row: dict = {"faces": n_f, "vertices": n_v, "write_s": round(t_write, 1)}
            if not a.memory_only:
                row.update(_dask_run(client, store, n_f, checks, a.scratch))
            if n_f <= a.memory_max:
                out = subprocess.run([sys.executable, "-c", IN_MEMORY, str(store),
                                      ",".join(checks)],
                                     capture_output=True, text=True, check=True)
                mem = json.loads(out.stdout.strip().splitlines()[-1])
                row.update({"memory_s": round(mem["seconds"], 1),
                            "memory_faces_per_s": round(n_f / mem["seconds"]),
                            "memory_peak_mib": round(mem["peak_mib"]), "memory_ok": mem["ok"],
                            "memory_cpu_s": round(mem["cpu_s"], 1),
                            "memory_ecc_sum": mem["ecc_sum"]})
                if "digest" in row:
                    row["same_report"] = row.pop("digest") == mem["digest"]
            print(json.dumps(row), flush=True)
            rows.append(row)
            if a.delete:
                shutil.rmtree(store, ignore_errors=True)
    print(f"checks: {', '.join(checks)} and the ECC (401 thresholds); {a.workers} "
          f"workers, memory limit "
          f"{a.memory_limit} each, chunks of {a.chunk} rows")


if __name__ == "__main__":
    main()
