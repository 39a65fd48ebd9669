"""Soft-finger contact model of the hand-knife contacts (Xue & Jia, II-C and footnote 6).

Every hand-knife contact is a MuJoCo ``condim=4`` contact: a normal force, tangential friction
bounded by mu * f_n and a torsional moment about the normal bounded by eta * f_n (eta in metres,
the paper's "torsional torque coefficient"). The knife's geoms carry priority 1, so their
friction, condim, solref and solimp set every contact with the hand (priority 0); the cutting
board carries priority 2 and sets the knife-board contacts.

MuJoCo friction is a soft constraint. For a flat ``solimp`` (d constant) and w the summed
translational ``body_invweight0`` of the two bodies [1/kg], a contact below its limit slips
viscously with the coefficients of :func:`torsional_slip_damping` / :func:`sliding_slip_damping`

    k_torsion = 2 * impratio / (timeconst * (1 - d) * w) * (eta / mu)**2   [N m s/rad]
    k_sliding = 2 * impratio / (timeconst * (1 - d) * w)                   [N s/m]

and the transmitted load is min(k * slip, limit). It rests at :func:`rest_penetration`, and
while slipping it rises by :func:`slip_dilation` (it may lift off a position-held finger).
The defaults keep k large and the dilation well below the rest penetration over the paper's
(mu, eta) range; measurements in docs/contact_model.md, tests/test_soft_finger_contract.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco

from knifegrip.errors import ParameterError

Cone = Literal["elliptic", "pyramidal"]
Solver = Literal["newton", "cg", "pgs"]
Integrator = Literal["euler", "implicitfast", "implicit", "rk4"]
Jacobian = Literal["dense", "sparse", "auto"]

HAND_PRIORITY = 0
"""Priority of the Shadow Hand geoms (the model's own value)."""
KNIFE_PRIORITY = 1
"""Knife geoms outrank the hand: they set every hand-knife contact."""
BOARD_PRIORITY = 2
"""The board outranks the knife: it sets every knife-board contact."""

SOFT_FINGER_CONDIM = 4
"""Normal + 2 tangential + torsional friction (MuJoCo's soft-finger contact)."""
BOARD_CONDIM = 3
"""Normal + 2 tangential: the tip contact exerts no moment (a point contact, paper II-C)."""

_CONES: dict[str, mujoco.mjtCone] = {
    "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
    "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
}
_SOLVERS: dict[str, mujoco.mjtSolver] = {
    "newton": mujoco.mjtSolver.mjSOL_NEWTON,
    "cg": mujoco.mjtSolver.mjSOL_CG,
    "pgs": mujoco.mjtSolver.mjSOL_PGS,
}
_INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
_JACOBIANS: dict[str, mujoco.mjtJacobian] = {
    "dense": mujoco.mjtJacobian.mjJAC_DENSE,
    "sparse": mujoco.mjtJacobian.mjJAC_SPARSE,
    "auto": mujoco.mjtJacobian.mjJAC_AUTO,
}


@dataclass(frozen=True)
class ContactSettings:
    """Friction coefficients of the scene and the solver choices that make them limits.

    Attributes:
        mu: Knife-finger sliding friction coefficient [-]; the paper uses [0.5, 2].
        eta: Knife-finger torsional coefficient [m]: torque limit eta * f_n; paper [0.005, 0.05].
        mu_board: Knife-board sliding friction coefficient [-]; the paper uses [0, 0.1].
        cone: Friction cone; "elliptic" is the one that meets the soft-finger contract.
        impratio: Friction-to-normal impedance ratio [-] (elliptic cones only).
        solref: Contact (timeconst [s], dampratio [-]), standard (positive) format.
        solimp: Contact impedance (d0, d_width, width [m], midpoint, power).
        noslip_iterations: Post-solve hard-friction passes (0 = off).
        solver: Constraint solver.
        iterations: Maximum main-solver iterations.
        tolerance: Main-solver tolerance [-].
        ls_iterations: Maximum line-search iterations per solver iteration.
        ls_tolerance: Line-search tolerance, relative to ``tolerance`` [-].
        warmstart: Start the solver from the previous step's accelerations.
        jacobian: Constraint Jacobian storage ("auto": dense below 60 dofs, as MuJoCo).
        multiccd: Several contact points per convex pair (capsule/box/mesh against a mesh);
            off: one point per pair.
        integrator: Time integrator.
        timestep: Physics step [s]; the paper's 2 ms.

    Raises:
        ParameterError: a field out of range (the message names the field).
    """

    mu: float = 1.0
    eta: float = 0.005
    mu_board: float = 0.05
    # Elliptic: an exact torsion + sliding limit (f_t/mu)^2 + (tau/eta)^2 <= f_n^2; the paper's
    # pyramidal cone gave 80-86 % of eta*f_n at 0.2 rad/s here and lost contacts when sliding.
    cone: Cone = "elliptic"
    # Friction rows 3000x harder than the normal row: torsion rows are softer by (mu/eta)^2,
    # up to 1.6e5 at eta/mu = 0.0025, and only this factor stiffens them without lifting.
    # Lower is cheaper (fewer Newton iterations) but creeps more, as 1/impratio, and the
    # handle then slides onto the palm where the grasp expects a gap (docs/contact_model.md,
    # the frontier).
    impratio: float = 3000.0
    # 5 ms, critically damped: rest penetration ~ timeconst and slip dilation 2*timeconst*slip;
    # a comfortable step above MuJoCo's 2-step floor (4 ms).
    solref: tuple[float, float] = (0.005, 1.0)
    # Flat d = 0.7: soft enough that a slipping contact does not lift off a position-held
    # finger (above 3 N), and no d(penetration) slope (d rising with depth gave stick-slip).
    solimp: tuple[float, float, float, float, float] = (0.7, 0.7, 0.001, 0.5, 2.0)
    # Off: unnecessary with the above; on MuJoCo's default contact it fixed torsion but not
    # lift-off in sliding, and it needs the dual solver's dense matrices every step.
    noslip_iterations: int = 0
    # Newton: exact and quadratically converging on the stiff (small-R) friction rows.
    solver: Solver = "newton"
    # Headroom: the rig and the stack needed at most 8 Newton iterations per step.
    iterations: int = 50
    # MuJoCo default; 1e-10 and 1e-14 changed no measured ratio.
    tolerance: float = 1e-8
    # MuJoCo's defaults: 10 line-search iterations lost the sliding contract (mu = 2) and the
    # pivot, ls_tolerance 0.1 saved nothing, no warm start tripled the iterations.
    ls_iterations: int = 50
    ls_tolerance: float = 0.01
    warmstart: bool = True
    # The same problem in sparse storage: a contact couples the knife's 6 dofs with one finger
    # chain and the arm, and the elliptic cones' per-iteration Hessian updates, half of a
    # dense step's instructions, are cheap on the sparse factor. MuJoCo's "auto" is dense
    # below 60 dofs (the scene has 36).
    jacobian: Jacobian = "sparse"
    # One contact per capsule/box-mesh pair: multi-point CCD re-ran the penetration search
    # four times per touching pair and added ~6 contacts to the wrapped hand (13 -> 7.4 a
    # step) that neither the contract (fingertip pads) nor the episode needed.
    multiccd: bool = False
    # Joint damping and servo gains are implicit, so stiff finger servos stay stable at 2 ms.
    integrator: Integrator = "implicitfast"
    # The paper's step (footnote 6), also the 2 ms control period.
    timestep: float = 0.002

    def __post_init__(self) -> None:
        # Store sequences as float tuples so the settings stay hashable and comparable.
        object.__setattr__(self, "solref", _float_tuple("solref", self.solref, 2))
        object.__setattr__(self, "solimp", _float_tuple("solimp", self.solimp, 5))
        _check_range("mu", self.mu, 0.0, 5.0, low_open=True)
        _check_range("eta", self.eta, 0.0, 0.1)
        _check_range("mu_board", self.mu_board, 0.0, 1.0)
        _check_choice("cone", self.cone, _CONES)
        _check_range("impratio", self.impratio, 1.0, 1e4)
        _check_choice("solver", self.solver, _SOLVERS)
        _check_choice("integrator", self.integrator, _INTEGRATORS)
        _check_range("timestep", self.timestep, 0.0, 0.01, low_open=True)
        _check_solref(self.solref, self.timestep)
        _check_solimp(self.solimp)
        _check_int("noslip_iterations", self.noslip_iterations, 0, 1000)
        _check_int("iterations", self.iterations, 1, 10000)
        _check_range("tolerance", self.tolerance, 0.0, 1e-2)
        _check_int("ls_iterations", self.ls_iterations, 1, 1000)
        _check_range("ls_tolerance", self.ls_tolerance, 0.0, 1.0, low_open=True)
        _check_bool("warmstart", self.warmstart)
        _check_choice("jacobian", self.jacobian, _JACOBIANS)
        _check_bool("multiccd", self.multiccd)


def apply_physics_options(spec: mujoco.MjSpec, settings: ContactSettings) -> None:
    """Write the global solver options of ``settings`` into ``spec.option``."""
    option = spec.option
    option.timestep = settings.timestep
    option.cone = _CONES[settings.cone]
    option.impratio = settings.impratio
    option.noslip_iterations = settings.noslip_iterations
    option.solver = _SOLVERS[settings.solver]
    option.iterations = settings.iterations
    option.tolerance = settings.tolerance
    option.ls_iterations = settings.ls_iterations
    option.ls_tolerance = settings.ls_tolerance
    option.jacobian = _JACOBIANS[settings.jacobian]
    option.integrator = _INTEGRATORS[settings.integrator]
    flags = {mujoco.mjtDisableBit.mjDSBL_WARMSTART: not settings.warmstart,
             mujoco.mjtDisableBit.mjDSBL_MULTICCD: not settings.multiccd}
    for bit, disabled in flags.items():
        option.disableflags = (option.disableflags | int(bit)) if disabled else (option.disableflags & ~int(bit))


def configure_knife_geom(geom: mujoco.MjsGeom, settings: ContactSettings) -> None:
    """Make ``geom`` (part of the knife) set the soft-finger parameters of its hand contacts."""
    geom.priority = KNIFE_PRIORITY
    geom.condim = SOFT_FINGER_CONDIM
    geom.friction = [settings.mu, settings.eta, 0.0]  # rolling friction: none in the paper
    geom.solref = list(settings.solref)
    geom.solimp = list(settings.solimp)


def configure_board_geom(geom: mujoco.MjsGeom, settings: ContactSettings) -> None:
    """Make ``geom`` (the cutting board) set the parameters of its contacts with the knife.

    mu_board = 0 gives a frictionless (condim 1) contact: MuJoCo would otherwise clamp the
    coefficient to 1e-5 and still build two friction rows.
    """
    geom.priority = BOARD_PRIORITY
    geom.condim = BOARD_CONDIM if settings.mu_board > 0.0 else 1
    geom.friction = [settings.mu_board, 0.0, 0.0]
    geom.solref = list(settings.solref)
    geom.solimp = list(settings.solimp)


def contact_inv_weight(model: mujoco.MjModel, geom1: int, geom2: int) -> float:
    """Summed translational inverse weight of the bodies of two geoms [1/kg]."""
    bodies = (model.geom_bodyid[geom1], model.geom_bodyid[geom2])
    return float(sum(model.body_invweight0[b, 0] for b in bodies))


def sliding_slip_damping(settings: ContactSettings, inv_weight: float) -> float:
    """Viscous coefficient of a hand-knife contact below its sliding limit [N s/m].

    Exact for a flat ``solimp`` (d0 == d_width); otherwise evaluated at d = d0 (no penetration).

    Args:
        settings: The contact settings.
        inv_weight: :func:`contact_inv_weight` of the contact [1/kg].

    Raises:
        ParameterError: ``inv_weight`` not a positive number.
    """
    _check_positive("inv_weight", inv_weight)
    d0, d_width = settings.solimp[0], settings.solimp[1]
    damping = 2.0 / (d_width * _timeconst(settings))  # MuJoCo's B [1/s]
    return damping * settings.impratio * d0 / ((1.0 - d0) * inv_weight)


def torsional_slip_damping(settings: ContactSettings, inv_weight: float) -> float:
    """Viscous coefficient of a hand-knife contact below its torsional limit [N m s/rad].

    Raises:
        ParameterError: ``inv_weight`` not a positive number.
    """
    return sliding_slip_damping(settings, inv_weight) * (settings.eta / settings.mu) ** 2


def rest_penetration(settings: ContactSettings, normal_force: float, inv_weight: float) -> float:
    """Steady penetration of a contact carrying ``normal_force`` [N] while it sticks [m].

    Exact for a flat ``solimp``; otherwise evaluated at d = d0.

    Args:
        settings: The contact settings.
        normal_force: Normal force of the contact [N].
        inv_weight: :func:`contact_inv_weight` of the contact [1/kg].

    Raises:
        ParameterError: ``normal_force`` negative or ``inv_weight`` not positive.
    """
    _check_range("normal_force", normal_force, 0.0, 1e6)
    _check_positive("inv_weight", inv_weight)
    d0, d_width = settings.solimp[0], settings.solimp[1]
    timeconst, dampratio = _timeconst(settings), settings.solref[1]
    stiffness = 1.0 / (d_width * timeconst * dampratio) ** 2  # MuJoCo's K [1/s^2]
    return normal_force * inv_weight * (1.0 - d0) / (d0 * d0 * stiffness)


def slip_dilation(settings: ContactSettings, slip_speed: float) -> float:
    """How much less a slipping contact penetrates than a sticking one [m].

    ``slip_speed`` is sqrt((mu*v)^2 + (eta*omega)^2) [m/s] for a sliding speed v [m/s] and a
    twist rate omega [rad/s]. A contact whose :func:`rest_penetration` is below this lifts off
    when it starts to slip against a position-held finger.

    Raises:
        ParameterError: ``slip_speed`` negative.
    """
    _check_range("slip_speed", slip_speed, 0.0, 1e3)
    d0, d_width = settings.solimp[0], settings.solimp[1]
    timeconst, dampratio = _timeconst(settings), settings.solref[1]
    return 2.0 * d_width * timeconst * dampratio**2 * slip_speed / d0


def coupled_slip_speed(settings: ContactSettings, load_ratio: float, twist_rate: float) -> float:
    """Sliding speed of a contact twisting at its torsional limit under a tangential load [m/s].

    The elliptic cone slips along the normal of its limit surface (maximum dissipation), so a
    contact turning at ``twist_rate`` [rad/s] with tangential load ``load_ratio`` * mu * f_n
    also slides at load_ratio / sqrt(1 - load_ratio^2) * eta * twist_rate / mu. This is the
    coupled limit of pivot_findings.md; the paper's model treats the two limits separately.

    Raises:
        ParameterError: ``load_ratio`` outside [0, 1) or ``twist_rate`` negative.
    """
    if not (isinstance(load_ratio, (int, float)) and 0.0 <= load_ratio < 1.0):
        raise ParameterError(f"load_ratio must be in [0, 1), got {load_ratio!r}.")
    _check_range("twist_rate", twist_rate, 0.0, 1e3)
    shape = load_ratio / math.sqrt(1.0 - load_ratio * load_ratio)
    return shape * settings.eta * twist_rate / settings.mu


def _timeconst(settings: ContactSettings) -> float:
    return max(settings.solref[0], 2.0 * settings.timestep)  # MuJoCo's refsafe clamp


def _check_positive(name: str, value: float) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (ok and math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} must be a positive number, got {value!r}.")


def _check_range(
    name: str, value: float, low: float, high: float, *, low_open: bool = False
) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ParameterError(f"{name} must be in {bracket}{low:g}, {high:g}], got {value!r}.")


def _check_int(name: str, value: int, low: int, high: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise ParameterError(f"{name} must be an integer in [{low}, {high}], got {value!r}.")


def _check_bool(name: str, value: bool) -> None:
    if not isinstance(value, bool):
        raise ParameterError(f"{name} must be True or False, got {value!r}.")


def _check_choice(name: str, value: str, choices: dict[str, object]) -> None:
    if value not in choices:
        raise ParameterError(f"{name} must be one of {', '.join(choices)}, got {value!r}.")


def _float_tuple(name: str, values: object, size: int) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        out = ()
    if len(out) != size:
        raise ParameterError(f"{name} must be {size} numbers, got {values!r}.")
    return out


def _check_solref(solref: tuple[float, float], timestep: float) -> None:
    _check_range("solref dampratio", solref[1], 0.0, 10.0, low_open=True)
    # Below 2 timesteps MuJoCo silently replaces the value (flag refsafe): refuse it instead.
    _check_range("solref timeconst", solref[0], 2.0 * timestep, 1.0)


def _check_solimp(solimp: tuple[float, float, float, float, float]) -> None:
    # MuJoCo clamps d to [0.0001, 0.9999]: refuse values it would change.
    _check_range("solimp d0", solimp[0], 1e-4, 0.9999)
    _check_range("solimp d_width", solimp[1], 1e-4, 0.9999)
    _check_range("solimp width", solimp[2], 0.0, 0.1)
    _check_range("solimp midpoint", solimp[3], 1e-4, 0.9999)
    _check_range("solimp power", solimp[4], 1.0, 10.0)
