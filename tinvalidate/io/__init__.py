"""One ``read_mesh`` in front of one small reader module per format."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..mesh import TriMesh

ADCIRC_SUFFIXES = {".14", ".grd"}
MESHIO_SUFFIXES = {".ply", ".obj", ".off", ".vtk", ".vtu", ".stl", ".msh", ".xdmf", ".xmf",
                   ".med", ".mesh", ".inp"}


def sniff_format(path: Path) -> str:
    """The reader for a path: by suffix, else by content (``fort.14`` has no suffix)."""
    suffix = path.suffix.lower()
    if suffix in ADCIRC_SUFFIXES or path.name.lower().startswith("fort.14"):
        return "adcirc"
    if suffix in MESHIO_SUFFIXES:
        return "meshio"
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096).decode("utf-8", "replace").splitlines()
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", str(path)) from None
    if len(head) >= 2 and len(head[1].split()) >= 2 and all(
            t.lstrip("-").isdigit() for t in head[1].split()[:2]):
        return "adcirc"
    raise InputError(f"unknown mesh format {suffix or '(no suffix)'}; use --format-in",
                     str(path))


def read_mesh(path: str | Path, format: str | None = None) -> TriMesh:
    """Read a mesh file, or a built-in ``sample:NAME?rule=…&stride=…``.

    Raises ``InputError`` (one line: file, line, problem) for anything malformed; input
    files are opened read-only.
    """
    spec = str(path)
    if spec.startswith("sample:"):
        from ..samples import load_sample
        return load_sample(spec)
    p = Path(spec)
    if not p.exists():
        raise InputError("no such file", spec)
    if p.is_dir():
        raise InputError("is a directory, not a mesh file", spec)
    fmt = format or sniff_format(p)
    if fmt == "adcirc":
        from .adcirc import read_adcirc
        return read_adcirc(p)
    if fmt == "meshio":
        from .meshio_reader import read_meshio
        return read_meshio(p)
    raise InputError(f"unknown input format {fmt!r}", spec)
