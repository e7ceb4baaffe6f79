"""Cross-check layer (X601 pymeshlab, X602 manifold3d) on hand-made defect meshes and real grids.

Every expected number below is worked out by hand from the mesh's construction (and, for
MeshLab's and manifold3d's own conventions, from their documented semantics), never taken
from the code under test. One table row per mesh: what pymeshlab must report, what our
manifold checks (M201-M203) find, and what manifold3d must say about the skirted proxy.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from tinvalidate import TriMesh, read_mesh, validate
from tinvalidate.context import MeshContext
from tinvalidate.crosscheck import manifold as mfd
from tinvalidate.crosscheck import meshlab as mlab
from tinvalidate.crosscheck import proxy as prx

pytest.importorskip("pymeshlab")
pytest.importorskip("manifold3d")


# --- hand-made meshes ---------------------------------------------------------------------
def grid4() -> tuple[np.ndarray, np.ndarray]:
    """4 x 4 vertices, 3 x 3 cells, two counter-clockwise triangles per cell (cell k -> faces
    2k, 2k+1): V 16, E 24 + 9 diagonals = 33, F 18, 12 boundary edges."""
    xs, ys = np.meshgrid(np.arange(4.0), np.arange(4.0))
    v = np.column_stack([xs.ravel(), ys.ravel(), (xs * ys).ravel() * 0.1])
    f = []
    for r in range(3):
        for c in range(3):
            a = 4 * r + c
            f += [[a, a + 1, a + 5], [a, a + 5, a + 4]]
    return v, np.array(f)


def square():
    return (np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float),
            np.array([[0, 1, 2], [0, 2, 3]]))


def fan():
    t = np.arange(6) * np.pi / 3
    v = np.vstack([[0, 0, 1], np.column_stack([np.cos(t), np.sin(t), np.zeros(6)])])
    return v, np.array([[0, 1 + i, 1 + (i + 1) % 6] for i in range(6)])


def disk_with_hole():
    v, f = grid4()
    return v, np.delete(f, [8, 9], axis=0)  # the centre cell: its diagonal goes, E = 32


def two_disks():
    v, f = square()
    return np.vstack([v, v + np.array([3.0, 0, 0])]), np.vstack([f, f + 4])


def bowtie():
    v = np.array([[0, 0, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0], [-1, -1, 0]], float)
    return v, np.array([[0, 1, 2], [0, 3, 4]])


def pinched_strip():
    """Five triangles in a strip whose two end triangles meet at vertex 0 only: one
    edge-connected component, vertex 0 with two fans, one boundary loop of 7 edges."""
    t = np.arange(6) * np.pi / 3
    v = np.column_stack([np.cos(t), np.sin(t), 0.3 * (-1.0) ** np.arange(6)])
    return v, np.array([[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4], [4, 5, 0]])


def fin():
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]], float)
    return v, np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])


def touching_sheets():
    """A square plus two triangles on its diagonal (0, 2), one in each direction: the edge
    has four faces, two running 0 -> 2 and two running 2 -> 0."""
    v, f = square()
    v = np.vstack([v, [[0.5, 0.5, 1.0], [0.5, 0.5, -1.0]]])
    return v, np.vstack([f, [[0, 4, 2], [0, 2, 5]]])


def flipped_face():
    v, f = grid4()
    f = f.copy()
    f[8] = f[8][::-1]  # an interior face: all three of its edges become inconsistent
    return v, f


def mobius(n: int = 6):
    """n quads round a loop, glued with a half twist: V 2n, F 2n, E 4n, one boundary loop of
    2n edges, chi 0; the seam rung (0, n) is run 0 -> n by both its faces."""
    t = np.arange(n) * 2 * np.pi / n
    r = 0.3 * np.cos(t / 2)
    top = np.column_stack([np.cos(t) * (1 + r), np.sin(t) * (1 + r), 0.3 * np.sin(t / 2)])
    bot = np.column_stack([np.cos(t) * (1 - r), np.sin(t) * (1 - r), -0.3 * np.sin(t / 2)])
    f = []
    for i in range(n):
        a, b = i, n + i
        c, d = (i + 1, n + i + 1) if i < n - 1 else (n, 0)
        f += [[a, b, d], [a, d, c]]
    return np.vstack([top, bot]), np.array(f)


def duplicate_face():
    v, f = square()
    return v, np.vstack([f, f[:1]])


def orphan_vertex():
    v, f = square()
    return np.vstack([v, [[5, 5, 0]]]), f


def degenerate_face():
    v, f = square()
    return v, np.vstack([f, [[1, 1, 2]]])


def torus(n: int = 4, m: int = 4):
    """A closed torus, n x m quads: V 16, E 48, F 32, genus 1, no boundary."""
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    u, w = 2 * np.pi * i / n, 2 * np.pi * j / m
    v = np.column_stack([((2 + np.cos(w)) * np.cos(u)).ravel(),
                         ((2 + np.cos(w)) * np.sin(u)).ravel(), np.sin(w).ravel()])

    def k(a, b):
        return (a % n) * m + (b % m)

    f = []
    for a in range(n):
        for b in range(m):
            f += [[k(a, b), k(a + 1, b), k(a + 1, b + 1)], [k(a, b), k(a + 1, b + 1), k(a, b + 1)]]
    return v, np.array(f)


MESHLAB_COLS = ("vertices_number", "edges_number", "faces_number", "unreferenced_vertices",
                "boundary_edges", "connected_components_number", "non_two_manifold_edges",
                "non_two_manifold_vertices", "incident_faces_on_non_two_manifold_edges",
                "incident_faces_on_non_two_manifold_vertices", "is_mesh_two_manifold",
                "number_holes", "genus")
U = None  # undefined in MeshLab (vcg: face-face topology on degenerate faces); not compared

# name: (builder, MeshLab row, ours (M201 edges, M202 vertices, M203 edges),
#        manifold3d (status, genus or U where its own pairing decides), why a library is blind)
TABLE = {
    "square": (square, (4, 5, 2, 0, 4, 1, 0, 0, 0, 0, True, 1, 0), (0, 0, 0), ("NoError", 0), ""),
    "fan": (fan, (7, 12, 6, 0, 6, 1, 0, 0, 0, 0, True, 1, 0), (0, 0, 0), ("NoError", 0), ""),
    "disk_with_hole": (disk_with_hole, (16, 32, 16, 0, 16, 1, 0, 0, 0, 0, True, 2, 0), (0, 0, 0),
                       ("NoError", 0), ""),  # capped hole: a sphere, genus 1 - C = 0
    "two_disks": (two_disks, (8, 10, 4, 0, 8, 2, 0, 0, 0, 0, True, 2, 0), (0, 0, 0),
                  ("NoError", -1), ""),  # two spheres: 1 - 4/2
    # MeshLab joins faces across edges only: the bowtie is 2 components there (1 in T302)
    "bowtie": (bowtie, (5, 6, 2, 0, 6, 2, 0, 1, 0, 2, False, -1, -1), (0, 1, 0),
               ("NoError", -1), "manifold3d splits the pinched vertex (blind to M202)"),
    "pinched_strip": (pinched_strip, (6, 11, 5, 0, 7, 1, 0, 1, 0, 2, False, -1, -1), (0, 1, 0),
                      ("NoError", 0), "manifold3d splits the pinched vertex (blind to M202)"),
    "fin": (fin, (5, 7, 3, 0, 6, 1, 1, 0, 3, 0, False, -1, -1), (1, 0, 0),
            ("NotManifold", None), ""),
    "touching_sheets": (touching_sheets, (6, 9, 4, 0, 8, 1, 1, 0, 4, 0, False, -1, -1),
                        (1, 0, 0), ("NoError", U),
                        "manifold3d pairs the four faces of the edge two by two"),
    # pymeshlab does not look at orientation: both meshes are two-manifold for it
    "flipped_face": (flipped_face, (16, 33, 18, 0, 12, 1, 0, 0, 0, 0, True, 1, 0), (0, 0, 3),
                     ("NotManifold", None), "pymeshlab is blind to orientation (M203)"),
    # genus -((12 + 12 - 24 + 1 - 2) / 2) is 0 only with C++ division truncating to zero
    "mobius": (mobius, (12, 24, 12, 0, 12, 1, 0, 0, 0, 0, True, 1, 0), (0, 0, 1),
               ("NotManifold", None), "pymeshlab is blind to orientation (M203)"),
    # (0, 2) carries three faces; (0, 1), (1, 2) two faces running the same way
    "duplicate_face": (duplicate_face, (4, 5, 3, 0, 2, 1, 1, 0, 3, 0, False, -1, -1), (1, 0, 2),
                       ("NotManifold", None), ""),
    "orphan_vertex": (orphan_vertex, (5, 5, 2, 1, 4, 1, 0, 0, 0, 0, True, 1, 0), (0, 0, 0),
                      ("NoError", 0), ""),
    # (1, 1, 2): E counts the self-loop (1, 1); (1, 2) gets a third face side (M201)
    "degenerate_face": (degenerate_face, (4, 6, 3, 0, U, U, U, U, U, U, U, U, U), (1, 0, 0),
                        ("NoError", 0), "manifold3d drops the degenerate face; MeshLab's "
                        "face-face topology is undefined on it (only V, E, F, unreferenced "
                        "compared)"),
    "torus": (torus, (16, 48, 32, 0, 0, 1, 0, 0, 0, 0, True, 0, 1), (0, 0, 0), ("NoError", 1),
              ""),
}


def _mesh(name: str) -> TriMesh:
    v, f = TABLE[name][0]()
    return TriMesh(v, f)


def _run_x(mesh: TriMesh, **rules):
    r = validate(mesh, rules={"select": ["X601", "X602"], **rules})
    return {c.code: c for layer in r.layers for c in layer.checks}


@pytest.mark.parametrize("name", list(TABLE))
def test_defect_table(name):
    """Our verdict and each library's answer, tabulated; the agreement checks pass on all."""
    _, ml_row, (m201, m202, m203), (m3_status, m3_genus), blind = TABLE[name]
    mesh = _mesh(name)
    ctx = MeshContext(mesh)
    # our own manifold verdict, as M201-M203 count it
    ours = mfd.our_manifold_verdict(ctx)
    assert (ours["nonmanifold_edges"], ours["nonmanifold_vertices"],
            ours["inconsistent_edges"]) == (m201, m202, m203)
    assert ours["manifold"] == (m201 == m202 == m203 == 0)
    # what pymeshlab says, and what we predict it says
    raw = mlab.pymeshlab_measures(mesh.vertices, mesh.faces)
    model = mlab.meshlab_model(ctx)
    for key, want in zip(MESHLAB_COLS, ml_row, strict=True):
        assert model[key] == want, key
        if want is not None:
            assert raw[key] == want, key
    # what manifold3d says about the proxy, and what we predict
    m3 = mfd.manifold3d_model(ctx)
    said = mfd.manifold3d_verdict(prx.skirted_proxy(ctx))
    assert m3.status == said.status == m3_status
    if m3_status == "NoError" and m3_genus is not None:
        assert m3.genus == said.genus == m3_genus
    if m3_status == "NoError" and not ours["manifold"]:
        assert blind.startswith("manifold3d")  # the only way it may accept what we reject
    if ml_row[10] is True and not ours["manifold"]:
        assert blind.startswith("pymeshlab")  # the only way it may accept what we reject
    # and so both agreement checks pass through the engine
    res = _run_x(mesh)
    assert res["X601"].status == "pass", res["X601"].message
    assert res["X602"].status == "pass", res["X602"].message
    assert res["X601"].data["pymeshlab"] == raw
    assert res["X602"].data["manifold3d"]["status"] == m3_status
    if "degenerate" in name:
        assert res["X601"].data["not_compared"] == list(MESHLAB_COLS[4:])
        assert "1 face that repeats a vertex" in res["X602"].message
    if m202:
        assert (f"{m202} non-manifold vertices" if m202 > 1 else "1 non-manifold vertex") \
            in res["X602"].message


def test_isolated_pymeshlab_calls_stay_right():
    """pymeshlab leaks face user-bits per call: from the fifth in-process call a fin edge
    reads 3. Every isolated call must still say 1."""
    v, f = fin()
    assert [mlab.pymeshlab_measures(v, f)["non_two_manifold_edges"] for _ in range(7)] == [1] * 7


def test_edge_components_differ_from_vertex_components():
    ctx = MeshContext(_mesh("bowtie"))
    assert ctx.n_components == 1  # through the shared vertex (T302)
    assert mlab.edge_connected_components(ctx) == 2  # across edges only (MeshLab)
    ctx = MeshContext(_mesh("pinched_strip"))
    assert ctx.n_components == mlab.edge_connected_components(ctx) == 1


# --- the proxy ----------------------------------------------------------------------------
@pytest.mark.parametrize("name,n_faces,n_verts,euler", [
    ("square", 2 + 3 * 4, 4 + 4 + 1, 2),
    ("disk_with_hole", 16 + 3 * 16, 16 + 16 + 2, 2),
    ("two_disks", 4 + 3 * 8, 8 + 8 + 2, 4),
    ("orphan_vertex", 2 + 3 * 4, 4 + 4 + 1, 2),  # the orphan is left out
    ("bowtie", 2 + 3 * 6, 5 + 6 + 2, 3),  # still pinched at the bowtie vertex (chi 4 split)
])
def test_proxy_is_closed_and_oriented(name, n_faces, n_verts, euler):
    """Checked with trimesh, an independent half-edge implementation."""
    trimesh = pytest.importorskip("trimesh")
    mesh = _mesh(name)
    p = prx.skirted_proxy(mesh)
    assert p.n_faces == n_faces and len(p.vertices) == n_verts
    t = trimesh.Trimesh(p.vertices, p.faces.astype(np.int64), process=False)
    assert t.is_watertight and t.is_winding_consistent
    assert t.euler_number == euler
    # walls go down to a flat base below the lowest vertex, coordinates recentred
    z = p.vertices[:, 2]
    top_min = (mesh.vertices[:, 2] - p.offset[2]).min()
    assert p.base_z < top_min and np.isclose(z.min(), p.base_z)
    assert np.allclose(p.vertices.max(axis=0)[:2] + p.vertices.min(axis=0)[:2], 0)


# --- failing and skipping -----------------------------------------------------------------
def test_x601_reports_both_values(monkeypatch):
    real = mlab.start_pymeshlab

    class Lying:
        def __init__(self, v, f):
            self.pending, self.seconds = real(v, f), 0.0

        def result(self):
            d = self.pending.result()
            d["boundary_edges"] += 1
            return d

    monkeypatch.setattr(mlab, "start_pymeshlab", Lying)
    r = _run_x(_mesh("square"))["X601"]
    assert r.status == "fail" and r.finding_count == 1
    fnd = r.findings[0]
    assert fnd.kind == "mesh" and fnd.note == "boundary_edges: ours 4, pymeshlab 5"
    assert fnd.extra == {"key": "boundary_edges", "ours": 4, "pymeshlab": 5}
    assert r.data["pymeshlab"]["boundary_edges"] == 5


def test_x602_fails_on_disagreement(monkeypatch):
    def says(status, genus):
        return lambda proxy: mfd.Manifold3dVerdict(status, genus, 0, 0, proxy.n_faces, 0.0)

    monkeypatch.setattr(mfd, "manifold3d_verdict", says("NotManifold", None))
    r = _run_x(_mesh("square"))["X602"]
    assert r.status == "fail" and r.message == "manifold3d says NotManifold, expected NoError"
    assert [f.kind for f in r.findings] == ["mesh"]
    # accepting a fin: the finding names the edge it should not have paired
    monkeypatch.setattr(mfd, "manifold3d_verdict", says("NoError", -1))
    r = _run_x(_mesh("fin"))["X602"]
    assert r.status == "fail" and r.finding_count == 1
    assert r.findings[0].kind == "edge" and r.findings[0].vertices == [0, 1]
    # a wrong genus is a disagreement too
    monkeypatch.setattr(mfd, "manifold3d_verdict", says("NoError", 1))
    r = _run_x(_mesh("square"))["X602"]
    assert r.status == "fail" and r.message == "manifold3d says genus 1, expected 0"


@pytest.mark.parametrize("module,code", [("pymeshlab", "X601"), ("manifold3d", "X602")])
def test_skipped_with_install_hint_when_missing(monkeypatch, module, code):
    monkeypatch.setitem(sys.modules, module, None)  # makes ``import module`` fail
    r = _run_x(_mesh("square"))[code]
    assert r.status == "skipped"
    assert r.reason == f"{module} is not installed: pip install tinvalidate[crosscheck]"


def test_size_guard_skips_with_reason():
    res = _run_x(_mesh("square"), checks={"X601": {"max_faces": 1}, "X602": {"max_faces": 1}})
    for code, lib in (("X601", "pymeshlab"), ("X602", "manifold3d")):
        assert res[code].status == "skipped"
        assert res[code].reason.startswith(f"2 faces is above max_faces=1: {lib} would need")


def test_strict_rules_select_the_cross_checks():
    r = validate(_mesh("square"), rules="strict")
    codes = {c.code: c.status for layer in r.layers for c in layer.checks}
    assert codes["X601"] == codes["X602"] == "pass"


# --- real ADCIRC grids ----------------------------------------------------------------------
@pytest.mark.parametrize("name,nodes,elements,holes", [
    ("quarterannular", 63, 96, 1), ("shinnecock_inlet", 3070, 5780, 1),
    ("katrina", 8303, 14761, 43)])
def test_real_grids_both_libraries_agree(realdata, name, nodes, elements, holes):
    mesh = read_mesh(str(realdata / f"{name}.14"))
    res = _run_x(mesh)
    assert res["X601"].status == "pass", res["X601"].message
    assert res["X602"].status == "pass", res["X602"].message
    raw = res["X601"].data["pymeshlab"]
    # node and element counts from the grids' README; holes as pymeshlab counts them
    assert (raw["vertices_number"], raw["faces_number"]) == (nodes, elements)
    assert raw["is_mesh_two_manifold"] and raw["number_holes"] == holes
    assert raw["connected_components_number"] == 1 and raw["genus"] == 0
    m3 = res["X602"].data["manifold3d"]
    assert m3["status"] == "NoError" and m3["genus"] == 0  # one capped component: a sphere
    assert res["X602"].data["proxy"]["loops"] == holes


# --- the corruption families of ``tinvalidate fixtures`` -----------------------------------
def _fixture_meshes():
    fxm = pytest.importorskip("tinvalidate.fixtures.fixture_set")
    from tinvalidate.io import read_mesh as read

    fixtures = fxm.build_fixtures(read(fxm.DEFAULT_BASE), fxm.DEFAULT_SEED)
    return [fx for fx in fixtures if fx.mesh is not None and fx.read_error is None]


def test_fixture_families_both_libraries_agree():
    """Every corruption family with a mesh: both agreement checks pass (the semantic mapping
    is right), or are skipped because a prerequisite fails (S101 bad indices, S106 NaN);
    the table of what each side said is printed for the log."""
    rows = []
    for fx in _fixture_meshes():
        res = _run_x(fx.mesh)
        ctx = MeshContext(fx.mesh)
        for code in ("X601", "X602"):
            r = res[code]
            if r.status == "skipped":
                pre = "S101" if code == "X601" or not ctx.index_valid else "S106"
                assert r.reason.startswith(f"prerequisite {pre}"), (fx.name, r.reason)
                if pre == "S101":
                    assert not ctx.index_valid
                else:
                    assert not np.isfinite(fx.mesh.vertices).all()
            else:
                assert r.status == "pass", (fx.name, code, r.message)
        ours = (mfd.our_manifold_verdict(ctx)["manifold"] if ctx.index_valid else None)
        ml = res["X601"].data.get("pymeshlab", {}).get("is_mesh_two_manifold")
        m3 = res["X602"].data.get("manifold3d", {}).get("status")
        rows.append(f"{fx.name:42s} ours={ours!s:5s} pymeshlab 2-manifold={ml!s:5s} "
                    f"manifold3d={m3}")
    assert len(rows) >= 20
    print("\n".join(rows))


def test_meshes_without_faces():
    """Three vertices, no faces: MeshLab sees three unreferenced vertices, no component,
    no hole, genus 0 and calls it two-manifold; manifold3d an empty solid (genus 1 - 0/2).
    With no vertices at all pymeshlab refuses the mesh, so X601 is skipped."""
    res = _run_x(TriMesh(np.zeros((3, 3)), np.zeros((0, 3), int)))
    raw = res["X601"].data["pymeshlab"]
    assert res["X601"].status == "pass"
    assert (raw["unreferenced_vertices"], raw["connected_components_number"],
            raw["number_holes"], raw["genus"], raw["is_mesh_two_manifold"]) == (3, 0, 0, 0, True)
    assert res["X602"].status == "pass" and res["X602"].measured["genus"] == 1
    res = _run_x(TriMesh(np.zeros((0, 3)), np.zeros((0, 3), int)))
    assert res["X601"].status == "skipped"
    assert res["X601"].reason == "the mesh has no vertices: pymeshlab refuses an empty mesh"


@pytest.mark.parametrize("name", ["fin", "flipped_face", "mobius", "duplicate_face"])
def test_x602_agrees_when_manifold3d_refuses(name):
    """On the defect meshes manifold3d refuses (3.x by status, 4.x by raising ManifoldError),
    X602 passes with the status the refusal stands for, under the installed version."""
    pytest.importorskip("manifold3d")
    res = _run_x(_mesh(name))["X602"]
    assert res.status == "pass", res.message
    assert res.measured["status"] == res.measured["expected_status"] == "NotManifold"


def test_manifold3d_exception_is_its_verdict(monkeypatch):
    """A manifold3d that raises ManifoldError (the 4.x behaviour), whatever is installed:
    the raised message becomes the status it names and is kept in the report."""
    import types

    class ManifoldError(Exception):
        pass

    error_enum = types.SimpleNamespace(
        __members__={"NoError": 0, "NonFiniteVertex": 1, "NotManifold": 2})

    def refuse(_mesh):
        raise ManifoldError("Not manifold")

    fake = types.SimpleNamespace(ManifoldError=ManifoldError, Error=error_enum,
                                 Mesh64=lambda v, f: (v, f), Manifold=refuse)
    monkeypatch.setitem(sys.modules, "manifold3d", fake)
    res = _run_x(_mesh("fin"))["X602"]
    assert res.status == "pass", res.message
    assert res.measured["status"] == "NotManifold"
    assert res.data["manifold3d"]["raised"] == "Not manifold"
    assert "it raised: 'Not manifold'" in res.message


def test_manifold3d_error_wordings():
    names = ["NoError", "NonFiniteVertex", "NotManifold", "VertexOutOfBounds"]
    assert mfd.manifold3d_status_of_error("Not manifold", names) == "NotManifold"
    assert mfd.manifold3d_status_of_error("Non finite vertex", names) == "NonFiniteVertex"
    assert mfd.manifold3d_status_of_error("vertex out of bounds.", names) == "VertexOutOfBounds"
    assert mfd.manifold3d_status_of_error("something new", names) == "something new"
