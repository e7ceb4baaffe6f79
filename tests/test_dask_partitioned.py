"""One mesh in a chunked store (``tinvalidate convert``), checked partition by partition on
a LocalCluster (2 workers in this process, one cluster for the module): the store holds the
reader's arrays exactly (fort.14 streamed), and with chunks small enough that every mesh is
split into many partitions the report equals the in-memory engine's byte for byte (timings
aside) on every readable fixture and every ../shared/realdata grid."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("distributed")
pytest.importorskip("zarr")

from tinvalidate import filtration as fl
from tinvalidate.cli import main
from tinvalidate.dask_engine.partitioned import (
    PARTITIONED,
    compute_partitions,
    load_trimesh,
    validate_store,
)
from tinvalidate.dask_engine.store import convert, open_store
from tinvalidate.engine import validate
from tinvalidate.errors import InputError
from tinvalidate.io import read_mesh
from tinvalidate.mesh import TriMesh

ROOT = Path(__file__).resolve().parents[1]
FIX = ROOT / "fixtures"
REAL = ROOT.parent / "shared" / "realdata"


def _meshes() -> list[Path]:
    entries = yaml.safe_load((FIX / "manifest.yaml").read_text(encoding="utf-8"))["fixtures"]
    out = sorted(FIX / n for n, e in entries.items() if "read_error" not in e)
    if REAL.is_dir():
        out += sorted(p for p in REAL.glob("*") if p.suffix in (".14", ".msh"))
    return out


@pytest.fixture(scope="module")
def client():
    from tinvalidate.dask_engine.cluster import client_for

    with client_for(workers=2, processes=False) as c:
        yield c


def _bare(mesh: TriMesh) -> TriMesh:
    """The reader's mesh without what a store does not carry (the file's line numbers, a
    source raster, the reader's informational extras)."""
    return TriMesh(mesh.vertices, mesh.faces, mesh.vertex_labels, mesh.face_labels,
                   mesh.source, mesh.format, mesh.coordinates, mesh.crs,
                   elevation=mesh.elevation, boundaries=mesh.boundaries,
                   boundary_lines=mesh.boundary_lines, nodestrings=mesh.nodestrings,
                   expected_topology=mesh.expected_topology, labels=mesh.labels,
                   title=mesh.title, coordinate_evidence=mesh.coordinate_evidence,
                   gmsh_groups=mesh.gmsh_groups)


def _store(tmp_path: Path, path: Path, n_faces: int) -> tuple[Path, int]:
    chunk = max(1, n_faces // 9)  # at least 9 face chunks, V / chunk vertex partitions
    out = tmp_path / (path.name + ".zarr")
    convert(str(path), out, chunk)
    return out, chunk


@pytest.mark.parametrize("path", _meshes(), ids=lambda p: p.name)
def test_partitioned_report_equals_in_memory(client, tmp_path, path):
    mesh = read_mesh(str(path))
    store, chunk = _store(tmp_path, path, mesh.n_faces)
    g = open_store(store)
    assert np.array_equal(g["faces"][:], mesh.faces)
    assert np.array_equal(g["vertices"][:], mesh.vertices, equal_nan=True)
    if mesh.vertex_labels is not None:
        assert np.array_equal(g["vertex_labels"][:], mesh.vertex_labels)
    assert g["faces"].chunks[0] == chunk and -(-mesh.n_faces // chunk) >= 9
    # the lower-star ECC at 401 thresholds and at an unsorted explicit set, exactly
    parts = compute_partitions(client, str(store), thresholds=401)
    assert parts["index_valid"] == ("ecc" in parts)
    if "ecc" in parts:
        assert np.array_equal(parts["ecc"][0], fl.threshold_grid(mesh, 401))
        assert np.array_equal(parts["ecc"][1], fl.ecc(_bare(mesh), 401))
        if path.parent.parent == FIX:  # an explicit unsorted set, on the fixtures
            th = np.array([np.inf, -1e300, 0.0, 1.5, -2.0, 10.0])
            p2 = compute_partitions(client, str(store), thresholds=th)
            assert np.array_equal(p2["ecc"][1], fl.ecc(_bare(mesh), th))
    rules = ["default", "adcirc"] if path.parent.parent == FIX else ["default"]
    for rs in rules:
        for mf in (None, 3):
            memory = validate(_bare(mesh), rs, select=list(PARTITIONED), max_findings=mf)
            dask = validate_store(client, str(store), rs, select=list(PARTITIONED),
                                  max_findings=mf, scratch=str(tmp_path) if mf else None,
                                  parts=parts if (rs, mf) == ("default", None) else None)
            assert dask.to_json(timings=False) == memory.to_json(timings=False), (rs, mf)


def _brute(faces: np.ndarray, n_v: int) -> dict:
    """Oracle: plain Python over the face list."""
    from collections import Counter

    edges = Counter(tuple(sorted((int(f[i]), int(f[(i + 1) % 3])))) for f in faces
                    for i in range(3))
    seen, dup = set(), []
    for i, f in enumerate(faces):
        key = tuple(sorted(int(x) for x in f))
        if key in seen:
            dup.append(i)
        seen.add(key)
    fwd = Counter(tuple(sorted((int(f[i]), int(f[(i + 1) % 3])))) for f in faces
                  for i in range(3) if f[i] < f[(i + 1) % 3])
    same = sorted(e for e, c in edges.items() if c == 2 and fwd[e] != 1)
    used = {int(x) for f in faces for x in f}
    # fans: faces around v glued across edges (v, w) with exactly two faces (a Python
    # union-find per vertex); vertices on a fin edge are left to M201
    fans = {}
    for v in used:
        around = [i for i, f in enumerate(faces) if v in f.tolist()]
        root = {i: i for i in around}

        def find(i, root=root):
            while root[i] != i:
                i = root[i]
            return i
        for w in {int(x) for i in around for x in faces[i]} - {v}:
            e = tuple(sorted((v, w)))
            on = [i for i in around if w in faces[i].tolist()]
            if edges[e] == 2 and len(on) == 2:
                root[find(on[0])] = find(on[1])
        fans[v] = len({find(i) for i in around})
    fin_v = {x for e, c in edges.items() if c > 2 for x in e}
    pinched = sorted(v for v, k in fans.items() if k > 1 and v not in fin_v)
    return {"fan_vertices": pinched, "fans": [fans[v] for v in pinched],
            "max_fans": max(fans.values(), default=0), "E": len(edges),
            "fins": sorted(e for e, c in edges.items() if c > 2),
            "dup": dup, "same": same, "orphans": [v for v in range(n_v) if v not in used]}


def _chi_brute(z: np.ndarray, faces: np.ndarray, h: float) -> int:
    """Oracle: chi of the sublevel complex z <= h (cells whose vertices are all at or
    below h), counted in plain Python."""
    verts = {i for i, zi in enumerate(z.tolist()) if zi <= h}
    edges = {tuple(sorted((int(f[i]), int(f[(i + 1) % 3])))) for f in faces for i in range(3)}
    n_e = sum(1 for e in edges if set(e) <= verts)
    n_f = sum(1 for f in faces if {int(x) for x in f} <= verts)
    return len(verts) - n_e + n_f


def test_partitions_merge_exactly_on_a_hand_made_mesh(client, tmp_path):
    """A 4x4-vertex grid, a fin on edge (5, 6), face 0 repeated twice, face 9 flipped, two
    orphans and a bowtie at corner 15: the merged counts equal brute force for chunk sizes
    1..7 and 1..5 vertex partitions."""
    from tests.conftest import grid_mesh

    base = grid_mesh(4, 4)
    v = np.vstack([base.vertices, [[9.0, 9, 0], [5.0, 5, 1], [8.0, 8, 0], [4, 3, 0],
                                   [3, 4, 0]]])
    f = np.vstack([base.faces, [[5, 6, 17]], base.faces[:1], base.faces[:1][:, ::-1],
                   [[15, 19, 20]]])
    f[9] = f[9, ::-1]  # one flipped interior face: its two-face edges run the same way
    mesh = TriMesh(v, f, source="hand")
    lines = ["hand-made", f"{len(f)} {len(v)}"]
    lines += [f"{i + 1} {x!r} {y!r} {-z!r}" for i, (x, y, z) in enumerate(v.tolist())]
    lines += [f"{i + 1} 3 {a + 1} {b + 1} {c + 1}" for i, (a, b, c) in enumerate(f.tolist())]
    (tmp_path / "m.14").write_text("\n".join([*lines, "0", "0", "0", "0"]) + "\n")
    want = _brute(f, len(v))
    assert want["dup"] == [len(f) - 3, len(f) - 2] and want["orphans"] == [16, 18]
    assert want["fan_vertices"] == [15] and want["fans"] == [2]
    for chunk in (1, 3, 7):
        store = tmp_path / f"m{chunk}.zarr"
        convert(str(tmp_path / "m.14"), store, chunk)
        for parts in (1, 2, 5):
            p = compute_partitions(client, str(store), vertex_partitions=parts)
            assert p["n_edges"] == want["E"]
            assert list(zip(p["fin_lo"].tolist(), p["fin_hi"].tolist(), strict=True)) == \
                want["fins"] and want["fins"]
            assert p["duplicates"].tolist() == want["dup"]
            assert list(zip(p["same_lo"].tolist(), p["same_hi"].tolist(), strict=True)) == \
                want["same"] and len(want["same"]) >= 2
            assert p["orphans"].tolist() == want["orphans"]
            assert p["sum_k"] == len(v) - want["E"] + len(f)  # Corollary 1
            th = np.linspace(-0.5, 6.5, 15)
            pe = compute_partitions(client, str(store), vertex_partitions=parts, thresholds=th)
            assert pe["ecc"][1].tolist() == [_chi_brute(v[:, 2], f, h) for h in th]
            assert p["fan_vertices"].tolist() == want["fan_vertices"]
            assert p["fans"].tolist() == want["fans"] and p["max_fans"] == want["max_fans"]
    assert np.array_equal(read_mesh(str(tmp_path / "m.14")).faces, mesh.faces)


def test_unpartitioned_checks_fall_back_in_memory_with_the_reason(client, tmp_path, caplog):
    path = FIX / "corrupt" / "pinched-boundary-node.14"
    mesh = read_mesh(str(path))
    store, _ = _store(tmp_path, path, mesh.n_faces)
    with caplog.at_level(logging.WARNING, logger="tinvalidate.dask"):
        dask = validate_store(client, str(store), "default")
    assert "S105" in caplog.text and "not partitioned" in caplog.text
    assert dask.to_json(timings=False) == validate(_bare(mesh)).to_json(timings=False)


def test_convert_and_run_from_the_command_line(tmp_path, capsys):
    src = FIX / "corrupt" / "fin-edge.ply"
    out = tmp_path / "fin.zarr"
    assert main(["convert", str(src), str(out), "--chunk", "100"]) == 0
    assert main(["convert", str(src), str(out)]) == 2  # never over an existing store
    capsys.readouterr()
    sel = ["--select", ",".join(PARTITIONED)]
    codes = {}
    for engine in ("memory", "dask"):
        argv = ["run", str(out), *sel, "-f", "json"] + (
            ["--engine", "dask", "--workers", "2", "--memory-limit", "1GB",
             "--scratch", str(tmp_path)] if engine == "dask" else [])
        codes[engine] = main(argv)
        doc = json.loads(capsys.readouterr().out)
        doc.pop("timings")
        codes[engine + "-doc"] = doc
    assert codes["memory"] == codes["dask"] == 1
    assert codes["memory-doc"] == codes["dask-doc"]
    fails = [c["code"] for lay in codes["dask-doc"]["layers"] for c in lay["checks"]
             if c["status"] == "fail"]
    assert fails == ["M201", "M204", "T303", "T304", "G406"]  # as fixtures/manifest.yaml has it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fin.zarr"]  # shuffle removed
    for bad in (["--scratch", str(tmp_path)], ["--engine", "dask", "--scratch",
                                                str(tmp_path / "absent")]):
        assert main(["run", str(out), *sel, *bad]) == 2
        assert "--scratch" in capsys.readouterr().err


def test_stream_converter_refuses_bad_fort14(tmp_path):
    p = tmp_path / "bad.14"
    p.write_text("t\n1 3\n1 0 0 1\n2 1 0 1\n3 0 x 1\n1 3 1 2 3\n", encoding="utf-8")
    with pytest.raises(InputError) as e:
        convert(str(p), tmp_path / "b.zarr", 2)
    assert e.value.line == 5
    p.write_text("t\n1 3\n1 0 0 1\n2 1 0 1\n3 0 1 1\n1 3 1 2 9\n", encoding="utf-8")
    with pytest.raises(InputError, match="node 9") as e:
        convert(str(p), tmp_path / "c.zarr", 2)
    assert e.value.line == 6
    # a bad boundary section: the reader's own message at the file's line, as read_mesh
    p.write_text("t\n1 3\n1 0 0 1\n2 1 0 1\n3 0 1 1\n1 3 1 2 3\n1 = NOPE\n2 = NETA\n"
                 "2\n1\n7\n", encoding="utf-8")
    with pytest.raises(InputError) as want:
        read_mesh(str(p))
    with pytest.raises(InputError) as e:
        convert(str(p), tmp_path / "e.zarr", 2)
    assert (e.value.message, e.value.line) == (want.value.message, want.value.line)
    assert e.value.line is not None and e.value.line > 6
    p.write_text("t\n999999 999999\n1 0 0 1\n", encoding="utf-8")
    with pytest.raises(InputError, match="bytes"):
        convert(str(p), tmp_path / "d.zarr", 2)


def _loops_brute(faces: list[tuple[int, int, int]]) -> tuple[int, list[set]]:
    """Oracle: components by a Python union-find over face vertices; boundary loops as the
    boundary edges (one face) grouped by a walk that leaves each vertex with exactly two
    boundary edges along the other one (no pinched vertex in between here)."""
    from collections import Counter

    root: dict[int, int] = {}

    def find(x):
        root.setdefault(x, x)
        while root[x] != x:
            x = root[x]
        return x
    for a, b, c in faces:
        root[find(a)] = find(b)
        root[find(c)] = find(b)
    n_comp = len({find(v) for f in faces for v in f})
    count = Counter(tuple(sorted((f[i], f[(i + 1) % 3]))) for f in faces for i in range(3))
    bnd = {e for e, c in count.items() if c == 1}
    return n_comp, sorted(bnd)


def test_components_and_loops_merge_exactly_on_a_hand_made_mesh(client, tmp_path):
    """A 4x4-vertex grid without its centre square (a hole), a triangle pinched onto
    corner 15 (a second loop through it, one component) and a detached triangle: 2
    components, 4 boundary loops (12 + 4 + 3 + 3 edges, all closed), corner 15 pinched with 4
    boundary edges, 2 holes; for chunk sizes 1..7 and 1..5 vertex partitions."""
    from tests.conftest import grid_mesh
    from tinvalidate.dask_engine import merge

    base = grid_mesh(4, 4)
    centre = [i for i, f in enumerate(base.faces.tolist()) if set(f) <= {5, 6, 9, 10}]
    assert len(centre) == 2
    keep = np.delete(base.faces, centre, axis=0)
    v = np.vstack([base.vertices, [[4, 3, 0], [3, 4, 0], [9, 9, 0], [10, 9, 0], [9, 10, 0]]])
    f = np.vstack([keep, [[15, 16, 17], [18, 19, 20]]])
    n_comp, bnd = _loops_brute([tuple(x) for x in f.tolist()])
    assert n_comp == 2 and len(bnd) == 12 + 4 + 3 + 3
    lines = ["hand-made", f"{len(f)} {len(v)}"]
    lines += [f"{i + 1} {x!r} {y!r} {-z!r}" for i, (x, y, z) in enumerate(v.tolist())]
    lines += [f"{i + 1} 3 {a + 1} {b + 1} {c + 1}" for i, (a, b, c) in enumerate(f.tolist())]
    (tmp_path / "h.14").write_text("\n".join([*lines, "0", "0", "0", "0"]) + "\n")
    want_loops = sorted([frozenset(e for e in bnd if set(e) <= {5, 6, 9, 10}),
                         frozenset(e for e in bnd if set(e) <= {15, 16, 17}),
                         frozenset(e for e in bnd if set(e) <= {18, 19, 20})], key=min)
    outer = frozenset(bnd) - frozenset().union(*want_loops)
    assert [len(x) for x in want_loops] == [4, 3, 3] and len(outer) == 12
    for chunk in (1, 3, 7):
        store = tmp_path / f"h{chunk}.zarr"
        convert(str(tmp_path / "h.14"), store, chunk)
        for parts in (1, 2, 5):
            scratch = tmp_path / f"shuffle{chunk}-{parts}"  # odd runs shuffle through disk
            scratch.mkdir()
            p = compute_partitions(client, str(store), vertex_partitions=parts,
                                   scratch=str(scratch) if parts != 2 else None)
            assert list(scratch.iterdir()) == []  # the shuffle files are removed
            n, vc, count, first = merge.components(p["res"], len(v))
            assert n == 2 and count.tolist() == [len(keep) + 1, 1]
            assert first.tolist() == [0, len(keep) + 1]
            assert vc.tolist() == [0] * 18 + [1] * 3
            b, lo, hi, *_ = merge.boundary(p["res"], p["edge_offsets"], len(v))
            edges = list(zip(lo.tolist(), hi.tolist(), strict=True))
            assert edges == bnd and b.n_loops == 4 and b.closed.all()
            got = {frozenset(e for e, lp in zip(edges, b.loop_of_edge, strict=True) if lp == k)
                   for k in range(4)}
            assert got == {outer, *want_loops}
            assert np.flatnonzero(b.vertex_boundary_degree > 2).tolist() == [15]
            assert b.vertex_boundary_degree[15] == 4


def _declaring() -> list[Path]:
    out = []
    for p in _meshes():
        m = read_mesh(str(p))
        if any(x is not None for x in (m.boundaries, m.boundary_lines, m.nodestrings,
                                       m.expected_topology)):
            out.append(p)
    return out


@pytest.mark.parametrize("path", _declaring(), ids=lambda p: p.name)
def test_a_store_keeps_the_files_declarations(client, tmp_path, path):
    """Boundary sections (a fort.14's streamed), line elements, nodestrings and expected
    topology survive the store: every B7xx and T30x check (from-file expectations under the
    adcirc rules) reports as on the file, on the store's engine."""
    mesh = read_mesh(str(path))
    store, _ = _store(tmp_path, path, mesh.n_faces)
    g = open_store(store)
    b, got = mesh.boundaries, load_trimesh(str(store))
    if b is not None:
        assert [(s.kind, s.number, s.ibtype, s.line, s.nodes.tolist(),
                 None if s.paired is None else s.paired.tolist(),
                 {k: v.tolist() for k, v in s.values.items()}) for s in b.segments] == \
            [(s.kind, s.number, s.ibtype, s.line, s.nodes.tolist(),
              None if s.paired is None else s.paired.tolist(),
              {k: v.tolist() for k, v in s.values.items()}) for s in got.boundaries.segments]
        assert (b.neta, b.nvel, b.neta_line, b.nvel_line, b.trailing_line) == (
            got.boundaries.neta, got.boundaries.nvel, got.boundaries.neta_line,
            got.boundaries.nvel_line, got.boundaries.trailing_line)
    assert "boundaries" in g["declarations"].attrs or b is None
    rules = ["default", "adcirc"] if path.suffix in (".14", ".gr3", ".grd") else ["default"]
    for rs in rules:
        memory = validate(_bare(mesh), rs, select=["B7", "T30"])
        dask = validate_store(client, str(store), rs, select=["B7", "T30"])
        assert dask.to_json(timings=False) == memory.to_json(timings=False), rs


def test_orientation_counts_merge_when_chunks_disagree(client, tmp_path):
    """A 6x6-vertex grid with its first 20 of 50 faces reversed (chunks of 3: the first
    chunks are all clockwise, the mesh is counterclockwise): G405 lists exactly those 20
    faces, as in memory, and G404 none; and with 30 reversed the dominant turns clockwise."""
    from tests.conftest import grid_mesh

    base = grid_mesh(6, 6)
    for n_flip, dominant, want in ((20, "counterclockwise", list(range(20))),
                                   (30, "clockwise", list(range(30, 50)))):
        f = base.faces.copy()
        f[:n_flip] = f[:n_flip, ::-1]
        lines = ["flipped", f"{len(f)} {len(base.vertices)}"]
        lines += [f"{i + 1} {x!r} {y!r} {-z!r}" for i, (x, y, z) in
                  enumerate(base.vertices.tolist())]
        lines += [f"{i + 1} 3 {a + 1} {b + 1} {c + 1}" for i, (a, b, c) in
                  enumerate(f.tolist())]
        src = tmp_path / f"flip{n_flip}.14"
        src.write_text("\n".join([*lines, "0", "0", "0", "0"]) + "\n")
        store = tmp_path / f"flip{n_flip}.zarr"
        convert(str(src), store, 3)
        sel = ["G404", "G405"]
        dask = validate_store(client, str(store), select=sel)
        memory = validate(_bare(read_mesh(str(src))), select=sel)
        assert dask.to_json(timings=False) == memory.to_json(timings=False)
        g405 = json.loads(dask.to_json(timings=False))["layers"][-1]["checks"][-1]
        assert g405["code"] == "G405" and g405["measured"]["dominant"] == dominant
        assert [x["index"] for x in g405["findings"]] == want[:len(g405["findings"])]
        assert g405["finding_count"] == len(want)


def test_a_store_keeps_the_readers_coordinate_evidence(client, tmp_path):
    """A UGRID file's own axes (CF standard_name longitude/latitude) decide its coordinates
    on the store's engine as on the file: the report names the same evidence."""
    from handmade import write_ugrid

    xy = np.array([(10.0, 50.0), (10.1, 50.0), (10.1, 50.1), (10.0, 50.1)])
    path = tmp_path / "lonlat.nc"
    write_ugrid(path, xy, np.array([(0, 1, 2), (0, 2, 3)]),
                x_attrs={"standard_name": "longitude", "units": "degrees_east"},
                y_attrs={"standard_name": "latitude", "units": "degrees_north"})
    mesh = read_mesh(str(path))
    assert mesh.coordinate_evidence is not None
    store = tmp_path / "lonlat.zarr"
    convert(str(path), store, 1)
    assert load_trimesh(str(store)).coordinate_evidence == mesh.coordinate_evidence
    memory = validate(_bare(mesh), "default", select=list(PARTITIONED))
    dask = validate_store(client, str(store), "default", select=list(PARTITIONED))
    assert dask.to_json(timings=False) == memory.to_json(timings=False)
    assert "standard_name" in memory.to_json(timings=False)


_SHAPE = ["S101", "S106", "G401", "G402", "G403", "G407"]


@pytest.mark.parametrize("path", [p for p in _meshes() if p.parent == REAL] +
                         [FIX / "corrupt" / "pinched-boundary-node.14"],
                         ids=lambda p: p.name)
def test_shape_statistics_by_rank_selection_equal_in_memory(client, tmp_path, monkeypatch,
                                                            path):
    """G401-G403 and G407 with no values gathered on the driver (every percentile by the radix
    selection over the chunks, every mean from exact partial sums): the in-memory
    report byte for byte, with a failing threshold so findings and worst lists are long."""
    from tinvalidate.dask_engine import geometry as dg

    monkeypatch.setattr(dg, "GATHER", 0)
    mesh = read_mesh(str(path))
    store, _ = _store(tmp_path, path, mesh.n_faces)
    rules = {"name": "shapes", "select": ["S", "G"], "severities": {"G": "error"},
             "checks": {"min-angle": {"min_deg": 40}, "shape-quality": {"q_min": 0.9},
                        "max-angle": {"max_deg": 80}, "area-ratio": {"max_ratio": 1.2}}}
    for mf in (None, 3):
        memory = validate(_bare(mesh), rules, select=_SHAPE, max_findings=mf)
        dask = validate_store(client, str(store), rules, select=_SHAPE, max_findings=mf)
        assert dask.to_json(timings=False) == memory.to_json(timings=False)
        assert not json.loads(memory.to_json())["ok"]


def test_area_ratios_merge_exactly_on_a_hand_made_mesh(client, tmp_path):
    """A 3x3-vertex grid with one vertex moved (areas differ), a repeated-index face and a
    zero-area face: G407's ratios equal a brute-force Python pass over the interior edges
    for 1..5 vertex partitions and chunks of 1 and 3 faces."""
    from collections import defaultdict

    from tests.conftest import grid_mesh

    base = grid_mesh(3, 3)
    v = base.vertices.astype(float).copy()
    v[4, :2] = [0.7, 1.2]
    v = np.vstack([v, [[3.0, 0.0, 0], [4.0, 0.0, 0]]])
    f = np.vstack([base.faces, [[10, 9, 8], [5, 5, 9], [5, 8, 9]]])
    lines = ["hand-made", f"{len(f)} {len(v)}"]
    lines += [f"{i + 1} {x!r} {y!r} {-z!r}" for i, (x, y, z) in enumerate(v.tolist())]
    lines += [f"{i + 1} 3 {a + 1} {b + 1} {c + 1}" for i, (a, b, c) in enumerate(f.tolist())]
    (tmp_path / "m.14").write_text("\n".join([*lines, "0", "0", "0", "0"]) + "\n")

    def area(t):
        (ax, ay), (bx, by), (cx, cy) = (v[i, :2] for i in t)
        return abs((bx - ax) * (cy - ay) - (cx - ax) * (by - ay)) / 2

    sides = defaultdict(list)
    for i, t in enumerate(f.tolist()):
        for k in range(3):
            if t[k] != t[(k + 1) % 3]:
                sides[tuple(sorted((t[k], t[(k + 1) % 3])))].append(i)
    want = [1.0] * len(f)
    for a_, b_ in (fs for fs in sides.values() if len(fs) == 2):
        hi, lo = max(area(f[a_]), area(f[b_])), min(area(f[a_]), area(f[b_]))
        r = 1.0 if hi == 0 else np.inf if lo == 0 else hi / lo
        want[a_], want[b_] = max(want[a_], r), max(want[b_], r)
    want[len(f) - 2] = 1.0  # the repeated-index face is S102's
    above = sorted((i for i in range(len(f)) if want[i] > 1.2), key=lambda i: (-want[i], i))
    n_inf = sum(1 for x in want if np.isinf(x))
    assert np.isinf(want[len(f) - 3]) and n_inf >= 1 and len(above) >= 4, want
    for chunk in (1, 3):
        store = tmp_path / f"m{chunk}.zarr"
        convert(str(tmp_path / "m.14"), store, chunk)
        for parts in (1, 2, 5):
            rep = validate_store(client, str(store), {"name": "r", "select": ["G407"],
                                                      "checks": {"area-ratio": {
                                                          "max_ratio": 1.2}}},
                                 vertex_partitions=parts, select=["S101", "S106", "G407"])
            out = next(c for lay in json.loads(rep.to_json())["layers"]
                       for c in lay["checks"] if c["code"] == "G407")
            assert [x["index"] for x in out["findings"]] == above
            assert [float(x["value"]) for x in out["findings"]] == pytest.approx(
                [want[i] for i in above], rel=1e-6)
            assert out["measured"]["infinite_ratio_faces"] == n_inf


def test_checks_not_partitioned_are_not_run_when_the_mesh_does_not_fit_a_worker(
        client, tmp_path, monkeypatch):
    """Above one worker's memory the unpartitioned checks are reported as not run here (and
    named as such), the partitioned ones still answer exactly; below it the whole mesh is
    validated in memory on one worker (the in-memory report)."""
    import tinvalidate.dask_engine.partitioned as pt
    from tinvalidate.render.describe import summary_line

    path = FIX / "valid" / "antimeridian.14"
    mesh = read_mesh(str(path))
    store, _ = _store(tmp_path, path, mesh.n_faces)
    memory = validate(_bare(mesh), "default")
    fits = validate_store(client, str(store), "default")
    assert fits.to_json(timings=False) == memory.to_json(timings=False)
    monkeypatch.setattr(pt, "_worker_memory_limit", lambda _c: 1000)  # a 1 kB worker
    rep = validate_store(client, str(store), "default")
    got = {r.code: r for r in rep.all_checks()}
    want = {r.code: r for r in memory.all_checks()}
    assert set(got) == set(want)
    rest = sorted(c for c, r in want.items() if c not in PARTITIONED and r.status != "skipped")
    assert rest and "S105" in rest
    for code, r in got.items():
        if code in PARTITIONED:
            assert (r.status, r.message) == (want[code].status, want[code].message), code
        elif code in rest:
            assert r.status == "skipped", code
            assert r.reason == (f"not partitioned, and the whole mesh ({mesh.n_faces:,} faces, "
                                f"about {mesh.n_faces * 640 / 2**30:.1f} GiB in memory) does "
                                "not fit one worker's memory limit (0.0 GiB)")
    assert sorted(rep.summary.not_run) == [c for c in sorted(set(rest))]
    assert f"not run in full: {', '.join(rep.summary.not_run)} skipped" in summary_line(rep)


def test_a_store_keeps_gmsh_physical_groups_and_names(client, tmp_path):
    """A gmsh mesh's physical groups (per-triangle physical and elementary tags, the
    ``$PhysicalNames`` entries, each line element's entity) survive the store, so the T30x
    boundary-lines expectation names the curves ('open sea', 'island') as on the file (the
    north_sea.msh failure: a store had no ``gmsh_groups``)."""
    from tests.test_fix_gmsh import write_msh

    path = write_msh(tmp_path / "named.msh")
    mesh = read_mesh(str(path))
    store, _ = _store(tmp_path, path, mesh.n_faces)
    got = load_trimesh(str(store))
    assert got.gmsh_groups.names == mesh.gmsh_groups.names == (
        (1, 100, "open sea"), (1, 300, "island"), (2, 7, "water"))
    assert got.gmsh_groups.face_physical.tolist() == mesh.gmsh_groups.face_physical.tolist()
    assert got.gmsh_groups.face_entity.tolist() == mesh.gmsh_groups.face_entity.tolist()
    assert got.boundary_lines.entities.tolist() == mesh.boundary_lines.entities.tolist()
    memory = validate(_bare(mesh), "default", select=["T30"])
    dask = validate_store(client, str(store), "default", select=["T30"])
    assert "'open sea'" in memory.to_json(timings=False)
    assert dask.to_json(timings=False) == memory.to_json(timings=False)
