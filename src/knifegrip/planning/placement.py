"""Initial finger placement (paper II-B): arm, thumb and index joints that pinch the handle.

Unknowns: the six arm joints, the two wrist joints, the thumb's five joints, the index
finger's three independent joints (FFJ1 follows FFJ2) and, per fingertip, the two spherical
coordinates (θ, φ) of the contact point on the tip cap. Equations (the paper's ten): each
fingertip's cap point touches p_i (3 each) with its outward normal along n_i, the handle's
inward normal there (2 independent each). The remaining freedom is spent, softly, on the
palm's orientation relative to the knife (the pinch chosen for phase 2), on a nominal
finger posture and on the arm staying near where it starts, which makes the optimum unique: the
solve runs to convergence, so the posture is a function of the knife's pose, not of how far an
iteration got.

Solver: `scipy.optimize.least_squares` (trust-region reflective, bounds = joint ranges
shrunk by a margin) with an exact Jacobian from `mujoco.mj_jac`. The kinematics run on a
private `MjData`, never the simulation's.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np
from scipy.optimize import least_squares

from knifegrip.world.shadow_hand import FINGERTIPS, HAND_JOINTS
from knifegrip.world.ur10 import UR10_JOINTS

PLACEMENT_JOINTS: tuple[str, ...] = (
    *UR10_JOINTS,
    "rh_WRJ2", "rh_WRJ1",
    "rh_THJ5", "rh_THJ4", "rh_THJ3", "rh_THJ2", "rh_THJ1",
    "rh_FFJ4", "rh_FFJ3", "rh_FFJ2",
)  # fmt: skip
"""Joints the placement solves for (FFJ1 = FFJ2)."""

JOINT_MARGIN: dict[str, float] = {"rh_WRJ": 0.05, "rh_TH": 0.10, "rh_FF": 0.05}
"""Distance kept from each joint limit [rad] (grasp_findings.md: thumb joints ≥ 0.10 inside)."""

INDEX_ADDUCTION_LIMIT = 0.0
"""Least FFJ4 of a pinch posture [rad]. The hand holds the middle finger at MFJ4 = 0, where the two
fingers' proximal phalanges already touch, so an index adducted toward it (FFJ4 < 0) presses on it
and spends its abduction motor's torque there (paring: FFJ4 = -0.2 rad put that motor at 72 % of
its limit during the pivot and the index gave way; 4 of 7 starts within 0.5 mm / 0.5 deg lost the
knife, none at FFJ4 >= 0)."""

CAP_THETA_RANGE = (np.radians(35.0), np.radians(85.0))
"""Contact normal's angle from the capsule axis: on the tip cap, pad side (90° = pure pad)."""
CAP_PHI_RANGE = (np.radians(-30.0), np.radians(30.0))
"""Contact normal's sideways angle from the pad normal."""

POSITION_TOLERANCE = 0.5e-3
NORMAL_TOLERANCE = np.radians(1.0)

# Residual weights: contacts dominate (mm and degree scale); orientation and posture are soft.
_W_POS = 1000.0  # per metre -> 1 per mm
_W_NRM = 10.0  # per unit vector error -> ~0.17 per degree
_W_ORI = 0.5
_W_POSTURE = 0.05
_W_ARM = 0.02
"""Weight of the arm's joints' distance from where they start [1/rad]. The contacts, the palm's
orientation and the finger posture leave the arm a family of postures that meet them equally
well; without a preference the solver wandered along it and stopped wherever its budget ran
out, 0.04 rad apart for inputs a few ulps apart (other CPU kernels). With it the optimum is
unique: 0.005-0.02 give the same palm orientation to 0.03 deg and the same verdicts on the
built-in knives from perturbed starts; 0.02 converges in the fewest evaluations."""
MAX_EVALUATIONS = 3000
"""Residual evaluations a posture solve may take; it converges (scipy's ftol) well before."""

NOMINAL_FINGERS = np.array([0.0, 0.0, 0.3, 1.0, 0.0, 0.0, -0.5, 0.0, 0.9, 0.9])
"""Nominal wrist, thumb and index posture (an opposed pinch), the start of the search."""


@dataclass(frozen=True)
class Placement:
    """A solved pinch posture and how well it meets the contact equations."""

    q: np.ndarray
    """Values of `PLACEMENT_JOINTS` [rad]."""
    cap_angles: np.ndarray
    """(θ, φ) of the thumb and index contact points on their tip caps [rad], (2, 2)."""
    position_error_m: np.ndarray
    """|contact point − p_i| for thumb and index [m]."""
    normal_error_rad: np.ndarray
    """Angle between the fingertip's outward normal and n_i for thumb and index [rad]."""
    palm_orientation_error_rad: float
    """Angle between the palm's orientation and the requested one [rad]."""
    palm_position: np.ndarray
    palm_rotation: np.ndarray

    @property
    def converged(self) -> bool:
        return bool(np.all(self.position_error_m < POSITION_TOLERANCE) and np.all(self.normal_error_rad < NORMAL_TOLERANCE))

    def arm_q(self) -> np.ndarray:
        return self.q[:6].copy()

    def hand_q(self) -> np.ndarray:
        """All 24 hand joints (`HAND_JOINTS` order): solved ones set, FFJ1 = FFJ2, others 0."""
        values = dict(zip(PLACEMENT_JOINTS[6:], self.q[6:]))
        values["rh_FFJ1"] = values["rh_FFJ2"]
        return np.array([values.get(name, 0.0) for name in HAND_JOINTS])


@lru_cache(maxsize=None)
def _cap_axes(finger: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Capsule axis, pad normal, side (axis x pad) and tip centre of a fingertip (read-only)."""
    tip = FINGERTIPS[finger]
    axis, pad = np.array(tip.axis, dtype=float), np.array(tip.pad_normal, dtype=float)
    out = (axis, pad, np.cross(axis, pad), np.array(tip.tip_center, dtype=float))
    for a in out:
        a.flags.writeable = False
    return out


def cap_point(finger: str, theta: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and outward normal of a fingertip's tip cap at spherical angles (θ, φ), body frame."""
    point, normal, _, _ = _cap_frame(finger, theta, phi)
    return point, normal


def _cap_frame(finger: str, theta: float, phi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`cap_point` and the derivatives of its normal by θ and φ, each sine and cosine taken once."""
    axis, pad, side, center = _cap_axes(finger)
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    ring = cp * pad + sp * side
    normal = ct * axis + st * ring
    return center + FINGERTIPS[finger].radius * normal, normal, -st * axis + ct * ring, st * (-sp * pad + cp * side)


class PlacementSolver:
    """Solves the pinch posture on a private copy of a scene's model."""

    def __init__(self, model: mujoco.MjModel, home_qpos: np.ndarray) -> None:
        self.model = copy.copy(model)
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = home_qpos
        ids = [self.model.joint(n).id for n in PLACEMENT_JOINTS]
        self._qadr = self.model.jnt_qposadr[ids]
        self._dof = self.model.jnt_dofadr[ids]
        self._ff1_qadr = self.model.jnt_qposadr[self.model.joint("rh_FFJ1").id]
        self._ff1_dof = self.model.jnt_dofadr[self.model.joint("rh_FFJ1").id]
        lo, hi = self.model.jnt_range[ids].T.copy()
        arm = np.arange(len(UR10_JOINTS))
        lo[arm], hi[arm] = -2 * np.pi, 2 * np.pi  # UR joints turn ±2π (the elbow ±π, set below)
        lo[2], hi[2] = -np.pi, np.pi
        margin = np.array([next((v for k, v in JOINT_MARGIN.items() if n.startswith(k)), 0.0) for n in PLACEMENT_JOINTS])
        ff4 = PLACEMENT_JOINTS.index("rh_FFJ4")
        lo[ff4] = max(lo[ff4], INDEX_ADDUCTION_LIMIT - margin[ff4])  # no index into the middle finger
        self.lower = np.r_[lo + margin, [CAP_THETA_RANGE[0], CAP_PHI_RANGE[0]] * 2]
        self.upper = np.r_[hi - margin, [CAP_THETA_RANGE[1], CAP_PHI_RANGE[1]] * 2]
        self._bodies = {f: self.model.body(FINGERTIPS[f].body).id for f in ("th", "ff")}
        self._palm = self.model.body("rh_palm").id
        self._jac = np.zeros((6, self.model.nv))
        self._posture_jac = _W_POSTURE * np.eye(10)
        self._arm_start = np.asarray(home_qpos, dtype=float)[self._qadr[:6]].copy()
        self._arm_jac = _W_ARM * np.eye(6)

    def _set(self, x: np.ndarray) -> None:
        self.data.qpos[self._qadr] = x[:16]
        self.data.qpos[self._ff1_qadr] = x[15]
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def _columns(self, jac: np.ndarray) -> np.ndarray:
        cols = jac[:, self._dof].copy()
        cols[:, -1] += jac[:, self._ff1_dof]  # FFJ1 moves with FFJ2
        return cols

    def solve(
        self,
        targets: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
        palm_rotation: np.ndarray,
        start: np.ndarray,
        *,
        posture: np.ndarray = NOMINAL_FINGERS,
    ) -> Placement:
        """Joint values that put the thumb on targets[0] = (p1, n1), the index on targets[1].

        Args:
            targets: ((p1, n1), (p2, n2)) world contact points and the handle's inward normals.
            palm_rotation: requested palm orientation (3x3, palm-to-world), met softly.
            start: initial arm joints (6,) or full variable vector (20,).
            posture: nominal wrist/thumb/index joints (10,), met softly.
        """
        x0 = np.empty(20)
        if len(start) == 20:
            x0[:] = start
        else:
            x0[:6] = start
            x0[6:16] = posture
            x0[16:] = [np.radians(60.0), 0.0, np.radians(60.0), 0.0]
        x0 = np.clip(x0, self.lower + 1e-9, self.upper - 1e-9)

        last: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

        def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            # least_squares asks for the Jacobian at the point it just evaluated: one pass for both
            key = x.tobytes()
            if key not in last:
                last.clear()
                last[key] = self._residual(x, targets, palm_rotation, posture)
            return last[key]

        def residual(x: np.ndarray) -> np.ndarray:
            return evaluate(x)[0].copy()

        def jacobian(x: np.ndarray) -> np.ndarray:
            return evaluate(x)[1].copy()

        sol = least_squares(
            residual, x0, jac=jacobian, bounds=(self.lower, self.upper), xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=MAX_EVALUATIONS
        )
        return self._placement(sol.x, targets, palm_rotation)

    def _residual(self, x, targets, palm_rotation, posture) -> tuple[np.ndarray, np.ndarray]:
        self._set(x)
        res = np.zeros(12 + 6 + 10 + 6)
        jac = np.zeros((len(res), 20))
        xmat, xpos = self.data.xmat, self.data.xpos
        for k, (finger, (p, n)) in enumerate(zip(("th", "ff"), targets)):
            body = self._bodies[finger]
            rot = xmat[body].reshape(3, 3)
            local, normal_b, dth, dph = _cap_frame(finger, x[16 + 2 * k], x[17 + 2 * k])
            point = xpos[body] + rot @ local
            normal = rot @ normal_b
            mujoco.mj_jac(self.model, self.data, self._jac[:3], self._jac[3:], point, body)
            cols = self._columns(self._jac)
            radius = FINGERTIPS[finger].radius
            turned_dth, turned_dph = rot @ dth, rot @ dph
            rows = slice(6 * k, 6 * k + 3)
            res[rows] = _W_POS * (point - p)
            jac[rows, :16] = _W_POS * cols[:3]
            jac[rows, 16 + 2 * k] = _W_POS * radius * turned_dth
            jac[rows, 17 + 2 * k] = _W_POS * radius * turned_dph
            rows = slice(6 * k + 3, 6 * k + 6)
            res[rows] = _W_NRM * (normal - n)
            jac[rows, :16] = -_W_NRM * _skew(normal) @ cols[3:]
            jac[rows, 16 + 2 * k] = _W_NRM * turned_dth
            jac[rows, 17 + 2 * k] = _W_NRM * turned_dph
        rot = self.data.xmat[self._palm].reshape(3, 3)
        mujoco.mj_jacBody(self.model, self.data, self._jac[:3], self._jac[3:], self._palm)
        ang = self._columns(self._jac)[3:]
        for k, col in enumerate((0, 2)):  # palm x (thumb side) and z (fingers) axes
            rows = slice(12 + 3 * k, 15 + 3 * k)
            res[rows] = _W_ORI * (rot[:, col] - palm_rotation[:, col])
            jac[rows, :16] = -_W_ORI * _skew(rot[:, col]) @ ang
        res[18:28] = _W_POSTURE * (x[6:16] - posture)
        jac[18:28, 6:16] = self._posture_jac
        res[28:] = _W_ARM * (x[:6] - self._arm_start)
        jac[28:, :6] = self._arm_jac
        return res, jac

    def _placement(self, x, targets, palm_rotation) -> Placement:
        self._set(x)
        pos_err, nrm_err = np.zeros(2), np.zeros(2)
        for k, (finger, (p, n)) in enumerate(zip(("th", "ff"), targets)):
            body = self._bodies[finger]
            rot = self.data.xmat[body].reshape(3, 3)
            local, normal_b = cap_point(finger, x[16 + 2 * k], x[17 + 2 * k])
            pos_err[k] = np.linalg.norm(self.data.xpos[body] + rot @ local - p)
            nrm_err[k] = np.arccos(np.clip((rot @ normal_b) @ n, -1.0, 1.0))
        palm_rot = self.data.xmat[self._palm].reshape(3, 3).copy()
        cos = np.clip((np.trace(palm_rotation.T @ palm_rot) - 1) / 2, -1.0, 1.0)
        return Placement(
            q=x[:16].copy(),
            cap_angles=x[16:].reshape(2, 2).copy(),
            position_error_m=pos_err,
            normal_error_rad=nrm_err,
            palm_orientation_error_rad=float(np.arccos(cos)),
            palm_position=self.data.xpos[self._palm].copy(),
            palm_rotation=palm_rot,
        )

    def fingertip_frames(self, placement: Placement) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """World contact point and outward normal of thumb and index at `placement`."""
        self._set(np.r_[placement.q, placement.cap_angles.reshape(-1)])
        out = {}
        for k, finger in enumerate(("th", "ff")):
            body = self._bodies[finger]
            rot = self.data.xmat[body].reshape(3, 3)
            local, normal_b = cap_point(finger, *placement.cap_angles[k])
            out[finger] = (self.data.xpos[body] + rot @ local, rot @ normal_b)
        return out


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


__all__ = ["Placement", "PlacementSolver", "PLACEMENT_JOINTS", "cap_point", "POSITION_TOLERANCE", "NORMAL_TOLERANCE"]
