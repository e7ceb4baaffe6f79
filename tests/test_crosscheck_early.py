"""X601's pymeshlab child is started right after S101 passes and X602's manifold3d call is
forked off once the boundary loops exist (the engine's ``start_early`` hook), so both work on
another core while the other layers run. What the checks report is the same as when each
library is asked in its own check's turn, and a child that dies is reported as it is without
the early start: X601 names the dead pymeshlab process, X602 asks manifold3d itself."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
from handmade import holed_grid

from tinvalidate import TriMesh, validate
from tinvalidate.checks import crosscheck as xc
from tinvalidate.crosscheck import common
from tinvalidate.crosscheck import manifold as mfd
from tinvalidate.crosscheck import meshlab as mlab

pytest.importorskip("pymeshlab")
pytest.importorskip("manifold3d")
if not xc.can_fork():  # pragma: no cover - the early manifold3d child needs fork
    pytest.skip("no fork start method here", allow_module_level=True)

RULES = {"extends": "strict", "select": ["S", "M", "T", "X601", "X602"]}


def _fin() -> TriMesh:
    """Three triangles on one edge (0, 1): a non-manifold edge, MeshLab genus -1."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0.2, 1.0]])
    return TriMesh(v, np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]), coordinates="projected")


@pytest.fixture(autouse=True)
def _no_hang():
    """A child that dies must not leave the parent waiting: fail after 60 s instead."""
    def hung(signum, frame):
        raise TimeoutError("validate() hung waiting for a child process")
    old = signal.signal(signal.SIGALRM, hung)
    signal.alarm(60)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture
def early_manifold3d(monkeypatch):
    """The fixture meshes are small: fork manifold3d off at every size."""
    monkeypatch.setattr(xc, "EARLY_MANIFOLD3D_MIN_FACES", 0)


def _x(report) -> dict[str, dict]:
    return {c.code: c.model_dump() for layer in report.layers for c in layer.checks
            if c.code in ("X601", "X602")}


def _sequential(monkeypatch, mesh: TriMesh) -> dict[str, dict]:
    """Each library asked in its own check's turn (no start_early hooks)."""
    with monkeypatch.context() as m:
        m.delattr(xc.PymeshlabAgreement, "start_early")
        m.delattr(xc.Manifold3dAgreement, "start_early")
        return _x(validate(mesh, RULES))


@pytest.mark.parametrize("make", [holed_grid, _fin])
def test_early_children_say_what_sequential_calls_say(monkeypatch, early_manifold3d, make):
    mesh = make()
    alone = _sequential(monkeypatch, mesh)
    events: list[str] = []
    parent = os.getpid()
    real_start, real_child = mlab.start_pymeshlab, xc.ChildCall

    def start(v, f):
        events.append("pymeshlab started")
        return real_start(v, f)

    def child(fn, args, what, **kw):
        events.append(f"{what} started")
        return real_child(fn, args, what, **kw)

    def verdict(proxy):  # appends in this process only: the child's list is its own
        if os.getpid() == parent:
            events.append("manifold3d asked here")
        return real_verdict(proxy)

    real_verdict = mfd.manifold3d_verdict
    monkeypatch.setattr(mlab, "start_pymeshlab", start)
    monkeypatch.setattr(xc, "ChildCall", child)
    monkeypatch.setattr(mfd, "manifold3d_verdict", verdict)
    early = _x(validate(mesh, RULES))
    assert early == alone
    assert alone["X601"]["status"] == "pass" and alone["X602"]["status"] == "pass"
    # each library asked once, manifold3d only in its child
    assert events == ["pymeshlab started", "manifold3d started"]


@pytest.mark.parametrize("make", [holed_grid, _fin])
def test_fresh_children_say_what_sequential_calls_say(monkeypatch, early_manifold3d, make):
    """Above FRESH_CHILD_MIN_FACES the libraries run in forkserver children (the mesh in
    shared memory, X602's skirt built here and its proxy closed there): the same reports,
    each child really a fresh one."""
    if not common.fresh_children(common.FRESH_CHILD_MIN_FACES):
        pytest.skip("no forkserver start method here")
    mesh = make()
    alone = _sequential(monkeypatch, mesh)
    monkeypatch.setattr(common, "FRESH_CHILD_MIN_FACES", 0)
    methods: list[str] = []
    real_child = xc.ChildCall

    def child(fn, args, what, fresh=False, **kw):
        made = real_child(fn, args, what, fresh=fresh, **kw)
        methods.append(f"{what} {made._proc._start_method or 'fork'}")
        return made

    real_start = mlab.start_pymeshlab

    def start(v, f):
        made = real_start(v, f)
        methods.append(f"pymeshlab {made._proc._start_method}")
        return made

    monkeypatch.setattr(xc, "ChildCall", child)
    monkeypatch.setattr(mlab, "start_pymeshlab", start)
    early = _x(validate(mesh, RULES))
    assert early == alone
    assert methods == ["pymeshlab forkserver", "manifold3d forkserver"]
    assert early["X601"]["status"] == "pass" and early["X602"]["status"] == "pass"


def test_early_start_happens_after_s101_and_before_s102(monkeypatch):
    order: list[str] = []
    real_start = mlab.start_pymeshlab
    monkeypatch.setattr(mlab, "start_pymeshlab",
                        lambda v, f: (order.append("pymeshlab"), real_start(v, f))[1])
    validate(holed_grid(), RULES, progress=lambda s: order.append(s.split()[0]))
    assert order[:3] == ["S101", "pymeshlab", "S102"]
    assert order.count("pymeshlab") == 1


def test_no_early_start_when_s101_fails(monkeypatch):
    """Faces with an index out of range: S101 fails, X601 is skipped, no child is forked."""
    started: list[int] = []
    monkeypatch.setattr(mlab, "start_pymeshlab", lambda v, f: started.append(1))
    bad = TriMesh(np.zeros((3, 3)), np.array([[0, 1, 5]]), coordinates="projected")
    r = validate(bad, RULES)
    x601 = next(c for layer in r.layers for c in layer.checks if c.code == "X601")
    assert x601.status == "skipped" and x601.reason.startswith("prerequisite S101")
    assert started == []


def _die(*args, **kwargs):
    os.kill(os.getpid(), signal.SIGKILL)


def test_pymeshlab_child_killed_is_x601s_reason_not_a_hang(monkeypatch):
    monkeypatch.setattr(mlab, "_pymeshlab_here", _die)
    mesh = holed_grid()
    early = _x(validate(mesh, RULES))["X601"]
    assert early["status"] == "error"
    assert early["reason"] == ("check raised RuntimeError: the pymeshlab process died "
                               "(exit code -9)")
    assert early == _sequential(monkeypatch, mesh)["X601"]


def test_manifold3d_child_killed_is_asked_again_here(monkeypatch, early_manifold3d):
    mesh = holed_grid()
    alone = _sequential(monkeypatch, mesh)["X602"]
    parent = os.getpid()
    asked: list[int] = []
    real_verdict = mfd.manifold3d_verdict

    def verdict(proxy):
        if os.getpid() != parent:
            _die()
        asked.append(1)
        return real_verdict(proxy)

    monkeypatch.setattr(mfd, "manifold3d_verdict", verdict)
    assert _x(validate(mesh, RULES))["X602"] == alone
    assert asked == [1]  # the child died, so this process asked, once


def test_no_early_start_without_memory_for_it(monkeypatch, early_manifold3d):
    """With too little memory beside the layers still to run, each library is asked in its
    own check's turn (X601 starts pymeshlab itself), and says the same."""
    from tinvalidate import alternatives

    mesh = holed_grid()
    alone = _sequential(monkeypatch, mesh)
    order: list[str] = []
    real_start, real_child = mlab.start_pymeshlab, xc.ChildCall
    monkeypatch.setattr(mlab, "start_pymeshlab",
                        lambda v, f: (order.append("pymeshlab"), real_start(v, f))[1])
    monkeypatch.setattr(xc, "ChildCall", lambda fn, args, what: (order.append(what),
                                                                  real_child(fn, args, what))[1])
    monkeypatch.setattr(alternatives, "memory_available", lambda: 1000)
    got = _x(validate(mesh, RULES, progress=lambda s: order.append(s.split()[0])))
    assert got == alone
    assert "manifold3d" not in order
    assert order.index("pymeshlab") == order.index("X601") + 1


def test_a_child_past_its_time_limit_is_killed_and_said_so():
    """A library call that hangs (pymeshlab, manifold3d) must not hang the run: the child is
    killed at its limit and X601 is skipped with the reason."""
    import os
    import time

    from tinvalidate.crosscheck.common import ChildCall, ChildTimeoutError, child_time_limit

    t = time.perf_counter()
    call = ChildCall(time.sleep, (3600,), "a sleeper", time_limit=1.0)
    with pytest.raises(ChildTimeoutError, match="a sleeper gave no answer within 1 s"):
        call.result()
    assert time.perf_counter() - t < 30
    assert call._proc.exitcode is not None and call._proc.exitcode < 0  # killed
    with pytest.raises(ProcessLookupError):
        os.kill(call._proc.pid, 0)
    assert child_time_limit(10_000_000) == 1200.0


def test_x601_is_skipped_when_pymeshlab_hangs(monkeypatch):
    pytest.importorskip("pymeshlab")
    import time

    from tinvalidate.crosscheck import common, meshlab

    monkeypatch.setattr(meshlab, "_pymeshlab_here", lambda v, f: time.sleep(3600))
    monkeypatch.setattr(common, "FRESH_CHILD_MIN_FACES", 10**12)  # a fork: sees the patch
    monkeypatch.setattr(meshlab, "child_time_limit", lambda n: 1.0)
    from tinvalidate import TriMesh, validate

    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    rep = validate(TriMesh(v, np.array([[0, 1, 2]])), "strict", select=["X601"])
    r = rep.check("X601")
    assert r.status == "skipped"
    assert r.reason == "pymeshlab gave no answer within 1 s (its process was killed)"


def _wait_and_say_when(seconds: float) -> float:
    import time

    time.sleep(seconds)
    return time.time()


def test_a_call_after_another_starts_once_its_process_has_ended():
    """X602's manifold3d child waits for X601's pymeshlab child (``ChildAfter``): one
    library at a time on the other core. The second call is made only after the first's
    process answered and ended; a call that cannot be made is a RuntimeError of result()."""
    import time

    first = common.ChildCall(_wait_and_say_when, (0.8,), "first")
    made: list[float] = []

    def make() -> common.ChildCall:
        made.append(time.time())
        return common.ChildCall(_wait_and_say_when, (0.0,), "second")

    later = common.ChildAfter(first, make)
    time.sleep(0.3)
    assert made == []  # the first is still working
    answered = first.result()
    second = later.result()
    assert made[0] >= answered and second >= made[0]

    def refuse() -> common.ChildCall:
        raise OSError("no more processes")

    with pytest.raises(RuntimeError, match="could not start"):
        common.ChildAfter(common.ChildCall(_wait_and_say_when, (0.0,), "x"), refuse).result()


def test_each_library_childs_times_are_in_the_report(monkeypatch, early_manifold3d):
    """The report's timings carry each library child's own seconds, CPU and system part
    (first touches of memory, what the machine's state makes them cost) for X602's child as
    for X601's, whether it ran after X601's (``ChildAfter``) or on its own; a library asked
    in this process has none."""
    mesh = holed_grid()
    keys = ("child_seconds", "child_cpu_seconds", "child_system_seconds")
    t = validate(mesh, RULES).timings
    for lib in ("X601.pymeshlab", "X602.manifold3d"):
        assert all(f"{lib}_{k}" in t for k in keys), sorted(t)
        assert t[f"{lib}_child_seconds"] > 0
        assert 0 <= t[f"{lib}_child_system_seconds"] <= t[f"{lib}_child_cpu_seconds"] + 0.05
    alone = validate(mesh, {**RULES, "select": ["S", "M", "X602"]}).timings
    assert "X602.manifold3d_child_seconds" in alone  # its own child, no X601 before it
    with monkeypatch.context() as m:
        m.delattr(xc.Manifold3dAgreement, "start_early")
        here = validate(mesh, RULES).timings
    assert "X602.manifold3d_seconds" in here and "X602.manifold3d_child_seconds" not in here
