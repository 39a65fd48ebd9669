"""What phase 1 depends on besides the scene: its phases' durations and its settings."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from knifegrip.control.arm_controller import ArmControllerConfig
from knifegrip.control.finger_controller import FingerGains
from knifegrip.control.sensor_models import SensorModelSettings
from knifegrip.geometry import MassProperties
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.planning.pinch_plan import PinchPlanSettings

SEARCH_EXTRA_DEG = 2.5
"""How far past the planned end the pivot goes on, slowly, when the hand has not felt the handle
there [deg]: the knife creeps in the pinch, so the touch the geometry predicted at ψ can be a
degree or two later (bread, nakiri: 4 of 59 sweep runs ended untouched at ψ + 0.5°). Stops at the
touch like the pivot; the judge allows 3° from ψ, which this keeps within."""
SEARCH_DURATION = 1.5
"""Duration of that search, rest to rest [s] (≈ 1.7°/s on average)."""


@dataclass(frozen=True)
class PivotTiming:
    """Durations of the phases [s]."""

    settle: float = 0.3
    approach: float = 2.0
    descend: float = 1.0
    close: float = 0.6
    preload: float = 0.4
    preload_timeout: float = 1.0
    """Longest the preload waits past `preload` for both fingertips to feel the pinch [s]: the
    thumb pushes along its normal through a lever of only ~10 mm (its smallest singular
    direction), so at a small squeeze (paring, μ ≥ 1.6: 0.25-0.32 N) it closes the last
    0.3-1.3 mm slower than the preload ramps, and the pivot used to start with no contact."""
    t01: float = 1.0
    """K0 → K1."""
    t12: float = 3.0
    """K1 → K2."""
    hold: float = 0.3


@dataclass(frozen=True)
class Knowledge:
    """What the strategy assumes of the knife and its contacts where it cannot measure them: the
    planner and the controllers use these, the simulation the truth (the scene's μ, η and the knife
    file). None (and a mass error of 0): the truth, as the paper assumes."""

    mu: float | None = None
    """Assumed knife-finger friction coefficient [-]."""
    eta: float | None = None
    """Assumed torsional friction coefficient [m]."""
    mass_error: float = 0.0
    """Relative error of the assumed mass and inertia (the same density error everywhere: the
    centre of mass is the knife file's) [-]."""

    def believed(self, params: ContactForceParams, mass: MassProperties) -> tuple[ContactForceParams, MassProperties]:
        """The true `params` and `mass` as the strategy believes them (the same objects where it
        assumes the truth)."""
        if self.mu is not None or self.eta is not None or self.mass_error != 0.0:
            scale = 1.0 + self.mass_error
            params = replace(params, mu=params.mu if self.mu is None else self.mu,
                             eta=params.eta if self.eta is None else self.eta, mass=params.mass * scale)
        if self.mass_error != 0.0:
            mass = MassProperties(mass=mass.mass * (1.0 + self.mass_error), com=mass.com,
                                  inertia=mass.inertia * (1.0 + self.mass_error))
        return params, mass


@dataclass(frozen=True)
class PivotSettings:
    """What the phase-1 episode depends on besides the scene."""

    squeeze: float | None = None
    """Per-finger squeeze [N]; None: chosen inside the squeeze window."""
    phi_deg: float = 3.0
    corner_phi_deg: float = 8.0
    """phi of a pivot onto one corner of a square tip [deg] (measured at the defaults: nakiri
    point slip 5.0 mm at 3°, 4.6 at 5°, 4.0 at 8°; bread 2.5 mm at 3°, 1.8 at 8°)."""
    psi_overshoot_deg: float = 0.5
    """How far past the handle's first touch of the hand the path goes [deg]."""
    behind_heel_fraction: float | None = None
    pinch_families: tuple[str, ...] = ("palm", "search", "fingers")
    """How the pinch is found, in order: fixed pinch families
    (`knifegrip.planning.grasp_plan.PINCH_FAMILIES`) and "search" (the continuous search of
    `knifegrip.planning.pinch_search`), each where those before it plan no pinch
    (`knifegrip.planning.pinch_settings.PinchPlanSettings.pinch_families`); ("search",): the
    search alone."""
    plan_options: Mapping[str, Any] | None = None
    """Keywords for `plan_grasp` (one pinch family: line_in_palm, point_in_palm, posture,
    candidates, max_palm_gap, align_line) in place of `pinch_families`; None: those."""
    timing: PivotTiming = field(default_factory=PivotTiming)
    finger_gains: FingerGains = field(default_factory=FingerGains)
    arm: ArmControllerConfig = field(default_factory=ArmControllerConfig)
    sensing: SensorModelSettings = field(default_factory=SensorModelSettings)
    knowledge: Knowledge = field(default_factory=Knowledge)
    """What the strategy assumes of μ, η and the knife's mass (default: the truth)."""
    """The sensor models between the simulation and the controllers (default: ideal, exact)."""
    seed: int = 0
    """Seed of the sensor models' generator (unused by the ideal profile)."""
    kappa: float = 0.8
    """Friction margin of the desired forces (μ_eff = κ μ)."""
    steer_kp: float = 0.0
    """Proportional gain of the fingertips' steering of the held points [m/m] (0: pure integral,
    since a finger moved by the error moves the knife by about as much, a gain near 1 rings)."""
    steer_ki_per_newton: float = 1.0
    """Integral gain of the fingertips' steering of the held points, per newton of squeeze
    [1/(N s)]. The knife follows a fingertip through the contact's creep, whose stiffness grows
    with the normal force (creep rate ~ eta f_t / (mu^2 F)): a light pinch (paring, 0.45 N)
    drops the knife at a gain a heavy one needs (cleaver, 8.4 N: 8/s)."""
    steer_ki_min: float = 1.5
    """Least integral gain of the steering [1/s]."""
    cradle_fallback: bool = True
    """Fixed families only: where the level pinch's squeeze window is empty or narrower than
    `MIN_WINDOW_RATIO`, plan cradle pinches (`CRADLE_LOWERING_DEG`, both
    `knifegrip.planning.pinch_plan`) and take the widest window among them, "palm" family first;
    the level pinch (and its refusal) stays when none is wide enough."""
    seat_deg: float = 0.15
    """How much further the pivot turns after the hand first feels the handle, before it freezes
    [deg]. Frozen at the first touch (0.05 N), the handle can rest on the link with no preload
    and come off it as the knife settles in the pinch. Sweep run 138 (cleaver) and 2 of 24
    random knives ended that way. At 0.15° all three pass; the built-ins' slip changes by at most
    0.6 mm, and the sweeps went 52 → 53 of 54 (phase 1) and 16 → 17 of 18 (every phase). At 0.3°
    the bread and the cleaver lost the knife in phase 2's present. 0.3° and 0.6° with the arm's
    earlier K_d = 20 were dropped, because the slip grew past 5 mm
    (docs/decisions.md)."""

    def pinch_plan(self) -> PinchPlanSettings:
        """What the pinch plan reads of these settings (`knifegrip.planning.pinch_plan`)."""
        return PinchPlanSettings(phi_deg=self.phi_deg, corner_phi_deg=self.corner_phi_deg,
                                 psi_overshoot_deg=self.psi_overshoot_deg,
                                 behind_heel_fraction=self.behind_heel_fraction, pinch_families=self.pinch_families,
                                 plan_options=self.plan_options, t01=self.timing.t01, t12=self.timing.t12,
                                 cradle_fallback=self.cradle_fallback, window_first=self.squeeze is None)


__all__ = ["SEARCH_DURATION", "SEARCH_EXTRA_DEG", "PivotSettings", "PivotTiming"]
