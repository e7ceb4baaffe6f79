"""Re-run the README's performance figures from their own commands (issue 22: every figure
carries its command and reproduces within its stated noise).

The commands' single source is the README: every markdown table with a ``command`` column,
each row's backticked command there (``same``: the row above's). A row is run when that cell
is one backticked command, optionally followed by a parenthesised remark; a cell of several
steps in prose (``a`` then ``b`` three times ...) is listed as manual, not guessed at.
``python`` is this interpreter, ``tinvalidate`` the one installed beside it, ``DIR`` the
``--dir`` folder; leading ``VAR=value`` words are the run's environment.

Each command runs ``--passes`` times, every pass in a fresh process and all rows of a pass
before the next pass; each run's full output goes to ``--log DIR/row<line>-pass<k>.log``.
Then per row it prints the README's figures, the load average at each run's start and the
output with every number shown for each pass side by side (``2.17|2.31``), so a reader can
state the noise. Run: ``python benchmarks/readme_figures.py [--only bench_core] [--passes 2]
[--list]``.
"""

from __future__ import annotations

import argparse
import itertools
import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPAN = re.compile(r"`([^`]+)`")
ONE_COMMAND = re.compile(r"`[^`]+`(\s*\(.*\))?")  # `cmd` or `cmd` (remark)
ENV_WORD = re.compile(r"\s*([A-Za-z_]\w*)=(\$\([^)]*\)|\S+)(\s+|$)")
NUMBER = re.compile(r"(?<![\w.])[-+]?\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?(?![\w])")


@dataclass
class Row:
    """One table row: its README line, cells by header, the command cell's backticked spans,
    and the command that is run (None: manual)."""

    line: int
    cells: dict[str, str]
    spans: list[str]
    command: str | None

    @property
    def what(self) -> str:
        return next(iter(self.cells.values()))


def split_cells(line: str) -> list[str]:
    """The cells of a markdown table line; a ``|`` inside backticks is text."""
    cells, cur, code = [], [], False
    for ch in line.strip().strip("|"):
        if ch == "`":
            code = not code
        if ch == "|" and not code:
            cells.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
    cells.append("".join(cur).strip())
    return cells


def parse_rows(text: str) -> list[Row]:
    """The rows of every table of ``text`` whose header has a ``command`` column."""
    rows: list[Row] = []
    header: list[str] | None = None
    for no, line in enumerate(text.splitlines(), 1):
        if not line.lstrip().startswith("|"):
            header = None
            continue
        cells = split_cells(line)
        if header is None:
            header = [c.lower() for c in cells]
            continue
        if "command" not in header or set("".join(cells)) <= set("-: "):
            continue
        named = dict(zip(header, cells, strict=False))
        cell = named["command"]
        if cell.lower() == "same" and rows and rows[-1].line == no - 1:
            rows.append(Row(no, named, rows[-1].spans, rows[-1].command))
            continue
        spans = SPAN.findall(cell)
        runnable = ONE_COMMAND.fullmatch(cell) is not None and "$(" not in spans[0]
        rows.append(Row(no, named, spans, spans[0] if runnable else None))
    return rows


def split_command(command: str) -> tuple[dict[str, str], list[str]]:
    """(leading ``VAR=value`` words, the argument list) of a README command."""
    env: dict[str, str] = {}
    while m := ENV_WORD.match(command):
        env[m.group(1)] = m.group(2)
        command = command[m.end():]
    return env, shlex.split(command)


def resolve(argv: list[str], folder: str) -> list[str]:
    """The argument list to run here: ``python`` is this interpreter, ``tinvalidate`` the
    console script beside it, ``DIR`` the given folder."""
    exe = {"python": [sys.executable]}
    script = Path(sys.executable).with_name("tinvalidate")
    exe["tinvalidate"] = [str(script)] if script.exists() else [sys.executable, "-m",
                                                                 "tinvalidate"]
    head = exe.get(argv[0], argv[:1])
    return head + [folder if a == "DIR" else a for a in argv[1:]]


def run(row: Row, k: int, a: argparse.Namespace) -> dict:
    """One pass of ``row``'s command in a fresh process; its output logged."""
    env, argv = split_command(row.command or "")
    load = os.getloadavg()
    t0 = time.perf_counter()
    p = subprocess.run(resolve(argv, a.dir), cwd=ROOT, env={**os.environ, **env},
                       capture_output=True, text=True, timeout=a.timeout)
    wall = time.perf_counter() - t0
    log = Path(a.log) / f"row{row.line}-pass{k}.log"
    log.write_text(f"$ {row.command}\n# pass {k}, load average {load}, exit {p.returncode}, "
                   f"{wall:.1f} s\n{p.stdout}\n--- stderr ---\n{p.stderr}", encoding="utf-8")
    print(f"line {row.line} pass {k}: exit {p.returncode}, {wall:.1f} s -> {log}", flush=True)
    return {"load": load[0], "exit": p.returncode, "wall": wall, "out": p.stdout}


def side_by_side(outputs: list[str]) -> list[str]:
    """The outputs' lines that hold a number, one line per line position: where the passes'
    lines differ only in their numbers, each number as ``pass1|pass2|...`` (once if all
    equal); otherwise each pass's line on its own."""
    per = [[ln for ln in out.splitlines() if NUMBER.search(ln)] for out in outputs]
    merged = []
    for lines in itertools.zip_longest(*per, fillvalue=""):
        shapes = {NUMBER.sub("#", ln) for ln in lines}
        if len(shapes) > 1:
            merged += [f"[pass {k}] {ln}" for k, ln in enumerate(lines, 1)]
            continue
        nums = zip(*(NUMBER.findall(ln) for ln in lines), strict=True)
        it = ("|".join(n) if len(set(n)) > 1 else n[0] for n in nums)
        merged.append(NUMBER.sub(lambda _, it=it: next(it), lines[0]))
    return merged


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--readme", default=str(ROOT / "README.md"))
    ap.add_argument("--only", help="run only rows whose command or first cell contain this")
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--log", default="readme-figures-logs", help="folder for the run logs")
    ap.add_argument("--dir", default=None, help="what DIR stands for (default: LOG/cache)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds per run")
    ap.add_argument("--list", action="store_true", help="print the rows and commands only")
    a = ap.parse_args(argv)
    rows = parse_rows(Path(a.readme).read_text(encoding="utf-8"))
    if a.only:
        rows = [r for r in rows if a.only in (r.command or "") or a.only in r.what]
    if a.list:
        for r in rows:
            print(f"line {r.line}: {r.command or 'manual: ' + r.cells['command']}")
        return 0
    a.log = str(Path(a.log).resolve())
    Path(a.log).mkdir(parents=True, exist_ok=True)
    a.dir = a.dir or os.path.join(a.log, "cache")
    os.makedirs(a.dir, exist_ok=True)
    todo: dict[str, list[Row]] = {}  # rows sharing one command ("same") run it once
    for r in rows:
        if r.command is None:
            print(f"line {r.line}: manual, not run: {r.cells['command']}")
        else:
            todo.setdefault(r.command, []).append(r)
    results: dict[str, list[dict]] = {c: [] for c in todo}
    for k in range(1, a.passes + 1):
        for command, same in todo.items():
            results[command].append(run(same[0], k, a))
    for command, same in todo.items():
        res = results[command]
        print(f"\n== {command}")
        for r in same:
            figures = " || ".join(v for h, v in r.cells.items() if h != "command")
            print(f"README line {r.line}: {figures}")
            if r.spans[1:]:
                print(f"  (not run: the remark's {', '.join(r.spans[1:])})")
        print("load average at start: " + "|".join(f"{x['load']:.1f}" for x in res)
              + "; exit " + "|".join(str(x["exit"]) for x in res) + "; process wall s "
              + "|".join(f"{x['wall']:.1f}" for x in res))
        for ln in side_by_side([x["out"] for x in res]):
            print("  " + ln)
    return 0


if __name__ == "__main__":
    sys.exit(main())
