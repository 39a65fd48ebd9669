"""The loop's small-vector helpers equal numpy's results bit for bit."""

import numpy as np

from knifegrip.control.finger_controller import _across, _error_and_integral
from knifegrip.control.sensing import as_slice
from knifegrip.geometry.vec3 import cross3


def test_cross3_equals_numpy_cross_bit_for_bit():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        a, b = rng.normal(size=3) * 10.0 ** rng.integers(-6, 6), rng.normal(size=3)
        assert np.array_equal(cross3(a, b), np.cross(a, b))


def test_across_and_integral_equal_their_numpy_forms_bit_for_bit():
    rng = np.random.default_rng(4)
    for _ in range(2000):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        assert np.array_equal(_across(n), np.eye(3) - np.outer(n, n))
        target, point = rng.normal(size=3) * 1e-2, rng.normal(size=3) * 1e-2
        integral, dt = rng.normal(size=3) * 1e-4, 0.002
        e, clipped = _error_and_integral(target, point, integral.tolist(), dt, 1e-4)
        assert np.array_equal(e, target - point)
        assert np.array_equal(clipped, np.clip(integral + (target - point) * dt, -1e-4, 1e-4))
    _, kept = _error_and_integral(np.array([np.nan, 0.0, 1.0]), np.zeros(3), [0.0, 0.0, 0.0], dt, 1e-4)
    assert np.isnan(kept[0]) and kept[1:] == [0.0, 1e-4]


def test_as_slice_only_for_runs():
    assert as_slice(np.array([3, 4, 5])) == slice(3, 6)
    gaps = as_slice(np.array([3, 5]))
    assert isinstance(gaps, np.ndarray) and gaps.tolist() == [3, 5]
