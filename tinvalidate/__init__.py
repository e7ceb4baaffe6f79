"""tinvalidate: a topology-aware quality gate for triangulated terrain and bathymetry meshes."""

__version__ = "0.1.0"

from .engine import validate  # noqa: E402
from .errors import InputError  # noqa: E402
from .io import read_mesh  # noqa: E402
from .mesh import TriMesh  # noqa: E402
from .report import Report  # noqa: E402
from .rules import RuleSet, load_rules  # noqa: E402

__all__ = ["InputError", "Report", "RuleSet", "TriMesh", "__version__", "load_rules",
           "read_mesh", "validate"]
