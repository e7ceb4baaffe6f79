"""The README's Python API block is run exactly as printed (a doctest), after a bare
``import tinvalidate``: every name it shows must work; its Architecture section names
modules that exist and every package."""

from __future__ import annotations

import doctest
import re

from conftest import ROOT


def _api_block() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    match = re.search(r"```pycon\n(.*?)```", section, re.S)
    assert match, "the Python API section has no pycon block"
    return match.group(1)


def test_readme_python_api_block_runs_as_printed():
    block = _api_block()
    test = doctest.DocTestParser().get_doctest(block, {}, "README.md", "README.md", 0)
    assert len(test.examples) >= 10
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} README examples failed"


def test_architecture_section_names_real_modules_and_every_package():
    """Each module or folder the Architecture section names exists in the package, and each
    subpackage of tinvalidate/ is named there (the section follows the layout)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Architecture"):text.index("## Performance")]
    pkg = ROOT / "tinvalidate"
    named = set(re.findall(r"`([A-Za-z_][\w/]*(?:\.py|\.js|\.yaml|/))`", section))
    assert len(named) > 60
    files = {p.relative_to(pkg).as_posix() for p in pkg.rglob("*") if "__pycache__" not in
             p.parts} | {p.relative_to(pkg).as_posix() + "/" for p in pkg.rglob("*")
                         if p.is_dir()}
    missing = {n for n in named if not any(f == n or f.endswith("/" + n) for f in files)}
    assert missing == set()
    packages = {p.parent.relative_to(pkg).as_posix() for p in pkg.rglob("__init__.py")
                if p.parent != pkg}
    unnamed = {p for p in packages if p.split("/")[-1] + "/" not in named}
    assert unnamed == set()
