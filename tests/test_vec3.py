"""The loop's small-vector helpers equal numpy's results bit for bit."""

import numpy as np

from knifegrip.control.finger_controller import _clipped
from knifegrip.control.sensing import as_slice
from knifegrip.geometry.vec3 import cross3


def test_cross3_equals_numpy_cross_bit_for_bit():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        a, b = rng.normal(size=3) * 10.0 ** rng.integers(-6, 6), rng.normal(size=3)
        assert np.array_equal(cross3(a, b), np.cross(a, b))


def test_the_fingertip_integral_clip_is_numpys_clip():
    rng = np.random.default_rng(4)
    for v in [*(rng.normal(size=2000) * 1e-4).tolist(), np.inf, -np.inf, 0.0, -0.0]:
        assert _clipped(v, 1e-4) == np.clip(v, -1e-4, 1e-4)
    assert np.isnan(_clipped(np.nan, 1e-4))


def test_as_slice_only_for_runs():
    assert as_slice(np.array([3, 4, 5])) == slice(3, 6)
    gaps = as_slice(np.array([3, 5]))
    assert isinstance(gaps, np.ndarray) and gaps.tolist() == [3, 5]


def test_rotation_angle_is_the_rotation_vectors_norm():
    from scipy.spatial.transform import Rotation  # noqa: PLC0415

    from knifegrip.geometry.fixed_order import rotation_angle_deg  # noqa: PLC0415

    rng = np.random.default_rng(9)
    for scale in (1e-7, 1e-3, 1.0, 3.14):
        for v in rng.normal(size=(300, 3)):
            v = v / np.linalg.norm(v) * min(scale * rng.uniform(0.5, 1.0), np.pi - 1e-6)
            R = Rotation.from_rotvec(v).as_matrix()
            expected = np.degrees(np.linalg.norm(Rotation.from_matrix(R).as_rotvec()))
            assert abs(rotation_angle_deg(R) - expected) <= 1e-9 * max(1.0, expected)
