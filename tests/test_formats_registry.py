"""One format table drives reading, ``--format-in``, the folder search, the pre-commit hook
and docs/formats.md; each of those is checked against the table here, and the table's
sniffing against hand-made files with known formats."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from conftest import run_cli

from tinvalidate.cli import expand_inputs
from tinvalidate.errors import InputError
from tinvalidate.io import FORMATS, read_mesh, sniff_format
from tinvalidate.io import formats as reg

ROOT = Path(__file__).resolve().parents[1]


def test_committed_formats_table_is_generated_from_the_registry():
    assert (ROOT / "docs" / "formats.md").read_text(encoding="utf-8") == \
        reg.formats_markdown(), "docs/formats.md is stale: run `tinvalidate formats " \
                                "--markdown > docs/formats.md`"
    rc, out, _ = run_cli("formats", "--markdown")
    assert rc == 0 and out == reg.formats_markdown()


def test_precommit_pattern_is_the_registry_and_the_folder_search():
    hooks = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text(encoding="utf-8"))
    pattern = hooks[0]["files"]
    assert pattern == reg.precommit_pattern()
    rx = re.compile(pattern)
    for s in sorted(reg.folder_suffixes()):
        assert rx.search(f"meshes/sub/grid{s}"), s
    for name in ("fort.14", "run1/fort.14.orig", "fort.grd"):
        assert rx.search(name), name
    for name in ("dem.tif", "dem.asc", "dem.npz", "grid.ele", "hgrid.ll", "notes.txt",
                 "dir.14/readme"):
        assert not rx.search(name), name


def test_precommit_pattern_folds_case_as_the_folder_search_does(tmp_path):
    """pre-commit passes the hook only the names its ``files:`` regex matches (Python ``re``
    search, pre_commit/commands/run.py), so it must take what a folder search takes."""
    from tinvalidate.cli import _is_mesh_file

    rx = re.compile(yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text(
        encoding="utf-8"))[0]["files"])
    names = ["MESH.14", "Grid.GR3", "FORT.14", "Fort.14.orig", "coast.2DM", "m.MSH", "a.Ply",
             "mesh.14", "DEM.TIF", "Notes.TXT", "Grid.ELE", "HGRID.LL"]
    for n in names:
        (tmp_path / n).write_text("x")
    picked = {n for n in names if _is_mesh_file(tmp_path / n, reg.folder_suffixes())}
    assert picked == {"MESH.14", "Grid.GR3", "FORT.14", "Fort.14.orig", "coast.2DM", "m.MSH",
                      "a.Ply", "mesh.14"}
    assert {n for n in names if rx.search(f"meshes/{n}")} == picked


def test_folder_search_takes_exactly_the_registry_names(tmp_path):
    names = ["a.14", "b.gr3", "c.2dm", "d.node", "d.ele", "e.nc", "f.ply", "g.msh", "fort.14",
             "h.tif", "i.asc", "j.npz", "hgrid.ll", "k.txt", "l.slf", "m.selafin", "n.srf"]
    for n in names:
        (tmp_path / n).write_text("x")
    got = sorted(Path(p).name for p in expand_inputs([str(tmp_path)]))
    assert got == ["a.14", "b.gr3", "c.2dm", "d.node", "e.nc", "f.ply", "fort.14", "g.msh",
                   "l.slf", "m.selafin", "n.srf"]


def test_format_in_names_are_the_registry_rows():
    assert FORMATS == reg.NAMES == ("adcirc", "schism", "2dm", "triangle", "ugrid", "selafin",
                                    "npz", "asc", "geotiff", "meshio")
    assert all(reg.BY_NAME[n].reader is not None for n in reg.NAMES)
    assert {n for n in reg.NAMES if reg.BY_NAME[n].writer} == {"adcirc", "schism", "2dm",
                                                                "meshio"}


@pytest.mark.parametrize(("name", "head", "fmt"), [
    ("grid.grd", b"CDF\x01rest", "ugrid"),         # magic beats the suffix (GMT .grd)
    ("grid.dat", b"\x89HDF\r\n\x1a\nrest", "ugrid"),
    ("dem.bin", b"II*\x00rest", "geotiff"),
    ("arrays", b"PK\x03\x04rest", "npz"),
    # SELAFIN by structure: title record (marker 80, 80 bytes, marker 80), then marker 8
    ("geo.dat", b"\0\0\0P" + b" " * 80 + b"\0\0\0P\0\0\0\x08" + bytes(8), "selafin"),
    ("geo", b"P\0\0\0" + b" " * 80 + b"P\0\0\0\x08\0\0\0" + bytes(8), "selafin"),
    ("fort.14.old", b"title\n2 4\n", "adcirc"),    # by name
    ("hgrid.ll", b"title\n2 4\n", "schism"),
    ("mesh.txt", b"MESH2D\nE3T 1 1 2 3 1\n", "2dm"),  # by content
    ("dem.txt", b"NCOLS 3\nnrows 2\n", "asc"),
    ("m.dat", b"ply\nformat ascii 1.0\n", "meshio"),
    ("m", b"my grid\n 2 4 ! NE NP\n", "adcirc"),
])
def test_sniffing_follows_the_registry(tmp_path, name, head, fmt):
    p = tmp_path / name
    p.write_bytes(head)
    assert sniff_format(p) == fmt


def test_unknown_content_names_every_format(tmp_path):
    p = tmp_path / "x.xyz"
    p.write_text("hello\n")
    with pytest.raises(InputError) as exc:
        read_mesh(p)
    assert str(exc.value).endswith("unknown mesh format .xyz; use --format-in (one of "
                                   + ", ".join(reg.NAMES) + ")")


def test_readers_share_helpers_through_one_module_only():
    """No reader imports a sibling reader's names; shared parsing is io/_cells.py, _text.py."""
    readers = {"adcirc", "sms2dm", "triangle", "ugrid", "raster", "meshio_reader",
               "gmsh_labels", "selafin"}
    for path in (ROOT / "tinvalidate" / "io").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"from \.(\w+) import", text):
            if path.stem != "formats" and path.stem != "__init__":
                assert m.group(1) not in readers or (path.stem, m.group(1)) == (
                    "meshio_reader", "gmsh_labels"), f"{path.name} imports .{m.group(1)}"
