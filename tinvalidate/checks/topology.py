"""Topology layer (T3xx): does the Euler accounting match the intended topology?"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from .. import units
from ..context import MeshContext
from ..expected import ResolvedExpectation
from .base import Check, CheckParams, FindingSet, Layer, Outcome, SkipCheck


def _expected(ctx: MeshContext) -> ResolvedExpectation:
    return ctx.expected


def _source(exp: ResolvedExpectation) -> str:
    """Where the expectation came from, for a message; the default says how to declare."""
    if exp.source == "default":
        return ("the default disk: nothing declares this mesh's topology; declare it with "
                "--expect-holes N / --expect-components N or expected: in a rule file")
    return exp.source + (f": {exp.detail}" if exp.detail else "")


def _geographic(ctx: MeshContext) -> bool:
    """Whether x, y are lon/lat (as the geometry layer decides: rules, CRS, file, guess)."""
    from ..coordinates import coordinates_of

    return coordinates_of(ctx).system == "geographic"


def _frac(x: Fraction) -> str:
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def _run_starts(labels: np.ndarray) -> np.ndarray:
    """Where each run of equal consecutive ``labels`` starts (a non-empty array): what is
    per label can be reduced per run first, and components come in long runs in file
    order (with np.unique's sort and ``ufunc.at`` over every face and vertex, the
    component table took 0.73 s of T303's 2.6 s at 4M faces)."""
    return np.flatnonzero(np.concatenate([[True], labels[1:] != labels[:-1]]))


def component_table(ctx: MeshContext) -> dict[str, np.ndarray]:
    """Per face component: element count, bounding box, its first face (the element a
    finding names) and its outer boundary loop (-1 for a closed component)."""
    def compute() -> dict[str, np.ndarray]:
        fc = ctx.vertex_component[ctx.mesh.faces[:, 0]]
        count = np.bincount(fc, minlength=ctx.n_components)
        starts = _run_starts(fc)  # a component's first face starts a run of its label
        first = starts[np.unique(fc[starts], return_index=True)[1]]
        return component_table_from(ctx, count, first)

    return ctx.cached("topology.components", compute)


def component_table_from(ctx: MeshContext, count: np.ndarray, first: np.ndarray) -> dict[
        str, np.ndarray]:
    """:func:`component_table` from each component's element count and first face (what a
    partitioned engine merges without the face table)."""
    n = ctx.n_components
    vc = ctx.vertex_component
    used = np.flatnonzero(vc >= 0)
    xy, vc = ctx.mesh.vertices[used, :2], vc[used]
    lo = np.full((n, 2), np.inf)
    hi = np.full((n, 2), -np.inf)
    if len(used):  # each run of one label reduced first: few runs, few scattered updates
        starts = _run_starts(vc)
        np.minimum.at(lo, vc[starts], np.minimum.reduceat(xy, starts, axis=0))
        np.maximum.at(hi, vc[starts], np.maximum.reduceat(xy, starts, axis=0))
    outer = np.full(n, -1, np.int64)
    repeated = bool(ctx.repeated_index.any())
    loops = loop_table(ctx) if not repeated else {"area": np.zeros(0)}  # S102 gates
    if len(loops["area"]):
        order = np.lexsort((-loops["area"], loops["component"]))
        comp_sorted = loops["component"][order]
        starts = np.unique(comp_sorted, return_index=True)[1]
        outer[comp_sorted[starts]] = order[starts]
    return {"count": count, "first": first, "lo": lo, "hi": hi, "outer": outer}


def loop_table(ctx: MeshContext) -> dict[str, np.ndarray]:
    """Per boundary loop: plan-view area (shoelace over its half-edges), perimeter, node
    count and face component. From the boundary's sides (``MeshContext.boundary_sides``),
    so on the renumbered path without the file-order edge table (T303's findings on a
    39.5M-face random-order mesh spent 21 s building it)."""
    def compute() -> dict[str, np.ndarray]:
        b = ctx.boundary_sides
        if b.n_loops == 0:
            z = np.zeros(0)
            return {"area": z, "perimeter": z, "nodes": z.astype(np.int64),
                    "component": z.astype(np.int64)}
        xy = ctx.mesh.vertices[:, :2]
        p, q = xy[b.start], xy[b.end]
        ref = p.min(axis=0)
        pr, qr = p - ref, q - ref
        cross = pr[:, 0] * qr[:, 1] - qr[:, 0] * pr[:, 1]
        area = np.abs(np.bincount(b.loop_of_edge, cross, b.n_loops)) / 2
        per = np.bincount(b.loop_of_edge, np.hypot(*(q - p).T), b.n_loops)
        nodes = np.bincount(b.loop_of_edge, minlength=b.n_loops)  # edges = nodes on a ring
        comp = np.zeros(b.n_loops, np.int64)
        comp[b.loop_of_edge] = ctx.vertex_component[b.start]
        return {"area": area, "perimeter": per, "nodes": nodes, "component": comp}

    return ctx.cached("topology.loops", compute)


def _component_findings(ctx: MeshContext) -> list[FindingSet]:
    """Each component, smallest first: its outline (outer loop) or, when closed, its first
    element, with element count, bounding box and one element label."""
    t = component_table(ctx)
    order = np.argsort(t["count"], kind="stable")
    labels = ctx.mesh.face_label(t["first"][order])
    geo = _geographic(ctx)
    notes = [f"component of {units.count(int(t['count'][c]), 'face')}, bbox "
             f"{units.point(*t['lo'][c], geo)}-{units.point(*t['hi'][c], geo)}, face {lab}"
             for c, lab in zip(order.tolist(), labels.tolist(), strict=True)]
    outer = t["outer"][order]
    has = outer >= 0
    sets = []
    if has.any():
        sets.append(FindingSet("loop", outer[has], t["count"][order][has].astype(float),
                               [n for n, k in zip(notes, has, strict=True) if k]))
    if (~has).any():
        sets.append(FindingSet("face", t["first"][order][~has],
                               t["count"][order][~has].astype(float),
                               [n for n, k in zip(notes, has, strict=True) if not k]))
    return sets


def _hole_findings(ctx: MeshContext) -> list[FindingSet]:
    """Each hole (a boundary loop that is not its component's outer one), smallest first,
    with its node count, perimeter and area."""
    loops = loop_table(ctx)
    if not len(loops["area"]):
        return []
    outer = component_table(ctx)["outer"]
    hole = np.ones(len(loops["area"]), bool)
    hole[outer[outer >= 0]] = False
    idx = np.flatnonzero(hole)
    idx = idx[np.argsort(loops["area"][idx], kind="stable")]
    unit = units.plan_unit(_geographic(ctx))  # the loops are measured in raw x, y
    notes = [f"hole: {units.count(int(loops['nodes'][i]), 'boundary vertex', 'boundary vertices')}"
             f", perimeter {units.length(loops['perimeter'][i], unit)}, area "
             f"{units.area(loops['area'][i], unit + '²')}" for i in idx]
    return [FindingSet("loop", idx, loops["area"][idx], notes)] if len(idx) else []


class EulerResidual(Check):
    """The topology checksum ``R_chi = |sum_v k(v) - chi_expected|`` with local Euler
    curvature ``k(v) = 1 - d(v)/2 + t(v)/3``.

    Why it matters: chi is what every topology descriptor of the report starts from (the components
    and holes the modeller declared, the ECC curves of F50x); a residual means the mesh is not the
    topology that was declared. A missing facet is a hole whose edges no segment declares, which
    ADCIRC takes as a no-normal-flow wall (no boundary term on undeclared edges,
    ``src/boundaries/gwce_bc_forcing_impl.F90``, see B709): water flows round an obstacle that is
    not there. Neither ADCIRC's ``read14`` nor SCHISM's ``aquire_hgrid`` compares a mesh's topology
    with anything, so the gate is where it is seen.

    Invalid example: two separate triangles: chi = 2, not the disk's 1::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (3, 0, 0), (4, 0, 0), (3, 1, 0)]
        faces = [(0, 1, 2), (3, 4, 5)]

    ``d(v)`` counts incident unique edges and ``t(v)`` incident faces. The sum equals
    ``chi = V - E + F`` for any finite triangle complex (paper, Corollary 1), so it is
    computed exactly in integers (``6 k = 6 - 3 d + 2 t``) and the residual is exactly 0 on
    every mesh whose topology is the declared one. It only needs valid indices: on meshes
    with duplicate faces, orphans or non-manifold parts it still measures (k duplicated
    faces or k orphans give a residual of k, k missing interior facets too). It is a
    checksum, not a validator: topology-preserving changes (diagonal flips) and cancelling
    defects leave it at 0.
    """

    code, name, layer = "T301", "euler-residual", Layer.TOPOLOGY
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        exp = _expected(ctx)
        residual = abs(ctx.sum_k - exp.chi)
        measured = {"sum_k": _frac(ctx.sum_k), "chi": ctx.chi, "V": ctx.n_vertices,
                    "E": ctx.n_edges, "F": ctx.n_faces, "residual": _frac(residual),
                    "residual_value": float(residual)}
        ok = residual == 0
        msg = (f"sum k = {_frac(ctx.sum_k)} = chi, as expected ({exp.source})" if ok else
               f"sum k = {_frac(ctx.sum_k)} but the expected chi is {exp.chi} "
               f"({_source(exp)}): R_chi = {_frac(residual)}")
        return Outcome(ok, msg, measured, {"chi_expected": exp.chi, "max_residual": 0})


class ComponentCount(Check):
    """Connected components (faces joined through shared vertices) against the expected
    number.

    Why it matters: a stray component (a few faces left over from clipping, a lake cut off by a
    missing element) is a water body that exchanges nothing with the rest of the domain; both models
    run it (neither reader counts components), its boundary is usually in no declared segment
    (B709), and it adds a beta0 step to the ECC curves. A missing component (two basins joined by a
    sliver bridge) lets water through where the modeller drew land.

    Invalid example: two components where one is expected::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (3, 0, 0), (4, 0, 0), (3, 1, 0)]
        faces = [(0, 1, 2), (3, 4, 5)]

    Orphan vertices are not components here (S104 names them). Passes with the measured
    count when the rule file declares only ``chi``. On a failure each component is a
    finding, smallest first: its outline (outer boundary loop; its first element when it
    has no boundary) with its element count, bounding box and one element label.
    """

    code, name, layer = "T302", "component-count", Layer.TOPOLOGY
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        exp = _expected(ctx)
        n = ctx.n_components
        if exp.components is None:
            return Outcome(True, f"{units.count(n, 'component')} (no expected count declared)",
                           {"components": n})
        ok = n == exp.components
        msg = units.count(n, "component") + ("" if ok else f", expected {exp.components} "
                                   f"({_source(exp)})")
        return Outcome(ok, msg, {"components": n}, {"components_expected": exp.components},
                       [] if ok else _component_findings(ctx))


class HoleCount(Check):
    """Holes (boundary loops beyond one per component with a boundary) against the
    expected number.

    Why it matters: an unintended hole is an island nobody drew: its boundary gets no declared
    condition, which ADCIRC takes as a no-normal-flow wall
    (``src/boundaries/gwce_bc_forcing_impl.F90`` adds boundary terms only for listed nodes, see
    B709), so flow is diverted round it; an island that should be there and is not floods land. The
    hole count is also the beta1 of the whole mesh the ECC descriptors start from.

    Invalid example: a ring of eight faces round a square hole::

        vertices = [(0, 0, 0), (3, 0, 0), (3, 3, 0), (0, 3, 0),
                    (1, 1, 0), (2, 1, 0), (2, 2, 0), (1, 2, 0)]
        faces = [(0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5),
                 (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]

    On a planar patch every hole is one extra boundary loop. A missing interior facet
    opens one, an island declared in a fort.14 is one. On a failure each hole (every loop
    but the largest of its component) is a finding, smallest first, with its boundary
    nodes, perimeter and area (plan view).
    """

    code, name, layer = "T303", "hole-count", Layer.TOPOLOGY
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        exp = _expected(ctx)
        h, loops = ctx.n_holes, ctx.boundary_summary.n_loops
        measured = {"holes": h, "boundary_loops": loops}
        if exp.holes is None:
            return Outcome(True, f"{units.count(h, 'hole')} (no expected count declared)",
                           measured)
        ok = h == exp.holes
        return Outcome(ok, units.count(h, "hole") + ("" if ok else f", expected {exp.holes} "
                                           f"({_source(exp)})"),
                       measured, {"holes_expected": exp.holes},
                       [] if ok else _hole_findings(ctx))


class IntrinsicEuler(Check):
    """The identity ``chi = 2C - L`` (C components, L boundary loops) that every planar
    triangulated patch, and every closed sphere, satisfies.

    Why it matters: every planar patch satisfies the identity, so a defect says the mesh is not a
    patch at all (a handle, a non-manifold junction, a duplicated face): the sublevel-set
    descriptors of F50x then measure the defect as much as the terrain, and the models' element
    neighbour tables, which assume two elements per side, are wrong there. It needs no declared
    topology, so it catches these on every mesh.

    Invalid example: a bowtie: one component, two boundary loops, chi = 1, so 2C - L - chi = -1::

        vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
        faces = [(0, 1, 2), (0, 3, 4)]

    Equivalently the genus ``(2C - L - chi) / 2`` is 0. It needs no declared topology:
    duplicate faces, orphan vertices, handles and non-manifold pieces break it. Its limit:
    a missing facet opens a new loop and keeps the identity (chi and L change together),
    which is why T301 against the *declared* topology is still needed.
    """

    code, name, layer = "T304", "intrinsic-euler", Layer.TOPOLOGY
    requires = ("S101", "S102")

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        c, loops, chi = ctx.n_components, ctx.boundary_summary.n_loops, ctx.chi
        defect = 2 * c - loops - chi
        measured = {"components": c, "boundary_loops": loops, "chi": chi,
                    "defect": defect, "genus": defect / 2}
        ok = defect == 0
        msg = (f"chi = 2C - L = {chi}" if ok else
               f"chi = {chi} but 2C - L = {2 * c - loops} (defect {defect})")
        return Outcome(ok, msg, measured, {"defect": 0})


class ReferenceCurvatureDelta(Check):
    """Per-vertex change of local Euler curvature against a reference mesh (``--reference``).

    Invalid example: the mesh lost face 1 of the reference (vertex 3 is left orphaned)::

        vertices = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
        faces = [(0, 1, 2)]
        reference_vertices = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
        reference_faces = [(0, 1, 2), (0, 2, 3)]

    Why it matters: after an edit (a cleaning tool, a remesh, a hand fix) the vertices whose
    one-ring changed are exactly where the topology was touched, so a mesh engineer reviews those
    places instead of the whole mesh; a non-zero sum says the edit changed chi (faces lost or
    gained), not only flipped diagonals.

    ``delta k(v) = k_mesh(v) - k_reference(v)`` on the same vertices (paper, eq. 17): the
    vertices whose one-ring changed, each with its exact change; the changes sum to the
    difference of chi. Ten removed vertex-disjoint interior faces change 30 vertices by
    -1/3 each. Skipped without a reference mesh.
    """

    code, name, layer = "T305", "reference-delta-k", Layer.TOPOLOGY
    requires = ("S101",)

    def run(self, ctx: MeshContext, params: CheckParams) -> Outcome:
        ref = ctx.reference
        if ref is None:
            raise SkipCheck("no reference mesh given (--reference)")
        if ref.n_vertices != ctx.n_vertices:
            has = units.count(ref.n_vertices, "vertex", "vertices")
            return Outcome(False, f"reference has {has}, the mesh {ctx.n_vertices}: delta k "
                           "needs the same vertices",
                           {"reference_vertices": ref.n_vertices})
        rctx = MeshContext(ref)
        if not rctx.index_valid:
            return Outcome(False, "reference mesh has face indices out of range")
        delta6 = ctx.six_k - rctx.six_k
        changed = np.flatnonzero(delta6)
        total = Fraction(int(delta6.sum()), 6)
        notes = [_frac(Fraction(int(x), 6)) for x in delta6[changed[:10000]]]
        fs = FindingSet("vertex", changed, delta6[changed] / 6.0,
                        note=notes + [""] * (len(changed) - len(notes)))
        measured = {"changed_vertices": len(changed), "sum_delta_k": _frac(total),
                    "chi_difference": ctx.chi - rctx.chi}
        msg = (f"{units.count(len(changed), 'vertex', 'vertices')} changed k; the changes sum to "
               f"{_frac(total)}"
               if len(changed) else "no vertex changed k against the reference")
        return Outcome(len(changed) == 0, msg, measured, {"max_changed": 0},
                       [fs] if len(changed) else [])


CHECKS = [EulerResidual, ComponentCount, HoleCount, IntrinsicEuler, ReferenceCurvatureDelta]
