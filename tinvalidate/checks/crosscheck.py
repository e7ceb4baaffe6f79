"""Cross-check layer (X6xx): do pymeshlab and manifold3d agree with our own manifold verdict,
and scikit-image with our raster Euler curves?

Each check hands the mesh (or its source raster) to an independent library, models that
library's semantics exactly (``tinvalidate.crosscheck``), and fails only on a real
disagreement. The library's
raw answer goes into the result's ``data``, so the report shows exactly what it said.
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import Field

from .. import units
from ..context import MeshContext
from ..crosscheck import manifold, meshlab, raster
from ..crosscheck.common import (
    ChildAfter,
    ChildCall,
    ChildTimeoutError,
    SharedArrays,
    can_fork,
    child_time_limit,
    child_timings,
    fresh_children,
    shared_mesh,
)
from ..crosscheck.proxy import Skirt, SkirtedProxy, skirt_of, skirted_proxy
from .base import CannotRun, Check, CheckParams, FindingSet, Layer, Outcome, SkipCheck

_HINT = "pip install tinvalidate[crosscheck]"

#: From this size on X602's manifold3d call is forked off early (below it a fork costs more
#: than the overlap gains); X601's pymeshlab call is always in a child process.
EARLY_MANIFOLD3D_MIN_FACES = 50_000


def _room_for(ctx: MeshContext, bytes_per_face: int) -> bool:
    """Whether a library call may start early, beside the layers still to run: the memory
    available holds its estimate plus the points ensemble's (F501/F502 may run meanwhile)
    twice over. Otherwise it starts in its check's own turn, as it would without."""
    from ..alternatives import memory_available, memory_needed

    avail = memory_available()
    need = ctx.n_faces * bytes_per_face + memory_needed(ctx.n_vertices)
    return avail is None or avail > 2 * need


def _early(ctx: MeshContext) -> dict[str, ChildCall]:
    """Library calls started early in child processes (``start_early``), by check code, until
    the check's run takes its own."""
    return ctx.cached("crosscheck.early", dict)


def _guard(ctx: MeshContext, max_faces: int, library: str, bytes_per_face: int) -> None:
    """Cannot run without ``library`` installed, or above ``max_faces`` (worded with the
    memory it would need)."""
    import importlib

    try:
        importlib.import_module(library)  # fail here, fast, when missing
    except ImportError:
        raise CannotRun(f"{library} is not installed: {_HINT}") from None
    if ctx.n_faces > max_faces:
        gib = ctx.n_faces * bytes_per_face / 2**30
        raise CannotRun(f"{ctx.n_faces} faces is above max_faces={max_faces}: {library} would "
                        f"need about {gib:.1f} GiB more here; raise max_faces in the rule file to "
                        "run it anyway")


class PymeshlabAgreement(Check["PymeshlabAgreement.Params"]):
    """pymeshlab's ``get_topological_measures`` agrees with our own counts, key by key.

    No invalid example: pymeshlab and our model of it count the same keys under MeshLab's
    definitions, so on a working install they agree on every mesh; only a bug on one side fails
    it (``tests/test_crosscheck.py`` makes pymeshlab report one boundary edge too many).

    Why it matters: MeshLab is an independent count of the structure and manifold measures the
    S, M and T layers rest on; if it disagrees, one of the two counts is wrong on this mesh and
    the report's verdicts cannot be trusted until that is explained.

    The raw vertex and face arrays go to ``pymeshlab.Mesh`` (no merging, no cleaning) and
    every key is compared with our count under MeshLab's own definitions: unique edges,
    unreferenced vertices, boundary edges, components joined across *edges* (a bowtie is two
    there, one in T302), non-two-manifold edges and vertices (a vertex on a non-manifold
    edge is not counted), the faces on them, and holes (= boundary loops, a disk has 1) and
    genus, both -1 on a non-manifold mesh. On a mesh with faces that repeat a vertex only
    the vertex, edge, face and unreferenced counts are compared (vcg's face-face topology is
    undefined there). Each differing key is one finding with both values; ``data`` holds
    pymeshlab's whole dictionary and our modelled one. pymeshlab is blind to orientation
    (M203). It runs in a child process (a pymeshlab bug corrupts repeated in-process calls).
    Skipped above ``max_faces`` (default 20M faces; it needs about 250 bytes per face on top
    of the gate's own data) or when pymeshlab is not installed.
    """

    code, name, layer = "X601", "pymeshlab-agreement", Layer.CROSSCHECK
    requires = ("S101",)

    class Params(CheckParams):
        max_faces: int = 20_000_000

    @classmethod
    def start_early(cls, ctx: MeshContext, params: Params) -> bool:
        """Once S101 passed, start the pymeshlab child at once: it works on another core
        through every layer before this one, and :meth:`run` collects it (the engine's
        ``start_early`` hook; a guard that raises, or too little memory for it beside the
        layers still to run, leaves the start to :meth:`run`)."""
        _guard(ctx, params.max_faces, "pymeshlab", meshlab.PYMESHLAB_BYTES_PER_FACE)
        if (ctx.n_vertices and "X601" not in _early(ctx)
                and _room_for(ctx, meshlab.PYMESHLAB_BYTES_PER_FACE)):
            _early(ctx)["X601"] = meshlab.start_pymeshlab(ctx.mesh.vertices, ctx.faces)
        return True

    def run(self, ctx: MeshContext, params: Params) -> Outcome:
        _guard(ctx, params.max_faces, "pymeshlab", meshlab.PYMESHLAB_BYTES_PER_FACE)
        if ctx.n_vertices == 0:
            raise SkipCheck("the mesh has no vertices: pymeshlab refuses an empty mesh")
        # pymeshlab works in a child process while we count (meshlab.pymeshlab_measures),
        # started early when the engine gave start_early its turn
        pending = _early(ctx).pop("X601", None)
        if pending is None:
            pending = meshlab.start_pymeshlab(ctx.mesh.vertices, ctx.faces)
        ours = meshlab.meshlab_model(ctx)
        _overlap_manifold3d(ctx)  # X602's library call, on the other core meanwhile
        try:
            theirs = pending.result()
        except ChildTimeoutError as exc:
            raise SkipCheck(str(exc)) from None
        seconds = pending.seconds or 0.0
        mism = meshlab.compare_measures(ours, theirs)
        compared = [k for k in meshlab.MESHLAB_KEYS if ours[k] is not None]
        skipped = [k for k in meshlab.MESHLAB_KEYS if ours[k] is None]
        data = {"pymeshlab": theirs, "ours": ours, "compared": compared,
                "not_compared": skipped}
        if skipped:
            data["why_not_compared"] = ("faces repeat a vertex (S102): MeshLab's face-face "
                                        "topology is undefined on them")
        measured = {"mismatches": len(mism), "keys_compared": len(compared)}
        timings = {"pymeshlab_seconds": seconds, **child_timings(pending, "pymeshlab")}
        if not mism:
            msg = f"pymeshlab agrees on all {units.count(len(compared), 'compared measure')}"
            if skipped:
                msg += f" ({len(skipped)} not compared: faces repeat a vertex)"
            return Outcome(True, msg, measured, {"max_mismatches": 0}, data=data,
                           timings=timings)
        fs = FindingSet("mesh", np.arange(len(mism)),
                        note=[f"{m.key}: ours {m.ours}, pymeshlab {m.theirs}" for m in mism],
                        extra={"key": np.array([m.key for m in mism], object),
                               "ours": np.array([m.ours for m in mism], object),
                               "pymeshlab": np.array([m.theirs for m in mism], object)})
        keys = ", ".join(m.key for m in mism)
        return Outcome(False, f"pymeshlab disagrees on {units.count(len(mism), 'measure')}: "
                       f"{keys}", measured,
                       {"max_mismatches": 0}, [fs], data, timings=timings)


class Manifold3dAgreement(Check["Manifold3dAgreement.Params"]):
    """manifold3d's verdict on a closed, skirted proxy of the patch agrees with ours.

    No invalid example: the expected status and genus are derived from our own counts with
    manifold3d's known blind spots taken out, so on a working install the library confirms them
    on every mesh; only a bug fails it (``tests/test_crosscheck.py`` makes manifold3d answer
    NotManifold, or a wrong genus, on a square).

    Why it matters: manifold3d judges the closed proxy with its own half-edge code; a verdict or
    genus other than the one our M2xx counts imply means our manifold verdict (or manifold3d) is
    wrong on this mesh, and a solid or boolean built from the patch would not be what the report
    promises.

    manifold3d only accepts closed oriented solids, so the patch is closed first: a wall
    down from every boundary edge to a flat base below the lowest vertex and a fan cap on
    every boundary loop there, in float64 (``Mesh64``) with recentred coordinates. If our
    counts are right it says ``NoError`` exactly when every edge with two or more faces is
    used equally often in each direction (no fin with an odd or unbalanced number of
    faces, no inconsistent orientation, M201/M203), and then its genus is ``1 - chi/2`` of
    the proxy with one vertex per fan, ``1 - (chi + L)/2`` with our L boundary loops: every
    loop, a hole's too, is capped, so a patch with ``chi = 2C - L`` (T304) gives ``1 - C``
    and a handle one more. Otherwise it says ``NotManifold``. It is
    blind to bowtie vertices (it splits pinched vertices, M202), to faces that repeat a
    vertex (it drops them, S102; they are left out of the proxy too) and to an edge whose
    faces alternate in orientation in even number; those are stated in the message, not
    counted as disagreements. ``data`` holds its status name, genus and sizes. A finding
    names the edges where it disagrees with our verdict when we can locate them. Skipped
    above ``max_faces`` (default 15M faces: manifold3d needs about 430 bytes per face on top
    of the gate's own data, and a 40M-face proxy needed more than 19 GiB) or when
    manifold3d is not installed.
    """

    code, name, layer = "X602", "manifold3d-agreement", Layer.CROSSCHECK
    requires = ("S101", "S106")

    class Params(CheckParams):
        max_faces: int = 15_000_000

    @classmethod
    def start_early(cls, ctx: MeshContext, params: Params) -> bool:
        """Fork manifold3d's call off (proxy and verdict, :func:`_ask_manifold3d`) once the
        boundary loops the proxy is built from are computed: it then works on another core
        while the later layers run, and :meth:`run` reads its verdict (the engine's
        ``start_early`` hook; False: not ready yet, ask after the next check)."""
        if (ctx.n_faces < EARLY_MANIFOLD3D_MIN_FACES or not can_fork()
                or "X602" in _early(ctx) or ctx.computed("crosscheck.manifold3d_said")):
            return True
        if not any(ctx.computed(k) for k in ("boundary", "boundary_summary", "boundary_sides")):
            return False
        _guard(ctx, params.max_faces, "manifold3d", manifold.MANIFOLD3D_BYTES_PER_FACE)
        if _room_for(ctx, manifold.MANIFOLD3D_BYTES_PER_FACE):
            limit = child_time_limit(ctx.n_faces)
            x601 = _early(ctx).get("X601")
            if fresh_children(ctx.n_faces):  # the child closes the patch with our skirt
                mesh = getattr(x601, "shared", None)  # X601's copy
                if mesh is None:
                    mesh = shared_mesh(ctx.mesh.vertices, ctx.faces)
                args = (mesh, skirt_of(ctx))

                def make() -> ChildCall:
                    return ChildCall(_verdict_on_shared, args, "manifold3d", fresh=True,
                                     time_limit=limit)
                # one library at a time on the other core: after X601's child, if any
                _early(ctx)["X602"] = make() if x601 is None else ChildAfter(x601, make)
            else:
                _early(ctx)["X602"] = ChildCall(_ask_manifold3d, (ctx,), "manifold3d",
                                                time_limit=limit)
        return True

    def run(self, ctx: MeshContext, params: Params) -> Outcome:
        _guard(ctx, params.max_faces, "manifold3d", manifold.MANIFOLD3D_BYTES_PER_FACE)
        ours = manifold.our_manifold_verdict(ctx)
        model = manifold.manifold3d_model(ctx)
        said, proxy = _manifold3d_said(ctx)
        status_ok = said.status == model.status
        genus_ok = (model.genus is None or said.status != "NoError"
                    or said.genus == model.genus)
        seen = ours if model.reduced is ctx else manifold.our_manifold_verdict(model.reduced)
        blind = []
        if seen["nonmanifold_vertices"]:
            nv = units.count(seen["nonmanifold_vertices"], "non-manifold vertex",
                             "non-manifold vertices")
            blind.append(f"{nv} (it splits pinched vertices)")
        if model.degenerate_faces:
            nf = units.count(model.degenerate_faces, "face that repeats", "faces that repeat")
            blind.append(f"{nf} a vertex (it drops them)")
        if model.status == "NoError" and model.nonmanifold_edges:
            ne = units.count(model.nonmanifold_edges, "non-manifold edge")
            blind.append(f"{ne} whose faces alternate in orientation (it pairs them)")
        data = {"manifold3d": said.as_dict(), "expected": {"status": model.status,
                                                            "genus": model.genus},
                "ours": ours, "blind_to": blind,
                "proxy": proxy}
        measured = {"status": said.status, "expected_status": model.status,
                    "genus": said.genus, "expected_genus": model.genus,
                    "our_verdict": "manifold" if ours["manifold"] else "not manifold"}
        timings = {"manifold3d_seconds": float(said.seconds),
                   **ctx.cached("crosscheck.manifold3d_child", dict)}
        tail = f"; blind to {', '.join(blind)}" if blind else ""
        if said.raised is not None:
            tail = f" (it raised: {said.raised!r}){tail}"
        if status_ok and genus_ok:
            g = f", genus {said.genus}" if said.status == "NoError" else ""
            return Outcome(True, f"manifold3d agrees: {said.status}{g}{tail}", measured,
                           data=data, timings=timings)
        findings = []
        if not status_ok and said.status == "NoError" and len(model.unbalanced_edges):
            # it accepted edges we find unpaired: name them (edges of the mesh it was shown)
            red = model.reduced
            found = ctx.find_edges(red.edge_vertices(model.unbalanced_edges))[0]
            eids = np.sort(found[found >= 0])
            findings.append(FindingSet("edge", eids, note=["manifold3d accepted this edge, "
                                                           "which cannot be paired"]
                                       * len(eids)))
        if not status_ok:
            msg = f"manifold3d says {said.status}, expected {model.status}"
        else:
            msg = f"manifold3d says genus {said.genus}, expected {model.genus}"
        if not findings:
            findings.append(FindingSet("mesh", np.zeros(1, np.int64), note=[msg]))
        return Outcome(False, msg + tail, measured, findings=findings, data=data,
                       timings=timings)


def _ask_manifold3d(ctx: MeshContext) -> tuple[manifold.Manifold3dVerdict, dict]:
    """manifold3d's verdict on the skirted proxy and the proxy's sizes (the proxy's arrays
    are not kept)."""
    return _verdict_on(skirted_proxy(ctx))


def _verdict_on(proxy: SkirtedProxy) -> tuple[manifold.Manifold3dVerdict, dict]:
    """:func:`_ask_manifold3d` on a proxy built already."""
    return manifold.manifold3d_verdict(proxy), _proxy_sizes(proxy)


def _proxy_sizes(proxy: SkirtedProxy) -> dict:
    return {"faces": proxy.n_faces, "patch_faces": proxy.n_top_faces,
            "boundary_edges": proxy.n_boundary_edges, "loops": proxy.n_loops,
            "base_z": proxy.base_z, "offset": proxy.offset.tolist(),
            "ends_paired_by_vertex": proxy.unresolved_ends}


def _verdict_on_shared(mesh: SharedArrays, skirt: Skirt
                       ) -> tuple[manifold.Manifold3dVerdict, dict]:
    """:func:`_verdict_on` the proxy a fresh child closes from the :func:`shared_mesh` and
    the :class:`Skirt` it is sent (a few arrays per boundary edge, not the whole proxy),
    the proxy dropped once manifold3d has its copy (``manifold3d_input``)."""
    t0 = time.perf_counter()
    proxy = skirt.close(mesh["vertices"], mesh["faces"])
    sizes = _proxy_sizes(proxy)
    given = manifold.manifold3d_input(proxy)
    del proxy
    return manifold.verdict_on_input(given, sizes["faces"], t0), sizes


def _manifold3d_said(ctx: MeshContext) -> tuple[manifold.Manifold3dVerdict, dict]:
    """:func:`_ask_manifold3d`, once per run: the early child's answer when one was started
    (``Manifold3dAgreement.start_early``); when that child failed, asked here, so what
    fails is reported as it is without the child."""
    def compute() -> tuple[manifold.Manifold3dVerdict, dict]:
        pending = _early(ctx).pop("X602", None)
        if pending is not None:
            try:
                said, proxy = pending.result()
                ctx.cached("crosscheck.manifold3d_child",
                           lambda: child_timings(pending, "manifold3d"))
                return said, proxy
            except ChildTimeoutError as exc:  # asking again here could hang the run
                raise SkipCheck(str(exc)) from None
            except RuntimeError:
                pass
        return _ask_manifold3d(ctx)
    return ctx.cached("crosscheck.manifold3d_said", compute)


def _overlap_manifold3d(ctx: MeshContext) -> None:
    """Ask manifold3d now, while X601's pymeshlab child works on the other core, when X602 is
    in this run and will get as far as asking (under its size guard, manifold3d installed,
    S106's coordinates finite): X602 then reads the verdict (a strict run's two library
    calls overlap instead of adding up). What either check says is unchanged."""
    plan = ctx.cached("engine.plan", lambda: None)
    if plan is None or "X602" not in plan[0] or "X602" in _early(ctx):
        return  # (a child started early asks manifold3d already)
    from importlib.util import find_spec

    if ctx.n_faces > plan[1]("X602").max_faces or find_spec("manifold3d") is None:
        return
    if ctx.n_vertices == 0 or not np.isfinite(ctx.mesh.vertices).all():
        return
    try:
        _manifold3d_said(ctx)
    except Exception:  # X602 asks again and reports it as its own error
        return


class SkimageAgreement(Check["SkimageAgreement.Params"]):
    """scikit-image's ``euler_number`` agrees with our raster 4/8-neighbour Euler curves.

    No invalid example: scikit-image and our raster kernel compute the same 4- and 8-neighbour
    Euler numbers of the same masks, so on a working install they agree on every raster; only a
    bug fails it (``tests/test_crosscheck_skimage.py`` perturbs our kernel: off by one, or ``<``
    for ``<=``).

    Why it matters: the raster Euler curves are the ground truth the F50x raster ensemble and
    ``tinvalidate ecc --raster-compare`` compare meshes with; an independent count that
    disagrees means those comparisons measure a kernel bug, not the mesh.

    For a grid TIN that carries its source raster (``sample:``, ``.npz``, ``.asc``, GeoTIFF;
    ``TriMesh.raster``), the strided raster's sublevel mask ``z <= h`` (nodata, any
    non-finite value, is never in) goes to ``skimage.measure.euler_number`` at each of
    ``thresholds`` levels, with ``connectivity=1`` (4-neighbour foreground, 8-neighbour
    background) and ``connectivity=2`` (8-neighbour foreground, 4-neighbour background), as
    its docstring defines them; it pads the image with background
    (``skimage/measure/_regionprops_utils.py``), so nothing outside the raster is in, as in
    ours. Each value must equal our kernel's (``tinvalidate.raster_ecc``, as ``tinvalidate
    ecc --raster-compare`` uses it) exactly. Half the levels are evenly spaced from the
    lowest to the highest elevation, the other half are the pixel values where our exact
    curves jump most, where ``<=`` and ``<`` differ.
    Each differing (connectivity, threshold) is one finding with both values; ``data`` holds
    the thresholds, both curves and scikit-image's version, and its seconds go to the
    report's timings (``X603.scikit-image``). Skipped when the mesh carries no source raster,
    when scikit-image is not installed, or above ``max_pixels`` (default 20M; it needs about
    72 bytes per pixel at its peak).
    """

    code, name, layer = "X603", "skimage-agreement", Layer.CROSSCHECK

    class Params(CheckParams):
        thresholds: int = Field(16, ge=2, description="levels compared per connectivity")
        max_pixels: int = Field(20_000_000, description="larger rasters are skipped")

    def run(self, ctx: MeshContext, params: Params) -> Outcome:
        z = raster.source_grid(ctx)
        if z is None:
            raise SkipCheck("the mesh carries no source raster (a grid TIN built from "
                            "sample:, .npz, .asc or GeoTIFF)")
        try:
            import skimage
        except ImportError:
            raise CannotRun(f"scikit-image is not installed: {_HINT}") from None
        if z.size > params.max_pixels:
            gib = z.size * raster.SKIMAGE_BYTES_PER_PIXEL / 2**30
            raise CannotRun(f"{z.size} raster pixels is above max_pixels={params.max_pixels}: "
                            f"the comparison would need about {gib:.1f} GiB; raise max_pixels "
                            "in the rule file to run it anyway")
        th = raster.agreement_thresholds(z, params.thresholds)
        if len(th) == 0:
            raise SkipCheck("the source raster has no finite value")
        ours = raster.our_raster_curves(z, th)
        theirs = raster.skimage_raster_curves(z, th)
        mism = raster.compare_raster_curves(ours, theirs)
        n_cmp = len(th) * len(raster.CONNECTIVITIES)
        data = {"scikit_image_version": skimage.__version__, "thresholds": th.tolist(),
                "ours": ours.as_dict(), "scikit_image": theirs.as_dict(),
                "raster": {"shape": list(z.shape),
                           "nodata_pixels": int(np.count_nonzero(np.isnan(z)))}}
        measured = {"mismatches": len(mism), "thresholds": len(th), "compared": n_cmp}
        timings = {"scikit-image": theirs.seconds}
        if not mism:
            return Outcome(True, f"scikit-image agrees at all {units.count(len(th), 'threshold')}"
                           ", 4- and 8-neighbour", measured, {"max_mismatches": 0}, data=data,
                           timings=timings)
        fs = FindingSet("mesh", np.arange(len(mism)),
                        note=[f"{raster.CONNECTIVITY_NAMES[m.connectivity]} chi at z <= "
                              f"{m.threshold:.10g}: ours {m.ours}, scikit-image {m.theirs}"
                              for m in mism],
                        extra={"connectivity": np.array([m.connectivity for m in mism]),
                               "threshold": np.array([m.threshold for m in mism]),
                               "ours": np.array([m.ours for m in mism]),
                               "scikit_image": np.array([m.theirs for m in mism])})
        return Outcome(False, f"scikit-image disagrees at {len(mism)} of "
                       f"{units.count(n_cmp, '(threshold, connectivity) pair')}", measured,
                       {"max_mismatches": 0}, [fs], data, timings=timings)


CHECKS = [PymeshlabAgreement, Manifold3dAgreement, SkimageAgreement]
