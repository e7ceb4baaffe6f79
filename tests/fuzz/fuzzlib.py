"""Mutation fuzzing of every reader through ``tinvalidate run``: seed files of every format,
byte mutations and truncations, each case run in a forked worker under a memory limit
(RLIMIT_AS) and a wall-clock limit. Used by tests/test_fuzz.py (a few hundred cases) and
tests/fuzz/run_fuzz.py (the long run whose figures the README reports).

Outcome classes: ``exit0``/``exit1``/``exit2`` (allowed), ``exit3`` (internal error),
``oom`` (the memory limit was reached: the reader allocated more than the bytes justify),
``timeout`` (a hang), ``crash`` (the worker died), ``traceback`` (a traceback on stderr).
"""

from __future__ import annotations

import io
import multiprocessing as mp
import os
import random
import re
import resource
import struct
import zipfile
from collections.abc import Callable
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np

OK_CLASSES = ("exit0", "exit1", "exit2")

# a 3 x 3 grid of nodes, 8 triangles: the mesh every seed encodes
_V = np.array([[x, y, 0.1 * (x + 2 * y)] for y in range(3) for x in range(3)], float)
_F = np.array([[i + 3 * j, i + 1 + 3 * j, i + 4 + 3 * j] for j in range(2) for i in range(2)]
              + [[i + 3 * j, i + 4 + 3 * j, i + 3 + 3 * j] for j in range(2) for i in range(2)])


def _fort14() -> bytes:
    lines = ["seed grid", f"{len(_F)} {len(_V)}"]
    lines += [f"{i + 1} {x:g} {y:g} {-z:g}" for i, (x, y, z) in enumerate(_V)]
    lines += [f"{i + 1} 3 {a + 1} {b + 1} {c + 1}" for i, (a, b, c) in enumerate(_F)]
    lines += ["1 = NOPE", "3 = NETA", "3 = NVDLL", "1", "2", "3",
              "1 = NBOU", "5 = NVEL", "5 0 = NVELL", "3", "6", "9", "8", "7"]
    return ("\n".join(lines) + "\n").encode()


def _2dm() -> bytes:
    lines = ["MESH2D"] + [f"E3T {i + 1} {a + 1} {b + 1} {c + 1} 1" for i, (a, b, c) in
                         enumerate(_F)]
    lines += [f"ND {i + 1} {x:g} {y:g} {z:g}" for i, (x, y, z) in enumerate(_V)]
    lines += ["NS 1 2 3 6 -9"]
    return ("\n".join(lines) + "\n").encode()


def _node() -> bytes:
    lines = [f"{len(_V)} 2 1 1"] + [f"{i + 1} {x:g} {y:g} {z:g} 1" for i, (x, y, z) in
                                    enumerate(_V)]
    return ("\n".join(lines) + "\n").encode()


def _ele() -> bytes:
    lines = [f"{len(_F)} 3 0"] + [f"{i + 1} {a + 1} {b + 1} {c + 1}" for i, (a, b, c) in
                                  enumerate(_F)]
    return ("\n".join(lines) + "\n").encode()


def _asc() -> bytes:
    z = _V[:, 2].reshape(3, 3)[::-1]
    body = "\n".join(" ".join(f"{v:g}" for v in row) for row in z)
    return (f"ncols 3\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n"
            f"{body}\n").encode()


def _npz() -> bytes:
    buf = io.BytesIO()
    np.savez(buf, z=_V[:, 2].reshape(3, 3), x=np.arange(3.0), y=np.arange(3.0))
    return buf.getvalue()


def _meshio(suffix: str, **kw) -> Callable[[], bytes]:
    def make() -> bytes:
        import tempfile

        import meshio

        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / f"m{suffix}"
            meshio.write_points_cells(str(p), _V, [("triangle", _F)], **kw)
            # meshio stamps the time into its comments: fixed, so seeds are reproducible
            return re.sub(rb"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d+", b"2000-01-01T00:00:00.000000",
                          p.read_bytes())
    return make


def _ugrid() -> bytes:
    import tempfile

    from scipy.io import netcdf_file

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.nc"
        with netcdf_file(p, "w") as nc:
            nc.createDimension("nMesh2_node", len(_V))
            nc.createDimension("nMesh2_face", len(_F))
            nc.createDimension("Three", 3)
            m = nc.createVariable("Mesh2", "i4", ())
            m[...] = 0  # unassigned, scipy writes whatever memory held
            m.cf_role = "mesh_topology"
            m.topology_dimension = 2
            m.node_coordinates = "Mesh2_node_x Mesh2_node_y"
            m.face_node_connectivity = "Mesh2_face_nodes"
            x = nc.createVariable("Mesh2_node_x", "f8", ("nMesh2_node",))
            x[:] = _V[:, 0]
            y = nc.createVariable("Mesh2_node_y", "f8", ("nMesh2_node",))
            y[:] = _V[:, 1]
            f = nc.createVariable("Mesh2_face_nodes", "i4", ("nMesh2_face", "Three"))
            f.start_index = 0
            f[:] = _F
        return p.read_bytes()


# boundary rank of each node of the 3 x 3 grid, counterclockwise from node 1; 0 inside
_IPOBO = [1, 2, 3, 8, 0, 4, 7, 6, 5]


def _cli() -> bytes:
    """The TELEMAC boundary conditions file of the SELAFIN seed: one wall line per boundary
    node, LIHBOR LIUBOR LIVBOR HBOR UBOR VBOR AUBOR LITBOR TBOR ATBOR BTBOR N K."""
    nodes = sorted((k, i + 1) for i, k in enumerate(_IPOBO) if k)
    return "".join(f"2 2 2 0.0 0.0 0.0 0.0 2 0.0 0.0 0.0 {n} {k}\n" for k, n in nodes).encode()


def _selafin() -> bytes:
    """TELEMAC SELAFIN, big-endian single precision, with a DATE record and the BOTTOM
    variable at one time step (the record layout of tinvalidate/io/selafin.py)."""
    def rec(payload: bytes) -> bytes:
        return struct.pack(">i", len(payload)) + payload + struct.pack(">i", len(payload))

    n = len(_V)
    out = [rec(b"seed grid".ljust(72) + b"SERAFIN "), rec(struct.pack(">2i", 1, 0)),
           rec(b"BOTTOM".ljust(16) + b"M".ljust(16)),
           rec(struct.pack(">10i", 1, 0, 0, 0, 0, 0, 0, 0, 0, 1)),
           rec(struct.pack(">6i", 2000, 1, 1, 0, 0, 0)),
           rec(struct.pack(">4i", len(_F), n, 3, 1)),
           rec(struct.pack(f">{_F.size}i", *(_F.reshape(-1) + 1))),
           rec(struct.pack(f">{n}i", *_IPOBO)),
           rec(struct.pack(f">{n}f", *_V[:, 0])), rec(struct.pack(f">{n}f", *_V[:, 1])),
           rec(struct.pack(">f", 0.0)), rec(struct.pack(f">{n}f", *_V[:, 2]))]
    return b"".join(out)


SEEDS: dict[str, Callable[[], bytes]] = {
    "seed.14": _fort14, "hgrid.gr3": _fort14, "seed.2dm": _2dm, "seed.node": _node,
    "seed.asc": _asc, "seed.npz": _npz, "seed.nc": _ugrid, "seed.slf": _selafin,
    "seed.ply": _meshio(".ply", binary=False), "bin.ply": _meshio(".ply", binary=True),
    "seed.obj": _meshio(".obj"), "seed.off": _meshio(".off"),
    "seed.stl": _meshio(".stl", binary=False), "bin.stl": _meshio(".stl", binary=True),
    "seed.vtk": _meshio(".vtk", binary=False), "seed.vtu": _meshio(".vtu", binary=False),
    "seed.msh": _meshio(".msh", file_format="gmsh22", binary=False),
    "v41.msh": _meshio(".msh", file_format="gmsh", binary=False),
}


def seeds() -> dict[str, bytes]:
    return {name: make() for name, make in SEEDS.items()}


# --- mutations --------------------------------------------------------------------------------
_TOKENS = [b"0", b"-1", b"1e400", b"nan", b"inf", b"-inf", b"9223372036854775808",
           b"99999999999", b"-5", b"1e155", b"\x00", b"\xff\xfe", b"\n", b"\r", b" ", b"#",
           b"end_header", b"$Nodes", b"$EndNodes", b"3", b"abc", b"2147483648"]


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One random mutation: truncate, flip bytes, replace a number by an extreme token,
    delete or duplicate a line, insert junk."""
    kind = rng.randrange(7)
    b = bytearray(data)
    if not b:
        return bytes(rng.choice(_TOKENS))
    if kind == 0:  # truncate anywhere
        return bytes(b[:rng.randrange(len(b))])
    if kind == 1:  # flip a few bytes
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    lines = bytes(b).split(b"\n")
    i = rng.randrange(len(lines))
    if kind == 2:  # replace a token on a line by an extreme one
        tok = lines[i].split()
        if tok:
            tok[rng.randrange(len(tok))] = rng.choice(_TOKENS)
            lines[i] = b" ".join(tok)
    elif kind == 3:
        del lines[i]
    elif kind == 4:
        lines.insert(i, lines[i])
    elif kind == 5:
        lines.insert(i, rng.choice(_TOKENS) * rng.randint(1, 3))
    else:  # binary: overwrite 4 or 8 bytes with an extreme integer
        pos = rng.randrange(len(b))
        val = rng.choice([0xFFFFFFFF, 0x7FFFFFFF, 2**31, 10**9, 0])
        b[pos:pos + 4] = struct.pack("<I", val)
        return bytes(b)
    return b"\n".join(lines)


def npz_bomb(n_bytes: int = 400_000_000) -> bytes:
    """A small .npz whose one array decompresses to ``n_bytes`` of zeros."""
    buf = io.BytesIO()
    header = io.BytesIO()
    side = int((n_bytes // 8) ** 0.5)
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                                  "shape": (side, side)})
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf, zf.open("z.npy", "w",
                                                                         force_zip64=True) as fh:
        fh.write(header.getvalue())
        chunk = bytes(1 << 20)
        left = side * side * 8
        while left > 0:
            fh.write(chunk[:min(left, len(chunk))])
            left -= len(chunk)
    return buf.getvalue()


# --- the bounded worker ------------------------------------------------------------------------
def _worker(conn, mem_bytes: int) -> None:
    import tinvalidate.cli as cli  # noqa: F401  (imports done before the limit)
    from tinvalidate.cli import main

    soft = _vm_size() + mem_bytes
    resource.setrlimit(resource.RLIMIT_AS, (soft, soft))
    while True:
        args = conn.recv()
        if args is None:
            return
        out, err = io.StringIO(), io.StringIO()
        try:
            with redirect_stdout(out), redirect_stderr(err):
                rc = main(list(args))
        except BaseException as exc:  # the harness reports it
            rc = 99
            err.write(f"{type(exc).__name__}: {exc}")
        conn.send((rc, out.getvalue()[-2000:], err.getvalue()[-2000:]))


def _vm_size() -> int:
    with open("/proc/self/status") as fh:
        for ln in fh:
            if ln.startswith("VmSize:"):
                return int(ln.split()[1]) * 1024
    return 0


class Runner:
    """``tinvalidate`` main() in a forked worker under a memory and time limit; restarted
    after a hang or a crash."""

    def __init__(self, mem_bytes: int = 1 << 30, timeout: float = 10.0):
        self.mem_bytes, self.timeout = mem_bytes, timeout
        self.ctx = mp.get_context("fork")
        self.proc = None
        self.conn = None

    def _start(self) -> None:
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, args=(child, self.mem_bytes),
                                     daemon=True)
        self.proc.start()

    def run(self, *args: str) -> tuple[str, str]:
        """(outcome class, stderr) of one ``tinvalidate ARGS``."""
        if self.proc is None or not self.proc.is_alive():
            self._start()
        self.conn.send(args)
        if not self.conn.poll(self.timeout):
            self.proc.kill()
            self.proc.join()
            self.proc = None
            return "timeout", ""
        try:
            rc, _out, err = self.conn.recv()
        except EOFError:
            self.proc = None
            return "crash", ""
        if "out of memory" in err or "MemoryError" in err:
            return "oom", err
        if "Traceback" in err:
            return "traceback", err
        return (f"exit{rc}" if rc in (0, 1, 2, 3) else "crash"), err

    def close(self) -> None:
        if self.proc is not None and self.proc.is_alive():
            self.conn.send(None)
            self.proc.join(5)
            if self.proc.is_alive():
                self.proc.kill()


def truncations(data: bytes, limit: int) -> list[bytes]:
    """The file cut at each of its first ``limit`` line ends (headers cut short)."""
    cuts = [i + 1 for i, c in enumerate(data) if c == 10][:limit]
    return [data[:1]] + [data[:c] for c in cuts] + [data[:c - 1] for c in cuts]


def cases(n_cases: int, seed: int, cut_lines: int = 6) -> list[tuple[str, bytes]]:
    """Every seed cut at its first ``cut_lines`` line ends, then random mutations cycling over
    the formats, ``n_cases`` in all."""
    rng = random.Random(seed)
    base = seeds()
    names = sorted(base)
    out = [(name, d) for name in names for d in truncations(base[name], cut_lines)]
    k = 0
    while len(out) < n_cases:
        name = names[k % len(names)]
        data = base[name]
        for _ in range(rng.choice((1, 1, 2, 3))):
            data = mutate(data, rng)
        out.append((name, data))
        k += 1
    return out[:n_cases]


def fuzz(root: Path, n_cases: int, seed: int, runner: Runner,
         on_case: Callable[[str, str, str], None] | None = None) -> dict[str, int]:
    """Write ``n_cases`` cut or mutated seed files under ``root``, run each, count outcome
    classes; the files of cases outside exit 0/1/2 are kept for a look."""
    rng = random.Random(seed + 1)
    counts: dict[str, int] = {}
    root.mkdir(parents=True, exist_ok=True)
    for k, (name, data) in enumerate(cases(n_cases, seed)):
        folder = root / f"c{k:05d}"
        folder.mkdir()
        path = folder / name
        path.write_bytes(data)
        if name == "seed.node":
            (folder / "seed.ele").write_bytes(mutate(_ele(), rng) if rng.random() < .5
                                              else _ele())
        if name == "seed.slf":
            (folder / "seed.cli").write_bytes(mutate(_cli(), rng) if rng.random() < .5
                                              else _cli())
        outcome, err = runner.run("run", str(path), "-q", "--rules", "strict")
        counts[outcome] = counts.get(outcome, 0) + 1
        if on_case is not None:
            on_case(str(path), outcome, err)
        if outcome in OK_CLASSES:
            for p in folder.iterdir():
                os.unlink(p)
            folder.rmdir()
    return counts
