"""tinvalidate: a topology-aware quality gate for triangulated terrain and bathymetry meshes.

The names below and the submodules (``tinvalidate.render``, ``tinvalidate.topology``, …)
load on first use, so ``import tinvalidate`` and the command line's ``--help`` do not pay
for numpy, scipy, pydantic or the checks until something needs them.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# public name -> submodule defining it
_EXPORTS = {
    "validate": "engine", "InputError": "errors", "read_mesh": "io", "TriMesh": "mesh",
    "Report": "report", "RuleSet": "rules", "load_rules": "rules",
    "keep_freed_memory": "_memory",
}

__all__ = ["InputError", "Report", "RuleSet", "TriMesh", "__version__", "keep_freed_memory",
           "load_rules", "read_mesh", "validate"]

if TYPE_CHECKING:
    from ._memory import keep_freed_memory
    from .engine import validate
    from .errors import InputError
    from .io import read_mesh
    from .mesh import TriMesh
    from .report import Report
    from .rules import RuleSet, load_rules


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
    else:
        try:
            value = import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
