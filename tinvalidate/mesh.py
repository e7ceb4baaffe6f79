"""The immutable triangle mesh every check reads; nothing derived is stored here."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .errors import InputError
from .source_lines import SourceLines

if TYPE_CHECKING:
    from .boundaries import BoundaryDeclarations

CoordinateKind = Literal["projected", "geographic", "unknown"]
# beyond any real coordinate (1e15 m is about 6700 au), and small enough that areas fit float32
# and the squared products of G401-G407 stay finite in float64
MAX_COORDINATE = 1e15


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only view: the caller's own array keeps its flags (never changed here)."""
    view = np.ascontiguousarray(a).view()
    view.setflags(write=False)
    return view


@dataclass(frozen=True)
class CoordinateEvidence:
    """What a reader found about how x, y are read: the kind, and where it found it
    (``where``: an attribute, an array name, said in the report's coordinate evidence).
    ``basis`` says what the evidence is about: ``"units"`` (the file names the axes or their
    units: CF ``standard_name``/``units``, a raster's ``longitude`` axis) holds for any
    coordinates on those axes; ``"range"`` (inferred from the numbers themselves) no longer
    holds once the coordinates change, so :meth:`TriMesh.with_vertices` drops it."""

    kind: Literal["projected", "geographic"]
    where: str
    basis: Literal["units", "range"] = "units"


@dataclass(frozen=True, eq=False)
class SourceRaster:
    """The raster a grid TIN was built from: elevations ``z`` (rows along ``y``, NaN for
    nodata), its axes ``x`` and ``y``, and the ``stride`` and diagonal ``rule`` of the build.
    The checks that compare a TIN with its raster (F50x's raster ensemble, X603) read it."""

    z: np.ndarray
    x: np.ndarray
    y: np.ndarray
    stride: int = 1
    rule: str = "main"


@dataclass(frozen=True, eq=False)
class BoundaryLines:
    """Line elements a file declares on its mesh's boundary (gmsh line elements with their
    physical tags, a UGRID ``boundary_node_connectivity``): ``(L, 2)`` vertex positions."""

    edges: np.ndarray
    what: str
    tags: np.ndarray | None = None
    #: gmsh's elementary (geometrical) entity of each line, written back by ``fix``
    entities: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class GmshGroups:
    """A gmsh mesh's physical groups on its triangles: each triangle's physical and
    elementary tag, and the file's ``$PhysicalNames`` as ``(dim, tag, name)``. A model's
    subdomains and (with the line elements' tags in :class:`BoundaryLines`) its boundary
    conditions are named by them (Thetis/Firedrake ``ds(tag)``, ``dx(tag)``), so ``fix``
    writes them back."""

    face_physical: np.ndarray
    face_entity: np.ndarray
    names: tuple[tuple[int, int, str], ...] = ()


@dataclass(frozen=True, eq=False)
class TriMesh:
    """A triangle list with the file's own labels and what its reader knows besides.

    ``vertices`` is ``(N, 3) float64`` (x, y, z; z is elevation, positive up), ``faces`` is
    ``(M, 3) int64`` of 0-based *positions* into ``vertices``. ``vertex_labels`` and
    ``face_labels`` are what the user sees in their file (fort.14 node numbers are labels, not
    positions), so findings can name them; ``labels`` says what they are when that is not
    obvious. ``coordinates`` and ``crs`` are what the file declares (the run decides, see
    :mod:`tinvalidate.coordinates`), ``coordinate_evidence`` what the reader found the kind
    from (it sets ``coordinates``). ``boundaries`` (fort.14/gr3 boundary sections),
    ``boundary_lines`` (gmsh, UGRID), ``nodestrings`` (2dm), ``gmsh_groups`` (gmsh physical
    groups of the triangles), ``expected_topology`` (a raster's
    nodata layout, ``{"components": C, "holes": H}``) are the file's declarations; ``raster``
    the source raster of a grid TIN; ``title`` the file's title line; ``elevation`` how z
    was derived (``"-depth"``: fort.14/gr3 depth, positive down, negated). ``extras`` keeps
    the reader's informational counts (quads split, mid-side nodes dropped, ...), which no
    check reads.
    """

    vertices: np.ndarray
    faces: np.ndarray
    vertex_labels: np.ndarray | None = None
    face_labels: np.ndarray | None = None
    source: str | None = None
    format: str | None = None
    coordinates: CoordinateKind = "unknown"
    crs: str | None = None
    extras: dict[str, Any] = field(default_factory=dict)
    boundaries: BoundaryDeclarations | None = None
    boundary_lines: BoundaryLines | None = None
    nodestrings: list[np.ndarray] | None = None
    gmsh_groups: GmshGroups | None = None
    expected_topology: dict[str, int] | None = None
    raster: SourceRaster | None = None
    labels: str | None = None
    title: str | None = None
    elevation: str | None = None
    # file lines of the vertices and faces, from the text readers (None: not a text file)
    lines: SourceLines | None = None
    coordinate_evidence: CoordinateEvidence | None = None

    def __post_init__(self) -> None:
        ev = self.coordinate_evidence
        if ev is not None:
            if self.coordinates not in ("unknown", ev.kind):
                raise ValueError(f"coordinates={self.coordinates!r} but the evidence says "
                                 f"{ev.kind} ({ev.where})")
            object.__setattr__(self, "coordinates", ev.kind)
        raw = np.asarray(self.vertices)
        if raw.dtype.kind not in "iuf":
            raise InputError(f"vertices must be numbers, got dtype {raw.dtype}", self.source)
        v = raw.astype(np.float64, copy=False)
        if v.ndim == 2 and v.shape[1] == 2:
            v = np.column_stack([v, np.zeros(len(v))])
        if v.ndim != 2 or v.shape[1] != 3:
            raise InputError(f"vertices must have shape (N, 2) or (N, 3), got {v.shape}",
                             self.source)
        # two reductions (NaN ignored) instead of (N, 3) temporaries; the rare mesh beyond
        # the bound (inf included, which S106 reports) is then looked at in full
        flat = v.reshape(-1)
        if len(flat) and (np.fmax.reduce(flat) > MAX_COORDINATE
                          or np.fmin.reduce(flat) < -MAX_COORDINATE) and (
                big := (np.abs(v) > MAX_COORDINATE) & np.isfinite(v)).any():
            i, k = (int(t) for t in np.argwhere(big)[0])
            lab = self.vertex_labels[i] if self.vertex_labels is not None and \
                len(self.vertex_labels) == len(v) else i
            raise InputError(f"vertex {lab} has {'xyz'[k]} = {v[i, k]:.6g}, beyond "
                             f"±{MAX_COORDINATE:g}: lengths and areas would overflow "
                             "(wrong units or a corrupt file?)", self.source)
        f = np.asarray(self.faces)
        if f.dtype.kind not in "iuf" and f.size:
            raise InputError(f"face indices must be integers, got dtype {f.dtype}", self.source)
        if f.size == 0:
            f = f.reshape(0, 3)
        if f.ndim != 2 or f.shape[1] != 3:
            raise InputError(f"faces must have shape (M, 3), got {f.shape}", self.source)
        if not np.issubdtype(f.dtype, np.integer) and (
                not np.all(np.isfinite(f)) or not np.all(f == np.round(f))):
            raise InputError("face indices must be integers", self.source)
        f = f.astype(np.int64, copy=False)
        object.__setattr__(self, "vertices", _frozen(v))
        object.__setattr__(self, "faces", _frozen(f))
        for name, n in (("vertex_labels", len(v)), ("face_labels", len(f))):
            lab = getattr(self, name)
            if lab is not None:
                lab = np.asarray(lab)
                if lab.shape != (n,):
                    raise InputError(f"{name} must have shape ({n},), got {lab.shape}",
                                     self.source)
                object.__setattr__(self, name, _frozen(lab))

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    def vertex_label(self, idx: np.ndarray) -> np.ndarray:
        """File labels of vertex positions (positions themselves when the file has none)."""
        idx = np.asarray(idx, dtype=np.int64)
        return idx if self.vertex_labels is None else self.vertex_labels[idx]

    def face_label(self, idx: np.ndarray) -> np.ndarray:
        idx = np.asarray(idx, dtype=np.int64)
        return idx if self.face_labels is None else self.face_labels[idx]

    def with_vertices(self, vertices: np.ndarray) -> TriMesh:
        """Same connectivity, labels and declarations, new coordinates (the sliver control of
        the paper). The source raster goes unless the vertices are unchanged: its samples no
        longer are the mesh's elevations (nor its axes the mesh's plan positions); so does
        coordinate evidence read from the numbers (``basis="range"``), with the kind it
        gave. Evidence about units stays: the new coordinates are on the same axes."""
        out = replace(self, vertices=vertices, extras=dict(self.extras))
        ev = self.coordinate_evidence
        if (self.raster is not None or (ev is not None and ev.basis == "range")) and \
                not np.array_equal(out.vertices, self.vertices, equal_nan=True):
            object.__setattr__(out, "raster", None)
            if ev is not None and ev.basis == "range":  # the kind came from the old numbers
                object.__setattr__(out, "coordinate_evidence", None)
                object.__setattr__(out, "coordinates", "unknown")
        return out

    def with_faces(self, faces: np.ndarray, face_labels: np.ndarray | None = None) -> TriMesh:
        """Same vertices and declarations, new connectivity (``face_labels`` for it); the
        file lines of the faces and the faces' gmsh groups no longer hold."""
        lines = None if self.lines is None else SourceLines(self.lines.vertices)
        return replace(self, faces=faces, face_labels=face_labels, extras=dict(self.extras),
                       lines=lines, gmsh_groups=None)
