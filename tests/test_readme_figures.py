"""benchmarks/readme_figures.py reads the README's performance table as its single source of
commands: on the real README every row has a command, each names an existing benchmarks/
script (or the tinvalidate command line) and only flags that script's ``--help`` lists (a
README row whose command no longer runs fails here); the runner's parsing, logging and
side-by-side figures are checked on hand-written tables and outputs."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import readme_figures as rf

README = (ROOT / "README.md").read_text(encoding="utf-8")


def _performance_table_lines() -> list[str]:
    """The data lines of the Performance section's table, found without the runner's parser."""
    section = README[README.index("## Performance"):README.index("## Engines")]
    lines = [ln for ln in section.splitlines() if ln.startswith("| ")]
    assert "| command |" in lines[0]
    return lines[1:]  # the separator line starts with "| ---" and is dropped below


def test_every_performance_row_is_parsed_with_its_command():
    want = [ln for ln in _performance_table_lines() if not ln.startswith("| ---")]
    rows = rf.parse_rows(README)
    assert len(rows) == len(want) >= 12
    text_lines = README.splitlines()
    for r in rows:
        assert text_lines[r.line - 1] in want
        assert r.spans, f"README line {r.line} has no backticked command"
    # the one prose cell (several steps) is manual; every other row runs one command
    manual = [r.line for r in rows if r.command is None]
    assert len(manual) == 1 and "meshgen.py" in text_lines[manual[0] - 1]


def _help(program: tuple[str, ...]) -> str:
    p = subprocess.run([*program, "--help"], capture_output=True, text=True, cwd=ROOT,
                       timeout=120)
    assert p.returncode == 0, f"{' '.join(program)} --help: {p.stderr[-300:]}"
    return p.stdout


def test_every_readme_command_names_a_real_script_and_flags_it_has():
    helps: dict[tuple[str, ...], str] = {}
    checked = 0
    for r in rf.parse_rows(README):
        for span in r.spans:
            env, argv = rf.split_command(span)
            assert all(re.fullmatch(r"[A-Z_]+", k) for k in env)
            if not argv:  # a variant's environment, e.g. `TINVALIDATE_NUMBA=0`
                continue
            if argv[0] == "python":
                assert argv[1].startswith("benchmarks/"), span
                assert (ROOT / argv[1]).is_file(), f"README line {r.line}: {argv[1]} missing"
                program = (sys.executable, argv[1])
                flags = argv[2:]
            elif argv[0] == "tinvalidate":
                program = (sys.executable, "-m", "tinvalidate", argv[1])
                flags = argv[2:]
            else:
                assert argv[0] == "/usr/bin/time", span  # the manual row's prose
                continue
            text = helps.setdefault(program, _help(program))
            for flag in (f.split("=")[0] for f in flags if f.startswith("-")):
                assert re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", text), \
                    f"README line {r.line}: {' '.join(program[1:])} has no {flag}"
                checked += 1
    assert checked >= 15


def test_cells_same_rows_and_manual_rows():
    text = "\n".join([
        "| what | command | ours |",
        "| --- | --- | --- |",
        "| a | `python benchmarks/x.py --only grid|unstructured` | 1 s |",
        "| b | same | 2 s |",
        "| c | `A=1 B=$(x) python y.py` | 3 s |",
        "| d | `python m.py 5 o.14` then `tinvalidate run o.14` three times | 4 s |",
        "| e | `python z.py` (`X=0` for numpy) | 5 s |",
        "",
        "| no command column |", "| --- |", "| `python w.py` |"])
    rows = rf.parse_rows(text)
    assert [(r.line, r.command) for r in rows] == [
        (3, "python benchmarks/x.py --only grid|unstructured"),
        (4, "python benchmarks/x.py --only grid|unstructured"),
        (5, None), (6, None), (7, "python z.py")]
    assert rows[1].cells == {"what": "b", "command": "same", "ours": "2 s"}
    assert rows[3].spans == ["python m.py 5 o.14", "tinvalidate run o.14"]
    assert rf.split_command("A=1 B=$(mktemp -d) python y.py --c 'd e'") == (
        {"A": "1", "B": "$(mktemp -d)"}, ["python", "y.py", "--c", "d e"])
    assert rf.split_command("X=0") == ({"X": "0"}, [])
    assert rf.resolve(["python", "b.py", "--cache", "DIR"], "/f") == [
        sys.executable, "b.py", "--cache", "/f"]


def test_side_by_side_shows_each_number_per_pass():
    one = "load 4.9 on 2 cores\nheader without figures\nG401 wall 0.384 s, 1,000 faces\nx 1\n"
    two = "load 4.5 on 2 cores\nheader without figures\nG401 wall 0.088 s, 1,000 faces\ny 2 3\n"
    assert rf.side_by_side([one, two]) == [
        "load 4.9|4.5 on 2 cores", "G401 wall 0.384|0.088 s, 1,000 faces",
        "[pass 1] x 1", "[pass 2] y 2 3"]


def test_runs_each_pass_in_a_fresh_process_and_logs_it(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("| what | command |\n| --- | --- |\n"
                      "| pid | `FIG=7 python -c \"import os; print(os.getpid(), os.environ['FIG'],"
                      " 'took 1.5 s')\"` |\n| skipped | `python -c \"print(1)\"` |\n",
                      encoding="utf-8")
    assert rf.main(["--readme", str(readme), "--only", "pid", "--passes", "2",
                    "--log", str(tmp_path / "logs"), "--dir", str(tmp_path / "cache")]) == 0
    out = capsys.readouterr().out
    logs = sorted(p.name for p in (tmp_path / "logs").glob("*.log"))
    assert logs == ["row3-pass1.log", "row3-pass2.log"]
    pids = [int(p.read_text().splitlines()[2].split()[0]) for p in
            sorted((tmp_path / "logs").glob("*.log"))]
    assert len(set(pids)) == 2  # two processes
    line = next(ln for ln in out.splitlines() if ln.endswith("took 1.5 s"))
    assert line == f"  {pids[0]}|{pids[1]} 7 took 1.5 s"
    assert "README line 3: pid" in out and "print(1)" not in out
    assert re.search(r"load average at start: [\d.]+\|[\d.]+; exit 0\|0;", out)


@pytest.mark.parametrize("cell", ["`python a.py`", "`python a.py` (3 runs)"])
def test_one_command_cells_run(cell):
    assert rf.parse_rows(f"| command |\n| --- |\n| {cell} |")[0].command == "python a.py"
