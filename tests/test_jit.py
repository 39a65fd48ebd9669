"""The compiled kernels (knifegrip.jit) give the numbers of the Python source they are compiled
from, bit for bit: on random inputs, on the arguments of an episode's ticks, and over a whole
episode run interpreted against the same episode run compiled in this process."""

import math

import numpy as np
import pytest

from knifegrip import _kernels, jit
from knifegrip.geometry import fixed_order as fo
from knifegrip.mechanics import contact_solve as cs

pytestmark = pytest.mark.xdist_group("test_jit")
"""On one xdist worker: the module's tests share `checked`, an instrumented episode (≈ 20 s)."""


def _copy(args):
    """Copies of the array arguments, inside tuples too (a kernel's argument tuples)."""
    return [tuple(_copy(a)) if isinstance(a, tuple) else np.array(a, copy=True, order="K")
            if isinstance(a, np.ndarray) else a for a in args]


def _arrays(args):
    """The array arguments, those inside tuples included, in order."""
    for a in args:
        if isinstance(a, tuple):
            yield from _arrays(a)
        elif isinstance(a, np.ndarray):
            yield a


def _same_result(fn, args) -> bool:
    """fn and its compiled kernel, each on its own copy of `args`: the same return value and
    the same bytes in every array argument afterwards (the outputs are written in place)."""
    a, b = _copy(args), _copy(args)
    got, expected = _kernels.compile_tree(fn)(*a), fn(*b)
    if not (got == expected or (isinstance(got, float) and math.isnan(got) and math.isnan(expected))):
        return False
    return all(x.tobytes() == y.tobytes() for x, y in zip(_arrays(a), _arrays(b)))


def _randomised(args, rng):
    """`args` with every float array's entries drawn at random (integer arrays, the indices, kept),
    inside tuples too."""
    return [tuple(_randomised(a, rng)) if isinstance(a, tuple) else rng.standard_normal(a.shape)
            * 10.0 ** rng.integers(-3, 3) if isinstance(a, np.ndarray) and a.dtype == np.float64 else a
            for a in args]


def test_pow_is_libm_pow_not_a_product():
    """x ** 2 is libm's pow, which differs from x * x in ~1 of 1200 doubles; the kernels call pow."""
    rng = np.random.default_rng(7)
    x = (rng.standard_normal(200_000) * 10.0 ** rng.integers(-5, 5, 200_000)).tolist()
    hard = [v for v in x if v ** 2 != v * v]
    assert len(hard) > 50
    assert all(_kernels.libm_pow(v, 2.0) == v ** 2 == math.pow(v, 2.0) for v in hard)


def test_fixed_order_products_compiled_are_interpreted_bit_for_bit():
    rng = np.random.default_rng(1)
    cols = np.array([0, 2, 3, 5, 6, 7])
    for _ in range(300):
        a, x, x6 = rng.standard_normal((6, 9)), rng.standard_normal(9), rng.standard_normal(6)
        m = rng.standard_normal((6, 6))
        assert _same_result(fo.dot, [x, x])
        assert _same_result(fo.matvec, [a, x, np.zeros(6)])
        assert _same_result(fo.matvec_t_cols, [a, cols, x6, np.zeros(6)])
        assert _same_result(fo.gram_cols, [a, cols, 1e-8, np.zeros((6, 6))])
        assert _same_result(fo.cholesky_solve, [m @ m.T + 1e-3 * np.eye(6), x6, np.zeros(6)])
        assert _same_result(fo.cholesky_solve, [-np.eye(6), x6, np.zeros(6)])  # not positive definite
        assert _same_result(fo.mat3_vec, [x, x6[:3], np.zeros(3)])
        q = rng.standard_normal(4)
        assert _same_result(fo.quat_to_mat, [q / np.linalg.norm(q), np.zeros(9)])
        assert _same_result(fo.cross, [x[:3], x6[:3], np.zeros(3)])


def test_the_fixed_order_products_are_the_products():
    """To the last bits they may differ from numpy's; to rounding they are the same products."""
    rng = np.random.default_rng(2)
    a, x, cols = rng.standard_normal((6, 9)), rng.standard_normal(9), np.array([1, 2, 4, 5, 7, 8])
    out = np.zeros(6)
    fo.matvec(a, x, out)
    assert np.allclose(out, a @ x, rtol=1e-14, atol=1e-14)
    fo.matvec_t_cols(a, cols, out, x[:6])
    assert np.allclose(x[:6], a[:, cols].T @ out, rtol=1e-14, atol=1e-13)
    g = np.zeros((6, 6))
    fo.gram_cols(a, cols, 0.5, g)
    assert np.allclose(g, a[:, cols] @ a[:, cols].T + 0.5 * np.eye(6), rtol=1e-14, atol=1e-13)
    spd, b = g.copy(), rng.standard_normal(6)
    assert fo.cholesky_solve(spd, b, out) and np.allclose(out, np.linalg.solve(g, b), rtol=1e-10, atol=1e-12)
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    rot = np.zeros(9)
    fo.quat_to_mat(q, rot)
    import mujoco  # noqa: PLC0415

    expected = np.zeros(9)
    mujoco.mju_quat2Mat(expected, q)
    assert np.allclose(rot, expected, rtol=0, atol=1e-15)


def test_the_compiled_force_solve_is_the_python_solve():
    rng = np.random.default_rng(5)
    solve = _kernels.compile_tree(cs.solve_packed)
    for trial in range(20_000):
        v = rng.standard_normal(21) * 0.1
        n1 = rng.standard_normal(3)
        n1 /= np.linalg.norm(n1)
        n2 = -n1 + 0.2 * rng.standard_normal(3)
        n2 /= np.linalg.norm(n2)
        q = rng.standard_normal((3, 3)) * 1e-3
        inp = (v[0:9].tolist() + n1.tolist() + n2.tolist() + v[9:15].tolist() + (q @ q.T).reshape(9).tolist()
               + [float(rng.choice([-1.0, 0.0, 1.0])), 0.2, 0.005, 9.81, 0.4, 0.1, float(trial % 2)])
        expected = [0.0] * cs.N_OUT
        got = np.zeros(cs.N_OUT)
        assert solve(np.array(inp), got) == cs.solve_packed(inp, expected)
        assert got.tobytes() == np.array(expected).tobytes()


class _Checker:
    """Stands in for `jit.compiled` in an episode: runs the kernel, and on every `every`-th call of
    each kernel first compares it with its source on copies of the arguments, as they are and with
    random floats (then, not later: kernels that take a MuJoCo model's and data's addresses must
    run while those live)."""

    def __init__(self, real, every: int) -> None:
        self._real, self._every = real, every
        self.results: dict[str, list[tuple[bool, bool]]] = {}
        self._wrapped: dict = {}
        self._rng = np.random.default_rng(11)

    def __call__(self, fn):
        if fn not in self._wrapped:
            kernel, count = self._real(fn), [0]
            results = self.results.setdefault(fn.__name__, [])

            def checking(*args):
                if count[0] % self._every == 0:
                    results.append((self._same(fn, args), self._same(fn, _randomised(args, self._rng))))
                count[0] += 1
                return kernel(*args)

            self._wrapped[fn] = checking
        return self._wrapped[fn]

    @staticmethod
    def _same(fn, args) -> bool:
        if fn is cs.solve_packed:  # the Python solve writes into a list
            out = [0.0] * cs.N_OUT
            got = np.zeros(cs.N_OUT)
            ok = fn(args[0].tolist(), out) == _kernels.compile_tree(fn)(args[0].copy(), got)
            return ok and got.tobytes() == np.array(out).tobytes()
        return _same_result(fn, args)


@pytest.fixture(scope="module")
def checked():
    """Every kernel checked on every 40th of its calls in the default episode of `knifegrip run`
    (phase 1 and phase 2)."""
    from knifegrip import bench  # noqa: PLC0415
    from knifegrip.episode import run_scenario  # noqa: PLC0415

    before, real = jit.enabled(), jit.compiled
    jit.enable(True)
    checker = _Checker(real, 40)
    jit.compiled = checker
    try:
        run_scenario(bench.scenario(), out=None)
    finally:
        jit.compiled = real
        jit.enable(before)
    return checker.results


KERNELS = ("_read", "evaluate_sensed_state", "arm_tick", "pinch_tick", "motor_ctrl", "contact_sums",
           "solve_packed", "_turn_about_at", "drift", "in_frame", "knife_tip", "record_tick", "board_gap",
           "carried_pinch_tick", "pivot_log_row")
"""The kernels the default episode calls (phase 2's `carried_command` runs inside `carried_pinch_tick`)."""


def test_every_kernel_of_the_loop_ran(checked):
    assert set(KERNELS) <= set(checked)


@pytest.mark.parametrize("name", KERNELS)
def test_each_kernel_is_its_source_on_an_episodes_ticks_and_on_random_inputs(checked, name):
    results = checked[name]
    assert results and all(as_is for as_is, _ in results), name
    assert all(randomised for _, randomised in results), name


def test_an_interpreted_episode_is_the_compiled_one_bit_for_bit(pin_report, compiled_chef_episode):
    """KNIFEGRIP_JIT=0 (the same functions, interpreted) runs the default chef phase-1 episode to
    the last bit of the compiled run in this process (every time-series field, the metrics)."""
    before = jit.enabled()
    jit.enable(False)
    try:
        interpreted = pin_report.fingerprint()
    finally:
        jit.enable(before)
    assert not pin_report.differences(compiled_chef_episode, interpreted)


def test_the_kernels_are_on_by_default_and_off_when_asked(monkeypatch):
    before = jit.enabled()
    try:
        monkeypatch.setenv("KNIFEGRIP_JIT", "0")
        jit._state["enabled"] = None
        assert not jit.enabled() and jit.compiled(fo.dot) is fo.dot
        assert jit.use_in_worker() is False
        monkeypatch.delenv("KNIFEGRIP_JIT")
        jit._state["enabled"] = None
        assert jit.enabled() and jit.compiled(fo.dot) is not fo.dot
        assert jit.use_in_worker() is True
    finally:
        jit.enable(before)


def test_the_disk_cache_follows_a_helper_in_another_file(tmp_path, monkeypatch):
    """numba checks only a kernel's own file; the key also hashes every helper's source, so an
    edited helper in another module is compiled again, not loaded stale from the cache."""
    import importlib  # noqa: PLC0415
    import sys  # noqa: PLC0415

    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "knifegrip_tmp_kernel.py").write_text(
        "from knifegrip_tmp_helper import helper\n\n\ndef kernel(x):\n    return helper(x)\n")
    results = []
    for step in (1.0, 2.0):
        (tmp_path / "knifegrip_tmp_helper.py").write_text(f"def helper(x):\n    return x + {step}\n")
        for name in ("knifegrip_tmp_helper", "knifegrip_tmp_kernel"):
            sys.modules.pop(name, None)
        importlib.invalidate_caches()
        module = importlib.import_module("knifegrip_tmp_kernel")
        _kernels._trees.clear()  # a new process, as far as the in-memory table is concerned
        results.append(_kernels.compile_tree(module.kernel)(1.0))
    assert results == [2.0, 3.0]
    assert list((tmp_path / "__pycache__").glob("knifegrip_tmp_kernel.kernel-*.nbi"))  # it was cached


@pytest.mark.parametrize("cone", ["elliptic", "pyramidal"])
def test_the_contact_loops_read_mj_contact_force_on_either_cone(cone):
    """Sensing and the judge take a contact's force as mj_contactForce gives it (on elliptic cones
    the efc forces directly, on others through mj_contactForce), to rounding of the product."""
    import mujoco  # noqa: PLC0415

    from knifegrip.geometry import resolve_knife  # noqa: PLC0415
    from knifegrip.world.scene import SceneConfig, compile_scene  # noqa: PLC0415
    from knifegrip.record.truth import ContactTruth  # noqa: PLC0415
    from knifegrip.control.wiring import wire  # noqa: PLC0415

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    model = scene.model
    model.opt.cone = getattr(mujoco.mjtCone, f"mjCONE_{cone.upper()}")
    data = scene.make_data()
    for _ in range(100):
        mujoco.mj_step(model, data)
    truth = ContactTruth(model, scene.knife_body_id)
    got = truth.forces(data)
    expected, w = np.zeros((4, 3)), np.zeros(6)
    for i in range(data.ncon):
        g1, g2 = data.contact.geom[i]
        knife = model.geom_bodyid == scene.knife_body_id
        if knife[g2] and g1 == model.geom("board_surface").id:
            mujoco.mj_contactForce(model, data, i, w)
            expected[0] += data.contact.frame[i].reshape(3, 3).T @ w[:3]
        elif knife[g1] and g2 == model.geom("board_surface").id:
            mujoco.mj_contactForce(model, data, i, w)
            expected[0] -= data.contact.frame[i].reshape(3, 3).T @ w[:3]
    assert expected[0, 2] > 0.1
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-12)
    reading = wire(scene).sensors.read(data)
    assert np.array_equal(reading.tactile_force, np.zeros_like(reading.tactile_force))  # the hand is away


def test_a_singular_task_jacobian_leaves_the_law_to_the_least_squares_fallback():
    """J_a J_a^T + λ² I not positive definite (λ = 0, a zero Jacobian): `_arm_law` says so in both
    forms and sets no torque; the controller then uses lstsq and `_arm_torque`."""
    from knifegrip.control import arm_controller as ac  # noqa: PLC0415

    rng = np.random.default_rng(12)
    nv, arm = 9, np.arange(6)
    v3 = [rng.standard_normal(3) for _ in range(8)]
    args = [v3[0], rng.standard_normal(9), v3[1], v3[2], v3[3], v3[4], v3[5], v3[6], np.zeros((6, nv)),
            rng.standard_normal((6, nv)), rng.standard_normal(nv), np.ones((3, 6)), np.zeros(6), True, 0.002, 0.05,
            0.0, arm, np.eye(nv), rng.standard_normal(nv), rng.standard_normal(nv), True, rng.standard_normal(9),
            v3[7], rng.standard_normal(3), rng.standard_normal((6, nv)), np.zeros((ac._WORK_ROWS, 6)),
            np.zeros((6, 6)), np.zeros(6), np.zeros(6), np.full(6, np.nan)]
    assert _same_result(ac._arm_law, args)
    assert ac._arm_law(*_copy(args)) is False
    tau = np.zeros(6)
    assert _same_result(ac._arm_torque, [rng.standard_normal(6), arm, np.eye(nv), *args[19:27], tau])
