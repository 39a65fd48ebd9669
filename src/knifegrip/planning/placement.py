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
_W_PALM = 100.0
"""Weight of the palm's orientation in `solve_at_palm`'s arm solve [per unit vector error]: 1 per
10 mrad against 1 per mm of the palm's position (the system is square: both are met exactly)."""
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

    def variables(self) -> np.ndarray:
        """The solve's 20 variables of this posture (`PlacementSolver.solve`'s `start`)."""
        return np.r_[self.q, self.cap_angles.reshape(-1)]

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
        max_evaluations: int = MAX_EVALUATIONS,
        tolerance: float = 1e-12,
    ) -> Placement:
        """Joint values that put the thumb on targets[0] = (p1, n1), the index on targets[1].

        Args:
            targets: ((p1, n1), (p2, n2)) world contact points and the handle's inward normals.
            palm_rotation: requested palm orientation (3x3, palm-to-world), met softly.
            start: initial arm joints (6,) or full variable vector (20,).
            posture: nominal wrist/thumb/index joints (10,), met softly.
            max_evaluations: residual evaluations the solve may take (a search caps it: a posture
                that needs more is far from its warm start).
            tolerance: scipy's xtol, ftol and gtol (the default solves to convergence; a search
                stops sooner, `pinch_search.SEARCH_TOLERANCE`).
        """
        x0 = self._start(start, posture)
        residual, jacobian = _memo(lambda x: self._residual(x, targets, palm_rotation, posture))
        sol = least_squares(
            residual, x0, jac=jacobian, bounds=(self.lower, self.upper), xtol=tolerance, ftol=tolerance, gtol=tolerance,
            max_nfev=max_evaluations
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

    def solve_at_palm(
        self,
        targets: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
        palm_rotation: np.ndarray,
        start: np.ndarray,
        *,
        posture: np.ndarray = NOMINAL_FINGERS,
        palm_position: np.ndarray | None = None,
        max_evaluations: int = MAX_EVALUATIONS,
        tolerance: float = 1e-12,
    ) -> Placement:
        """The posture that pinches `targets`, in two solves: the hand as a free body (the palm's
        pose, thumb, index and cap angles; the palm's orientation near `palm_rotation` and the
        finger posture soft, weighted as in `solve`), then the arm that puts the palm there with
        the wrist at its nominal posture (six joints for the palm's six coordinates: a square
        system, its branch the one nearest `start`). Neither solve has the shallow valley that
        the soft wrist and arm terms leave `solve` (hundreds to 1800 evaluations there: the arm's
        eight joints place the palm's six coordinates); a warm start converges in 20-60.

        Args:
            targets, palm_rotation, posture: as `solve` (the orientation met exactly).
            start: initial arm joints (6,) or full variable vector (20,).
            palm_position: initial palm position [m] (world); None: from `start`.
            max_evaluations: residual evaluations each solve may take.
            tolerance: the hand solve's xtol, ftol and gtol (as `solve`).
        """
        x0 = self._start(start, posture)
        self._set(x0)
        palm_rot, palm_pos = self.data.xmat[self._palm].reshape(3, 3).copy(), self.data.xpos[self._palm].copy()
        if palm_position is None:
            if len(start) == 20:
                palm_position = palm_pos
            else:  # cold: the nominal fingertips' midpoint onto the contacts' midpoint
                tips = [self.data.xpos[self._bodies[f]] for f in ("th", "ff")]
                middle = palm_rot.T @ (0.5 * (tips[0] + tips[1]) - palm_pos)
                palm_position = 0.5 * (targets[0][0] + targets[1][0]) - palm_rotation @ middle
        hand = slice(8, 20)
        y0 = np.r_[palm_position, np.zeros(3), x0[hand]]
        inf = np.full(6, np.inf)
        fun, jac = _memo(lambda v: self._hand_residual(v, targets, palm_rotation, posture))
        y = least_squares(fun, y0, jac=jac, bounds=(np.r_[-inf, self.lower[hand]], np.r_[inf, self.upper[hand]]),
                          xtol=tolerance, ftol=tolerance, gtol=tolerance, max_nfev=max_evaluations).x
        palm = _turn_and_jacobian(y[3:6])[0] @ palm_rotation
        wrist = np.clip(posture[:2], self.lower[6:8], self.upper[6:8])
        fun, jac = _memo(lambda v: self._arm_residual(v, y[:3], palm, wrist))
        z = least_squares(fun, x0[:6], jac=jac, bounds=(self.lower[:6], self.upper[:6]), xtol=1e-12, ftol=1e-12,
                          gtol=1e-12, max_nfev=max_evaluations).x
        return self._placement(np.r_[z, wrist, y[6:]], targets, palm_rotation)

    def _start(self, start: np.ndarray, posture: np.ndarray) -> np.ndarray:
        x0 = np.empty(20)
        if len(start) == 20:
            x0[:] = start
        else:
            x0[:6] = start
            x0[6:16] = posture
            x0[16:] = [np.radians(60.0), 0.0, np.radians(60.0), 0.0]
        return np.clip(x0, self.lower + 1e-9, self.upper - 1e-9)

    def _hand_residual(self, y, targets, palm_rotation, posture) -> tuple[np.ndarray, np.ndarray]:
        """Contacts, palm orientation (soft, `_W_ORI`) and finger posture with the palm at
        y[:3] turned by the rotation vector y[3:6] from `palm_rotation`; y[6:] the thumb, index
        and cap angles (x[8:20] of `solve`)."""
        self.data.qpos[self._qadr[8:16]] = y[6:14]
        self.data.qpos[self._ff1_qadr] = y[13]
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        palm_rot, palm_pos = self.data.xmat[self._palm].reshape(3, 3), self.data.xpos[self._palm]
        tilt, lever = _turn_and_jacobian(y[3:6])  # the palm's turn off the request, and d(turn)/dy
        palm = tilt @ palm_rotation
        turn = palm @ palm_rot.T  # the hand as it is -> the hand at the solved palm
        res, jac = np.zeros(12 + 6 + 8), np.zeros((26, 18))
        for k, (finger, (p, n)) in enumerate(zip(("th", "ff"), targets)):
            body = self._bodies[finger]
            rot = self.data.xmat[body].reshape(3, 3)
            local, normal_b, dth, dph = _cap_frame(finger, y[14 + 2 * k], y[15 + 2 * k])
            point_now = self.data.xpos[body] + rot @ local
            arm = turn @ (point_now - palm_pos)
            normal = turn @ (rot @ normal_b)
            mujoco.mj_jac(self.model, self.data, self._jac[:3], self._jac[3:], point_now, body)
            cols = self._columns(self._jac)[:, 8:16]
            radius = FINGERTIPS[finger].radius
            rows = slice(6 * k, 6 * k + 3)
            res[rows] = _W_POS * (y[:3] + arm - p)
            jac[rows, :3] = _W_POS * np.eye(3)
            jac[rows, 3:6] = -_W_POS * _skew(arm) @ lever
            jac[rows, 6:14] = _W_POS * turn @ cols[:3]
            jac[rows, 14 + 2 * k] = _W_POS * radius * turn @ rot @ dth
            jac[rows, 15 + 2 * k] = _W_POS * radius * turn @ rot @ dph
            rows = slice(6 * k + 3, 6 * k + 6)
            res[rows] = _W_NRM * (normal - n)
            jac[rows, 3:6] = -_W_NRM * _skew(normal) @ lever
            jac[rows, 6:14] = -_W_NRM * _skew(normal) @ turn @ cols[3:]
            jac[rows, 14 + 2 * k] = _W_NRM * turn @ rot @ dth
            jac[rows, 15 + 2 * k] = _W_NRM * turn @ rot @ dph
        for k, col in enumerate((0, 2)):  # palm x (thumb side) and z (fingers) axes, as `solve`
            rows = slice(12 + 3 * k, 15 + 3 * k)
            res[rows] = _W_ORI * (palm[:, col] - palm_rotation[:, col])
            jac[rows, 3:6] = -_W_ORI * _skew(palm[:, col]) @ lever
        res[18:] = _W_POSTURE * (y[6:14] - posture[2:])
        jac[18:, 6:14] = _W_POSTURE * np.eye(8)
        return res, jac

    def _arm_residual(self, z, palm_position, palm_rotation, wrist) -> tuple[np.ndarray, np.ndarray]:
        """The palm's pose error (position [m] by `_W_POS`, the x and z axes by `_W_PALM`) for the
        arm's joints z (x[:6] of `solve`) with the wrist at `wrist` (2,) [rad]."""
        self.data.qpos[self._qadr[:6]] = z
        self.data.qpos[self._qadr[6:8]] = wrist
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        rot, pos = self.data.xmat[self._palm].reshape(3, 3), self.data.xpos[self._palm]
        mujoco.mj_jacBody(self.model, self.data, self._jac[:3], self._jac[3:], self._palm)
        cols = self._columns(self._jac)[:, :6]
        res, jac = np.zeros(9), np.zeros((9, 6))
        res[:3] = _W_POS * (pos - palm_position)
        jac[:3] = _W_POS * cols[:3]
        for k, col in enumerate((0, 2)):
            rows = slice(3 + 3 * k, 6 + 3 * k)
            res[rows] = _W_PALM * (rot[:, col] - palm_rotation[:, col])
            jac[rows] = -_W_PALM * _skew(rot[:, col]) @ cols[3:]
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
        self._set(placement.variables())
        out = {}
        for k, finger in enumerate(("th", "ff")):
            body = self._bodies[finger]
            rot = self.data.xmat[body].reshape(3, 3)
            local, normal_b = cap_point(finger, *placement.cap_angles[k])
            out[finger] = (self.data.xpos[body] + rot @ local, rot @ normal_b)
        return out


def _turn_and_jacobian(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rotation matrix of the rotation vector `v` [rad] and its left Jacobian J (a change dv
    turns R by the small rotation J dv)."""
    theta = float(np.linalg.norm(v))
    k = _skew(v)
    if theta < 1e-8:
        return np.eye(3) + k, np.eye(3) + 0.5 * k
    a, b = np.sin(theta) / theta, (1.0 - np.cos(theta)) / theta**2
    c = (theta - np.sin(theta)) / theta**3
    return np.eye(3) + a * k + b * k @ k, np.eye(3) + b * k + c * k @ k


def _memo(both):
    """(residual, jacobian) callables for least_squares from one function returning both: it asks
    for the Jacobian at the point it just evaluated, so one pass serves the two."""
    last: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = x.tobytes()
        if key not in last:
            last.clear()
            last[key] = both(x)
        return last[key]

    return (lambda x: evaluate(x)[0].copy()), (lambda x: evaluate(x)[1].copy())


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


__all__ = ["Placement", "PlacementSolver", "PLACEMENT_JOINTS", "cap_point", "POSITION_TOLERANCE", "NORMAL_TOLERANCE"]
