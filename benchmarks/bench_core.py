"""Structure + manifold + topology layers at 10 million faces on a grid TIN and on the
coastal-like unstructured mesh of meshgen.py (random vertex order), beside pymeshlab and
trimesh on the same arrays, in one run, with the ratios (issue 16: core gate at real size).

The parent builds each mesh once and hands it to the children as ``.npy`` files (``--cache``
keeps them between runs: the unstructured one takes minutes to triangulate). Each tool runs
in its own subprocess (so peak memory is its own): one warm-up, then the median of
``--repeat`` runs, wall and CPU seconds. Run:
``MALLOC_MMAP_MAX_=0 python benchmarks/bench_core.py [--meshes grid,unstructured]``
(the malloc setting is printed; see ../shared/PERFORMANCE.md for why it matters here:
freed memory that glibc trims goes back to the host and costs 1.2-2.6 s per GiB when touched
again, so ``MALLOC_TRIM_THRESHOLD_=68719476736`` keeps it for the next run).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from meshgen import mesh_files


def ours(v, f):
    from tinvalidate import TriMesh, validate

    r = validate(TriMesh(v, f), rules={"select": ["S", "M", "T"]})
    assert r.ok, r.verdict
    return {"chi": r.mesh.chi, "timings": r.timings}


def pymeshlab_run(v, f):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(v, f.astype(np.int32)))
    out = ms.get_topological_measures()
    return {"edges": int(out["edges_number"])}


def trimesh_run(v, f):
    import trimesh

    m = trimesh.Trimesh(v, f, process=False)
    return {"euler": int(m.euler_number), "watertight": bool(m.is_watertight),
            "winding": bool(m.is_winding_consistent), "edges": len(m.edges_unique),
            "adjacency": len(m.face_adjacency)}


def ours_numpy(v, f):
    """The same layers with the optional numba kernels turned off."""
    os.environ["TINVALIDATE_NUMBA"] = "0"
    return ours(v, f)


TOOLS = {"tinvalidate": ours, "tinvalidate-numpy": ours_numpy, "pymeshlab": pymeshlab_run,
         "trimesh": trimesh_run}


def child(tool: str, vp: str, fp: str, repeat: int) -> None:
    v, f = np.load(vp), np.load(fp)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    fn = TOOLS[tool]
    fn(v, f)  # warm-up
    times, cpu, info = [], [], {}
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        info = fn(v, f)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"tool": tool, "median_s": statistics.median(times), "times": times,
                      "median_cpu_s": statistics.median(cpu), "cpu": cpu,
                      "peak_extra_gib": (peak - base) / 2**20, "peak_gib": peak / 2**20,
                      "faces": len(f), "info": info}))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=2000)
    ap.add_argument("--cols", type=int, default=2500)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tools", default=",".join(TOOLS))
    ap.add_argument("--meshes", default="grid,unstructured")
    ap.add_argument("--cache", help="folder keeping the meshes' .npy files between runs")
    ap.add_argument("--child", nargs=3, metavar=("TOOL", "VERTICES", "FACES"))
    a = ap.parse_args()
    if a.child:
        child(a.child[0], a.child[1], a.child[2], a.repeat)
        return
    print(f"{a.rows} x {a.cols} vertices; "
          f"MALLOC_MMAP_MAX_={os.environ.get('MALLOC_MMAP_MAX_', 'unset')}, "
          f"MALLOC_TRIM_THRESHOLD_={os.environ.get('MALLOC_TRIM_THRESHOLD_', 'unset')}; "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        for kind in a.meshes.split(","):
            vp, fp = mesh_files(kind, a.rows, a.cols, a.cache or tmp)
            run_mesh(kind, vp, fp, a)


def run_mesh(kind: str, vp: str, fp: str, a: argparse.Namespace) -> None:
    res = {}
    for tool in a.tools.split(","):
        p = subprocess.run([sys.executable, __file__, "--child", tool, vp, fp,
                            "--repeat", str(a.repeat)], capture_output=True, text=True)
        if p.returncode:
            print(f"{kind} {tool}: failed: {p.stderr.strip().splitlines()[-1:]}")
            continue
        res[tool] = json.loads(p.stdout.strip().splitlines()[-1])
        r = res[tool]
        print(f"{kind:<12} {tool:<17} {r['faces']:,} faces: median {r['median_s']:7.2f} s "
              f"wall, {r['median_cpu_s']:7.2f} s CPU; peak +{r['peak_extra_gib']:.2f} GiB "
              f"(process {r['peak_gib']:.2f} GiB)")
    if "tinvalidate" in res:
        t = res["tinvalidate"]
        per = {k: round(v, 3) for k, v in t["info"]["timings"].items()}
        print(f"{kind} tinvalidate per check (last run, wall): {per}")
        for peer in ("pymeshlab", "trimesh"):
            if peer in res:
                print(f"{kind} ratio {peer} / tinvalidate: "
                      f"{res[peer]['median_s'] / t['median_s']:.1f}x wall, "
                      f"{res[peer]['median_cpu_s'] / t['median_cpu_s']:.1f}x CPU")


if __name__ == "__main__":
    main()
