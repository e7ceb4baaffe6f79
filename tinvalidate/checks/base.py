"""The shape every check has: a stable code, a layer, parameters, prerequisites, ``run``."""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar, Generic, Literal, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict

from .. import units
from ..context import MeshContext


class Layer(str, Enum):
    """A layer of checks: its report name (the value), the letter its codes start with, and
    its place in the run order (the order of definition here)."""

    letter: str

    def __new__(cls, value: str, letter: str) -> Layer:
        obj = str.__new__(cls, value)
        obj._value_ = value
        obj.letter = letter
        return obj

    STRUCTURE = ("structure", "S")
    MANIFOLD = ("manifold", "M")
    TOPOLOGY = ("topology", "T")
    GEOMETRY = ("geometry", "G")
    READINESS = ("readiness", "R")
    BOUNDARY = ("boundary", "B")
    FILTRATION = ("filtration", "F")
    CROSSCHECK = ("cross-check", "X")

    @property
    def order(self) -> int:
        """Place in the run order: a layer's checks run (and are reported) before the next's."""
        return list(Layer).index(self)


class Stability(str, Enum):
    """How settled a check is: ``preview`` checks may still change their codes, parameters or
    verdicts; ``deprecated`` ones are going away (their docs say what replaces them)."""

    STABLE = "stable"
    PREVIEW = "preview"
    DEPRECATED = "deprecated"


class Severity(str, Enum):
    ERROR = "error"
    WARNING = "warning"
    INFO = "info"


class CheckParams(BaseModel):
    """Parameters of a check, set per check in a rule file; unknown keys are errors."""

    model_config = ConfigDict(extra="forbid")


ElementKind = Literal["vertex", "edge", "face", "loop", "mesh"]


@dataclass
class FindingSet:
    """All findings of one check as arrays; the engine lists the first N and counts all.

    ``index`` holds positions (vertex, unique-edge, face or boundary-loop ids) into the
    mesh; ``value`` an optional measure per finding; ``note`` an optional text per finding.
    ``extra`` maps a name to an array of per-finding values written into each finding.
    """

    kind: ElementKind
    index: np.ndarray
    value: np.ndarray | None = None
    note: list[str] | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.index)


@dataclass
class Outcome:
    """What ``run`` returns: pass/fail, a message, measured values and the findings.

    ``timings`` holds seconds of named parts of the run (an external library's call): they
    vary from run to run, so they go to the report's ``timings`` as ``CODE.part`` (within
    the check's own ``CODE`` entry), never into ``measured`` or ``data``.
    """

    passed: bool
    message: str
    measured: dict[str, Any] = field(default_factory=dict)
    thresholds: dict[str, Any] = field(default_factory=dict)
    findings: list[FindingSet] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    # wall-clock figures of the check's own parts: reported under the report's ``timings``
    # (as ``CODE.key``), never in ``measured``/``data``, so two runs give the same JSON
    timings: dict[str, float] = field(default_factory=dict)
    #: What each target model does with this failure, where that depends on what was found
    #: (replaces the check's ``consequence``; a target missing here does not mind it).
    consequence: dict[str, str] | None = None


class SkipCheck(Exception):  # noqa: N818 - a control-flow signal, not an error
    """Raised by ``run`` when the check does not apply to this mesh (no source raster, no
    boundary declarations, no reference mesh, no time step)."""


class CannotRun(SkipCheck):
    """Raised by ``run`` when the check applies to this mesh but cannot run here: above a
    size or memory limit, an optional library not installed, no valid alternative to compare
    with. The report's summary lists such checks and the verdict line names them, so a PASS
    never hides that the rule set was not run in full."""


P = TypeVar("P", bound=CheckParams)


class Check(Generic[P]):
    """Base class. Subclasses set the class attributes and implement ``run``; one with its
    own ``Params`` names it as the type argument (``class MinAngle(Check["MinAngle.Params"])``)
    so ``run`` takes that type.

    The first paragraph of a subclass docstring is its summary; the whole docstring is
    its reference entry (``tinvalidate checks --doc`` and the generated docs).
    """

    code: ClassVar[str]
    name: ClassVar[str]
    layer: ClassVar[Layer]
    severity: ClassVar[Severity] = Severity.ERROR
    #: Shown by ``tinvalidate checks`` and in docs/checks.md.
    stability: ClassVar[Stability] = Stability.STABLE
    requires: ClassVar[tuple[str, ...]] = ()
    Params: ClassVar[type[CheckParams]] = CheckParams
    #: What each target model (``target:`` of a rule file: ``adcirc``, ``schism``) does with a
    #: mesh that fails this check, e.g. ``{"schism": "SCHISM aborts in aquire_hgrid: ..."}``.
    #: The engine leads a failing error's message with the rule set's targets' sentences;
    #: a failing error none of the targets aborts on or miscomputes is reported as a warning
    #: (an ``Outcome.consequence`` can say so per failure). The docstring cites the reader
    #: source each sentence comes from.
    consequence: ClassVar[dict[str, str]] = {}

    def run(self, ctx: MeshContext, params: P) -> Outcome:  # pragma: no cover - abstract
        raise NotImplementedError

    @classmethod
    def doc(cls) -> str:
        return inspect.cleandoc(cls.__doc__ or "")

    @classmethod
    def summary(cls) -> str:
        return cls.doc().split("\n\n")[0].replace("\n", " ")

    @staticmethod
    def count_outcome(findings: FindingSet, what: str | tuple[str, str],
                      ok_msg: str | None = None, **measured: Any) -> Outcome:
        """The common case: pass iff there are no findings. ``what`` names the findings in
        the plural (``"orphan vertices"``); one finding is named in the singular
        (:func:`tinvalidate.units.singular`), or as ``(singular, plural)`` gives it."""
        n = len(findings)
        one, many = (units.singular(what), what) if isinstance(what, str) else what
        msg = ok_msg or f"no {many}" if n == 0 else units.count(n, one, many)
        return Outcome(n == 0, msg, {"count": n, **measured}, {"max_count": 0},
                       [findings] if n else [])
