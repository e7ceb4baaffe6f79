"""Every check is documented once (its docstring) and the committed reference is current;
third-party checks plug in through the entry point group."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tinvalidate.checks.base import Check
from tinvalidate.checks.registry import all_checks
from tinvalidate.docs import check_reference_markdown
from tinvalidate.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def test_codes_names_layers_and_docstrings_are_well_formed():
    names = set()
    for code, cls in all_checks().items():
        assert re.fullmatch(r"[SMTGRFXB]\d{3}", code)
        assert code[0] == cls.layer.letter
        assert re.fullmatch(r"[a-z0-9]+(-[a-z0-9]+)*", cls.name) and cls.name not in names
        names.add(cls.name)
        assert len(cls.summary()) > 20, f"{code} needs a summary paragraph"
        for req in cls.requires:
            assert req in all_checks(), f"{code} requires unknown {req}"


def test_committed_reference_is_generated_from_the_docstrings():
    committed = (ROOT / "docs" / "checks.md").read_text()
    assert committed == check_reference_markdown(), (
        "docs/checks.md is stale: run `tinvalidate checks --markdown > docs/checks.md`")


def test_third_party_check_registers_through_entry_point(monkeypatch):
    from tinvalidate.checks import registry
    from tinvalidate.checks.base import Layer, Outcome

    class Plugin(Check):
        """A plugin check from another package, registered by entry point."""

        code, name, layer = "T399", "plugin-check", Layer.TOPOLOGY

        def run(self, ctx, params):
            return Outcome(True, "plugin ran")

    class EP:
        def load(self):
            return [Plugin]

    monkeypatch.setattr(registry, "entry_points", lambda group: [EP()])
    registry.all_checks.cache_clear()
    try:
        assert "T399" in registry.all_checks()
        import handmade as hm

        from tinvalidate import validate

        r = validate(hm.square(), rules={"select": ["T399"]})
        assert r.check("T399").message == "plugin ran"
    finally:
        registry.all_checks.cache_clear()


def test_duplicate_codes_are_refused(monkeypatch):
    from tinvalidate.checks import registry
    from tinvalidate.checks.structure import IndexOutOfRange

    class EP:
        name, value = "dup", "dup.checks:CHECKS"

        def load(self):
            return IndexOutOfRange

    monkeypatch.setattr(registry, "entry_points", lambda group: [EP()])
    registry.all_checks.cache_clear()
    try:
        with pytest.raises(InputError) as exc:
            registry.all_checks()
        assert exc.value.one_line() == ("plugin 'dup' (dup.checks:CHECKS): check code 'S101' "
                                        "is already the built-in check S101; plugin checks "
                                        "need their own code")
    finally:
        registry.all_checks.cache_clear()


# the cross-checks compare two right answers: they fail only on a bug (their docstrings
# say so in a "No invalid example:" paragraph; tests/test_crosscheck*.py perturb one side)
NO_INVALID_EXAMPLE = {"X601", "X602", "X603"}


@pytest.mark.parametrize("code", sorted(all_checks()))
def test_every_check_is_documented_in_fixed_sections(code):
    """What it checks, why it matters, an invalid example (or why none can fail it) and its
    parameters, for every registered check."""
    from tinvalidate.docs import _check_markdown, check_sections

    cls = all_checks()[code]
    s = check_sections(cls.doc())
    assert s.checks and len(s.checks[0]) > 20, f"{code}: no summary"
    assert s.why or cls.consequence, f"{code}: no 'Why it matters:' paragraph"
    assert all(len(p) > 60 for p in s.why), f"{code}: a why paragraph says nothing"
    if code in NO_INVALID_EXAMPLE:
        assert s.example is None and s.no_example, code
    else:
        assert s.example is not None and s.no_example is None, f"{code}: no invalid example"
    md = _check_markdown(cls)
    for heading in ("#### What it checks", "#### Why it matters", "#### Invalid example",
                    "#### Parameters"):
        assert heading in md, (code, heading)


@pytest.mark.parametrize("code", sorted(set(all_checks()) - NO_INVALID_EXAMPLE))
def test_every_invalid_example_fails_its_check(code):
    """Each check's documented invalid example, run alone, fails that very check (not
    skipped: an example needs no optional library)."""
    from tinvalidate.docs import run_example

    r = run_example(code)
    assert r.code == code
    assert r.status == "fail", f"{code}'s invalid example does not fail it: {r.message}"
    assert r.message


def test_docstring_sections_by_label():
    """Paragraphs go to fixed sections by their label, as written; Source: is its own."""
    from tinvalidate.docs import check_sections, example_values

    doc = ("A face is wrong.\n\nInvalid example: face 0 is wrong::\n\n"
           "    vertices = [(0, 0, 0)]\n    faces = [(0, 0, 0)]\n\nMore detail.\n\n"
           "Model consequence: the model aborts.\n\n"
           "Source: adcirc/adcirc ``src/mesh.F`` (read14).")
    s = check_sections(doc)
    assert s.checks == ["A face is wrong.", "More detail."]
    assert s.why == ["Model consequence: the model aborts."]
    assert s.source == ["adcirc/adcirc ``src/mesh.F`` (read14)."]  # the label is the heading
    assert s.example_intro == "Face 0 is wrong."
    assert example_values(s.example) == {"vertices": [(0, 0, 0)], "faces": [(0, 0, 0)]}
    with pytest.raises(ValueError):
        example_values("import os")
    none = check_sections("A check.\n\nNo invalid example: it compares two right answers.")
    assert (none.example, none.no_example) == (None, "it compares two right answers.")
