"""Every malformed input of the formats issue, through the real CLI: exit code 2, one line
``file:line: problem`` naming the exact line, and the input file left untouched.

The files are in tests/data_malformed/ (written by its make_malformed.py from good.14).
"""

from __future__ import annotations

import hashlib
import os
import time
import tracemalloc
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from tinvalidate.errors import InputError
from tinvalidate.io import read_mesh

DATA = Path(__file__).resolve().parent / "data_malformed"

# file -> (line the message must name, a fragment it must contain)
CASES = {
    "truncated.14": (2, "declares 9 nodes and 8 elements (17 lines) but only 14 lines"),
    "truncated_boundary.14": (22, "open boundary 1 declares 3 nodes but only 2 lines follow"),
    "np_larger.14": (12, "duplicate node number 1 (first defined at line 3): an element "
                         "line? NP on line 2 declares 10 nodes"),
    "np_smaller.14": (11, "element line has 4 fields, expected 5 (a node line? NP on line 2 "
                          "declares 8 nodes)"),
    "ne_larger.14": (20, "element line has 1 field, expected 5 (NE on line 2 declares 9 "
                         "elements"),
    "ne_smaller.14": (19, "expected NOPE (number of open boundaries), got a line of 5 fields"),
    "non_numeric.14": (7, "node line has a non-numeric field 'abc'"),
    "crlf_bad.14": (7, "node line has a non-numeric field '1,0'"),
    "nan.14": (5, "node 3 has a non-finite coordinate or depth"),
    "inf.14": (9, "node 7 has a non-finite coordinate or depth"),
    "duplicate_label.14": (8, "duplicate node number 2 (first defined at line 4)"),
    "missing_node.14": (15, "element 4 refers to node 99, which is not defined"),
    "boundary_missing_node.14": (24, "open boundary 1 refers to node 66, which is not "
                                     "defined"),
    "mixed_elements.gr3": (12, "element 1 is a quadrilateral (1 in the file)"),
    "empty.14": (1, "empty file"),
    "empty_mesh.14": (2, "empty mesh: declares 0 elements and 0 nodes"),
    "huge_count.14": (2, "declares 1500000000 nodes and 2000000000 elements"),
    "huge_boundary_count.14": (22, "open boundary 1 declares 2000000000 nodes but only 13"),
    "mixed_quad.2dm": (8, "element card E4Q (1 quadrilaterals in the file) is not a "
                          "triangle"),
    "line_element.2dm": (10, "element card E2L (1 in the file) is not a triangle"),
    "missing_node.2dm": (9, "E3T 8 refers to node 42, which is not defined"),
    "empty.2dm": (1, "empty mesh: no ND (node) lines"),
    "truncated.asc": (1, "header declares 3 x 3 = 9 values; the 12 bytes"),
    "huge.asc": (1, "header declares 100000 x 100000 = 10000000000 values"),
}


def _stamp(p: Path) -> tuple[str, int]:
    return hashlib.sha256(p.read_bytes()).hexdigest(), os.stat(p).st_mtime_ns


@pytest.mark.parametrize("name", sorted(CASES))
def test_malformed_file_input_error_names_the_line(name: str) -> None:
    """In-process: the InputError carries this file, this line and this problem."""
    path = DATA / name
    line, fragment = CASES[name]
    before = _stamp(path)
    with pytest.raises(InputError) as ei:
        read_mesh(path)
    assert (ei.value.path, ei.value.line) == (str(path), line)
    assert fragment in ei.value.message
    assert ei.value.one_line().startswith(f"{path}:{line}: ")
    assert _stamp(path) == before


def test_every_malformed_file_through_the_cli() -> None:
    """The real entry point on every file (run concurrently to keep the suite fast): exit
    code 2, exactly one stderr line ``file:line: problem``, no traceback, file untouched."""
    names = sorted(CASES)
    stamps = {n: _stamp(DATA / n) for n in names}
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = dict(zip(names, pool.map(lambda n: run_cli("run", str(DATA / n), "-q"),
                                           names), strict=True))
    for name in names:
        rc, out, err = results[name]
        line, fragment = CASES[name]
        assert rc == 2, (name, out, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1, (name, err)
        assert f"{DATA / name}:{line}: " in lines[0], (name, lines[0])
        assert fragment in lines[0], (name, lines[0])
        assert "\r" not in lines[0] and "Traceback" not in err
        assert _stamp(DATA / name) == stamps[name], name


def test_zero_based_triangle_read_as_one_based() -> None:
    node = DATA / "zero_based.node"
    rc, _, err = run_cli("run", str(node), "-q")
    assert rc == 2
    assert err.strip().splitlines() == [
        f"tinvalidate: error: {DATA / 'zero_based.ele'}:2: triangle 1 refers to vertex 0, "
        "which is not defined (the .node file numbers from 1; this .ele looks 0-based)"]


def test_huge_declared_count_fails_fast_without_allocating() -> None:
    """2e9 elements declared in a 489-byte file: refused from the header, in milliseconds,
    with almost no memory (a 3.5e9-line table would need > 100 GB)."""
    path = DATA / "huge_count.14"
    assert path.stat().st_size < 1024
    tracemalloc.start()
    t0 = time.perf_counter()
    with pytest.raises(InputError) as ei:
        read_mesh(path)
    dt = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert ei.value.line == 2
    assert dt < 0.5
    assert peak < 2_000_000


@pytest.mark.parametrize("name", ["crlf.14", "tabs.14", "comments.14"])
def test_line_endings_tabs_comments_read_exactly_like_the_clean_file(name: str) -> None:
    good = read_mesh(DATA / "good.14")
    other = read_mesh(DATA / name)
    assert np.array_equal(good.vertices, other.vertices)
    assert np.array_equal(good.faces, other.faces)
    assert np.array_equal(good.vertex_labels, other.vertex_labels)
    gb, ob = good.boundaries, other.boundaries
    assert [s.nodes.tolist() for s in gb.segments] == [s.nodes.tolist() for s in ob.segments]
    rc, out, _ = run_cli("run", str(DATA / name), "-q")
    assert rc == 0, out


def test_unknown_format_and_format_override(tmp_path: Path) -> None:
    odd = tmp_path / "mesh.txt"
    odd.write_bytes((DATA / "good.14").read_bytes())
    assert read_mesh(odd).n_faces == 8  # sniffed from content: line 2 is 'NE NP'
    junk = tmp_path / "junk.xyz"
    junk.write_text("hello\nworld\n")
    rc, _, err = run_cli("run", str(junk), "-q")
    assert rc == 2 and "unknown mesh format .xyz; use --format-in" in err
    rc, _, err = run_cli("run", str(odd), "--format-in", "2dm", "-q")
    assert rc == 2 and f"{odd}:1: not an SMS 2dm mesh: expected MESH2D" in err
    rc, _, err = run_cli("run", str(odd), "--format-in", "nope", "-q")
    assert rc == 2 and "unknown input format 'nope'" in err


@pytest.mark.parametrize("name", ["good.14", "good.2dm"])
def test_every_truncation_and_byte_corruption_is_a_mesh_or_an_input_error(
        tmp_path: Path, name: str) -> None:
    """Never a crash: every prefix of a valid file, and 300 seeded random byte edits, either
    read as a mesh or raise InputError naming a line inside the file."""
    data = (DATA / name).read_bytes()
    rng = np.random.default_rng(6)
    variants = [data[:k] for k in range(len(data))]
    for _ in range(300):
        b = bytearray(data)
        for pos in rng.integers(0, len(b), rng.integers(1, 4)):
            b[pos] = int(rng.choice(list(b"0123456789 .-\n\t\rxe!=#")))
        variants.append(bytes(b))
    p = tmp_path / name
    outcomes = Counter()
    for v in variants:
        p.write_bytes(v)
        try:
            m = read_mesh(p)
        except InputError as exc:
            n_lines = v.count(b"\n") + 1
            assert exc.line is None or 1 <= exc.line <= n_lines + 1, (v, exc)
            assert "\n" not in exc.one_line()
            outcomes["error"] += 1
        else:
            assert m.faces.min() >= 0 and m.faces.max() < m.n_vertices
            outcomes["mesh"] += 1
    assert outcomes["error"] > 0 and outcomes["mesh"] > 0


def test_ply_face_shorter_than_its_count_is_an_input_error(tmp_path: Path) -> None:
    """The long fuzz run's case: an ASCII PLY whose first face says 3 vertices but lists 2
    (the line ends in '\\r'); meshio returns a (1, 2) triangle block beside the (7, 3) one,
    which was an internal error (exit 3) when the blocks were concatenated."""
    head = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
            "property double z\nelement face 2\nproperty list uint8 int32 vertex_indices\n"
            "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n")
    p = tmp_path / "short.ply"
    p.write_bytes((head + "3 0 1 \r\n3 0 2 3\n").encode())
    rc, _out, err = run_cli("run", str(p), "-q")
    assert rc == 2 and "internal error" not in err, err
    assert len(err.strip().splitlines()) == 1 and "not (n, 3)" in err, err
