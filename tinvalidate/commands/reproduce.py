"""``tinvalidate reproduce OUTDIR [--quick]``: regenerate the paper's tables, figures and
numbers from matplotlib's sample data, with a report that sets each beside the paper's."""

from __future__ import annotations

import sys
from typing import Any

import click


class _Stages:
    """A rich progress bar over the protocol's stages, on stderr, only when stderr is a
    terminal (pipelines and CI logs get none)."""

    def __init__(self, stages: tuple[str, ...], enabled: bool):
        self.stages = stages
        self.enabled = enabled
        self._p: Any = None
        self._task: Any = None
        self._done = -1

    def __enter__(self) -> _Stages:
        if self.enabled:
            import rich.progress as rp
            from rich.console import Console

            self._p = rp.Progress(rp.SpinnerColumn(), rp.TextColumn("[bold]reproduce"),
                                  rp.BarColumn(), rp.MofNCompleteColumn(),
                                  rp.TextColumn("{task.description}"), rp.TimeElapsedColumn(),
                                  console=Console(stderr=True), transient=True)
            self._task = self._p.add_task("starting", total=len(self.stages))
            self._p.start()
        return self

    def __call__(self, stage: str) -> None:
        self._done += 1
        if self._p is not None:
            self._p.update(self._task, description=stage, completed=self._done)

    def __exit__(self, *exc: object) -> None:
        if self._p is not None:
            self._p.update(self._task, completed=len(self.stages))
            self._p.stop()


@click.command("reproduce")
@click.argument("outdir", type=click.Path(file_okay=False))
@click.option("--quick", is_flag=True, help="Only the stride-4 Jacksboro mesh (Table 4, "
              "4.5-4.7) and the topobathy experiments: a few seconds.")
def command(outdir: str, quick: bool) -> None:
    """Regenerate the paper's experiments into OUTDIR: table1.csv ... table4.csv,
    results.json, Figures 2-8 (PNG and SVG) and report.md (computed beside printed values).

    Exit status 1 when a computed value does not agree with the paper's printed value at
    the paper's precision.
    """
    from ..reproduce import ALL_STAGES, reproduce

    with _Stages(ALL_STAGES, sys.stderr.isatty()) as progress:
        rep = reproduce(outdir, quick=quick, progress=progress)
    bad = rep.disagreements
    click.echo(f"{rep.compared - len(bad)} of {rep.compared} printed values agree with the "
               f"paper ({'quick' if quick else 'full'} run, {rep.elapsed:.1f} s)")
    for r in bad:
        click.echo(f"  differs: {r['section']} {r['label']}: paper {r['paper']}, "
                   f"computed {r['rounded']}")
    click.echo(f"wrote {len(rep.outputs['tables'])} tables, results.json, "
               f"{len(rep.outputs['figures'])} figure files and report.md to {rep.outdir}")
    if bad:
        sys.exit(1)
