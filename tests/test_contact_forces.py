"""Tests of the desired pivot contact forces (paper II-D, eq. (3)) and of the re-timing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from knifegrip.errors import ParameterError
from knifegrip.mechanics.contact_solve import cone_interval
from knifegrip.mechanics.contact_forces import (
    ContactForceParams,
    ContactForceSolution,
    build_system,
    solve_contact_forces,
)
from knifegrip.mechanics.retiming import PathSamples, retime, retime_path

X = np.array([1.0, 0.0, 0.0])
G = 9.81


# --------------------------------------------------------------------------- fixtures


def random_case(rng: np.random.Generator) -> tuple[ContactForceParams, dict]:
    """A physically plausible pivot instant: point on the board, l roughly horizontal."""
    yaw = Rotation.from_rotvec([0.0, 0.0, rng.uniform(-np.pi, np.pi)]).as_matrix()
    tilt = Rotation.from_rotvec(rng.uniform(-0.3, 0.3) * np.array([0.0, 1.0, 0.0])).as_matrix()
    u = yaw @ tilt @ X  # direction of l, from p2 to p1
    elevation = rng.uniform(0.05, 1.0)  # pivot angle of the knife's long axis [rad]
    axis = yaw @ np.array([0.0, math.cos(elevation), math.sin(elevation)])
    up = np.cross(u, axis)
    c = rng.uniform(0.05, 0.2) * axis + rng.uniform(-0.01, 0.01) * up
    centre = rng.uniform(0.15, 0.28) * axis + rng.uniform(0.0, 0.02) * up
    width = rng.uniform(0.015, 0.03)
    rot = Rotation.random(random_state=rng).as_matrix()
    mass = rng.uniform(0.05, 0.5)
    Q = rot @ np.diag(mass * rng.uniform(0.02, 0.1, 3) ** 2) @ rot.T
    params = ContactForceParams(
        mass=mass,
        mu=rng.uniform(0.5, 2.0),
        eta=rng.uniform(0.005, 0.05),
        kappa=float(rng.choice([1.0, 0.8])),
        f0_min=float(rng.choice([0.0, 0.05])),
        torsion_model="paper" if rng.uniform() < 0.3 else "corrected",
    )
    case = dict(
        r0=-c,
        r1=centre + 0.5 * width * u - c,
        r2=centre - 0.5 * width * u - c,
        n1=-u,
        n2=u.copy(),
        Q=Q,
        omega=rng.normal(0.0, 1.5, 3),
        omega_dot=rng.normal(0.0, 10.0, 3),
        relative_spin=float(rng.choice([-0.8, 0.0, 1.3])),
    )
    return params, case


CASES = [random_case(np.random.default_rng(seed)) for seed in range(200)]

# The chef-like knife of the pivot experiment, in the paper's frame {W} at K1: point at the
# origin, long axis along +y, l along x through (0, 0.27, 0.035).
MASS = 0.176
C_K1 = np.array([0.0, 0.19, 0.02])
L_K1 = np.array([0.0, 0.27, 0.035])
P1_K1 = L_K1 + [0.009, 0.0, 0.0]
P2_K1 = L_K1 - [0.009, 0.0, 0.0]
Q_K1 = np.diag([2.2e-3, 1.0e-4, 2.2e-3])


def pivot_state(
    psi: float, dpsi: float = 0.0, ddpsi: float = 0.0, spin: float | None = None
) -> dict:
    """K1 turned by psi about x_W through p0; the hand translates, so the relative spin is dpsi."""
    R = Rotation.from_rotvec([psi, 0.0, 0.0]).as_matrix()
    c = R @ C_K1
    return dict(
        r0=-c,
        r1=R @ P1_K1 - c,
        r2=R @ P2_K1 - c,
        n1=-X,
        n2=X.copy(),
        Q=R @ Q_K1 @ R.T,
        omega=dpsi * X,
        omega_dot=ddpsi * X,
        relative_spin=dpsi if spin is None else spin,
    )


def pivot_sampler(duration: float, psi_max: float = 0.8):
    """Rest-to-rest quintic pivot of psi_max [rad] in duration [s]."""

    def sampler(t: np.ndarray) -> PathSamples:
        tau = np.clip(t / duration, 0.0, 1.0)
        q = tau**3 * (10 - 15 * tau + 6 * tau**2)
        dq = 30 * tau**2 * (1 - tau) ** 2 / duration
        ddq = 60 * tau * (1 - 3 * tau + 2 * tau**2) / duration**2
        states = [pivot_state(psi_max * a, psi_max * b, psi_max * c) for a, b, c in zip(q, dq, ddq)]
        return PathSamples(t=t, **{k: np.array([s[k] for s in states]) for k in states[0]})

    return sampler


def constraint_margins(
    params: ContactForceParams, case: dict, lam: np.ndarray, line: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    """min over constraints of their margins at x = f + lam h (> 0 inside), shape of lam."""
    f, h = line
    x = f[None, :] + np.atleast_1d(lam)[:, None] * h[None, :]
    mu = params.kappa * params.mu
    margins = [x[:, 0] - params.f0_min]
    for force, n in ((x[:, 1:4], case["n1"]), (x[:, 4:7], case["n2"])):
        normal = force @ n
        tangential = np.linalg.norm(force - normal[:, None] * n[None, :], axis=1)
        margins.append(mu * normal - tangential)
    return np.min(margins, axis=0)


def reference_line(params: ContactForceParams, case: dict) -> tuple[np.ndarray, np.ndarray]:
    """(f*, f_hat) from numpy's least squares and SVD, f_hat signed as the module documents."""
    A, b = build_system(params, **case)
    f_star = np.linalg.lstsq(A, b, rcond=None)[0]
    f_hat = np.linalg.svd(A)[2][-1]
    if abs(f_hat[0]) <= 1e-12:
        f_hat[0] = 0.0
        sign = f_hat[1:4] @ case["n1"] + f_hat[4:7] @ case["n2"]
    else:
        sign = f_hat[0]
    return f_star, f_hat * np.sign(sign)


def solve(params: ContactForceParams, case: dict) -> ContactForceSolution:
    return solve_contact_forces(params, **case)


# --------------------------------------------------------------------------- eq. (3)


@pytest.mark.parametrize("params, case", CASES[:100])
def test_solution_satisfies_eq3_and_null_vector(params, case):
    sol = solve(params, case)
    A, b = build_system(params, **case)
    assert np.linalg.matrix_rank(A) == 6
    assert np.linalg.norm(A @ sol.x - b) <= 1e-9
    assert sol.residual <= 1e-9
    assert np.linalg.norm(A @ sol.f_hat) <= 1e-12
    assert np.linalg.norm(sol.f_hat) == pytest.approx(1.0, abs=1e-15)
    assert sol.f_hat[0] >= 0.0
    # f* is the minimum-norm solution and f_hat the signed unit null vector.
    x_ref, null_ref = reference_line(params, case)
    assert np.linalg.norm(sol.f_star - x_ref) <= 1e-9 * (1.0 + np.linalg.norm(x_ref))
    assert np.linalg.norm(sol.f_hat - null_ref) <= 1e-9
    np.testing.assert_array_equal(sol.x[0], sol.f0)
    np.testing.assert_array_equal(sol.x[1:4], sol.f1)
    np.testing.assert_array_equal(sol.x[4:7], sol.f2)
    assert sol.normal_forces == pytest.approx((sol.f1 @ case["n1"], sol.f2 @ case["n2"]), rel=1e-14)
    np.testing.assert_array_equal(sol.x, sol.f_star + sol.lam * sol.f_hat)


@pytest.mark.parametrize("params, case", CASES)
def test_interval_and_lambda_match_brute_force(params, case):
    sol = solve(params, case)
    line = reference_line(params, case)  # independent of the solver's own f* and f_hat
    lo, hi = sol.lam_interval
    target_f0 = 0.5 * params.mass * G
    flat = line[1][0] == 0.0
    finite = [abs(v) for v in (lo, hi, sol.lam) if math.isfinite(v)]
    window = 10.0 * max([1.0, float(np.linalg.norm(line[0]))] + finite)
    grid = np.linspace(-window, window, 100_001)
    step = grid[1] - grid[0]
    inside = np.flatnonzero(constraint_margins(params, case, grid, line) > 0.0)
    if not sol.feasible:
        assert sol.reason != "ok" and sol.limiting
        assert inside.size == 0 or (inside[-1] - inside[0]) * step < 1e-6
        return
    assert sol.reason == "ok" and sol.limiting == ()
    if hi - lo < 10 * step:
        pytest.skip("interval narrower than the brute-force grid")
    # The feasible set on the line is one interval (convexity).
    assert inside[-1] - inside[0] + 1 == inside.size

    def boundary(i_out: int, i_in: int) -> float:
        def margin(s: float) -> float:
            return float(constraint_margins(params, case, s, line)[0])

        return brentq(margin, grid[i_out], grid[i_in], xtol=1e-14)

    lo_bf = -math.inf if inside[0] == 0 else boundary(inside[0] - 1, inside[0])
    hi_bf = math.inf if inside[-1] == grid.size - 1 else boundary(inside[-1] + 1, inside[-1])
    for mine, ref in ((lo, lo_bf), (hi, hi_bf)):
        if math.isinf(ref):
            assert math.isinf(mine) and np.sign(mine) == np.sign(ref)
        else:
            assert mine == pytest.approx(ref, abs=1e-9 * (1.0 + abs(ref)))
    # The dense search: the feasible grid point with f0 closest to m|g|/2 (with the smallest
    # |lambda| when f0 is constant along the line), then its exact value on the boundary.
    lam = grid[inside]
    f0 = line[0][0] + lam * line[1][0]
    best = lam[np.argmin(np.abs(lam) if flat else np.abs(f0 - target_f0))]
    assert abs(sol.lam - best) <= 1.01 * step
    exact = float(np.clip(0.0 if flat else (target_f0 - line[0][0]) / line[1][0], lo_bf, hi_bf))
    assert sol.lam == pytest.approx(exact, abs=1e-9 * (1.0 + abs(exact)))
    if lo < sol.lam < hi and not flat:
        assert sol.f0 == pytest.approx(target_f0, abs=1e-12)


def test_target_f0_inside_the_interval_is_met_exactly():
    # The centre of mass near the point: the gravity torque about l exceeds m g L / 2, so a
    # positive squeeze brings f0 to m|g|/2.
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.01)
    case = pivot_state(0.2, 0.5, 1.0)
    for key in ("r0", "r1", "r2"):  # c moved 0.12 m towards the point
        case[key] = case[key] + [0.0, 0.12, 0.0]
    sol = solve(params, case)
    assert sol.feasible
    assert sol.lam_interval[0] < sol.lam < sol.lam_interval[1]
    assert sol.f0 == pytest.approx(0.5 * MASS * G, abs=1e-12)


def test_no_relative_spin_leaves_only_the_squeeze_free():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.01)
    sol = solve(params, pivot_state(0.3, spin=0.0))
    assert sol.feasible
    # f_hat is the pure squeeze (f0 unchanged); lambda is the minimum-norm feasible choice.
    squeeze = np.array([0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0]) / math.sqrt(2.0)
    np.testing.assert_allclose(sol.f_hat, squeeze, atol=1e-15)
    assert sol.lam == min(max(0.0, sol.lam_interval[0]), sol.lam_interval[1])
    assert sol.lam_interval[1] == math.inf


@pytest.mark.parametrize(
    "a, b, expected",
    [
        ((0, 0, 1), (1, 0, 0), (-1.0, 1.0)),  # across the cone: a segment
        ((0, 0, 1), (0, 0, 1), (-1.0, math.inf)),  # along the axis
        ((0, 0, 1), (1, 0, 1), (-0.5, math.inf)),  # parallel to a generator (a = 0)
        ((2, 0, 1), (0, 0, 1), (1.0, math.inf)),  # steeper than the cone, entering upwards
        ((2, 0, 1), (0, 0, -1), (-math.inf, -1.0)),  # the same, downwards
        ((0, 0, 0), (0.5, 0, 1), (0.0, math.inf)),  # through the apex
        ((0, 2, 0.5), (1, 0, 0), None),  # passes beside the cone
        ((2, 0, 0), (0, 1, 0), None),  # in the tangent plane, N = 0
        ((0, 0, -1), (1, 0, 0), None),  # the lower nappe only
    ],
)
def test_cone_interval_exact_cases(a, b, expected):
    lo, hi = cone_interval(tuple(map(float, a)), tuple(map(float, b)), (0.0, 0.0, 1.0), 1.0)
    if expected is None:
        assert not lo < hi
    else:
        assert (lo, hi) == pytest.approx(expected, abs=1e-15)


# --------------------------------------------------------------------------- infeasible cases


def test_tiny_friction_empties_the_thumb_cone():
    params = ContactForceParams(mass=MASS, mu=0.01, eta=0.005)
    sol = solve(params, pivot_state(0.3, 1.0))
    assert not sol.feasible
    assert sol.limiting == ("cone1",)
    assert sol.reason == (
        "The thumb friction cone (finger 1) holds nowhere on the solution line of (3)."
    )
    assert sol.lam_interval[0] >= sol.lam_interval[1]
    # The squeeze that would let the fingers carry the weight also unloads the board.
    grid = np.linspace(-1e4, 1e4, 200_001)
    line = (sol.f_star, sol.f_hat)
    assert np.max(constraint_margins(params, pivot_state(0.3, 1.0), grid, line)) < 0.0


def test_hard_braking_sets_board_against_thumb_cone():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.005)
    case = pivot_state(0.3, 1.0, -200.0)
    sol = solve(params, case)
    assert not sol.feasible
    assert sol.limiting == ("f0", "cone1")
    assert "board force f0 >= f0_min and the thumb friction cone (finger 1) exclude" in sol.reason
    grid = np.linspace(-1e3, 1e3, 200_001)
    f0 = sol.f_star[0] + grid * sol.f_hat[0]
    f1 = sol.f_star[1:4] + grid[:, None] * sol.f_hat[1:4]
    normal = f1 @ case["n1"]
    tangential = np.linalg.norm(f1 - normal[:, None] * case["n1"], axis=1)
    assert not np.any((f0 > 0.0) & (tangential < params.mu * normal))
    # A gentler brake is fine.
    assert solve(params, pivot_state(0.3, 1.0, -50.0)).feasible


def test_rank_deficient_system_is_reported():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.01)
    case = pivot_state(0.3, 1.0)
    case["r2"] = case["r1"].copy()  # p1 = p2
    sol = solve(params, case)
    assert not sol.feasible and sol.limiting == ("rank",)
    assert math.isnan(sol.f0) and np.all(np.isnan(sol.f_hat))
    # Without torsion, the point straight below l leaves f0 no moment about l.
    below = pivot_state(0.0, spin=0.0)
    below["r0"] = below["r0"] + [0.0, 0.27, 0.0]
    assert solve(params, below).limiting == ("rank",)
    A, _ = build_system(params, **below)
    assert np.linalg.matrix_rank(A) == 5


# --------------------------------------------------------------------------- torsion models


@pytest.mark.parametrize("psi", [0.0, 0.4, 0.87])
@pytest.mark.parametrize("eta", [0.005, 0.02, 0.05])
def test_quasi_static_moment_about_l_corrected(psi, eta):
    params = ContactForceParams(mass=MASS, mu=1.0, eta=eta)
    sol = solve(params, pivot_state(psi, spin=1.0))
    R = Rotation.from_rotvec([psi, 0.0, 0.0]).as_matrix()
    lever = (R @ L_K1)[1]  # horizontal distance from p0 to l [m]
    tau_g = MASS * G * (R @ L_K1 - R @ C_K1)[1]  # gravity torque about l [N m]
    for lam in (sol.lam, sol.lam - 1.0):
        x = sol.f_star + lam * sol.f_hat
        squeeze = x[1:4] @ -X
        assert x[4:7] @ X == pytest.approx(squeeze, abs=1e-12)
        assert x[0] * lever == pytest.approx(tau_g - 2.0 * eta * squeeze, abs=1e-12)


def test_quasi_static_moment_about_l_paper_cancels_torsion():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.05, torsion_model="paper")
    sol = solve(params, pivot_state(0.4, spin=1.0))
    R = Rotation.from_rotvec([0.4, 0.0, 0.0]).as_matrix()
    lever = (R @ L_K1)[1]
    tau_g = MASS * G * (R @ L_K1 - R @ C_K1)[1]
    assert sol.f_hat[0] == pytest.approx(0.0, abs=1e-15)  # squeeze no longer moves f0
    assert sol.f0 * lever == pytest.approx(tau_g, abs=1e-12)


@pytest.mark.parametrize("spin", [1.7, -0.3, 0.0])
def test_models_differ_only_in_torsion_columns(spin):
    eta = 0.02
    case = pivot_state(0.3, 0.4, 2.0, spin=spin)
    A_c, b_c = build_system(ContactForceParams(mass=MASS, mu=1.0, eta=eta), **case)
    A_p, b_p = build_system(
        ContactForceParams(mass=MASS, mu=1.0, eta=eta, torsion_model="paper"), **case
    )
    np.testing.assert_array_equal(b_c, b_p)
    sigma = float(np.sign(spin))
    u = case["n2"]
    expected = np.zeros((6, 7))
    for j, n in ((1, case["n1"]), (2, case["n2"])):
        # paper: -eta n n^T; corrected: -eta sigma u n^T.
        expected[3:6, 3 * j - 2 : 3 * j + 1] = -eta * (np.outer(n, n) - sigma * np.outer(u, n))
    np.testing.assert_allclose(A_p - A_c, expected, atol=1e-18)
    # The corrected torsion opposes the relative spin at both fingers: -eta sigma u (N1 + N2).
    sol = solve(ContactForceParams(mass=MASS, mu=1.0, eta=eta), case)
    skew_part = np.cross(case["r1"], sol.f1) + np.cross(case["r2"], sol.f2)
    torsion = A_c[3:6, 1:4] @ sol.f1 + A_c[3:6, 4:7] @ sol.f2 - skew_part
    np.testing.assert_allclose(torsion, -eta * sigma * u * sum(sol.normal_forces), atol=1e-15)


def test_paper_model_solution_satisfies_paper_system():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.02, torsion_model="paper")
    case = pivot_state(0.3, 1.0, 5.0)
    A, b = build_system(params, **case)
    sol = solve(params, case)
    assert np.linalg.norm(A @ sol.x - b) <= 1e-12
    assert sol.residual <= 1e-12


def test_friction_margin_is_kept():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.005, kappa=0.7, f0_min=0.1)
    case = pivot_state(0.3, 1.0, 5.0)
    sol = solve(params, case)
    assert sol.feasible
    for f, n in ((sol.f1, case["n1"]), (sol.f2, case["n2"])):
        normal = f @ n
        assert np.linalg.norm(f - normal * n) <= 0.7 * normal * (1 + 1e-12)
    assert sol.f0 >= 0.1


# --------------------------------------------------------------------------- validation


def test_results_are_read_only():
    sol = solve(ContactForceParams(mass=MASS, mu=1.0, eta=0.01), pivot_state(0.3, 1.0))
    for arr in (sol.f1, sol.f2, sol.f_star, sol.f_hat):
        with pytest.raises(ValueError):
            arr[0] = 1.0


@pytest.mark.parametrize(
    "field, value",
    [
        ("mass", 0.0),
        ("mu", -1.0),
        ("eta", -0.1),
        ("kappa", 1.5),
        ("kappa", 0.0),
        ("f0_min", -1.0),
        ("mass", math.nan),
    ],
)
def test_bad_params_raise(field, value):
    kwargs = dict(mass=MASS, mu=1.0, eta=0.01)
    kwargs[field] = value
    with pytest.raises(ParameterError, match=field):
        ContactForceParams(**kwargs)
    with pytest.raises(ParameterError, match="torsion_model"):
        ContactForceParams(
            mass=MASS, mu=1.0, eta=0.01, torsion_model="literal"  # type: ignore[arg-type]
        )


def test_bad_inputs_raise_naming_the_argument():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.01)
    with pytest.raises(ParameterError, match="r1 must have shape"):
        solve(params, {**pivot_state(0.3), "r1": np.zeros(2)})
    with pytest.raises(ParameterError, match="Q must have shape"):
        solve(params, {**pivot_state(0.3), "Q": np.eye(2)})
    with pytest.raises(ParameterError, match="n2 .* unit"):
        solve(params, {**pivot_state(0.3), "n2": 2 * X})
    with pytest.raises(ParameterError, match="omega_dot has a non-finite"):
        solve(params, {**pivot_state(0.3), "omega_dot": np.array([np.nan, 0, 0])})
    # Plain sequences are accepted.
    state = pivot_state(0.3)
    listed = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in state.items()}
    np.testing.assert_array_equal(solve(params, listed).x, solve(params, pivot_state(0.3)).x)


# --------------------------------------------------------------------------- re-timing


def test_scaling_of_samples():
    samples = pivot_sampler(0.2)(np.linspace(0.0, 0.2, 11))
    slow = samples.scaled(2.0)
    np.testing.assert_array_equal(slow.t, samples.t * 2.0)
    np.testing.assert_array_equal(slow.omega, samples.omega / 2.0)
    np.testing.assert_array_equal(slow.omega_dot, samples.omega_dot / 4.0)
    np.testing.assert_array_equal(slow.relative_spin, samples.relative_spin / 2.0)
    np.testing.assert_array_equal(slow.r0, samples.r0)


def test_retiming_returns_the_smallest_feasible_rung():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.005)
    samples = pivot_sampler(0.15)(np.linspace(0.0, 0.15, 101))
    result = retime(params, samples)
    assert result.feasible and result.scale == 1.5

    def infeasible(scale: float) -> list[int]:
        s = samples.scaled(scale)
        return [
            i
            for i in range(len(s))
            if not solve_contact_forces(
                params,
                r0=s.r0[i], r1=s.r1[i], r2=s.r2[i], n1=s.n1[i], n2=s.n2[i], Q=s.Q[i],
                omega=s.omega[i], omega_dot=s.omega_dot[i], relative_spin=s.relative_spin[i],
            ).feasible
        ]

    assert list(result.infeasible_at_base) == infeasible(1.0)
    assert len(result.infeasible_at_base) == 26
    assert infeasible(1.25) and not infeasible(1.5)
    assert result.tried == ((1.0, 26), (1.25, 1), (1.5, 0))
    assert set(result.base_limiting) == {("f0", "cone1")}
    assert result.message == (
        "pivot timing x1.5: feasible at all 101 samples (26 infeasible at x1: f0+cone1 x26)"
    )


def test_retime_path_samples_the_sampler_once_and_agrees():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.005)
    by_path = retime_path(params, pivot_sampler(0.1), duration=0.1, n_samples=101)
    by_samples = retime(params, pivot_sampler(0.1)(np.linspace(0.0, 0.1, 101)))
    assert by_path == by_samples
    assert by_path.scale == 2.0


def test_retiming_reports_infeasible_at_any_timing():
    params = ContactForceParams(mass=MASS, mu=0.01, eta=0.005)
    result = retime_path(params, pivot_sampler(0.2), duration=0.2, n_samples=21)
    assert not result.feasible and math.isnan(result.scale)
    assert result.quasi_static_feasible is False
    assert result.reason.startswith(
        "infeasible at any timing (every rung to x8 and the quasi-static limit fail): "
        "quasi-statically at sample 1 (t = 0.01 s): The thumb friction cone"
    )
    # The end samples are at rest relative to the hand: no torsion, a pure squeeze suffices.
    assert result.infeasible_at_base == tuple(range(1, 20))
    assert len(result.tried) == 8


def test_retiming_short_ladder_says_slower_may_work():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.005)
    result = retime_path(params, pivot_sampler(0.1), duration=0.1, n_samples=51, ladder=(1.0, 1.5))
    assert not result.feasible
    assert result.quasi_static_feasible is True
    assert result.reason.startswith("infeasible up to x1.5")


def test_retiming_validates_inputs():
    params = ContactForceParams(mass=MASS, mu=1.0, eta=0.005)
    samples = pivot_sampler(0.2)(np.linspace(0.0, 0.2, 5))
    for ladder in ((), (0.5, 1.0), (1.0, 1.0), (2.0, 1.5)):
        with pytest.raises(ParameterError, match="ladder"):
            retime(params, samples, ladder=ladder)
    with pytest.raises(ParameterError, match="Q must have shape"):
        PathSamples(**{**samples.__dict__, "Q": np.zeros((5, 3))})
    with pytest.raises(ParameterError, match="duration"):
        retime_path(params, pivot_sampler(0.2), duration=0.0, n_samples=5)

