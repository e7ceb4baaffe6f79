"""The format registry: one row per input format (like meshio's ``register_format``).

Each :class:`Format` names its ``--format-in`` name, the suffixes and file names it claims,
the magic bytes that identify it whatever the suffix, how its content is recognised when
neither does, its reader and writer, and what the format can carry (the file's own labels,
boundary declarations, elevations). :func:`tinvalidate.io.read_mesh`, ``--format-in``, the
command line's folder search, the pre-commit hook's file pattern and docs/formats.md are all
derived from :data:`FORMATS`. Readers and writers are imported on first use only.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..mesh import TriMesh


@dataclass(frozen=True)
class ReadOptions:
    """What ``read_mesh`` passes on: quad splitting, and a raster's diagonal rule and stride."""

    split_quads: bool = False
    rule: str = "main"
    stride: int = 1


Reader = Callable[[Path, str, ReadOptions], "TriMesh"]
Writer = Callable[["TriMesh", str], bytes]  # (mesh, output suffix) -> the file's bytes


@dataclass(frozen=True)
class Format:
    """One input format. ``suffixes`` pick it by file suffix (lower case), ``prefixes`` by
    file name (``fort.14`` has no meaningful suffix), ``magic`` by the first bytes (binary
    containers, checked before the suffix, except for meshio's suffixes), ``sniff`` by the
    first lines of a file nothing else identified. ``folder``: the suffixes a folder search
    and the pre-commit hook pick up (rasters are not necessarily meshes; ``.ele`` comes with
    its ``.node``); ``folder_names``: whether they also pick up files by ``prefixes``.
    ``labels``, ``boundaries``, ``elevations`` say what the format carries (None: nothing)."""

    name: str
    title: str
    reader: Reader
    suffixes: tuple[str, ...] = ()
    prefixes: tuple[str, ...] = ()
    magic: tuple[bytes, ...] = ()
    sniff: Callable[[list[str]], bool] | None = None
    binary_sniff: Callable[[bytes], bool] | None = None  # the first bytes' structure
    writer: Writer | None = None
    raster: bool = False
    folder: tuple[str, ...] | None = None  # None: all of ``suffixes``
    folder_names: bool = True  # a folder search also takes files named by ``prefixes``
    extra: str | None = None  # the optional dependency it needs, as a pip extra or package
    labels: str | None = None
    boundaries: str | None = None
    elevations: str | None = None

    @property
    def folder_suffixes(self) -> tuple[str, ...]:
        return () if self.raster else self.suffixes if self.folder is None else self.folder


# --- readers and writers, imported on first use -------------------------------------------
def _adcirc(path: Path, fmt: str, o: ReadOptions) -> TriMesh:
    from .adcirc import read_adcirc
    return read_adcirc(path, o.split_quads, fmt)


def _2dm(path: Path, fmt: str, o: ReadOptions) -> TriMesh:
    from .sms2dm import read_2dm
    return read_2dm(path, o.split_quads)


def _triangle(path: Path, fmt: str, o: ReadOptions) -> TriMesh:
    from .triangle import read_triangle
    return read_triangle(path)


def _ugrid(path: Path, fmt: str, o: ReadOptions) -> TriMesh:
    from .ugrid import read_ugrid
    return read_ugrid(path, o.split_quads)


def _raster(path: Path, fmt: str, o: ReadOptions) -> TriMesh:
    from .raster import read_raster
    return read_raster(path, fmt, o.rule, o.stride)


def _selafin(path: Path, fmt: str, o: ReadOptions) -> TriMesh:
    from .selafin import read_selafin
    return read_selafin(path, o.split_quads)


def _selafin_like(head: bytes) -> bool:
    from .selafin import looks_like_selafin
    return looks_like_selafin(head)


def _meshio(path: Path, fmt: str, o: ReadOptions) -> TriMesh:
    from .meshio_reader import read_meshio
    return read_meshio(path)


def _write_fort14(mesh: TriMesh, suffix: str) -> bytes:
    from .writers import fort14_text
    return fort14_text(mesh).encode("utf-8")


def _write_2dm(mesh: TriMesh, suffix: str) -> bytes:
    from .writers import twodm_text
    return twodm_text(mesh).encode("utf-8")


def _write_meshio(mesh: TriMesh, suffix: str) -> bytes:
    """PLY and gmsh .msh by tinvalidate's own writers (.msh with its labels, physical groups
    and boundary line elements), the others by meshio: vertices and triangles only."""
    if suffix == ".ply":
        from .writers import ply_bytes

        return ply_bytes(mesh, f"tinvalidate fix of {Path(mesh.source or 'mesh').name}")
    if suffix == ".msh":
        from .writers import gmsh22_text

        return gmsh22_text(mesh).encode("utf-8")
    import contextlib
    import io
    import tempfile

    import meshio
    import numpy as np

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f"m{suffix}"
        with contextlib.redirect_stdout(io.StringIO()):
            meshio.write_points_cells(str(p), np.asarray(mesh.vertices),
                                      [("triangle", np.asarray(mesh.faces, np.int64))])
        return p.read_bytes()


def _adcirc_like(head: list[str]) -> bool:
    """A title line, then ``NE NP`` (two integers; a ``!`` comment may follow)."""
    if len(head) < 2:
        return False
    tok = head[1].replace("!", " ").split()
    return len(tok) >= 2 and all(t.lstrip("-").isdigit() for t in tok[:2])


def _first_word(*words: str, fold: bool = False) -> Callable[[list[str]], bool]:
    def test(head: list[str]) -> bool:
        first = head[0].split() if head else []
        return bool(first) and (first[0].lower() if fold else first[0]) in words
    return test


FULL_LABELS = "node and element numbers"
DEPTH = "depth (z = -depth)"

FORMATS: tuple[Format, ...] = (
    Format("adcirc", "ADCIRC fort.14 / .grd", _adcirc, (".14", ".grd"),
           ("fort.14", "fort.grd"), sniff=_adcirc_like, writer=_write_fort14,
           labels=FULL_LABELS, boundaries="open and land boundary sections (barriers, pairs)",
           elevations=DEPTH),
    # hgrid.gr3 has its suffix; its siblings (hgrid.ll, hgrid.utm) are copies of one grid
    Format("schism", "SCHISM hgrid.gr3 / .gr3", _adcirc, (".gr3",), ("hgrid",),
           folder_names=False, writer=_write_fort14, labels=FULL_LABELS,
           boundaries="open and land boundary sections", elevations=DEPTH),
    Format("2dm", "SMS .2dm", _2dm, (".2dm",), sniff=_first_word("MESH2D"),
           writer=_write_2dm, labels=FULL_LABELS, boundaries="node strings (NS)",
           elevations="z"),
    Format("triangle", "Triangle .node + .ele", _triangle, (".node", ".ele"),
           folder=(".node",), labels="vertex and triangle numbers (0- or 1-based)",
           elevations="first vertex attribute"),
    Format("ugrid", "UGRID netCDF", _ugrid, (".nc", ".nc4"),
           magic=(b"CDF", b"\x89HDF\r\n\x1a\n"), extra="`tinvalidate[netcdf]` for netCDF-4",
           labels="start_index numbering", boundaries="boundary_node_connectivity",
           elevations="altitude or depth node variable"),
    Format("selafin", "TELEMAC SELAFIN / Serafin geometry", _selafin,
           (".slf", ".selafin", ".srf"), binary_sniff=_selafin_like,
           labels="node and element positions (TELEMAC numbers by position)",
           boundaries="the .cli beside it, checked against IPOBO on reading",
           elevations="BOTTOM / FOND variable, first time step"),
    Format("npz", "raster .npz (numpy arrays)", _raster, (".npz",), magic=(b"PK\x03\x04",),
           raster=True, boundaries="nodata mask", elevations="z"),
    Format("asc", "raster ESRI ASCII grid", _raster, (".asc",),
           sniff=_first_word("ncols", fold=True), raster=True, boundaries="nodata mask",
           elevations="z"),
    Format("geotiff", "raster GeoTIFF", _raster, (".tif", ".tiff"),
           magic=(b"II*\x00", b"MM\x00*"), raster=True, extra="`rasterio`",
           boundaries="nodata mask", elevations="band 1"),
    Format("meshio", "meshio (PLY, OBJ, OFF, STL, VTK, gmsh, XDMF, MED, Medit, Abaqus)",
           _meshio, (".ply", ".obj", ".off", ".vtk", ".vtu", ".stl", ".msh", ".xdmf", ".xmf",
                     ".med", ".mesh", ".inp"),
           sniff=_first_word("ply", "OFF", "solid"), writer=_write_meshio,
           labels="gmsh node and element tags",
           boundaries="gmsh line elements (physical tags)", elevations="z of the points"),
)

BY_NAME: dict[str, Format] = {f.name: f for f in FORMATS}
NAMES: tuple[str, ...] = tuple(BY_NAME)
MESHIO_SUFFIXES = frozenset(BY_NAME["meshio"].suffixes)
# every claimed suffix to its format: a suffix belongs to one format
SUFFIX_FORMAT: dict[str, str] = {s: f.name for f in FORMATS for s in f.suffixes}
if len(SUFFIX_FORMAT) != sum(len(f.suffixes) for f in FORMATS):  # pragma: no cover
    raise RuntimeError("a file suffix is claimed by two formats")
# the sniff order of the content: binary magic, then the first-line words, then fort.14's
# two integers on its second line (the loosest test, last)
_SNIFF_ORDER = ("2dm", "asc", "meshio", "adcirc")


def magic_format(raw: bytes) -> str | None:
    """The format whose magic bytes ``raw`` starts with (a GMT ``.grd`` is netCDF)."""
    for f in FORMATS:
        if any(raw.startswith(m) for m in f.magic) or (
                f.binary_sniff is not None and f.binary_sniff(raw)):
            return f.name
    return None


def name_format(name: str) -> str | None:
    """The format a file name claims (``fort.14*``, ``hgrid*``), lower-cased name."""
    for f in FORMATS:
        if any(name.startswith(p) for p in f.prefixes):
            return f.name
    return None


def content_format(head: list[str]) -> str | None:
    """The format the first lines of a text file look like, or None."""
    for name in _SNIFF_ORDER:
        sniff = BY_NAME[name].sniff
        if sniff is not None and sniff(head):
            return name
    return None


def folder_suffixes() -> frozenset[str]:
    """Suffixes a folder search (and the pre-commit hook) picks up."""
    return frozenset(s for f in FORMATS for s in f.folder_suffixes)


def folder_prefixes() -> tuple[str, ...]:
    return tuple(p for f in FORMATS if f.folder_names and not f.raster for p in f.prefixes)


def precommit_pattern() -> str:
    """The pre-commit hook's ``files:`` regex: the folder search's names and suffixes, case
    folded as the folder search folds them (``MESH.14``, ``Grid.GR3``); pre-commit compiles it
    with Python's ``re`` (pre_commit/commands/run.py: filter_by_include_exclude), where a
    leading ``(?i)`` is the whole pattern's flag."""
    pre = "|".join(re.escape(p) for p in folder_prefixes())
    suf = "|".join(sorted(re.escape(s[1:]) for s in folder_suffixes()))
    return f"(?i)(^|/)(({pre})[^/]*|[^/]+\\.({suf}))$"


def formats_markdown() -> str:
    """docs/formats.md: the registry as a table."""
    out = ["# Input formats", "",
           "Generated from the format registry (`tinvalidate/io/formats.py`) by "
           "`tinvalidate formats --markdown`; do not edit by hand.", "",
           "The format comes from `--format-in NAME`, else the file's magic bytes, its name "
           "(`fort.14`, `hgrid.gr3`), its suffix, and last its first lines. A folder given "
           "to `tinvalidate run` (and the pre-commit hook) takes every name and suffix here "
           "except those marked *not folder*. `tinvalidate fix` writes its output in the "
           "input's format where the last column says yes (fort.14 text for fort.14/.grd/gr3 "
           "inputs, with their labels and boundary sections); from any other input the "
           "meshio format the output's suffix names (vertices and triangles; a name of no "
           "format: the input's own meshio format, else PLY). An output named for another "
           "format is refused.", "",
           "| `--format-in` | format | names | labels | boundaries | elevations | fix writes |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for f in FORMATS:
        names = [f"`{p}*`" + ("" if f.folder_names else " (not folder)") for p in f.prefixes]
        names += [f"`{s}`" + ("" if s in f.folder_suffixes else " (not folder)")
                  for s in f.suffixes]
        title = f.title + (f" (needs {f.extra})" if f.extra else "")
        out.append(f"| `{f.name}` | {title} | {', '.join(names)} | {f.labels or '—'} | "
                   f"{f.boundaries or '—'} | {f.elevations or '—'} | "
                   f"{'yes' if f.writer else '—'} |")
    return "\n".join(out) + "\n"
