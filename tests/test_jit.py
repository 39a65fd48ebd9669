"""The compiled kernels (knifegrip.jit) give the numbers of the Python they replace, bit for bit."""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from knifegrip import jit
from knifegrip.mechanics import contact_forces as cf

pytestmark = pytest.mark.skipif(not jit.available(), reason="numba is not installed")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def compiled():
    """The kernels on for the test, the process's previous choice restored after it."""
    before = jit.enabled()
    jit.enable(True)
    yield
    jit.enable(before)


def test_pow_is_libm_pow_not_a_product():
    """x ** 2 is libm's pow, which differs from x * x in ~1 of 1200 doubles; the kernels call pow."""
    rng = np.random.default_rng(7)
    x = (rng.standard_normal(200_000) * 10.0 ** rng.integers(-5, 5, 200_000)).tolist()
    hard = [v for v in x if v ** 2 != v * v]
    assert len(hard) > 50
    p = jit.kernel("pow")
    assert all(p(v, 2.0) == v ** 2 == math.pow(v, 2.0) for v in hard)


def test_the_transposed_frame_product_is_numpys():
    rng = np.random.default_rng(3)
    tp, out = jit.kernel("transposed_product"), np.zeros(3)
    for _ in range(20_000):
        frame, f = rng.standard_normal(9), rng.standard_normal(3) * 10.0 ** rng.integers(-3, 3)
        tp(frame, f, out)
        assert out.tobytes() == (frame.reshape(3, 3).T @ f).tobytes()


def test_the_compiled_force_solve_is_the_python_solve():
    rng = np.random.default_rng(5)
    solve = jit.kernel("solve")
    for trial in range(20_000):
        v = rng.standard_normal(21) * 0.1
        n1 = rng.standard_normal(3)
        n1 /= np.linalg.norm(n1)
        n2 = -n1 + 0.2 * rng.standard_normal(3)
        n2 /= np.linalg.norm(n2)
        q = rng.standard_normal((3, 3)) * 1e-3
        inp = (v[0:9].tolist() + n1.tolist() + n2.tolist() + v[9:15].tolist() + (q @ q.T).reshape(9).tolist()
               + [float(rng.choice([-1.0, 0.0, 1.0])), 0.2, 0.005, 9.81, 0.4, 0.1, float(trial % 2)])
        expected = [0.0] * cf._N_OUT
        got = np.zeros(cf._N_OUT)
        assert solve(np.array(inp), got) == cf._solve(inp, expected)
        assert got.tobytes() == np.array(expected).tobytes()


def test_a_compiled_episode_is_the_pinned_episode_and_every_contact_reading_is_the_same(compiled):
    """The default chef episode with the kernels on: the sensor's and the judge's contact loops
    agree with the Python loops on every tick, and the episode matches the pin bit for bit."""
    from knifegrip.geometry import resolve_knife  # noqa: PLC0415
    from knifegrip.report.pivot_report import pivot_metrics  # noqa: PLC0415
    from knifegrip.sim.pivot_episode import PivotSettings, run_pivot  # noqa: PLC0415
    from knifegrip.sim.scene import SceneConfig, compile_scene  # noqa: PLC0415
    from knifegrip.sim.truth import ContactTruth  # noqa: PLC0415
    from knifegrip.sim.wiring import wire  # noqa: PLC0415

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    truth_c, sensors_c = ContactTruth(scene.model, scene.knife_body_id), wire(scene).sensors
    jit.enable(False)
    truth_p, sensors_p = ContactTruth(scene.model, scene.knife_body_id), wire(scene).sensors
    jit.enable(True)
    assert truth_c._kernel is not None and sensors_c._kernel is not None
    assert truth_p._kernel is None and sensors_p._kernel is None
    differ = []

    def both(data, phase, log, tick):
        a, b = truth_p.forces(data), truth_c.forces(data)
        same = a.tobytes() == b.tobytes() and truth_p.hand_geoms == truth_c.hand_geoms
        same &= all(x.tobytes() == y.tobytes() for x, y in zip(sensors_p._tactile(data), sensors_c._tactile(data)))
        if not same:
            differ.append(tick)

    run = run_pivot(scene, PivotSettings(), observer=both)
    assert not differ
    spec = importlib.util.spec_from_file_location("pin_report", ROOT / "benchmarks" / "pin_report.py")
    pin_report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(pin_report)
    pinned = json.loads(pin_report.PIN.read_text())
    now = pin_report.fingerprint()  # a second episode, no observer
    assert not pin_report.differences(pinned, now)
    assert json.loads(json.dumps(pivot_metrics(run), default=pin_report._plain)) == pinned["metrics"]


def test_workers_use_the_kernels_unless_told_not_to(monkeypatch):
    before = jit.enabled()
    try:
        monkeypatch.setenv("KNIFEGRIP_JIT", "0")
        assert jit.use_in_worker() is False and not jit.enabled()
        monkeypatch.delenv("KNIFEGRIP_JIT")
        assert jit.use_in_worker() is True and jit.enabled()
    finally:
        jit.enable(before)


def test_a_product_that_is_not_numpys_is_caught():
    """Where the BLAS build computes frame.T @ f in another order, the contact loops stay Python."""
    assert jit._products_match(jit.kernel("transposed_product"))
    assert not jit._products_match(lambda frame, f, out: out.__setitem__(slice(None), frame.reshape(3, 3).T @ f * 1.0000001))
