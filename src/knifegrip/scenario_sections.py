"""The sections of a scenario: timing, arm, fingers, pivot, grasp, limits, sensing and outputs.

Each section is a strict, frozen, validated part of `knifegrip.scenario.Scenario` whose defaults
are the library's own (the simulation's dataclasses), with what the simulation takes from it
(`to_timing`, `to_config`, `to_gains`, `to_settings`, `to_limits`). Ranges the simulation checks
itself (`ArmControllerConfig`, `ContactSettings`) are asked of it (`domain_check`) rather than
repeated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields, replace
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from knifegrip.control.arm_controller import ArmControllerConfig
from knifegrip.control.finger_controller import FingerGains
from knifegrip.control.sensor_models import BOUNDS, SensorModelSettings
from knifegrip.errors import ParameterError
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.pivot_settings import Knowledge, PivotSettings, PivotTiming
from knifegrip.report.grasp_report import GraspLimits
from knifegrip.report.pivot_report import PivotLimits
from knifegrip.report.render import DEFAULT_CAMERA
from knifegrip.world.scene import Camera

_TIMING, _FINGERS, _ARM = PivotTiming(), FingerGains(), ArmControllerConfig()
_PIVOT, _LIMITS = PivotSettings(), PivotLimits()
_GRASP, _GRASP_LIMITS = GraspSettings(), GraspLimits()
_SENSING = SensorModelSettings()

Positive = Annotated[float, Field(gt=0)]
Seconds = Annotated[float, Field(gt=0, le=60.0)]
NonNegative = Annotated[float, Field(ge=0)]
Gains6 = Annotated[tuple[float, float, float, float, float, float], Field(strict=False)]
"""Six gains (3 position, 3 orientation); a TOML array is accepted for the tuple."""


class KeyedError(ValueError):
    """A domain check's failure that belongs to a named key (not the section as a whole)."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key


def domain_check(build: Callable[[], object], key: str | None = None, keys: tuple[str, ...] = ()) -> None:
    """Run one of the simulation's own checks; its ParameterError becomes a validation error of
    `key`, or of the one of `keys` its message starts with."""
    try:
        build()
    except ParameterError as err:
        message = str(err).rstrip(".")
        key = key or next((k for k in keys if message.split(" ", 1)[0] == k), None)
        raise (KeyedError(key, message) if key else ValueError(message)) from None


class Section(BaseModel):
    """Strict, frozen, no unknown keys, no NaN or infinity."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)


class TimingScenario(Section):
    """Durations of the phase-1 phases [s] (`PivotTiming`)."""

    settle: Seconds = _TIMING.settle
    approach: Seconds = _TIMING.approach
    descend: Seconds = _TIMING.descend
    close: Seconds = _TIMING.close
    preload: Seconds = _TIMING.preload
    t01: Seconds = _TIMING.t01
    t12: Seconds = _TIMING.t12
    hold: Seconds = _TIMING.hold

    def to_timing(self) -> PivotTiming:
        return PivotTiming(**self.model_dump())


class ArmScenario(Section):
    """Gains of the task-space arm controller (`ArmControllerConfig`, paper II-F)."""

    kp: Gains6 = _ARM.kp
    """K_a,p diagonal [1/s²]."""
    kd: Gains6 = _ARM.kd
    """K_a,d diagonal [1/s]."""
    ki: Gains6 = _ARM.ki
    """K_a,i diagonal [1/s³]."""
    load: Literal["sensor", "model", "none"] = _ARM.load
    pinv_damping: float = _ARM.pinv_damping
    """Damped least-squares λ [m or rad]."""
    integral_limit: float = _ARM.integral_limit
    """Anti-windup bound [m s or rad s]."""

    @model_validator(mode="after")
    def _arm_accepts(self) -> ArmScenario:
        domain_check(self.to_config, keys=tuple(type(self).model_fields))
        return self

    def to_config(self) -> ArmControllerConfig:
        return ArmControllerConfig(**self.model_dump())


class FingerScenario(Section):
    """Fingertip gains of the hybrid finger controller (`FingerGains`, paper II-G)."""

    kp: NonNegative = _FINGERS.kp
    """Position stiffness [N/m]."""
    kd: NonNegative = _FINGERS.kd
    """Damping of a free fingertip [N s/m]."""
    kd_holding: NonNegative = _FINGERS.kd_holding
    """Damping once the knife is held (pivot, hold) [N s/m]."""
    ki: NonNegative = _FINGERS.ki
    """Integral gain [N/(m s)]."""
    force_kp: NonNegative = _FINGERS.force_kp
    """Thumb normal-force proportional gain [-]."""
    force_ki: NonNegative = _FINGERS.force_ki
    """Thumb normal-force integral gain [1/s]."""
    force_kd: NonNegative = _FINGERS.force_kd
    """Thumb damping along its normal [N s/m]."""
    integral_limit: Positive = _FINGERS.integral_limit
    """Bound on ∫e dt [m s]."""
    force_integral_limit: Positive = _FINGERS.force_integral_limit
    """Bound on ∫(F_d − F) dt [N s]."""

    def to_gains(self) -> FingerGains:
        return FingerGains(**self.model_dump())


class PivotScenario(Section):
    """The pivot's geometry and force margin (`PivotSettings`; the pinch family's order is the
    scenario's `PINCH_ORDER`)."""

    phi_deg: Annotated[float, Field(gt=0, lt=90)] = _PIVOT.phi_deg
    """Tilt φ from K0 to K1 [deg] (paper II-A)."""
    psi_overshoot_deg: Annotated[float, Field(ge=0, le=20)] = _PIVOT.psi_overshoot_deg
    """How far past the handle's first touch of the hand the path is planned [deg]."""
    behind_heel_fraction: Annotated[float, Field(gt=0, lt=1)] | None = _PIVOT.behind_heel_fraction
    """Where the pinch crosses the handle, as a fraction of its length behind the heel; unset: searched."""
    kappa: Annotated[float, Field(gt=0, le=1)] = _PIVOT.kappa
    """Friction margin of the desired forces, μ_eff = κ μ [-]."""
    steer_kp: Annotated[float, Field(ge=0, le=1)] = _PIVOT.steer_kp
    """Proportional gain of the fingertips' steering of the held points of the knife [m/m]."""
    steer_ki_per_newton: Annotated[float, Field(ge=0, le=20)] = _PIVOT.steer_ki_per_newton
    """Integral gain of that steering per newton of squeeze [1/(N s)]."""
    steer_ki_min: Annotated[float, Field(ge=0, le=50)] = _PIVOT.steer_ki_min
    """Least integral gain of that steering [1/s]."""
    seat_deg: Annotated[float, Field(ge=0, le=5)] = _PIVOT.seat_deg
    """How much further the pivot turns after the hand first feels the handle, before it freezes [deg]."""
    pinch_family: Literal["auto", "search", "palm", "fingers"] = "auto"
    """How the pinch is found: one fixed family (`knifegrip.planning.grasp_plan.PINCH_FAMILIES`),
    the pivot ending on the palm or its little-finger edge ("palm") or under the proximal
    phalanges of fingers 3-5 ("fingers"); searched for the most margin of both phases
    ("search", `knifegrip.planning.pinch_search`); or "palm", else "fingers", else searched
    where no fixed pinch fits ("auto")."""


class GraspScenario(Section):
    """Phase 2's main settings (`GraspSettings`; the rest keep its defaults). The library's
    "unset" choices (the pivot's squeeze in the wrap, the lift's press in the tighten) are left
    out: TOML has no null, so a file could not say them."""

    wrap_speed: Annotated[float, Field(gt=0, le=3)] = _GRASP.wrap.speed
    """Closing speed of fingers 3-5 in the wrap [rad/s]."""
    wrap_squeeze_N: Annotated[float, Field(gt=0, le=40)] = _GRASP.wrap_squeeze
    """Thumb normal force from the start of the wrap on [N]."""
    cage_margin_deg: Annotated[float, Field(ge=0, le=40)] = _GRASP.cage_margin_deg
    """How far below atan μ the cage brings ξ [deg]."""
    try_release: bool = _GRASP.try_release
    """Try the paper's release of thumb and index (III-C) from a saved state, undone unless it
    ends in a power grasp (a what-if that rewinds the simulation; off by default)."""
    power_route: bool = _GRASP.power_route
    """After a release that holds, reorient the palm and enclose with thumb and index (III-C)."""
    reorient_hold_tips: bool = _GRASP.reorient_hold_tips
    """In the reorient, fingers 3-5 hold their tips in place (False: they follow the palm)."""
    seat: bool = _GRASP.seat
    """When the tightened grasp is not a power grasp, seat the palm on the handle and close again
    the fingers of 3-5 that lost it (phases palm_seat, rewrap)."""
    tighten_wrap_torque_Nm: Annotated[float, Field(ge=0, le=1)] = _GRASP.tighten_wrap_torque
    """Press of the wrapped joints in the tighten, on the board [N m]."""
    lift_squeeze_N: Annotated[float, Field(gt=0, le=40)] = _GRASP.lift_squeeze
    """Thumb normal force for the lift and after [N]."""
    lift_wrap_torque_Nm: Annotated[float, Field(ge=0, le=1)] = _GRASP.lift_wrap_torque
    """Press of the wrapped joints from the lift on [N m]."""
    lift_height_m: Annotated[float, Field(gt=0, le=0.4)] = _GRASP.lift_height
    lift_duration: Seconds = _GRASP.lift_duration
    present_duration: Seconds = _GRASP.present_duration
    hold: Seconds = _GRASP.hold
    """Stillness in the cutting-ready pose before the hold drift is measured [s]."""
    hold_stiffness_Nm_per_rad: Annotated[float, Field(gt=0, le=100)] = _GRASP.hold_stiffness
    """Stiffness the pressed joints of fingers 3-5 hold their posture with from the hold on
    [N m/rad] (2: the wrap's own)."""

    def to_settings(self) -> GraspSettings:
        return replace(_GRASP, wrap=replace(_GRASP.wrap, speed=self.wrap_speed), wrap_squeeze=self.wrap_squeeze_N,
                       cage_margin_deg=self.cage_margin_deg, try_release=self.try_release,
                       power_route=self.power_route, reorient_hold_tips=self.reorient_hold_tips, seat=self.seat,
                       tighten_wrap_torque=self.tighten_wrap_torque_Nm,
                       lift_squeeze=self.lift_squeeze_N, lift_wrap_torque=self.lift_wrap_torque_Nm,
                       lift_height=self.lift_height_m, lift_duration=self.lift_duration,
                       present_duration=self.present_duration, hold=self.hold,
                       hold_stiffness=self.hold_stiffness_Nm_per_rad)


class KnowledgeScenario(Section):
    """What the strategy assumes of the knife and its contacts (`Knowledge`): the planner and the
    controllers use these numbers, the simulation keeps the scenario's `mu`, `eta` and the knife
    file's mass. Unset: the truth."""

    mu: Annotated[float, Field(gt=0, le=5.0)] | None = None
    """Assumed knife-finger friction coefficient [-]; unset: the scenario's `mu`."""
    eta: Annotated[float, Field(ge=0, le=0.1)] | None = None
    """Assumed torsional friction coefficient [m]; unset: the scenario's `eta`."""
    mass_error: Annotated[float, Field(ge=-0.5, le=1.0)] = 0.0
    """Relative error of the assumed mass and inertia [-] (0.1: 10 % heavier than the knife file)."""

    def to_knowledge(self) -> Knowledge:
        return Knowledge(**self.model_dump())


class LimitsScenario(Section):
    """The invariants the judges check: phase 1's (`PivotLimits`) and issue 4's criteria for
    phase 2 (`GraspLimits`)."""

    tip_slip_m: Positive = _LIMITS.tip_slip_m
    contact_loss_s: Positive = _LIMITS.contact_loss_s
    pivot_angle_error_deg: Positive = _LIMITS.pivot_angle_error_deg
    knife_motion_before_pivot_m: Positive = _LIMITS.knife_motion_before_pivot_m
    phase2_motion_m: Positive = _GRASP_LIMITS.phase2_motion_m
    """Knife motion relative to the board from the wrap to the grasp formed [m]."""
    phase2_motion_deg: Positive = _GRASP_LIMITS.phase2_motion_deg
    min_lift_m: NonNegative = _GRASP_LIMITS.min_lift_m
    """Lowest knife point above the board after the lift, at least [m]."""
    hold_drift_m: Positive = _GRASP_LIMITS.hold_drift_m
    hold_drift_deg: Positive = _GRASP_LIMITS.hold_drift_deg
    power_grasp: bool = _GRASP_LIMITS.power_grasp
    """Whether a grasp other than a power grasp fails the episode."""
    disturbance_force_weights: NonNegative = _GRASP_LIMITS.disturbance_force_weights
    """Each force limit of the disturbance test at least this many knife weights."""
    disturbance_torque_arm_m: NonNegative = _GRASP_LIMITS.disturbance_torque_arm_m
    """Each torque limit at least the knife's weight times this arm [m]."""

    def to_limits(self) -> PivotLimits:
        return PivotLimits(**{f.name: getattr(self, f.name) for f in fields(PivotLimits) if f.name in type(self).model_fields})

    def to_grasp_limits(self) -> GraspLimits:
        return GraspLimits(**{f.name: getattr(self, f.name) for f in fields(GraspLimits)})


class SensingScenario(Section):
    """The sensor models between the simulation and the controllers (`SensorModelSettings`,
    `knifegrip.control.sensor_models`: every default's source is documented there). "ideal":
    exact sensing (the other keys unused); "realistic": each channel whose switch is on is
    modelled with these numbers. Ranges are the model's own (`BOUNDS`)."""

    profile: Literal["ideal", "realistic"] = _SENSING.profile
    vision: bool = _SENSING.vision
    """Model the knife's vision (rate, latency, noise, estimated twist)."""
    ft: bool = _SENSING.ft
    """Model the F/T sensor (noise, bias, low-pass)."""
    encoders: bool = _SENSING.encoders
    """Quantise the joint encoders."""
    tactile: bool = _SENSING.tactile
    """Model the tactile sensing (threshold, noise, rate)."""
    vision_rate_hz: float = _SENSING.vision_rate_hz
    vision_latency_s: float = _SENSING.vision_latency_s
    vision_pos_noise_m: float = _SENSING.vision_pos_noise_m
    vision_rot_noise_deg: float = _SENSING.vision_rot_noise_deg
    vision_twist_cutoff_hz: float = _SENSING.vision_twist_cutoff_hz
    """0: the raw finite-difference twist."""
    vision_extrapolate: bool = _SENSING.vision_extrapolate
    """Carry the delivered pose forward to now with the estimated twist (latency compensation)."""
    vision_tracker_alpha: float = _SENSING.vision_tracker_alpha
    """Gain of an alpha-beta tracker on the delivered poses (0: none)."""
    ft_force_noise_N: float = _SENSING.ft_force_noise_N
    ft_torque_noise_Nm: float = _SENSING.ft_torque_noise_Nm
    ft_force_bias_N: float = _SENSING.ft_force_bias_N
    ft_torque_bias_Nm: float = _SENSING.ft_torque_bias_Nm
    ft_cutoff_hz: float = _SENSING.ft_cutoff_hz
    hand_encoder_step_deg: float = _SENSING.hand_encoder_step_deg
    arm_encoder_step_rad: float = _SENSING.arm_encoder_step_rad
    """0: exact."""
    tactile_threshold_N: float = _SENSING.tactile_threshold_N
    tactile_noise_rel: float = _SENSING.tactile_noise_rel
    tactile_point_noise_m: float = _SENSING.tactile_point_noise_m
    tactile_point_cutoff_hz: float = _SENSING.tactile_point_cutoff_hz
    """0: no smoothing of the felt points."""
    tactile_rate_hz: float = _SENSING.tactile_rate_hz

    @model_validator(mode="after")
    def _model_accepts(self) -> SensingScenario:
        domain_check(self.to_settings, keys=tuple(BOUNDS))
        return self

    def to_settings(self) -> SensorModelSettings:
        return SensorModelSettings(**self.model_dump())


class OutputsScenario(Section):
    """What a run writes besides report.json, timeseries.npz, scene.xml and scenario.toml.

    Only files: watching the run live (``knifegrip run --view``) is a choice of the person at
    the terminal, not part of the scenario, so a rerun from a report never opens a window."""

    video: bool = False
    """episode.mp4, 30 fps of simulated time, H.264 (`knifegrip.report.video`)."""
    camera: Camera = DEFAULT_CAMERA
    """Camera of the video, the final picture and the viewer."""
    html: bool = True
    """report.html and the picture of the final state it shows (final_grasp.png)."""
    plots: bool = True
    """The PNG plots of the time series (phase 1)."""


__all__ = [
    "ArmScenario",
    "FingerScenario",
    "GraspScenario",
    "KeyedError",
    "KnowledgeScenario",
    "LimitsScenario",
    "NonNegative",
    "OutputsScenario",
    "PivotScenario",
    "Positive",
    "Seconds",
    "Section",
    "SensingScenario",
    "TimingScenario",
    "domain_check",
]
