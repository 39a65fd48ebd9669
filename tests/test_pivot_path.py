"""Tests of the pivoting path K0 -> K1 -> K2 (paper II-A) and of its quintic timing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from knifegrip.errors import KnifegripError, ParameterError
from knifegrip.planning.pivot_path import PathError, PivotPath, PivotSample, plan_pivot
from knifegrip.planning.timing import (
    QUINTIC_PEAK_ACCELERATION,
    QUINTIC_PEAK_VELOCITY,
    quintic,
    quintic_array,
    quintic_profile,
)

# Test knife, knife frame: x from butt to point, origin at the heel, plane of symmetry z = 0 [m].
P0_K = np.array([0.2, 0.0125, 0.0])
C_K = np.array([0.05, -0.005, 0.0])
P1_K = np.array([-0.045, 0.0125, 0.0])  # thumb, spine side
P2_K = np.array([-0.045, -0.0125, 0.0])  # index finger, edge side
BOARD_POINT = np.array([0.55, 0.10, 0.02])  # where the point rests on the board [m]
TILT = math.radians(2.0)  # knife tipped about its y axis so the point touches the board
PHI = math.radians(3.0)
PSI = math.radians(25.0)
T01, T12 = 1.0, 1.5
Z = np.array([0.0, 0.0, 1.0])
YAWS = [0.0, *np.random.default_rng(20240611).uniform(-math.pi, math.pi, size=4).tolist()]


def settled_pose(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """K0: knife flat (z up), tipped by TILT about its y axis, turned by yaw about world z."""
    R0 = Rotation.from_euler("ZY", [yaw, TILT]).as_matrix()
    o0 = BOARD_POINT - R0 @ P0_K
    return R0, o0


def make_path(yaw: float = 0.0, **overrides: float) -> PivotPath:
    R0, o0 = settled_pose(yaw)
    kwargs = dict(phi=PHI, psi=PSI, t01=T01, t12=T12)
    kwargs.update(overrides)
    return plan_pivot(R0, o0, P0_K, C_K, P1_K, P2_K, **kwargs)


def vee(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0


def segment_times(path: PivotPath, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    first = rng.uniform(0.01, path.t1 - 0.01, size=n)
    second = rng.uniform(path.t1 + 0.01, path.duration - 0.01, size=n)
    return np.concatenate((first, second))


# --- timing ---------------------------------------------------------------------------------


def test_quintic_ends_at_rest() -> None:
    assert quintic(0.0) == (0.0, 0.0, 0.0)
    assert quintic(1.0) == (1.0, 0.0, 0.0)
    assert quintic(-0.3) == (0.0, 0.0, 0.0)
    assert quintic(1.7) == (1.0, 0.0, 0.0)
    assert quintic(0.5) == (0.5, QUINTIC_PEAK_VELOCITY, 0.0)


def test_quintic_derivatives_match_finite_differences() -> None:
    h = 1e-6
    for tau in np.linspace(0.02, 0.98, 49):
        q, dq, ddq = quintic(tau)
        assert q == pytest.approx(10 * tau**3 - 15 * tau**4 + 6 * tau**5, rel=1e-14, abs=1e-16)
        assert dq == pytest.approx((quintic(tau + h)[0] - quintic(tau - h)[0]) / (2 * h), abs=1e-8)
        assert ddq == pytest.approx((quintic(tau + h)[1] - quintic(tau - h)[1]) / (2 * h), abs=1e-8)


def test_quintic_peaks() -> None:
    taus = np.linspace(0.0, 1.0, 200001)
    _, dq, ddq = quintic_array(taus)
    assert dq.max() == pytest.approx(QUINTIC_PEAK_VELOCITY, rel=1e-12)
    assert np.abs(ddq).max() == pytest.approx(QUINTIC_PEAK_ACCELERATION, rel=1e-9)
    assert quintic((3 - math.sqrt(3)) / 6)[2] == pytest.approx(QUINTIC_PEAK_ACCELERATION, rel=1e-14)


def test_quintic_array_equals_scalar() -> None:
    taus = np.linspace(-0.5, 1.5, 401)
    arrays = quintic_array(taus)
    for i, tau in enumerate(taus):
        assert tuple(float(a[i]) for a in arrays) == quintic(float(tau))


def test_quintic_profile_scales_with_duration() -> None:
    q, dq, ddq = quintic(0.3)
    assert quintic_profile(0.6, 2.0) == (q, dq / 2.0, ddq / 4.0)
    with pytest.raises(ParameterError, match="duration"):
        quintic_profile(0.1, 0.0)


# --- the poses K1, K2 and the frame {W} -----------------------------------------------------


@pytest.mark.parametrize("yaw", YAWS)
def test_point_stays_at_p0(yaw: float) -> None:
    path = make_path(yaw)
    p0 = BOARD_POINT
    for t in np.linspace(-0.2, path.duration + 0.2, 2001):
        s = path.sample(float(t))
        np.testing.assert_allclose(s.origin + s.R @ P0_K, p0, rtol=0, atol=1e-9)
        np.testing.assert_allclose(s.R.T @ s.R, np.eye(3), rtol=0, atol=1e-12)
        assert np.linalg.det(s.R) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(s.p0, p0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("yaw", YAWS)
def test_k1_conditions(yaw: float) -> None:
    path = make_path(yaw)
    k0, k1 = path.sample(0.0), path.sample(path.t1)
    np.testing.assert_allclose(k1.R, path.R1, rtol=0, atol=1e-15)
    ell = (k1.p1 - k1.p2) / np.linalg.norm(k1.p1 - k1.p2)
    assert abs(ell @ Z) < 1e-9
    r0, r1 = k0.c - BOARD_POINT, k1.c - BOARD_POINT
    plane_normal = np.cross(Z, r0) / np.linalg.norm(np.cross(Z, r0))
    assert abs(plane_normal @ r1) < 1e-9
    cos_phi = r0 @ r1 / (np.linalg.norm(r0) * np.linalg.norm(r1))
    assert math.acos(min(1.0, cos_phi)) == pytest.approx(PHI, abs=1e-9)
    assert k1.c[2] > k0.c[2]  # the branch in which the handle goes up


@pytest.mark.parametrize("yaw", YAWS)
def test_world_frame(yaw: float) -> None:
    path = make_path(yaw)
    Rw, origin = path.world_frame
    np.testing.assert_allclose(origin, BOARD_POINT, rtol=0, atol=1e-15)
    np.testing.assert_allclose(Rw.T @ Rw, np.eye(3), rtol=0, atol=1e-15)
    assert np.linalg.det(Rw) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_array_equal(Rw[:, 2], Z)
    k1 = path.sample(path.t1)
    ell = (k1.p1 - k1.p2) / np.linalg.norm(k1.p1 - k1.p2)
    np.testing.assert_allclose(Rw[:, 0], ell, rtol=0, atol=1e-12)


@pytest.mark.parametrize("yaw", YAWS)
def test_k2_is_k1_turned_by_psi_about_x_w(yaw: float) -> None:
    path = make_path(yaw)
    k1, k2 = path.sample(path.t1), path.sample(path.duration)
    np.testing.assert_allclose(k2.R, path.R2, rtol=0, atol=1e-15)
    rotvec = Rotation.from_matrix(k2.R @ k1.R.T).as_rotvec()
    expected = path.psi_sign * PSI * path.world_frame.rotation[:, 0]
    np.testing.assert_allclose(rotvec, expected, rtol=0, atol=1e-12)
    assert k2.c[2] > k1.c[2]  # the handle rises further


def test_branch_and_sign_for_the_test_knife() -> None:
    path = make_path(0.0)
    # l runs along the knife's +y (spine side) and stays near world +y; the handle lies towards -y_W.
    np.testing.assert_allclose(path.world_frame.rotation[:, 0], [0.0, 1.0, 0.0], atol=2e-3)
    assert path.psi_sign == 1.0
    # the small-rotation root: K1 is within a few phi of K0, not the knife flipped over
    assert PHI < path.theta01 < 1.2 * PHI


def test_k1_relative_to_knife_is_independent_of_yaw() -> None:
    ref = make_path(0.0)
    for yaw in YAWS[1:]:
        path = make_path(yaw)
        np.testing.assert_allclose(path.R0.T @ path.R1, ref.R0.T @ ref.R1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(path.R0.T @ path.R2, ref.R0.T @ ref.R2, rtol=0, atol=1e-12)
        assert path.theta01 == pytest.approx(ref.theta01, abs=1e-12)


# --- derivatives ----------------------------------------------------------------------------


@pytest.mark.parametrize("yaw", YAWS)
def test_omega_and_omega_dot_match_finite_differences(yaw: float) -> None:
    path = make_path(yaw)
    h = 1e-5
    peak_w = max(np.linalg.norm(path.sample(t).omega) for t in (0.5 * T01, T01 + 0.5 * T12))
    peak_a = max(np.linalg.norm(path.sample(t).omega_dot) for t in np.linspace(0.0, path.duration, 501))
    for t in segment_times(path, 20, seed=1):
        s, before, after = path.sample(t), path.sample(t - h), path.sample(t + h)
        omega_fd = vee((after.R - before.R) / (2 * h) @ s.R.T)
        np.testing.assert_allclose(s.omega, omega_fd, rtol=0, atol=1e-6 * peak_w)
        omega_dot_fd = (after.omega - before.omega) / (2 * h)
        np.testing.assert_allclose(s.omega_dot, omega_dot_fd, rtol=0, atol=1e-6 * peak_a)


@pytest.mark.parametrize("yaw", YAWS)
def test_c_derivatives_match_finite_differences_and_ii_d(yaw: float) -> None:
    path = make_path(yaw)
    h = 1e-5
    times = np.linspace(0.0, path.duration, 501)
    peak_v = max(np.linalg.norm(path.sample(t).c_dot) for t in times)
    peak_a = max(np.linalg.norm(path.sample(t).c_ddot) for t in times)
    for t in segment_times(path, 20, seed=2):
        s, before, after = path.sample(t), path.sample(t - h), path.sample(t + h)
        r0 = s.p0 - s.c
        np.testing.assert_allclose(s.c_dot, -np.cross(s.omega, r0), rtol=0, atol=1e-15)
        expected_ddot = -np.cross(s.omega_dot, r0) - np.cross(s.omega, np.cross(s.omega, r0))
        np.testing.assert_allclose(s.c_ddot, expected_ddot, rtol=0, atol=1e-15)
        np.testing.assert_allclose(s.c_dot, (after.c - before.c) / (2 * h), rtol=0, atol=1e-6 * peak_v)
        c_ddot_fd = (after.c_dot - before.c_dot) / (2 * h)
        np.testing.assert_allclose(s.c_ddot, c_ddot_fd, rtol=0, atol=1e-6 * peak_a)
        np.testing.assert_allclose(s.c, s.p0 - s.R @ (P0_K - C_K), rtol=0, atol=1e-15)


def test_at_rest_at_k0_k1_k2_and_outside() -> None:
    path = make_path(0.3)
    for t in (-1.0, 0.0, path.t1, path.duration, path.duration + 1.0):
        s = path.sample(t)
        for v in (s.omega, s.omega_dot, s.c_dot, s.c_ddot):
            np.testing.assert_array_equal(v, np.zeros(3))
    np.testing.assert_array_equal(path.sample(-1.0).R, path.sample(0.0).R)
    np.testing.assert_array_equal(path.sample(path.duration + 1.0).R, path.sample(path.duration).R)


def test_k0_is_the_settled_pose() -> None:
    R0, o0 = settled_pose(0.7)
    s = make_path(0.7).sample(0.0)
    np.testing.assert_allclose(s.R, R0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.origin, o0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.p1, R0 @ P1_K + o0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.p2, R0 @ P2_K + o0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("yaw", YAWS)
def test_fast_sample_matches_reference(yaw: float) -> None:
    path = make_path(yaw)
    times = np.concatenate((np.linspace(-0.1, path.duration + 0.1, 157), [path.t1]))
    ref = path.sample_many(times)
    assert isinstance(ref, PivotSample)
    for i, t in enumerate(times):
        fast = path.sample(float(t))
        for name, value in fast._asdict().items():
            np.testing.assert_allclose(value, getattr(ref, name)[i], rtol=0, atol=1e-13,
                                       err_msg=name)


# --- re-timing ------------------------------------------------------------------------------


def test_retimed_by_power_of_two_scales_exactly() -> None:
    path = make_path(0.3)
    slow = path.retimed(2.0)
    assert (slow.t1, slow.duration) == (2.0 * T01, 2.0 * (T01 + T12))
    np.testing.assert_array_equal(slow.R1, path.R1)
    for t in segment_times(path, 10, seed=3):
        a, b = path.sample(t), slow.sample(2.0 * t)
        np.testing.assert_array_equal(b.R, a.R)
        np.testing.assert_array_equal(b.c, a.c)
        np.testing.assert_array_equal(b.omega, a.omega / 2.0)
        np.testing.assert_array_equal(b.omega_dot, a.omega_dot / 4.0)
        np.testing.assert_array_equal(b.c_dot, a.c_dot / 2.0)
        np.testing.assert_array_equal(b.c_ddot, a.c_ddot / 4.0)


def test_retimed_by_any_scale() -> None:
    path = make_path(-1.1)
    scale = 1.37
    slow = path.retimed(scale)
    assert slow.duration == pytest.approx(scale * path.duration, rel=1e-15)
    assert path.duration == T01 + T12  # the original is untouched
    for t in segment_times(path, 10, seed=4):
        a, b = path.sample(t), slow.sample(scale * t)
        np.testing.assert_allclose(b.R, a.R, rtol=0, atol=1e-14)
        np.testing.assert_allclose(b.omega, a.omega / scale, rtol=1e-12, atol=1e-17)
        np.testing.assert_allclose(b.omega_dot, a.omega_dot / scale**2, rtol=1e-12, atol=1e-17)
    with pytest.raises(ParameterError, match="scale"):
        path.retimed(0.0)


def test_path_is_immutable() -> None:
    path = make_path()
    with pytest.raises(AttributeError):
        path.t01 = 2.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        path.R1[0, 0] = 1.0


# --- errors ---------------------------------------------------------------------------------


def test_path_error_is_a_knifegrip_error() -> None:
    assert issubclass(PathError, KnifegripError)


def test_no_k1_when_antipodal_line_parallel_to_c_minus_p0() -> None:
    R0, o0 = settled_pose(0.0)
    direction = (C_K - P0_K) / np.linalg.norm(C_K - P0_K)
    with pytest.raises(PathError, match="antipodal line parallel to the board"):
        p1_k, p2_k = C_K + 0.01 * direction, C_K - 0.01 * direction
        plan_pivot(R0, o0, P0_K, C_K, p1_k, p2_k, phi=PHI, psi=PSI, t01=T01, t12=T12)


def test_no_vertical_plane_when_c_above_p0() -> None:
    R0, o0 = settled_pose(0.0)
    with pytest.raises(PathError, match="vertical"):
        plan_pivot(R0, o0, P0_K, P0_K + R0.T @ Z * 0.1, P1_K, P2_K, phi=PHI, psi=PSI, t01=T01, t12=T12)


def test_coincident_contacts() -> None:
    R0, o0 = settled_pose(0.0)
    with pytest.raises(PathError, match="p1 and p2"):
        plan_pivot(R0, o0, P0_K, C_K, P1_K, P1_K, phi=PHI, psi=PSI, t01=T01, t12=T12)


def test_psi_that_brings_c_back_down() -> None:
    with pytest.raises(PathError, match="psi"):
        make_path(psi=3.1)


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"phi": 0.0}, "phi"),
        ({"phi": math.pi / 2}, "phi"),
        ({"phi": math.nan}, "phi"),
        ({"psi": -0.1}, "psi"),
        ({"t01": 0.0}, "t01"),
        ({"t12": math.inf}, "t12"),
    ],
)
def test_out_of_range_parameters(overrides: dict[str, float], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        make_path(**overrides)


def test_malformed_arrays_are_named() -> None:
    R0, o0 = settled_pose(0.0)
    with pytest.raises(ParameterError, match="c_k"):
        plan_pivot(R0, o0, P0_K, C_K[:2], P1_K, P2_K, psi=PSI, t01=T01, t12=T12)
    with pytest.raises(ParameterError, match="R0"):
        plan_pivot(2.0 * R0, o0, P0_K, C_K, P1_K, P2_K, psi=PSI, t01=T01, t12=T12)
    with pytest.raises(ParameterError, match="R0"):
        plan_pivot(-R0, o0, P0_K, C_K, P1_K, P2_K, psi=PSI, t01=T01, t12=T12)


def test_default_phi_is_three_degrees() -> None:
    R0, o0 = settled_pose(0.0)
    path = plan_pivot(R0, o0, P0_K, C_K, P1_K, P2_K, psi=PSI, t01=T01, t12=T12)
    assert path.phi == math.radians(3.0)


def test_the_search_past_k2_turns_on_about_x_w_from_k2_at_rest_to_rest() -> None:
    path = make_path()
    extra, t23 = math.radians(2.5), 1.5
    search = path.searching(extra, t23)
    assert search.duration == path.duration + t23
    for t in np.linspace(0.0, path.duration, 23)[:-1]:  # the planned path is untouched
        a, b = path.sample(float(t)), search.sample(float(t))
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    for x, y in zip(path.sample(path.duration), search.sample(path.duration)):  # K2: continuous
        np.testing.assert_allclose(x, y, atol=1e-15)
    k2, end = search.sample(path.duration), search.sample(search.duration)
    turn = Rotation.from_matrix(end.R @ k2.R.T).as_rotvec()
    np.testing.assert_allclose(turn, path.psi_sign * extra * path.world_frame.rotation[:, 0], atol=1e-12)
    np.testing.assert_allclose(end.p0, k2.p0, atol=1e-15)  # still about the point
    for s in (k2, end):
        np.testing.assert_allclose(s.omega, 0.0, atol=1e-15)
    mid = search.sample(path.duration + 0.5 * t23)
    assert mid.omega @ (path.psi_sign * path.world_frame.rotation[:, 0]) > 0.0
    reference = search.sample_many([path.duration + 0.3 * t23, path.duration + 0.8 * t23])
    for i, t in enumerate((path.duration + 0.3 * t23, path.duration + 0.8 * t23)):
        np.testing.assert_allclose(search.sample(t).R, reference.R[i], atol=1e-13)
        np.testing.assert_allclose(search.sample(t).omega, reference.omega[i], atol=1e-13)
    with pytest.raises(PathError):
        search.searching(extra, t23)
    with pytest.raises(ParameterError):
        path.searching(0.0, t23)


@pytest.mark.parametrize("t", [1.2, 1.7, 2.3])
def test_time_after_turn_is_where_the_knife_has_turned_that_much_more(t: float) -> None:
    path = make_path()
    angle = math.radians(0.15)
    later = path.time_after_turn(t, angle)
    assert t < later < path.duration
    turn = Rotation.from_matrix(path.sample(later).R @ path.sample(t).R.T).magnitude()
    assert turn == pytest.approx(angle, abs=1e-12)
    assert path.time_after_turn(t, 0.0) == t


def test_time_after_turn_stops_at_the_paths_end() -> None:
    path = make_path()
    assert path.time_after_turn(path.duration - 0.01, math.radians(5.0)) == path.duration
