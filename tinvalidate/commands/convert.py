"""``tinvalidate convert MESH OUT.zarr``: the chunked store the Dask engine checks partition
by partition (see :mod:`tinvalidate.dask_engine.store`)."""

from __future__ import annotations

import click


@click.command("convert")
@click.argument("mesh")
@click.argument("out", type=click.Path(file_okay=False))
@click.option("--chunk", type=click.IntRange(min=1), default=1 << 20, show_default=True,
              help="Rows (vertices, faces) per chunk: the unit each Dask task reads.")
def command(mesh: str, out: str, chunk: int) -> None:
    """Write MESH to a chunked zarr store OUT.zarr for --engine dask (a fort.14 streamed chunk
    by chunk, never whole in memory)."""
    from pathlib import Path

    from ..dask_engine.store import convert
    from ..errors import InputError

    if Path(out).suffix != ".zarr":
        raise InputError(f"{out}: the store's name must end in .zarr")
    if Path(out).exists():
        raise InputError(f"{out}: exists; the store is written new (remove it first)")
    attrs = convert(mesh, out, chunk)
    kept = ", ".join(attrs["declarations"]) or "none"
    click.echo(f"wrote {out} from {mesh} ({attrs['format']}, chunks of {chunk} rows; "
               f"declarations kept: {kept}; not carried: {attrs['not_carried']})")
