"""Tests of the squeeze window of the pivot (mechanics/squeeze_window.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from knifegrip.errors import KnifegripError, ParameterError
from knifegrip.geometry import (
    choose_pinch_pair,
    mass_properties,
    point_p0,
    resolve_knife,
    resting_pose,
)
from knifegrip.mechanics.contact_forces import ContactForceParams, solve_contact_forces
from knifegrip.mechanics.squeeze_window import (
    DEFAULT_CREEP_GAIN,
    SqueezeWindow,
    SqueezeWindowError,
    choose_squeeze,
    predicted_creep,
    squeeze_window,
    with_upper_bound,
)
from knifegrip.mechanics.squeeze_lines import pivot_path_samples, squeeze_lines
from knifegrip.planning.pivot_path import PivotPath, plan_pivot
from knifegrip.planning.timing import quintic_array

# The pinch and pivot of pivot_findings.md: l 45-50 mm from the butt, the butt meeting the palm
# at psi = 47-51.5 deg, a 4 s pivot. (The default pinch of choose_pinch_pair sits elsewhere.)
L_FROM_BUTT = 0.0475  # [m]
PSI = math.radians(50.0)
PHI = math.radians(3.0)
T01, T12 = 1.0, 3.0
EDGE = 0.005  # [m] contact to face edge (the findings' test had 5.5 mm)
N = 100  # samples per phase: enough to resolve the quintic, fast


@pytest.fixture(scope="module")
def chef() -> tuple[PivotPath, float, np.ndarray]:
    spec = resolve_knife("chef")
    props = mass_properties(spec)
    rest = resting_pose(spec)
    pair = choose_pinch_pair(spec, behind_heel=spec.handle.length - L_FROM_BUTT)
    path = plan_pivot(
        rest.rotation, rest.position, point_p0(spec), props.com,
        [*pair.p1, 0.0], [*pair.p2, 0.0], phi=PHI, psi=PSI, t01=T01, t12=T12,
    )
    return path, props.mass, props.inertia


def window(chef, mu: float, eta: float, **kw) -> SqueezeWindow:
    path, mass, inertia = chef
    kw.setdefault("samples", N)
    kw.setdefault("edge_margin", EDGE)
    params = ContactForceParams(mass=mass, mu=mu, eta=eta)
    return squeeze_window(params, path, inertia=inertia, **kw)


# --------------------------------------------------------------------------- the affine lines


@pytest.mark.parametrize("kappa", [1.0, 0.8])
def test_affine_forces_match_the_solver_on_its_line(chef, kappa):
    path, mass, inertia = chef
    params = ContactForceParams(mass=mass, mu=1.0, eta=0.02, kappa=kappa)
    samples = pivot_path_samples(path, np.linspace(0.0, path.duration, 61), inertia=inertia)
    lines = squeeze_lines(params, samples)
    np.testing.assert_allclose(np.einsum("ij,ij->i", lines.b[:, 1:4], lines.n1), 1.0, atol=1e-12)
    for i in range(len(samples)):
        sol = solve_contact_forces(
            params, r0=samples.r0[i], r1=samples.r1[i], r2=samples.r2[i], n1=samples.n1[i],
            n2=samples.n2[i], Q=samples.Q[i], omega=samples.omega[i],
            omega_dot=samples.omega_dot[i], relative_spin=float(samples.relative_spin[i]),
        )
        for lam in (sol.lam, sol.lam - 2.0, sol.lam + 5.0):
            x = sol.f_star + lam * sol.f_hat
            squeeze = float(x[1:4] @ samples.n1[i])
            np.testing.assert_allclose(lines.forces(squeeze)[i], x, rtol=0, atol=1e-9)


def test_quasi_static_f0_is_the_moment_balance_about_l(chef):
    path, mass, inertia = chef
    eta = 0.02
    slow = path.retimed(1e3)  # omega ~ 1e-3 rad/s: dynamic terms ~ 1e-6 of gravity
    t = np.linspace(slow.t1, slow.duration, 41)
    samples = pivot_path_samples(slow, t, inertia=inertia)
    lines = squeeze_lines(ContactForceParams(mass=mass, mu=1.0, eta=eta), samples)
    s = slow.sample_many(t)
    u = samples.n2
    z = np.array([0.0, 0.0, 1.0])
    lever = np.abs(np.einsum("ij,ij->i", np.cross(s.p0 - s.p1, z), u))  # L0 [m]
    tau_g = mass * 9.81 * np.abs(np.einsum("ij,ij->i", np.cross(s.c - s.p1, z), u))  # [N m]
    for squeeze in (0.0, 1.0, 3.0):
        f0 = lines.forces(squeeze)[:, 0]
        np.testing.assert_allclose(f0, (tau_g - 2.0 * eta * squeeze) / lever, rtol=0, atol=1e-5)
        # With l horizontal the index finger squeezes exactly as hard as the thumb.
        index = np.einsum("ij,ij->i", lines.forces(squeeze)[:, 4:7], lines.n2)
        np.testing.assert_allclose(index, squeeze, rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- trends


def test_window_shrinks_as_eta_grows(chef):
    windows = [window(chef, 2.0, eta) for eta in (0.002, 0.005, 0.01, 0.015, 0.02, 0.03)]
    f_min = [w.f_min for w in windows]
    f_max = [w.f_max for w in windows]
    assert all(b < a for a, b in zip(f_max, f_max[1:]))  # the board bound goes as 1/eta
    assert all(b > a for a, b in zip(f_min, f_min[1:]))
    assert windows[0].feasible and not windows[-1].feasible


def test_window_widens_as_mu_grows(chef):
    windows = [window(chef, mu, 0.005) for mu in (0.5, 1.0, 2.0, 4.0)]
    assert all(b.f_min < a.f_min for a, b in zip(windows, windows[1:]))
    # The board bound does not involve friction at all: mu enters none of its arithmetic (it
    # bounds the cone, not the solved system), so the very same operations give the same bits.
    assert all(w.f_max_f0 == windows[0].f_max_f0 for w in windows)
    assert all(w.feasible for w in windows)


# --------------------------------------------------------------------------- the chef knife


def test_board_bound_is_a_torque_limit(chef):
    """eta F_max_f0 is one number for every eta and mu: the paper's 2 eta F < tau_g is a limit
    on the torsion moment, and the board margin does not depend on eta or mu either. The
    simulated upper bounds of docs/window_validation.md are read as a margin on this bound."""
    windows = [window(chef, mu, eta) for mu in (0.5, 2.0) for eta in (0.001, 0.02, 0.1)]
    torque = windows[0].f_max_f0 * 0.001
    assert torque > 0.0
    for w, eta in zip(windows, (0.001, 0.02, 0.1) * 2):
        assert w.f_max_f0 * eta == pytest.approx(torque, rel=1e-12)
        # The margin is the quasi-static f0 at F = 0, tau_g / L0, whatever eta is: one number in
        # exact arithmetic, but eta enters the solved system, so the BLAS kernels' rounding may
        # move it (by 1 ulp measured under the Haswell, Sandybridge and Prescott kernels, none
        # under SkylakeX). The binding sample is one and the same.
        np.testing.assert_array_max_ulp(w.f0_margin, windows[0].f0_margin, maxulp=4)
        assert w.t_f0 == windows[0].t_f0


def test_chef_window_at_small_torsion_agrees_with_the_experiment(chef):
    """Sanity check against an independent experiment (pivot_findings.md, MuJoCo, mu = 1,
    eta = 0.005, a 0.176 kg chef-like knife): it pivoted for F = 3-12 N and f0 reached 0 at
    16 N (model there: F < 15.7 N). This knife is heavier near the handle, so expect the same
    range, not the same numbers."""
    w = window(chef, 1.0, 0.005)
    bare = window(chef, 1.0, 0.005, f0_margin=0.0)
    assert w.feasible and w.reason == ""
    assert 10.0 <= bare.f_max <= 20.0
    assert w.upper_limit == "f0" and w.f_max < bare.f_max  # the margin only lowers F_max
    assert w.f_min == max(w.f_min_cone, w.f_min_creep)


def test_chef_window_is_empty_at_large_torsion(chef):
    w = window(chef, 1.0, 0.05)  # findings: no F worked
    assert not w.feasible
    assert f"F <= {w.f_max_f0:.3g} N" in w.reason and "bound" in w.reason
    assert not w.contains(w.f_max_f0 / 2.0)


def test_paper_predicts_a_pivot_the_coupled_contact_cannot_do(chef):
    w = window(chef, 1.0, 0.02)  # findings: the paper's model says yes, MuJoCo no
    assert w.paper_feasible and not w.feasible
    assert w.lower_limit == "creep" and "creep" in w.reason
    assert w.paper_f_min == w.f_min_cone and w.paper_f_max == w.f_max_f0


def test_f0_too_small_whatever_the_squeeze(chef):
    w = window(chef, 1.0, 0.005, f0_margin=5.0)  # more than the knife weighs
    assert not w.feasible and w.f_max_f0 == -math.inf
    assert "whatever the squeeze" in w.reason


# --------------------------------------------------------------------------- creep


def test_creep_bound_is_the_root_of_the_creep(chef):
    path, mass, inertia = chef
    params = ContactForceParams(mass=mass, mu=1.0, eta=0.005)
    w = window(chef, 1.0, 0.005)
    assert w.lower_limit == "creep"

    def creep(f: float, gain: float = DEFAULT_CREEP_GAIN) -> float:
        return predicted_creep(params, path, f, inertia=inertia, creep_gain=gain, samples=N)

    assert creep(w.f_min_creep) == pytest.approx(EDGE, rel=1e-9)
    assert w.creep_at_fmin_m == pytest.approx(EDGE, rel=1e-9)
    assert creep(0.99 * w.f_min_creep) > EDGE > creep(1.01 * w.f_min_creep)
    assert creep(3.0, gain=2.0 * DEFAULT_CREEP_GAIN) == pytest.approx(2.0 * creep(3.0), rel=1e-12)


def test_creep_matches_the_small_load_formula(chef):
    """k_c eta integral f_t / (mu^2 f_n) dpsi, from the solver's forces, within the s^2 term."""
    path, mass, inertia = chef
    mu, eta, gain, squeeze = 1.0, 0.005, 1.5, 4.0
    params = ContactForceParams(mass=mass, mu=mu, eta=eta)
    t = np.linspace(path.t1, path.duration, N)
    samples = pivot_path_samples(path, t, inertia=inertia)
    psi = PSI * quintic_array((t - path.t1) / path.t12)[0]
    worst, s_min, s_max = 0.0, math.inf, 0.0
    for pad in ("thumb", "index"):
        ratio = np.empty(N)
        for i in range(N):
            sol = solve_contact_forces(
                params, r0=samples.r0[i], r1=samples.r1[i], r2=samples.r2[i],
                n1=samples.n1[i], n2=samples.n2[i], Q=samples.Q[i], omega=samples.omega[i],
                omega_dot=samples.omega_dot[i], relative_spin=float(samples.relative_spin[i]),
            )
            lam = (squeeze - sol.f_star[1:4] @ samples.n1[i]) / (sol.f_hat[1:4] @ samples.n1[i])
            x = sol.f_star + lam * sol.f_hat
            f, n = (x[1:4], samples.n1[i]) if pad == "thumb" else (x[4:7], samples.n2[i])
            ratio[i] = np.linalg.norm(f - (f @ n) * n) / (f @ n)
        s_min, s_max = min(s_min, float(ratio.min()) / mu), max(s_max, float(ratio.max()) / mu)
        integral = float(np.sum(0.5 * (ratio[1:] + ratio[:-1]) * np.diff(psi)))
        worst = max(worst, gain * eta / mu**2 * integral)
    got = predicted_creep(params, path, squeeze, inertia=inertia, creep_gain=gain, samples=N)
    # s / sqrt(1 - s^2) = s (1 + s^2/2 + 3 s^4/8 + ...), and s is about 0.15 here
    assert worst * (1.0 + 0.5 * s_min**2) < got < worst * (1.0 + s_max**2)


def test_creep_is_convex_in_inverse_squeeze(chef):
    """The window search relies on it (see `Creep`)."""
    path, mass, inertia = chef
    params = ContactForceParams(mass=mass, mu=1.0, eta=0.02)
    y = np.linspace(0.05, 1.0, 20)  # F from 1 N to 20 N
    c = np.array([predicted_creep(params, path, 1.0 / v, inertia=inertia, samples=40) for v in y])
    assert np.all(np.diff(c, 2) >= -1e-12 * c.max())


# --------------------------------------------------------------------------- API


def test_contains_and_choose_squeeze(chef):
    w = window(chef, 1.0, 0.005)
    f = choose_squeeze(w)
    assert f == pytest.approx(math.sqrt(w.f_min * w.f_max), rel=1e-15)
    assert w.contains(f) and w.contains(w.f_min) and w.contains(w.f_max)
    assert not w.contains(0.999 * w.f_min) and not w.contains(1.001 * w.f_max)
    assert not w.contains(math.nan)


def test_choose_squeeze_refuses_an_empty_window(chef):
    w = window(chef, 1.0, 0.05)
    with pytest.raises(SqueezeWindowError, match="No squeeze works") as err:
        choose_squeeze(w)
    assert isinstance(err.value, KnifegripError) and w.reason in str(err.value)
    assert not w.contains(w.f_min) and not w.contains(0.5 * w.f_max_f0)


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(edge_margin=0.0), "edge_margin"),
        (dict(creep_gain=-1.0), "creep_gain"),
        (dict(f0_margin=math.nan), "f0_margin"),
        (dict(samples=2), "samples"),
        (dict(inertia=np.eye(2)), "inertia"),
    ],
)
def test_bad_arguments_raise_naming_them(chef, kw, name):
    path, mass, inertia = chef
    args = dict(inertia=inertia, edge_margin=EDGE, samples=N)
    args.update(kw)
    with pytest.raises(ParameterError, match=name):
        squeeze_window(ContactForceParams(mass=mass, mu=1.0, eta=0.005), path, **args)


# --------------------------------------------------------------------------- an extra upper bound


def test_an_upper_bound_below_f_max_narrows_the_window_and_is_named(chef):
    w = window(chef, 1.0, 0.005)
    assert w.feasible
    cap = 0.5 * (w.f_min + w.f_max)
    narrowed = with_upper_bound(w, cap, "strength", "the index's motor is at 80 % of its range")
    assert narrowed.f_max == cap and narrowed.f_min == w.f_min
    assert narrowed.feasible and narrowed.upper_limit == "strength" and narrowed.reason == ""
    assert choose_squeeze(narrowed) == pytest.approx(math.sqrt(w.f_min * cap), rel=1e-15)
    assert with_upper_bound(w, 2 * w.f_max, "strength", "-") is w  # above f_max: nothing changes


def test_an_upper_bound_below_f_min_closes_the_window_with_its_reason(chef):
    w = window(chef, 1.0, 0.005)
    closed = with_upper_bound(w, 0.5 * w.f_min, "strength", "the index's motor is at 80 % of its range")
    assert not closed.feasible and not closed.contains(0.5 * (closed.f_min + w.f_max))
    assert closed.reason.endswith("the index's motor is at 80 % of its range.")
    assert f"F <= {0.5 * w.f_min:.3g} N" in closed.reason
    with pytest.raises(SqueezeWindowError, match="motor"):
        choose_squeeze(closed)
