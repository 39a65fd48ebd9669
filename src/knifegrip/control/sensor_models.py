"""Sensor models: what a real cell's sensors would deliver instead of the simulation's exact state.

`knifegrip.control.sensing.Sensors` reads the ideal `Reading` (exact joint state, exact contact
forces and points, the knife's true pose and twist). A `SensorModel` turns it into the sensed one,
channel by channel:

* vision: the knife's pose sampled at a camera rate, delivered a latency later, with Gaussian
  noise on position and orientation (a random rotation vector), held between deliveries; the
  twist is estimated from consecutive delivered poses (finite difference, optionally low-passed),
  never read from the simulation. The latency is not compensated by extrapolation: see
  `VISION_LATENCY_S`.
* F/T: Gaussian noise and a first-order low-pass filter (the sensor's DSP), plus a constant bias
  drawn once per episode.
* encoders: the hand's joint positions quantised at its sensors' resolution; the arm's are exact
  unless a step is given. Joint velocities are passed through (not modelled).
* tactile: per tactile geom a threshold below which nothing is felt, a relative noise on the
  force, Gaussian noise on the contact point, and a sampling rate (held between samples).

Settings are a frozen `SensorModelSettings`; profile "ideal" means no model at all (`build_model`
returns None, and the reading is today's exact one, bit for bit). Every random number comes from
one `numpy.random.Generator` seeded from the scenario's seed, so an episode is deterministic.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Literal

import numpy as np

from knifegrip.control.sensing import Reading
from knifegrip.errors import ParameterError

# -- defaults and their sources ----------------------------------------------------------------

VISION_RATE_HZ = 30.0
"""Camera frame rate [Hz]: the common rate of RGB-D cameras used for object tracking (e.g. Intel
RealSense D435 at 30 fps in its default depth mode). Assumption of a standard camera, no datasheet
of this cell's own."""
VISION_LATENCY_S = 0.040
"""Capture-to-delivery latency of a pose [s]: exposure, transfer and a pose estimator, an
assumption of the order reported for RGB-D tracking pipelines (tens of ms)."""
VISION_POS_NOISE_M = 0.001
"""Standard deviation of each coordinate of the delivered position [m]: 1 mm, an assumption of
a good marker-less tracker at ~0.5 m (RGB-D depth error at that range is of this order)."""
VISION_ROT_NOISE_DEG = 1.0
"""Standard deviation of each component of the orientation noise's rotation vector [deg]:
assumption, of the same quality as the position noise over a knife's ~0.1 m features."""
VISION_TWIST_CUTOFF_HZ = 0.0
"""Cutoff of the first-order low-pass on the estimated twist [Hz]; 0: the raw finite difference."""
VISION_TRACKER_ALPHA = 0.0
"""Position gain α of an optional alpha-beta tracker on the delivered poses (β = α²/(2 − α), the
Benedict-Bordner pair: it follows a constant velocity without lag; at α = 0.2 it passes ~0.4 of
the frames' noise); 0 (default): no tracker, each frame as measured and the twist by finite
difference of consecutive frames. Off by default: measured at α = 0.2 with noise-free frames it
lags the pivot's accelerations and fails phase 1 on all seven knives (docs/sensing.md)."""
VISION_EXTRAPOLATE = False
"""Whether the delivered pose is carried forward from its capture to the reading's time with the
estimated twist (latency compensation). The pivot turns the knife by ~25° in ~4 s, so a point
0.2 m out moves ~20 mm/s and the 40 ms latency plus the 30 Hz hold put it ~1.5 mm behind.
Measured with noise-free frames: the lag alone fails phase 1 on all seven knives and the
extrapolation with the finite-difference twist restores all seven. Off by default because with
the default noise it does harm: the finite difference of 1 mm / 1° frames at 30 Hz has ~40 mm/s
of velocity noise, ~3 mm once carried over the ~70 ms a frame is old at most (measured: the
knife moves 4.5-10 mm before the pivot instead of 2.9-8.7 mm)."""
FT_FORCE_NOISE_N = 0.1
"""Standard deviation of each force component before the filter [N]: of the order of the
resolution ATI states for mid-size F/T sensors (e.g. Mini45: 1/16 N; Gamma: 1/40 N), rounded up
for a robot flange's electrical noise. Assumption."""
FT_TORQUE_NOISE_NM = 0.005
"""Standard deviation of each torque component before the filter [N m] (as above, assumption)."""
FT_FORCE_BIAS_N = 0.2
"""Standard deviation of each force component's bias, drawn once per episode [N]: what a tare
leaves after temperature drift and the hand's cable forces; assumption, about a tenth of the
chef knife's weight."""
FT_TORQUE_BIAS_NM = 0.01
"""Standard deviation of each torque component's bias, drawn once per episode [N m]: the force
bias over a 50 mm lever. Assumption."""
FT_CUTOFF_HZ = 100.0
"""Cutoff of the F/T sensor's first-order low-pass filter [Hz]. F/T sensor DSPs (ATI's Net F/T,
Axia) offer a choice of low-pass filters from a few Hz to ~1 kHz; 100 Hz is an assumption among
them that keeps the filter's lag (1.6 ms) below a control tick at 500 Hz sampling."""
HAND_ENCODER_STEP_DEG = 0.2
"""Quantum of the hand's joint positions [deg]. The Shadow Hand measures each joint with a
Hall-effect sensor in a magnet's field, sampled by ADCs in the phalanges and palm (Shadow Robot's
documentation, "Position sensors"); 0.2° is an assumption (a 12-bit ADC over the sensor's
usable swing, after calibration), not a datasheet figure."""
ARM_ENCODER_STEP_RAD = 0.0
"""Quantum of the arm's joint positions [rad]; 0: exact. UR arms have high-resolution absolute
encoders whose quantum (< 1e-4 rad) is far below anything this task resolves, so they are exact
by default (an override can quantise them)."""
TACTILE_THRESHOLD_N = 0.05
"""Least normal force a tactile geom feels [N] (below it: no contact, no point): assumption of
the order of fingertip pressure sensors' thresholds, and the same as the pivot's touch test."""
TACTILE_NOISE_REL = 0.05
"""Standard deviation of the relative error of a felt force [-]: 5 %, assumption."""
TACTILE_POINT_NOISE_M = 0.002
"""Standard deviation of each coordinate of a felt contact point [m]: 2 mm, assumption of the
spatial resolution of a taxel array or an electrode-based fingertip."""
TACTILE_POINT_CUTOFF_HZ = 5.0
"""Cutoff of a first-order low-pass on each felt contact point while the contact lasts [Hz]
(the sensor's own smoothing of its centroid); 0: none, each sample's point as felt. The pivot
re-plans its turning line through the two pinch points the pads feel; from one raw sample, 2 mm
of point noise over a ~20 mm pinch tilts that line by degrees (measured, chef: point slip 8.1 mm,
limit 5). At 5 Hz (time constant 32 ms, the point moves on the pad by well under a millimetre
in that time) the noise left is ~0.18 of the raw; measured: slip 4.3 mm, angle error 0.0°."""
TACTILE_RATE_HZ = 500.0
"""Tactile sampling rate [Hz]: assumption that the hand's tactile data arrive with its joint data
in each frame of its bus, i.e. every 2 ms control tick."""

EPS_S = 1e-9
"""Tolerance of the sampling clocks [s]: reading times are sums of the 2 ms step."""

Profile = Literal["ideal", "realistic"]
PROFILES: tuple[str, ...] = ("ideal", "realistic")


@dataclass(frozen=True)
class SensorModelSettings:
    """A sensor-model profile and its numbers (SI units, angles in degrees).

    profile "ideal": today's exact sensing, the numbers unused. "realistic": each channel whose
    switch (`vision`, `ft`, `encoders`, `tactile`) is on is modelled with the numbers below."""

    profile: Profile = "ideal"
    vision: bool = True
    ft: bool = True
    encoders: bool = True
    tactile: bool = True
    vision_rate_hz: float = VISION_RATE_HZ
    vision_latency_s: float = VISION_LATENCY_S
    vision_pos_noise_m: float = VISION_POS_NOISE_M
    vision_rot_noise_deg: float = VISION_ROT_NOISE_DEG
    vision_twist_cutoff_hz: float = VISION_TWIST_CUTOFF_HZ
    vision_extrapolate: bool = VISION_EXTRAPOLATE
    vision_tracker_alpha: float = VISION_TRACKER_ALPHA
    ft_force_noise_N: float = FT_FORCE_NOISE_N
    ft_torque_noise_Nm: float = FT_TORQUE_NOISE_NM
    ft_force_bias_N: float = FT_FORCE_BIAS_N
    ft_torque_bias_Nm: float = FT_TORQUE_BIAS_NM
    ft_cutoff_hz: float = FT_CUTOFF_HZ
    hand_encoder_step_deg: float = HAND_ENCODER_STEP_DEG
    arm_encoder_step_rad: float = ARM_ENCODER_STEP_RAD
    tactile_threshold_N: float = TACTILE_THRESHOLD_N
    tactile_noise_rel: float = TACTILE_NOISE_REL
    tactile_point_noise_m: float = TACTILE_POINT_NOISE_M
    tactile_point_cutoff_hz: float = TACTILE_POINT_CUTOFF_HZ
    tactile_rate_hz: float = TACTILE_RATE_HZ

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ParameterError(f"profile must be one of {', '.join(PROFILES)} (got {self.profile!r}).")
        for name, (lo, hi, lo_open) in BOUNDS.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ParameterError(f"{name} must be a finite number (got {value!r}).")
            if value < lo or (lo_open and value == lo) or value > hi:
                low = f"> {lo:g}" if lo_open else f">= {lo:g}"
                raise ParameterError(f"{name} must be {low} and <= {hi:g} (got {value:g}).")

    @property
    def ideal(self) -> bool:
        return self.profile == "ideal"

    def resolved(self) -> dict[str, Any]:
        """The profile and, for "realistic", every number in use (the report's ``sensing``)."""
        if self.ideal:
            return {"profile": "ideal"}
        return asdict(self)


BOUNDS: dict[str, tuple[float, float, bool]] = {
    "vision_rate_hz": (0.0, 1000.0, True),
    "vision_latency_s": (0.0, 1.0, False),
    "vision_pos_noise_m": (0.0, 0.05, False),
    "vision_rot_noise_deg": (0.0, 30.0, False),
    "vision_twist_cutoff_hz": (0.0, 1000.0, False),
    "vision_tracker_alpha": (0.0, 1.0, False),
    "ft_force_noise_N": (0.0, 10.0, False),
    "ft_torque_noise_Nm": (0.0, 1.0, False),
    "ft_force_bias_N": (0.0, 10.0, False),
    "ft_torque_bias_Nm": (0.0, 1.0, False),
    "ft_cutoff_hz": (0.0, 5000.0, True),
    "hand_encoder_step_deg": (0.0, 5.0, False),
    "arm_encoder_step_rad": (0.0, 0.01, False),
    "tactile_threshold_N": (0.0, 5.0, False),
    "tactile_noise_rel": (0.0, 1.0, False),
    "tactile_point_noise_m": (0.0, 0.02, False),
    "tactile_point_cutoff_hz": (0.0, 1000.0, False),
    "tactile_rate_hz": (0.0, 10000.0, True),
}
"""Per number: (low, high, whether low is excluded): physical ranges, not tuning."""


def build_model(settings: SensorModelSettings, seed: int) -> SensorModel | None:
    """The model of `settings`, seeded with `seed`; None for the ideal profile (no transformation)."""
    return None if settings.ideal else SensorModel(settings, seed)


# -- rotations (small helpers, no scipy in the loop) -------------------------------------------

def rotvec_to_mat(w: np.ndarray) -> np.ndarray:
    """Rodrigues: the rotation matrix of rotation vector `w` [rad]."""
    theta = math.sqrt(float(w @ w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + (math.sin(theta) / theta) * k + ((1.0 - math.cos(theta)) / theta ** 2) * (k @ k)


def mat_to_rotvec(R: np.ndarray) -> np.ndarray:
    """The rotation vector [rad] of rotation matrix `R` (angle < π)."""
    c = max(-1.0, min(1.0, 0.5 * (float(np.trace(R)) - 1.0)))
    theta = math.acos(c)
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if theta < 1e-9:
        return v
    return v * (theta / math.sin(theta))


def low_pass_gain(cutoff_hz: float, dt: float) -> float:
    """Gain α of the exact discretisation y += α (x − y) of a first-order low-pass of cutoff
    `cutoff_hz` over a step `dt` held constant (DC gain 1; step response 1 − exp(−t/τ))."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def quantise(x: np.ndarray, step: float) -> np.ndarray:
    """`x` rounded to the nearest multiple of `step` (error ≤ step/2); unchanged when step is 0."""
    return x.copy() if step <= 0.0 else step * np.round(x / step)


# -- the model ---------------------------------------------------------------------------------

@dataclass
class _VisionState:
    next_capture: float
    queue: deque
    """Captured frames not yet delivered: (delivery time, capture time, position, rotation)."""
    pos: np.ndarray | None = None
    rot: np.ndarray | None = None
    captured: float = math.nan
    """Capture time of the delivered frame [s]."""
    lin: np.ndarray | None = None
    ang: np.ndarray | None = None

    def copy(self) -> _VisionState:
        return _VisionState(self.next_capture, deque(self.queue), self.pos, self.rot, self.captured,
                            self.lin, self.ang)


class SensorModel:
    """Turns ideal `Reading`s into sensed ones, one `apply` per read, in time order.

    Stateful: the camera's clock, its frames in flight and the delivered one; the F/T filter and
    its bias; the tactile clock and its held sample; the generator. `state` and `set_state` save
    and restore all of it (the disturbance test's trials, the paper route's rewind). Arrays the
    model keeps are never modified in place once handed out, so a state is a shallow copy."""

    def __init__(self, settings: SensorModelSettings, seed: int) -> None:
        if settings.ideal:
            raise ParameterError("the ideal profile has no sensor model (build_model returns None).")
        self.settings = s = settings
        self.rng = np.random.default_rng(seed)
        # the bias first: drawn once, whatever the channels read later
        self.ft_bias = np.concatenate([self.rng.normal(0.0, s.ft_force_bias_N, 3),
                                       self.rng.normal(0.0, s.ft_torque_bias_Nm, 3)])
        self._vision = _VisionState(next_capture=-math.inf, queue=deque())
        self._ft: np.ndarray | None = None
        """The F/T filter's output (force | torque, sensor frame)."""
        self._last_time = math.nan
        self._tactile_next = -math.inf
        self._tactile: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    # -- state --------------------------------------------------------------------------------
    def state(self) -> tuple:
        """Everything `apply` depends on besides its reading (a copy)."""
        return (self.rng.bit_generator.state, self._vision.copy(), self._ft, self._last_time,
                self._tactile_next, self._tactile)

    def set_state(self, state: tuple) -> None:
        rng, vision, self._ft, self._last_time, self._tactile_next, self._tactile = state
        self.rng.bit_generator.state = rng
        self._vision = vision.copy()

    # -- one reading --------------------------------------------------------------------------
    def apply(self, r: Reading) -> Reading:
        """The sensed reading of ideal reading `r` (a new `Reading`; `r` is not modified)."""
        s, changes = self.settings, {}
        dt = 0.0 if math.isnan(self._last_time) else max(r.time - self._last_time, 0.0)
        self._last_time = r.time
        if s.vision:
            changes.update(self._see(r))
        if s.ft:
            changes.update(self._ft_sample(r, dt))
        if s.encoders:
            changes["hand_q"] = quantise(r.hand_q, math.radians(s.hand_encoder_step_deg))
            if s.arm_encoder_step_rad > 0.0:
                changes["arm_q"] = quantise(r.arm_q, s.arm_encoder_step_rad)
        if s.tactile:
            changes.update(self._feel(r))
        return replace(r, **changes)

    def _see(self, r: Reading) -> dict[str, np.ndarray]:
        s, v = self.settings, self._vision
        t = r.time
        if t >= v.next_capture - EPS_S:
            pos = r.knife_pos + self.rng.normal(0.0, s.vision_pos_noise_m, 3)
            noise = self.rng.normal(0.0, math.radians(s.vision_rot_noise_deg), 3)
            rot = rotvec_to_mat(noise) @ r.knife_rot
            if v.pos is None:  # the first frame: the camera was running and the knife at rest
                v.pos, v.rot, v.captured = pos, rot, t
                v.lin, v.ang = np.zeros(3), np.zeros(3)
            else:
                v.queue.append((t + s.vision_latency_s, t, pos, rot))
            period = 1.0 / s.vision_rate_hz
            v.next_capture = t + period if v.next_capture == -math.inf else v.next_capture + period
            if v.next_capture <= t + EPS_S:  # readings sparser than frames: restart the clock
                v.next_capture = t + period
        while v.queue and v.queue[0][0] <= t + EPS_S:
            _, captured, pos, rot = v.queue.popleft()
            self._deliver(captured, pos, rot)
        pos, rot = v.pos, v.rot
        if s.vision_extrapolate:  # carried forward from its capture to now with the estimated twist
            h = t - v.captured
            pos, rot = pos + h * v.lin, rotvec_to_mat(h * v.ang) @ rot
        return {"knife_pos": pos, "knife_rot": rot, "knife_lin_vel": v.lin, "knife_ang_vel": v.ang}

    def _deliver(self, captured: float, pos: np.ndarray, rot: np.ndarray) -> None:
        """A new delivered frame: the twist from it and the previous one (finite difference in
        world coordinates, low-passed when a cutoff is set)."""
        s, v = self.settings, self._vision
        h = captured - v.captured
        alpha = s.vision_tracker_alpha
        if h > EPS_S and alpha > 0.0:  # alpha-beta: predict with the twist, correct by the residual
            beta = alpha * alpha / (2.0 - alpha)
            pred_pos, pred_rot = v.pos + h * v.lin, rotvec_to_mat(h * v.ang) @ v.rot
            r_pos, r_rot = pos - pred_pos, mat_to_rotvec(rot @ pred_rot.T)
            v.lin, v.ang = v.lin + (beta / h) * r_pos, v.ang + (beta / h) * r_rot
            v.pos, v.rot, v.captured = pred_pos + alpha * r_pos, rotvec_to_mat(alpha * r_rot) @ pred_rot, captured
            return
        if h > EPS_S:
            lin = (pos - v.pos) / h
            ang = mat_to_rotvec(rot @ v.rot.T) / h
            if s.vision_twist_cutoff_hz > 0.0:
                a = low_pass_gain(s.vision_twist_cutoff_hz, h)
                lin, ang = v.lin + a * (lin - v.lin), v.ang + a * (ang - v.ang)
            v.lin, v.ang = lin, ang
        v.pos, v.rot, v.captured = pos, rot, captured

    def _ft_sample(self, r: Reading, dt: float) -> dict[str, np.ndarray]:
        s = self.settings
        raw = np.concatenate([r.ft_force + self.rng.normal(0.0, s.ft_force_noise_N, 3),
                              r.ft_torque + self.rng.normal(0.0, s.ft_torque_noise_Nm, 3)])
        if self._ft is None:
            self._ft = raw  # the filter has run before the episode: its state is the signal
        else:
            self._ft = self._ft + low_pass_gain(s.ft_cutoff_hz, dt) * (raw - self._ft)
        out = self._ft + self.ft_bias
        return {"ft_force": out[:3], "ft_torque": out[3:]}

    def _feel(self, r: Reading) -> dict[str, np.ndarray]:
        s = self.settings
        if r.time >= self._tactile_next - EPS_S or self._tactile is None:
            period = 1.0 / s.tactile_rate_hz
            self._tactile_next = (r.time + period if self._tactile_next == -math.inf
                                  else max(self._tactile_next + period, r.time + EPS_S))
            sample = feel(r.tactile_force, r.tactile_point, r.tactile_normal_force, s, self.rng)
            if s.tactile_point_cutoff_hz > 0.0 and self._tactile is not None:
                a = low_pass_gain(s.tactile_point_cutoff_hz, period)
                before, point = self._tactile[1], sample[1]
                held = np.isfinite(before[:, 0]) & np.isfinite(point[:, 0])  # contacts that last
                point[held] = before[held] + a * (point[held] - before[held])
            self._tactile = sample
        force, point, normal = self._tactile
        return {"tactile_force": force, "tactile_point": point, "tactile_normal_force": normal}


def feel(force: np.ndarray, point: np.ndarray, normal: np.ndarray, s: SensorModelSettings,
         rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One tactile sample: each geom's force scaled by one relative error, nothing below the
    threshold, the point moved by Gaussian noise. A geom with no force draws nothing, so the
    generator's sequence depends on the contacts (deterministically)."""
    n = len(normal)
    force_out, point_out, normal_out = np.zeros((n, 3)), np.full((n, 3), np.nan), np.zeros(n)
    for k in np.flatnonzero(normal > 0.0):
        scale = max(1.0 + s.tactile_noise_rel * float(rng.standard_normal()), 0.0)
        felt = float(normal[k]) * scale
        jitter = rng.normal(0.0, s.tactile_point_noise_m, 3)
        if felt < s.tactile_threshold_N:
            continue
        normal_out[k] = felt
        force_out[k] = force[k] * scale
        point_out[k] = point[k] + jitter
    return force_out, point_out, normal_out


SETTING_NAMES: tuple[str, ...] = tuple(f.name for f in fields(SensorModelSettings))


__all__ = [
    "ARM_ENCODER_STEP_RAD",
    "BOUNDS",
    "FT_CUTOFF_HZ",
    "FT_FORCE_BIAS_N",
    "FT_FORCE_NOISE_N",
    "FT_TORQUE_BIAS_NM",
    "FT_TORQUE_NOISE_NM",
    "HAND_ENCODER_STEP_DEG",
    "PROFILES",
    "SETTING_NAMES",
    "TACTILE_NOISE_REL",
    "TACTILE_POINT_CUTOFF_HZ",
    "TACTILE_POINT_NOISE_M",
    "TACTILE_RATE_HZ",
    "TACTILE_THRESHOLD_N",
    "VISION_EXTRAPOLATE",
    "VISION_LATENCY_S",
    "VISION_POS_NOISE_M",
    "VISION_RATE_HZ",
    "VISION_ROT_NOISE_DEG",
    "VISION_TRACKER_ALPHA",
    "VISION_TWIST_CUTOFF_HZ",
    "SensorModel",
    "SensorModelSettings",
    "build_model",
    "feel",
    "low_pass_gain",
    "mat_to_rotvec",
    "quantise",
    "rotvec_to_mat",
]
