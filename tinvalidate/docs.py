"""The rule reference, generated from each check's own docstring (written once, there).

A check's docstring is read in fixed sections, each paragraph by its label:

* unlabelled paragraphs (the first is the summary): **What it checks**;
* ``Model consequence: ...`` or ``Why it matters: ...``: **Why it matters**;
* ``Invalid example: <what is wrong>::`` followed by an indented block of literal
  assignments (``vertices = [...]``, ``faces = [...]``, optionally ``coordinates``,
  ``rules`` for the check's parameters, or ``fort14 = [lines]`` for a whole file):
  **Invalid example**, a tiny mesh that fails the check (val3dity's error pages do the
  same); ``tests/test_docs_registry.py`` runs every example. Besides the mesh a block may
  give what the check compares against: ``reference_vertices``/``reference_faces`` (a
  ``--reference`` mesh), ``dt`` (``--dt``, seconds), or a whole gmsh file ``msh = [lines]``;
* ``No invalid example: ...``: in **Invalid example**, why no input can fail the check
  (a cross-check that fails only where a library or our model of it is wrong);
* ``Source: ...``: **Source**, the model manual or reader source a rule comes from.

Parameters come from the check's ``Params``, consequences from ``consequence``.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from typing import Any

from .checks.base import Layer
from .checks.registry import all_checks

_LABEL = re.compile(r"(Model consequence[^:\n]*|Why it matters|Source|No invalid example"
                    r"|Invalid example[^:\n]*):")


@dataclass
class CheckSections:
    """A check's docstring split into the reference's sections (paragraphs as written)."""

    checks: list[str] = field(default_factory=list)
    why: list[str] = field(default_factory=list)
    example_intro: str | None = None
    example: str | None = None  # the literal block, dedented
    no_example: str | None = None  # why no input fails the check, where none can
    source: list[str] = field(default_factory=list)


def check_sections(doc: str) -> CheckSections:
    """Split a (cleaned) docstring into :class:`CheckSections` by paragraph labels."""
    out = CheckSections()
    paragraphs = doc.split("\n\n")
    i = 0
    while i < len(paragraphs):
        p = paragraphs[i]
        m = _LABEL.match(p)
        label = m.group(1) if m else ""
        if label.startswith("Invalid example"):
            intro = p[m.end():].strip().removesuffix("::").rstrip(" :")
            out.example_intro = intro[:1].upper() + intro[1:] + "."
            block = []
            while i + 1 < len(paragraphs) and paragraphs[i + 1].startswith("    "):
                i += 1
                block.append(paragraphs[i])
            out.example = "\n".join(ln[4:] for ln in "\n\n".join(block).splitlines())
        elif label == "Source":
            out.source.append(p[m.end():].lstrip())
        elif label == "No invalid example":
            out.no_example = p[m.end():].lstrip()
        elif label:
            out.why.append(p)
        else:
            out.checks.append(p)
        i += 1
    return out


def example_values(block: str) -> dict[str, Any]:
    """The literal assignments of an example block (nothing is executed)."""
    values: dict[str, Any] = {}
    for node in ast.parse(block).body:
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1
                and isinstance(node.targets[0], ast.Name)):
            raise ValueError(f"an example holds only `name = literal` lines: {block!r}")
        values[node.targets[0].id] = ast.literal_eval(node.value)
    return values


def check_reference_markdown() -> str:
    """Markdown reference of every registered check, grouped by layer, in fixed sections."""
    out = ["# Check reference", "",
           "Generated from the checks' docstrings by `tinvalidate checks --markdown`; "
           "do not edit by hand.", "",
           "Each check in fixed sections: what it checks, why it matters, an invalid example, "
           "its parameters and, where given, its source. An invalid example lists vertices as "
           "(x, y, z) in projected units and faces as 0-based vertex positions (or a whole "
           "fort.14 file, line by line); run alone, it fails its check (tested).", ""]
    checks = list(all_checks().values())
    for layer in Layer:
        group = [c for c in checks if c.layer == layer]
        if not group:
            continue
        out += [f"## {layer.value}", ""]
        for c in group:
            out += _check_markdown(c)
    return "\n".join(out).rstrip() + "\n"


def _check_markdown(c: Any) -> list[str]:
    s = check_sections(c.doc())
    out = [f"### {c.code} `{c.name}`", "",
           f"Default severity: **{c.severity.value}**; stability: **{c.stability.value}**"
           + (f"; requires {', '.join(c.requires)}" if c.requires else "") + ".", "",
           "#### What it checks", ""]
    for p in s.checks:
        out += [p, ""]
    if s.why or c.consequence:
        out += ["#### Why it matters", ""]
        for p in s.why:  # the heading says it: no "Why it matters:" in front again
            text = p.removeprefix("Why it matters:").lstrip()
            out += [text[:1].upper() + text[1:], ""]
        if c.consequence:
            out += ["What the target model does with a failure (leads the message of a "
                    "failing error under a rule set with `target:`):", ""]
            out += [f"- `{t}`: {text}" for t, text in c.consequence.items()] + [""]
    if s.example is not None:
        out += ["#### Invalid example", "", s.example_intro or "", "", "```python",
                s.example, "```", ""]
    elif s.no_example is not None:
        out += ["#### Invalid example", "", "None can be given: " + s.no_example, ""]
    out += ["#### Parameters", ""]
    params = c.Params.model_fields
    if params:
        out += ["| parameter | default | meaning |", "| --- | --- | --- |"]
        for name, f in params.items():
            out.append(f"| `{name}` | `{f.default!r}` | {f.description or ''} |")
        out.append("")
    else:
        out += ["None.", ""]
    if s.source:
        out += ["#### Source", ""]
        for p in s.source:
            out += [p, ""]
    return out


def run_example(code: str) -> Any:
    """Run check ``code`` alone on the invalid example of its docstring and return its
    result (``None`` when the docstring has no example)."""
    import os
    import tempfile

    from .engine import validate
    from .io import read_mesh

    cls = all_checks()[code]
    block = check_sections(cls.doc()).example
    if block is None:
        return None
    v = example_values(block)
    files = {"fort14": "example.14", "msh": "example.msh"}
    kind = next((k for k in files if k in v), None)
    if kind is not None:
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, files[kind])
            with open(path, "w", encoding="utf-8") as f:
                f.write("\n".join(v[kind]) + "\n")
            mesh = read_mesh(path)
    else:
        mesh = _example_mesh(v["vertices"], v["faces"], v.get("coordinates", "projected"))
    reference = None
    if "reference_vertices" in v:
        reference = _example_mesh(v["reference_vertices"], v["reference_faces"],
                                  v.get("coordinates", "projected"))
    rules: dict[str, Any] = {"select": [code]}
    if "rules" in v:
        rules["checks"] = {code: v["rules"]}
    return validate(mesh, rules=rules, reference=reference, dt=v.get("dt")).check(code)


def _example_mesh(vertices: list, faces: list, coordinates: str) -> Any:
    import numpy as np

    from .mesh import TriMesh

    return TriMesh(np.array(vertices, dtype=np.float64),
                   np.array(faces, dtype=np.int64).reshape(-1, 3), coordinates=coordinates)
