"""``fix``: apply the repair kernels (:mod:`tinvalidate.repair`) to a TriMesh in a fixed
order, keep labels and boundary declarations consistent, and record every change.

Order: S102 (faces with a repeated index), S103 (duplicates), S105 (coincident nodes
merged), M201 (fins), M202 (pinched vertices split), T302 (small pieces), M203/G405
(orientation), S104 (orphans). Nodes that a repair leaves unused are removed with that
repair (and listed under it); S104 removes the orphans the input already had.
Vertex positions are never compacted until the end, so each repair reads the positions
of the input (plus the copies M202 appends) and the boundary lists are rewritten once.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import repair as rp
from .boundaries import PAIRED_TYPES, BoundaryDeclarations, BoundarySegment, declarations
from .fix_report import Repair, RepairItem
from .mesh import BoundaryLines, GmshGroups, TriMesh

#: repair codes in the order they run; "M203" also answers G405.
ORDER = ("S102", "S103", "S105", "M201", "M202", "T302", "M203", "S104")
ALIASES = {"G405": "M203"}


def resolve_codes(only: list[str] | None) -> list[str]:
    """The repairs to run (all when ``only`` is None); unknown codes are a usage error."""
    from .errors import InputError

    if not only:
        return list(ORDER)
    out = set()
    for c in only:
        c = c.strip().upper()
        c = ALIASES.get(c, c)
        if c not in ORDER:
            raise InputError(f"--only {c}: no repair for this code; repairs: "
                             f"{', '.join(ORDER)} (G405 = M203)")
        out.add(c)
    return [c for c in ORDER if c in out]


@dataclass
class _State:
    mesh: TriMesh
    verts: np.ndarray
    faces: np.ndarray  # (M, 3) int64 positions into verts
    fsrc: np.ndarray  # (M,) input face position of each face
    vsrc: np.ndarray  # (N,) input vertex position of each vertex (copies: their source)
    alive: np.ndarray  # (N,) bool
    redirect: np.ndarray  # (N,) where references to a vertex go (merges); -1 removed
    input_orphan: np.ndarray
    new_labels: np.ndarray  # labels of M202 copies
    repairs: list[Repair] = field(default_factory=list)
    max_items: int = 1000
    _inc: tuple[np.ndarray, Any] | None = None

    def incidence(self) -> Any:
        """Edge incidence of the current faces, shared by the repairs until faces change."""
        if self._inc is None or self._inc[0] is not self.faces:
            from .topology import edge_incidence

            self._inc = (self.faces, edge_incidence(self.faces, len(self.verts)))
        return self._inc[1]

    # --- labels ----------------------------------------------------------------------------
    def vlabel(self, v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, np.int64)
        n0 = self.mesh.n_vertices
        base = self.mesh.vertex_label(np.minimum(v, n0 - 1)) if n0 else v
        if len(self.new_labels):
            base = np.where(v >= n0, self.new_labels[np.maximum(v - n0, 0)], base)
        return np.asarray(base, np.int64)

    def flabel(self, f: np.ndarray) -> np.ndarray:
        return np.asarray(self.mesh.face_label(self.fsrc[f]), np.int64)

    def items_faces(self, fids: np.ndarray, after: np.ndarray | None = None) -> list[RepairItem]:
        k = fids[:self.max_items]
        lab = self.flabel(k).tolist()
        bef = self.vlabel(self.faces[k]).tolist()
        aft = [None] * len(k) if after is None else self.vlabel(after[:len(k)]).tolist()
        return [RepairItem(kind="element", label=a, before=b, after=c)
                for a, b, c in zip(lab, bef, aft, strict=True)]

    # --- edits -----------------------------------------------------------------------------
    def drop_faces(self, fids: np.ndarray) -> list[int]:
        """Remove faces; the nodes no face uses any more go too (their labels returned)."""
        if len(fids) == 0:
            return []
        keep = np.ones(len(self.faces), bool)
        keep[fids] = False
        touched = np.unique(self.faces[fids].reshape(-1))
        self.faces, self.fsrc = self.faces[keep], self.fsrc[keep]
        near = np.zeros(len(self.verts), bool)
        near[touched] = True
        used = np.zeros(len(self.verts), bool)
        used[self.faces[near[self.faces].any(axis=1)].reshape(-1)] = True
        gone = touched[~used[touched]]
        self.alive[gone] = False
        self.redirect[gone] = -1
        return self.vlabel(gone[:self.max_items]).tolist()  # all are in the label map

    def record(self, code: str, action: str, count: int, items: list[RepairItem],
               **kw: Any) -> None:
        self.repairs.append(Repair(code=code, action=action, applied=True, count=count,
                                   items=items, items_truncated=count > len(items), **kw))


def declared_nodes(mesh: TriMesh) -> np.ndarray:
    """Nodes of barrier segments (IBTYPE 4/24/64/5/25, both sides): declared node pairs
    such as vertical element walls are coincident on purpose and never merged."""
    out = np.zeros(mesh.n_vertices, bool)
    decl = declarations(mesh)
    if decl is not None:
        for s in decl.land:
            if s.ibtype in PAIRED_TYPES:
                out[s.nodes] = True
                if s.paired is not None:
                    out[s.paired] = True
    return out


def _setup(mesh: TriMesh, geometry: Any) -> Any:
    """The geometry layer's resolved coordinates, frame and mode for this mesh."""
    from .checks.geometry import setup
    from .context import MeshContext

    return setup(MeshContext(mesh, geometry=geometry))


@dataclass
class FixResult:
    """The fixed mesh, what was done, and where every input node and element went."""

    mesh: TriMesh
    repairs: list[Repair]
    changed: bool
    vmap: np.ndarray | None = None  # (V_in,) output position of each input node, -1 gone
    fmap: np.ndarray | None = None  # (F_in,) output position of each input element, -1 gone
    copies: np.ndarray | None = None  # (k, 2) (input node, output position) of M202 copies

    def label_map(self, before: TriMesh) -> str | None:
        """CSV ``kind,old,new`` of every input label that changed or vanished (``new``
        empty) and every copy M202 added (a second row for its source); None when the
        numbering did not change."""
        if not self.changed or self.vmap is None or self.fmap is None:
            return None
        after = self.mesh
        rows: list[str] = []
        for kind, mp, old_of, new_of in (
                ("node", self.vmap, before.vertex_label, after.vertex_label),
                ("element", self.fmap, before.face_label, after.face_label)):
            old = np.asarray(old_of(np.arange(len(mp))), np.int64)
            new = np.full(len(mp), -1, np.int64)
            ok = mp >= 0
            new[ok] = np.asarray(new_of(mp[ok]), np.int64)
            diff = np.flatnonzero(~ok | (new != old))
            rows += [f"{kind},{o},{'' if n < 0 else n}"
                     for o, n in zip(old[diff].tolist(), new[diff].tolist(), strict=True)]
        if self.copies is not None and len(self.copies):
            src = before.vertex_label(self.copies[:, 0]).tolist()
            dst = after.vertex_label(self.copies[:, 1]).tolist()
            rows += [f"node,{a},{b}" for a, b in zip(src, dst, strict=True)]
        return "kind,old,new\n" + "\n".join(rows) + "\n" if rows else None


def _needed(code: str, passed: set[str], done: set[str]) -> bool:
    """Whether a repair can find anything: not when its check passed on the input and no
    earlier repair could have made its defect. Removing duplicates or fins can uncover a
    pinched vertex that M202 leaves to M201, and a merge or removal can glue faces of
    opposite orientation."""
    if code == "M202":
        return not {"M201", "M202"} <= passed or bool(done & {"S102", "S103", "M201"})
    if code == "M203":
        return (not {"M203", "G405"} <= passed
                or bool(done & {"S102", "S103", "S105", "M201"}))
    return code not in passed


def run_repairs(mesh: TriMesh, codes: list[str], geometry: Any, min_piece_faces: int = 0,
                max_items: int = 1000, passed: set[str] | None = None) -> FixResult:
    """Apply the selected repairs (see the module docstring).

    The mesh must have valid indices (S101 passes); the caller checks that. ``passed``:
    codes of the checks that passed on this mesh (a repair that cannot find anything is
    not run; see :func:`_needed`).
    """
    n = mesh.n_vertices
    faces = np.asarray(mesh.faces, np.int64)
    used = np.zeros(n, bool)
    used[faces.reshape(-1)] = True
    st = _State(mesh, np.asarray(mesh.vertices), faces.copy(), np.arange(len(faces)),
                np.arange(n), np.ones(n, bool), np.arange(n), ~used,
                np.zeros(0, np.int64), max_items=max_items)
    frame = None
    ok = passed or set()

    def want(code: str) -> bool:
        done = {r.code for r in st.repairs if r.applied}
        return code in codes and _needed(code, ok, done)

    if want("S102"):
        bad = rp.repeated_index_faces(st.faces)
        if len(bad):
            items = st.items_faces(bad)
            gone = st.drop_faces(bad)
            st.record("S102", "removed elements with a repeated node index", len(bad), items,
                      nodes_left_unused=gone)
    if want("S103"):
        bad = rp.duplicate_faces(st.faces, len(st.verts))
        if len(bad):
            items = st.items_faces(bad)
            gone = st.drop_faces(bad)
            st.record("S103", "removed duplicate elements (the first copy stays)", len(bad),
                      items, nodes_left_unused=gone)
    if want("S105"):
        _merge(st, declared_nodes(mesh))
    if want("M201"):
        geo = _setup(mesh, geometry)
        frame = geo.frame
        _fins(st, frame, geo.mode)
    if want("M202"):
        _split(st)
    if "T302" in codes and min_piece_faces > 0:
        bad, sizes = rp.small_pieces(st.faces, len(st.verts), min_piece_faces,
                                     st.incidence())
        if len(bad):
            items = st.items_faces(bad)
            gone = st.drop_faces(bad)
            sz = sorted(sizes.tolist())
            shown = ", ".join(map(str, sz[:20])) + (", ..." if len(sz) > 20 else "")
            st.record("T302", f"removed {len(sz)} disconnected pieces of fewer than "
                      f"{min_piece_faces} elements (sizes {shown})",
                      len(bad), items, nodes_left_unused=gone)
    if want("M203"):
        _orient(st, geometry, frame)
    if want("S104"):
        bad = rp.orphans(st.faces, st.alive & st.input_orphan)
        if len(bad):
            st.alive[bad] = False
            st.redirect[bad] = -1
            items = [RepairItem(kind="node", label=lab, before=lab, after=None)
                     for lab in st.vlabel(bad[:max_items]).tolist()]
            st.record("S104", "removed nodes no element uses", len(bad), items)
    if not any(r.applied for r in st.repairs):
        return FixResult(mesh, st.repairs, False)
    return _assemble(st)


def _merge(st: _State, protected: np.ndarray) -> None:
    n = len(st.verts)
    prot = np.zeros(n, bool)
    prot[:len(protected)] = protected
    plan = rp.plan_merge(st.verts, st.faces, st.alive, prot, st.incidence())
    refused = [RepairItem(kind="node", label=int(lab), before=int(lab), after=why)
               for lab, why in zip(st.vlabel(plan.refused[:st.max_items]).tolist(),
                                   plan.refused_reason[:st.max_items], strict=True)]
    if len(plan.merged) == 0:
        if refused:
            st.repairs.append(Repair(code="S105", action="merge coincident nodes",
                                     applied=False, count=0, refused=refused,
                                     note="every coincident group was left apart"))
        return
    m = plan.merged
    items = [RepairItem(kind="node", label=a, before=a, after=b) for a, b in
             zip(st.vlabel(m[:st.max_items]).tolist(),
                 st.vlabel(plan.into[m[:st.max_items]]).tolist(), strict=True)]
    st.faces = plan.into[st.faces]
    st.alive[m] = False
    st.redirect = np.where(st.redirect >= 0, plan.into[np.maximum(st.redirect, 0)], -1)
    st.record("S105", "merged nodes at identical (x, y, z) into the first of each group",
              len(m), items, refused=refused)


def _fins(st: _State, frame: Any, mode: str) -> None:
    drop, fin_edges = rp.fin_faces(st.verts, st.faces, frame, mode, st.incidence())
    if len(drop) == 0:
        return
    trial = np.delete(st.faces, drop, axis=0)
    n = len(st.verts)
    before_pinched = rp.plan_split(st.faces, n, st.incidence()).vertices
    after = rp.manifold_vertices(trial, n)
    new_bad = np.setdiff1d(np.flatnonzero(~after & st.alive), before_pinched)
    still = rp.fin_faces(st.verts, trial, frame, mode)[1]
    if len(still) or len(new_bad):
        st.repairs.append(Repair(
            code="M201", action="remove the worst-shaped element on each edge with more "
            "than two", applied=False, count=0, items=st.items_faces(drop),
            note="not applied: the result would still have non-manifold edges or new "
                 "non-manifold nodes"))
        return
    items = st.items_faces(drop)
    gone = st.drop_faces(drop)
    st.record("M201", f"removed the worst-shaped element (by q) beyond two on each of "
              f"{len(fin_edges)} edges with more than two", len(drop), items,
              nodes_left_unused=gone)


def _split(st: _State) -> None:
    n = len(st.verts)
    plan = rp.plan_split(st.faces, n, st.incidence())
    if len(plan.corners) == 0:
        return
    k = len(plan.source)
    flat = st.faces.reshape(-1).copy()
    flat[plan.corners] = plan.new_vertex
    trial = flat.reshape(-1, 3)
    ok = rp.manifold_vertices(trial, n + k)
    if not ok[np.concatenate([plan.vertices, n + np.arange(k)])].all():
        st.repairs.append(Repair(code="M202", action="split pinched nodes", applied=False,
                                 count=0, note="not applied: the split would leave a "
                                 "non-manifold node"))
        return
    if st.mesh.vertex_labels is None:  # label-less formats: positions
        labels = n + np.arange(k)
    else:  # new labels above every label in use
        top = max(int(np.max(st.mesh.vertex_labels, initial=0)),
                  int(np.max(st.new_labels, initial=0)))
        labels = top + 1 + np.arange(k)
    src_label = st.vlabel(plan.source)
    st.new_labels = np.concatenate([st.new_labels, labels])
    st.verts = np.vstack([st.verts, st.verts[plan.source]])
    st.vsrc = np.concatenate([st.vsrc, st.vsrc[plan.source]])
    st.alive = np.concatenate([st.alive, np.ones(k, bool)])
    st.redirect = np.concatenate([st.redirect, n + np.arange(k)])
    st.input_orphan = np.concatenate([st.input_orphan, np.zeros(k, bool)])
    st.faces = trial
    items = [RepairItem(kind="node", label=a, before=a, after=b) for a, b in
             zip(src_label[:st.max_items].tolist(), labels[:st.max_items].tolist(),
                 strict=True)]
    st.record("M202", f"split {len(plan.vertices)} pinched nodes: a copy per fan beyond "
              "the first (the copy is at the same place)", k, items)


def _orient(st: _State, geometry: Any, frame: Any) -> None:
    from .geometry.measures import face_geometry

    if frame is None:
        frame = _setup(st.mesh, geometry).frame
    orient = np.asarray(face_geometry(st.verts, st.faces, frame).orient)
    plan = rp.plan_orientation(st.faces, len(st.verts), orient, st.incidence())
    note = None
    if plan.non_orientable_components:
        note = (f"{plan.non_orientable_components} non-orientable component(s) "
                f"({len(plan.non_orientable_faces)} elements) left as they are: no "
                "orientation is consistent on a Moebius-like band")
    if len(plan.flip) == 0:
        if note:
            st.repairs.append(Repair(code="M203", action="orientation", applied=False,
                                     count=0, note=note))
        return
    f = plan.flip
    after = st.faces[f][:, [0, 2, 1]]
    items = st.items_faces(f, after)
    st.faces = st.faces.copy()  # a new array: the shared incidence no longer applies
    st.faces[f] = after
    st.record("M203", "reversed the elements of the minority orientation of each "
              "component (consistent and counter-clockwise, G405)", len(f), items, note=note)


def _rewrite_list(nodes: np.ndarray, redirect: np.ndarray, collapse: bool) -> np.ndarray:
    r = redirect[nodes]
    r = r[r >= 0]
    if collapse and len(r) > 1:
        keep = np.ones(len(r), bool)
        keep[1:] = r[1:] != r[:-1]
        r = r[keep]
    return r


def _pick_copies(seq: np.ndarray, copies: dict[int, list[int]], bedge: set) -> np.ndarray:
    """For each node of a boundary list that M202 split, the copy whose boundary edges
    join its neighbours in the list."""
    out = seq.copy()
    for i in np.flatnonzero(np.isin(seq, list(copies))).tolist():
        cands = [int(seq[i])] + copies[int(seq[i])]
        nb = [int(out[j]) for j in (i - 1, i + 1) if 0 <= j < len(seq)]
        for c in cands:
            if any((min(c, b), max(c, b)) in bedge for b in nb):
                out[i] = c
                break
    return out


def _assemble(st: _State) -> FixResult:
    mesh = st.mesh
    n = len(st.verts)
    keep = st.alive.copy()
    newpos = np.full(n, -1, np.int64)
    newpos[keep] = np.arange(int(keep.sum()))
    faces = newpos[st.faces]
    red = np.where(st.redirect >= 0, newpos[np.maximum(st.redirect, 0)], -1)
    copies: dict[int, list[int]] = {}
    n0 = mesh.n_vertices
    for j, s in enumerate(st.vsrc[n0:].tolist()):
        if newpos[n0 + j] >= 0:
            copies.setdefault(int(red[s]), []).append(int(newpos[n0 + j]))
    bedge: set = set()
    if copies:
        from .topology import edge_incidence

        inc = edge_incidence(faces, int(keep.sum()))
        bedge = {tuple(e) for e in inc.edges[inc.face_count == 1].tolist()}
    decl = declarations(mesh)
    boundaries = mesh.boundaries if decl is None else _rewrite_decl(decl, red, copies, bedge)
    ns = mesh.nodestrings
    if ns:
        out = []
        for s in ns:
            r = _rewrite_list(np.asarray(s, np.int64), red, True)
            out.append(_pick_copies(r, copies, bedge) if copies else r)
        ns = [s for s in out if len(s)]
    vl = None if mesh.vertex_labels is None else st.vlabel(np.flatnonzero(keep))
    fl = None if mesh.face_labels is None else np.asarray(mesh.face_labels)[st.fsrc]
    bl = None if mesh.boundary_lines is None else _rewrite_lines(mesh.boundary_lines, red,
                                                                 copies, bedge)
    gg = mesh.gmsh_groups
    if gg is not None:
        gg = GmshGroups(gg.face_physical[st.fsrc], gg.face_entity[st.fsrc], gg.names)
    out = replace(mesh, vertices=st.verts[keep], faces=faces, vertex_labels=vl, face_labels=fl,
                  extras=dict(mesh.extras), boundaries=boundaries, nodestrings=ns,
                  boundary_lines=bl, gmsh_groups=gg)
    fmap = np.full(mesh.n_faces, -1, np.int64)
    fmap[st.fsrc] = np.arange(len(st.fsrc))
    cp = np.flatnonzero(newpos[n0:] >= 0)
    copies = np.column_stack([st.vsrc[n0 + cp], newpos[n0 + cp]]).astype(np.int64)
    return FixResult(out, st.repairs, True, red[:n0].copy(), fmap, copies)


def _rewrite_lines(bl: BoundaryLines, red: np.ndarray, copies: dict[int, list[int]],
                   bedge: set) -> BoundaryLines | None:
    """The file's boundary line elements on the repaired mesh: ends redirected (merged or
    removed nodes), lines that lost an end or collapsed to a point dropped, and an end that
    M202 split moved to the copy whose boundary edge the line is."""
    a, b = red[bl.edges[:, 0]], red[bl.edges[:, 1]]
    ok = (a >= 0) & (b >= 0) & (a != b)
    edges = np.column_stack([a[ok], b[ok]])
    if copies and len(edges):
        for i in np.flatnonzero(np.isin(edges, list(copies)).any(axis=1)).tolist():
            u, v = (int(x) for x in edges[i])
            pairs = [(p, q) for p in [u, *copies.get(u, [])] for q in [v, *copies.get(v, [])]]
            edges[i] = next(((p, q) for p, q in pairs if (min(p, q), max(p, q)) in bedge),
                            (u, v))
    if not len(edges):
        return None

    def pick(x: np.ndarray | None) -> np.ndarray | None:
        return None if x is None else x[ok]
    return BoundaryLines(edges, bl.what, pick(bl.tags), pick(bl.entities))


def _rewrite_decl(decl: BoundaryDeclarations, red: np.ndarray, copies: dict[int, list[int]],
                  bedge: set) -> BoundaryDeclarations:
    def seg(s: BoundarySegment, number: int) -> BoundarySegment | None:
        if s.paired is not None:  # a barrier: drop a pair when either side vanished
            a, b = red[s.nodes], red[s.paired]
            ok = (a >= 0) & (b >= 0)
            vals = {k: v[ok] for k, v in s.values.items()}
            if not ok.any():
                return None
            return BoundarySegment(s.kind, number, s.ibtype, a[ok], s.line, b[ok], vals)
        ok = red[s.nodes] >= 0
        r = red[s.nodes][ok]
        vals = {k: v[ok] for k, v in s.values.items()}
        if len(r) > 1:
            k = np.ones(len(r), bool)
            k[1:] = r[1:] != r[:-1]
            r, vals = r[k], {kk: v[k] for kk, v in vals.items()}
        if copies:
            r = _pick_copies(r, copies, bedge)
        if len(r) == 0:
            return None
        return BoundarySegment(s.kind, number, s.ibtype, r, s.line, None, vals)

    opens = [x for x in (seg(s, 0) for s in decl.open) if x is not None]
    lands = [x for x in (seg(s, 0) for s in decl.land) if x is not None]
    opens = [BoundarySegment(s.kind, i + 1, s.ibtype, s.nodes, s.line, s.paired, s.values)
             for i, s in enumerate(opens)]
    lands = [BoundarySegment(s.kind, i + 1, s.ibtype, s.nodes, s.line, s.paired, s.values)
             for i, s in enumerate(lands)]
    new = BoundaryDeclarations(opens, lands, decl.neta, decl.nvel, decl.neta_line,
                               decl.nvel_line, decl.trailing_line)
    neta = new.counted_neta() if decl.neta == decl.counted_neta() else decl.neta
    nvel = new.counted_nvel() if decl.nvel == decl.counted_nvel() else decl.nvel
    return BoundaryDeclarations(opens, lands, neta, nvel, decl.neta_line, decl.nvel_line,
                                decl.trailing_line)
