"""The compiled tokenizer (io/_tokenize.py) against the general table path it falls back to:
the same mesh or the same ``file:line`` message on every test, fixture and real file, on
generated files with awkward floats and layouts, and on random byte mutations (so the fast
path never accepts what the general path rejects); every float equals Python's ``float()``
of its token bit for bit.

Small files reach the compiled path by lowering its size threshold (``COMPILED_MIN_LINES``).
"""

from __future__ import annotations

import decimal
import glob
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tinvalidate.errors import InputError
from tinvalidate.io import _text, _tokenize, read_mesh

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parent
FILES = sorted(
    glob.glob(str(ROOT / "data_malformed" / "*.*")) + glob.glob(str(ROOT.parent / "fixtures"
                                                                    / "*" / "*.*"))
    + glob.glob(str(ROOT / "data" / "*.*"))
    + glob.glob(str(ROOT.parent.parent / "shared" / "realdata" / "*.14")))
FILES = [f for f in FILES if Path(f).suffix in (".14", ".gr3", ".2dm", ".node", ".grd")]


def _outcome(path, monkeypatch, compiled: bool):
    """(outcome, calls): the mesh or the error, and whether each compiled call answered."""
    monkeypatch.setattr(_text, "COMPILED_MIN_LINES", 1 if compiled else 1 << 62)
    monkeypatch.setattr(_tokenize, "COLD_COMPILE_BYTES", 0)  # compile even on a cold cache
    calls: list[bool] = []
    for name in ("table", "fort14_body"):
        real = getattr(_tokenize, name)

        def spy(*a, _real=real, **k):
            out = _real(*a, **k)
            calls.append(out is not None)
            return out

        monkeypatch.setattr(_tokenize, name, spy)
    try:
        m = read_mesh(str(path), split_quads=True)
    except InputError as exc:
        return ("error", exc.one_line()), calls
    return ("mesh", m.vertices, m.faces, m.vertex_labels, m.face_labels,
            m.extras.get("boundaries")), calls


def _same(a, b) -> bool:
    if a[0] != b[0]:
        return False
    if a[0] == "error":
        return a == b
    arrays_equal = all(x.dtype == y.dtype and x.shape == y.shape
                       and np.array_equal(x.view(np.uint8), y.view(np.uint8))
                       for x, y in zip(a[1:5], b[1:5], strict=True))
    return arrays_equal and repr(a[5]) == repr(b[5])


@pytest.mark.parametrize("path", FILES, ids=lambda p: Path(p).name)
def test_compiled_and_general_paths_agree_on_every_test_file(path, monkeypatch):
    slow, _ = _outcome(path, monkeypatch, compiled=False)
    fast, _ = _outcome(path, monkeypatch, compiled=True)
    assert _same(slow, fast), (slow[:2], fast[:2])


@pytest.mark.parametrize("path", [f for f in FILES if Path(f).suffix in (".14", ".gr3")],
                         ids=lambda p: Path(p).name)
def test_blocks_on_threads_read_what_one_block_reads(path, monkeypatch):
    """fort.14 bodies are read in blocks, runs of blocks on threads of their own, and line
    indexes on byte ranges: with 3-line blocks on 3 threads (every file then spans several
    runs) the mesh or the ``file:line`` message is the general path's."""
    slow, _ = _outcome(path, monkeypatch, compiled=False)
    _, one_block = _outcome(path, monkeypatch, compiled=True)
    monkeypatch.setattr(_tokenize, "BODY_CHUNK", 3)
    monkeypatch.setattr(_text, "COMPILED_MIN_BYTES", 0)
    monkeypatch.setenv("TINVALIDATE_THREADS", "3")
    fast, calls = _outcome(path, monkeypatch, compiled=True)
    assert _same(slow, fast), (slow[:2], fast[:2])
    assert calls[:1] == one_block[:1]  # the body: blocks answer where one block does


def _grid_arrays(n: int) -> tuple[np.ndarray, np.ndarray]:
    """An n x n node grid TIN (depth varying), two triangles per cell."""
    xx, yy = np.meshgrid(np.arange(n) * 0.5, np.arange(n) * 0.25)
    v = np.column_stack([xx.ravel(), yy.ravel(), -1.0 - xx.ravel() * 0.125])
    q = np.arange(n * n).reshape(n, n)[:-1, :-1].ravel()
    f = np.concatenate([np.column_stack([q, q + 1, q + n + 1]),
                        np.column_stack([q, q + n + 1, q + n])])
    return v, f


def test_a_bad_line_in_a_later_threads_blocks_is_named(tmp_path, monkeypatch):
    """A bad node or element line in the last run of blocks makes the compiled body give
    up and the general path name that line."""
    v, f = _grid_arrays(12)
    for kind, row in (("node", 130), ("element", 230)):
        p = tmp_path / f"{kind}.14"
        lines = ["bad late line", f"{len(f)} {len(v)}"]
        lines += [f"{i + 1} {x!r} {y!r} {-z!r}" for i, (x, y, z) in enumerate(v.tolist())]
        lines += [f"{i + 1} 3 {a + 1} {b + 1} {c + 1}" for i, (a, b, c) in
                  enumerate(f.tolist())]
        at = 2 + row if kind == "node" else 2 + len(v) + row
        lines[at] = lines[at].replace(" ", " x", 1)
        p.write_text("\n".join([*lines, "0", "0", "0", "0"]) + "\n")
        slow, _ = _outcome(p, monkeypatch, compiled=False)
        monkeypatch.setattr(_tokenize, "BODY_CHUNK", 16)
        monkeypatch.setenv("TINVALIDATE_THREADS", "3")
        fast, calls = _outcome(p, monkeypatch, compiled=True)
        assert slow[0] == fast[0] == "error" and slow == fast
        assert f":{at + 1}:" in fast[1] and False in calls, fast


def test_real_grids_take_the_compiled_path(monkeypatch):
    real = [f for f in FILES if "realdata" in f]
    if not real:
        pytest.skip("no ../shared/realdata")
    for path in real:
        _, calls = _outcome(path, monkeypatch, compiled=True)
        assert calls and calls[0], (path, calls)  # fort14_body answered for the body


AWKWARD = ["0", "-0", "-0.0", "0.0", "+7", ".5", "5.", "-.25", "1e5", "1E-5", "1.5D+03",
           "2.5d-3", "1D0", "9007199254740993", "9007199254740992.5", "123456789012345678",
           "0.1", "0.30000000000000004", "1e22", "1e23", "1e-22", "8.98846567431158e307",
           "2.2250738585072014e-308", "4.9406564584124654e-324", "1e-320",
           "3.14159265358979323846264338327950288", "0.000000000000000000000000001234567",
           "123456789012345678901234567890", "-72.0576782709", "40.99023169490000000000001",
           "1.00000000000000011102230246251565404236316680908203125",
           "1.00000000000000011102230246251565404236316680908203124",
           "7.2057594037927933e16", "1" + "0" * 30, "0." + "0" * 30 + "1"]


def _halfway_tokens(n: int, seed: int) -> list[str]:
    """Decimals at and next to the midpoint of two neighbouring doubles (the hard cases of
    correct rounding), written with 17, 19 and 25 significant digits."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=n) * 10.0 ** rng.integers(-25, 25, n)
    out = []
    for x in v.tolist():
        mid = (decimal.Decimal(x) + decimal.Decimal(float(np.nextafter(x, np.inf)))) / 2
        out += [format(mid, ".17g"), format(mid, ".19g"), format(mid, ".25g"), repr(x),
                f"{x:.17g}"]
    return out


def _fort14(path: Path, depth_tokens: list[str], node_fmt: str = "{k} {x} {y} {d}\n") -> None:
    n = len(depth_tokens)
    side = int(np.ceil(np.sqrt(n))) + 1
    nodes, k = [], 0
    for j in range(side):
        for i in range(side):
            d = depth_tokens[k % n]
            nodes.append(node_fmt.format(k=k + 1, x=f"{i + 0.1 * j!r}", y=f"{j}.0", d=d))
            k += 1
    elems = []
    for j in range(side - 1):
        for i in range(side - 1):
            a = j * side + i + 1
            elems += [(a, a + 1, a + side + 1), (a, a + side + 1, a + side)]
    path.write_text(f"awkward\n{len(elems)} {len(nodes)}\n" + "".join(nodes) + "".join(
        f"{e + 1} 3 {a} {b} {c}\n" for e, (a, b, c) in enumerate(elems)) + "0\n0\n0\n0\n",
        encoding="ascii")


@pytest.mark.parametrize("layout", ["{k} {x} {y} {d}\n", "  {k}\t{x}  {y} {d}  \r\n",
                                    "{k} {x} {y} {d} ! c 1 2\n", "{k} {x} {y} {d} 7 8.5\n",
                                    "{k} {x} {y} {d}= x\n"])
def test_awkward_floats_equal_python_float_bit_for_bit(layout, tmp_path, monkeypatch):
    toks = [t for t in AWKWARD + _halfway_tokens(200, len(layout))  # the reader's range
            if abs(float(t.replace("D", "e").replace("d", "e"))) < 1e15]
    p = tmp_path / "a.14"
    _fort14(p, toks, layout)
    monkeypatch.setattr(_tokenize, "MAX_SLOW_FRACTION", 1.0)  # many 25-digit tokens here
    slow, _ = _outcome(p, monkeypatch, compiled=False)
    fast, calls = _outcome(p, monkeypatch, compiled=True)
    assert slow[0] == "mesh", slow
    assert calls == [True]  # the whole body went through the compiled tokenizer
    assert _same(slow, fast)
    depth = -fast[1][:, 2]
    expect = np.array([float(t.replace("D", "e").replace("d", "e"))
                       for t in (toks * 3)[:len(depth)]])
    assert np.array_equal(depth.view(np.int64), expect.view(np.int64))  # -(-d) keeps d


def test_kernel_values_on_many_random_tokens():
    """The kernel alone on 100k tokens of every writer's style against Python's float."""
    toks = _halfway_tokens(5000, 3) + AWKWARD
    rng = np.random.default_rng(4)
    v = (rng.normal(size=20000) * 10.0 ** rng.integers(-40, 40, 20000)).tolist()
    toks += [f"{x:.17g}" for x in v] + [f"{x:.6E}" for x in v] + [repr(x) for x in v]
    raw = ("\n".join(toks) + "\n").encode()
    buf = np.frombuffer(raw, np.uint8)
    nl = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], nl[:-1] + 1]).astype(np.int64)
    old = _tokenize.MAX_SLOW_FRACTION
    old_cold = _tokenize.COLD_COMPILE_BYTES
    try:
        _tokenize.MAX_SLOW_FRACTION = 1.0
        _tokenize.COLD_COMPILE_BYTES = 0
        got = _tokenize.table(buf, starts, nl.astype(np.int64), np.arange(len(toks)), 1, 1,
                              b"", False, False)
    finally:
        _tokenize.MAX_SLOW_FRACTION = old
        _tokenize.COLD_COMPILE_BYTES = old_cold
    assert got is not None
    expect = np.array([float(t.replace("D", "e").replace("d", "e")) for t in toks])
    assert np.array_equal(got[0][:, 0].view(np.int64), expect.view(np.int64))


def test_quads_labels_out_of_order_and_extra_element_fields_fall_back(tmp_path, monkeypatch):
    base = tmp_path / "b.14"
    _fort14(base, ["1.5"] * 4)
    text = base.read_text(encoding="ascii")
    lines = text.splitlines(keepends=True)
    n_p = int(lines[1].split()[1])
    cases = {
        "swapped_labels": lambda ls: [*ls[:2], "2" + ls[2][1:], "1" + ls[3][1:], *ls[4:]],
        "quad": lambda ls: [*ls[:2 + n_p], "1 4 1 2 7 6\n", *ls[3 + n_p:]],
        "real_label": lambda ls: [*ls[:2], ls[2].replace("1 ", "1.0 ", 1), *ls[3:]],
        "element_field_6": lambda ls: [*ls[:2 + n_p], ls[2 + n_p].rstrip() + " 9\n",
                                       *ls[3 + n_p:]],
    }
    for name, edit in cases.items():
        p = tmp_path / f"{name}.14"
        p.write_text("".join(edit(list(lines))), encoding="ascii")
        slow, _ = _outcome(p, monkeypatch, compiled=False)
        fast, calls = _outcome(p, monkeypatch, compiled=True)
        assert _same(slow, fast), (name, slow[:2], fast[:2])
        if name == "element_field_6":
            assert calls == [True], name  # extra integer fields are read, as Fortran does
        else:
            assert calls[:1] == [False], (name, calls)


def test_2dm_and_triangle_tables_through_the_compiled_table(tmp_path, monkeypatch):
    rng = np.random.default_rng(9)
    n = 6
    xy = [(i + rng.random() * 0.3, j + rng.random() * 0.3) for j in range(n) for i in range(n)]
    z = rng.normal(size=n * n) * 10
    tri = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i + 1
            tri += [(a, a + 1, a + n + 1), (a, a + n + 1, a + n)]
    p = tmp_path / "m.2dm"
    p.write_text("MESH2D\n" + "".join(f"E3T {k + 1} {a} {b} {c} 1\n"
                                      for k, (a, b, c) in enumerate(tri))
                 + "".join(f"ND {k + 1} {x!r} {y:.17g} {d:.6e}\n"
                           for k, ((x, y), d) in enumerate(zip(xy, z, strict=True))),
                 encoding="ascii")
    node = tmp_path / "t.node"
    node.write_text(f"{n * n} 2 1 0\n" + "".join(
        f"{k + 1} {x!r} {y:.17g}  {d:.6e}  # c\n" for k, ((x, y), d) in
        enumerate(zip(xy, z, strict=True))), encoding="ascii")
    (tmp_path / "t.ele").write_text(f"{len(tri)} 3 0\n" + "".join(
        f"{k + 1} {a} {b} {c}\n" for k, (a, b, c) in enumerate(tri)), encoding="ascii")
    for path in (p, node):
        slow, _ = _outcome(path, monkeypatch, compiled=False)
        fast, calls = _outcome(path, monkeypatch, compiled=True)
        assert slow[0] == "mesh" and _same(slow, fast) and calls and all(calls), calls


def test_without_numba_the_general_path_reads(tmp_path, monkeypatch):
    p = tmp_path / "c.14"
    _fort14(p, ["1.25", "-0.5"])
    slow, _ = _outcome(p, monkeypatch, compiled=False)
    monkeypatch.setattr(_tokenize, "HAVE_NUMBA", False)
    fast, calls = _outcome(p, monkeypatch, compiled=True)
    assert _same(slow, fast) and calls and not any(calls)


ALPHABET = b"0123456789.eEdD+-  \t\n\r!=x\x00,"


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=st.lists(st.tuples(st.integers(0, 10**6), st.sampled_from(list(ALPHABET))),
                min_size=1, max_size=4))
def test_fuzz_compiled_path_never_accepts_what_the_general_path_rejects(edits, tmp_path,
                                                                         monkeypatch):
    base = tmp_path / "seed.14"
    if not base.exists():
        _fort14(base, ["1.5", "-2.25e-3", "3D2", "0.30000000000000004", "-0"])
    raw = bytearray(base.read_bytes())
    start = raw.index(b"\n", raw.index(b"\n") + 1) + 1  # keep title and counts
    for pos, byte in edits:
        raw[start + pos % (len(raw) - start)] = byte
    p = tmp_path / "mut.14"
    p.write_bytes(bytes(raw))
    slow, _ = _outcome(p, monkeypatch, compiled=False)
    fast, _ = _outcome(p, monkeypatch, compiled=True)
    assert _same(slow, fast), (bytes(raw), slow[:2], fast[:2])


@pytest.mark.parametrize("data", [b"", b"a", b"a\n", b"\n\n", b"ab\r\ncd", b"ab\ncd\n\n x",
                                  b"\x00\n\xff", b"x" * 45 + b"\n" + b"y" * 30,
                                  b"\n" * 41, b"ab\n" * 17 + b"long" * 20 + b"\nz\n"])
def test_compiled_line_index_equals_the_numpy_one(data, tmp_path, monkeypatch):
    p = tmp_path / "l.txt"
    p.write_bytes(data)
    monkeypatch.setattr(_text, "COMPILED_MIN_BYTES", 1 << 62)
    with _text.LineFile(p) as lf:
        ref = (lf.starts.tolist(), lf.ends.tolist(), lf.n_lines)
    monkeypatch.setattr(_text, "COMPILED_MIN_BYTES", 0)
    monkeypatch.setattr(_tokenize, "COLD_COMPILE_BYTES", 0)
    for threads in ("1", "2", "3", "5"):  # byte ranges, one thread each
        monkeypatch.setenv("TINVALIDATE_THREADS", threads)
        with _text.LineFile(p) as lf:
            assert (lf.starts.tolist(), lf.ends.tolist(), lf.n_lines) == ref, threads


def test_cold_cache_keeps_mid_size_files_off_the_compiler(tmp_path):
    """With an empty numba cache, a file below COLD_COMPILE_BYTES is read without compiling
    (the first run after install costs about a warm run); a large one, or a forced one,
    compiles; once compiled the kernel is cached and used at any size."""
    import os
    import subprocess
    import sys

    code = ("from tinvalidate.io import _tokenize as T; import os, sys; "
            "print(T.ready(T._tables, 10**7), T.ready(T._line_bounds, 10**7), "
            "'numba' in sys.modules, T.ready(T._tables, 2**30)); "
            "os.environ['TINVALIDATE_NUMBA'] = '1'; print(T.ready(T._tables, 10))")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "nc"))
    env.pop("TINVALIDATE_NUMBA", None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    # cold is decided from the missing cache index file, without importing numba (0.2-0.4 s)
    assert out == ["False", "False", "False", "True", "True"], out


def test_warm_fills_the_cache_so_mid_size_files_use_the_tokenizer(tmp_path):
    """``python -m tinvalidate.warm io`` (the install-time step) leaves the reader's kernels
    in numba's cache: afterwards a mid-size file takes the compiled path."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "nc"))
    env.pop("TINVALIDATE_NUMBA", None)
    subprocess.run([sys.executable, "-m", "tinvalidate.warm", "io"], env=env, check=True,
                   capture_output=True)
    code = ("from tinvalidate.io import _tokenize as T; "
            "print(T.ready(T._tables, 10**7), T.ready(T._tables, 10**7), "
            "T.ready(T._line_bounds, 10**7))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["True", "True", "True"], out


_NO_COMPILE_AFTER_WARM = r"""
import os, sys
os.environ["TINVALIDATE_NUMBA"] = "1"
import numpy as np
from tinvalidate import TriMesh, validate, _fast
from tinvalidate.fixer import resolve_codes, run_repairs
from tinvalidate.rules import load_rules
from tinvalidate.triangulate import grid_tin

# not warm's mesh: 30 x 40 nodes, shuffled, with a fin, a reversed face and a copy
rng = np.random.default_rng(7)
z = -5.0 - np.abs(rng.normal(size=(30, 40)).cumsum(axis=0))
v, f = grid_tin(z, np.arange(40) * 12.5 + 3e5, 6e6 - np.arange(30) * 12.5, "main")
f = np.concatenate([f, [[f[40, 0], f[40, 1], len(v)]], f[[77]]])
f[300] = f[300, ::-1]
v = np.concatenate([v, v[:1] + [40.0, 9.0, 0.0]])
vp = rng.permutation(len(v))
inv = np.empty_like(vp)
inv[vp] = np.arange(len(vp))
v, f = v[vp], inv[f][rng.permutation(len(f))]
mesh = TriMesh(v, f, coordinates="projected")
for renumber in ("1", "0"):
    os.environ["TINVALIDATE_RENUMBER"] = renumber
    validate(mesh, "default")
    validate(mesh, "strict", ignore=["X601", "X602"])
    validate(mesh, "adcirc", dt=2.0)
    validate(mesh, "schism", dt=2.0)
    run_repairs(mesh, resolve_codes(None), load_rules("default").geometry)
import gc
used = [k for k in gc.get_objects()
        if isinstance(k, _fast.LazyKernel) and k.dispatcher is not None]
compiled = sorted({k.__name__ for k in used if sum(k.dispatcher.stats.cache_misses.values())})
print(len(used), compiled)
"""


def test_after_warm_a_run_on_a_broken_scattered_mesh_compiles_nothing(tmp_path):
    """``python -m tinvalidate.warm`` (all) compiles every kernel a run takes, so a mesh it
    never saw - scattered, with a fin, a reversed face and a copy, on the renumbered and
    the plain kernels, under the default, strict, adcirc and schism rules with a time
    step, and repaired - loads each from numba's cache and compiles none (numba counts
    cache misses)."""
    import os
    import subprocess
    import sys

    pytest.importorskip("numba")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "nc"))
    env.pop("TINVALIDATE_NUMBA", None)
    subprocess.run([sys.executable, "-m", "tinvalidate.warm"], env=env, check=True,
                   capture_output=True)
    out = subprocess.run([sys.executable, "-c", _NO_COMPILE_AFTER_WARM], env=env,
                         capture_output=True, text=True, check=True).stdout.split(" ", 1)
    assert int(out[0]) > 40, out  # the run used the kernels
    assert out[1].strip() == "[]", out
