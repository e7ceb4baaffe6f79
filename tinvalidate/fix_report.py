"""The fix report: what ``tinvalidate fix`` changed, refused and could not repair, with the
verdicts before and after (pydantic, with its own JSON Schema: ``tinvalidate schema fix``)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from .report import RulesInfo, ToolInfo

FIX_SCHEMA_VERSION = "1"


class RepairItem(BaseModel):
    """One changed element, named by the file's labels (positions for label-less formats)."""

    kind: Literal["node", "element"]
    label: int = Field(description="the element's or node's label in the input")
    before: Any = Field(None, description="node labels of an element, or the node's label")
    after: Any = Field(None, description="the same after the repair; null when removed")


class Repair(BaseModel):
    """One repair kind, tied to the check code it resolves."""

    code: str = Field(description="the check the repair resolves (S103, M203, ...)")
    action: str
    applied: bool
    count: int = Field(description="elements changed (all of them, also beyond `items`)")
    items: list[RepairItem] = Field(default_factory=list)
    items_truncated: bool = False
    nodes_left_unused: list[int] = Field(default_factory=list,
                                         description="node labels no element used any more "
                                                     "after this repair (removed with it; "
                                                     "the first max-items)")
    refused: list[RepairItem] = Field(default_factory=list,
                                      description="candidates deliberately left as they were "
                                                  "(their `after` says why)")
    note: str | None = None


class Unrepaired(BaseModel):
    """A check that still fails after the fix, and why no repair resolves it."""

    code: str
    name: str
    findings: int
    reason: str


class Verdict(BaseModel):
    verdict: Literal["PASS", "FAIL"]
    errors: int
    warnings: int
    failed: dict[str, int] = Field(description="failing checks and their finding counts")
    skipped: list[str] = Field(default_factory=list)


class FixReport(BaseModel):
    """Everything one ``tinvalidate fix`` run did (deterministic: no timings)."""

    schema_version: str = FIX_SCHEMA_VERSION
    tool: ToolInfo
    input: str
    input_sha256: str | None
    output: str | None
    format: str | None
    written: bool
    dry_run: bool
    byte_copy: bool = Field(description="nothing needed changing and the output is in the "
                                        "input's format: it is a byte copy of the input")
    label_map: str | None = None
    rules: RulesInfo
    selected: list[str]
    min_piece_faces: int
    before: Verdict
    after: Verdict
    worse: list[str] = Field(default_factory=list,
                             description="checks the full set of repairs made worse (then "
                                         "repairs were tried one by one)")
    repairs: list[Repair]
    unrepaired: list[Unrepaired]
    nodes: dict[str, int] = Field(description="node counts before and after")
    elements: dict[str, int] = Field(description="element counts before and after")

    def to_json(self, indent: int | None = 2) -> str:
        return self.model_dump_json(indent=indent)


def fix_schema() -> dict[str, Any]:
    return FixReport.model_json_schema()
