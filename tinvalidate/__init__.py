"""tinvalidate: a topology-aware quality gate for triangulated terrain and bathymetry meshes."""

__version__ = "0.1.0"

from .engine import validate
from .errors import InputError
from .io import read_mesh
from .mesh import TriMesh
from .report import Report
from .rules import RuleSet, load_rules

__all__ = ["InputError", "Report", "RuleSet", "TriMesh", "__version__", "load_rules",
           "read_mesh", "validate"]
