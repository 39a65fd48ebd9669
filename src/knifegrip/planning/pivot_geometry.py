"""Kinematic checks of a pinch before anything moves: ψ, clearance and the reach of fingers 3-5.

During K1 → K2 the hand translates without turning while the knife turns about the
antipodal line ℓ; relative to the hand, the knife turns about ℓ by the pivot angle. So the
pivot's end ψ (paper II-A) is found in the hand's frame: turn the knife about ℓ, from the
pinch pose, in the sense that lifts its butt, until its handle first touches a hand link
other than the two pinching fingertips (the palm or a knuckle: "the handle's end meets the
palm"). At that pose the fingers 3-5 must be able to reach the handle, or phase 2 cannot
wrap them around it (grasp_findings.md).

Everything runs on a private `MjData` of a contact-free model copy with `mj_geomDistance`.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation

from knifegrip import jit
from knifegrip.mujoco_c import mj_geomDistance, mj_kinematics

PIVOT_STEP = np.radians(0.25)
"""Step of the fixed families' ψ sweep [rad], and the least step of the search's, which advances
conservatively (`_first_within`): each step is the handle's clearance over the fastest speed of
a handle point about ℓ, so it can overshoot no touch; this floor ends the approach once the
clearance is below ~0.5 mm."""
PSI_RESOLUTION = np.radians(0.005)
"""Resolution to which ψ and the near-touch angle are found between two steps of the sweep [rad]."""
PSI_MAX = np.radians(80.0)
"""Largest pivot angle searched [rad]."""
_DISTANCE_CUTOFF = 0.2  # [m]; larger distances are reported as the cutoff
PATH_SAMPLES = 16
"""Postures `PivotGeometryChecker.path_clearance` samples along a joint move before it refines the
nearest one."""
PATH_TOLERANCE = 1e-3
"""How finely `path_clearance` locates the least gap along a move (a fraction of the move)."""

PINCHING_GEOMS = ("rh_C_thdistal", "rh_C_ffdistal")
"""The fingertips that hold the handle; their contact is the pinch, not an obstruction."""
PALM_GEOMS = ("rh_C_palm0", "rh_C_palm1")
"""The palm's collision boxes."""

POWER_PALM_GEOMS = ("rh_C_palm0", "rh_C_palm1", "rh_C_lfmetacarpal")
"""The palm's links of a power grasp (the palm boxes and the hypothenar; the judge's palm links)."""

WRAP_FINGERS = ("mf", "rf", "lf")

REACH_GRID = (5, 13, 13)
"""Samples of (abduction J4, J3, J2 = J1) of the reach check of fingers 3-5 over their ranges."""
SEARCH_REACH_GRID = (3, 5, 5)
"""The reach check's grid during a search: every node is one of `REACH_GRID`'s (odd counts that
halve its intervals), so the estimate is never deeper than the full check, which the chosen
pinch gets."""

PSI_TOLERANCE = 0.002
"""Clearance at which the handle counts as meeting the hand for the expected ψ [m]: the knife's
pose relative to the hand is known to 1-2 mm during the pivot (creep, sway), and a handle that
grazes a link (cleaver on the ring finger: 2.2 mm at 46°, 1.0 mm at 50°, touching at 52°) meets
it anywhere in that band."""


@dataclass(frozen=True)
class PivotGeometry:
    """What the hand's geometry says about a pinch."""

    psi: float
    """Pivot angle at which the handle first meets the hand [rad] (NaN: not within PSI_MAX)."""
    psi_near: float
    """First pivot angle at which the handle is within `PSI_TOLERANCE` of a link [rad] (≤ psi)."""
    stop_geom: str
    """The hand geom it meets ('' if none)."""
    rotation_axis: np.ndarray
    """Unit axis (world) about which the knife turns relative to the hand, through p1."""
    start_clearance: dict[str, float]
    """Smallest distance at the pinch pose [m]: 'hand-knife' (non-pinching links), 'hand-board'."""
    reach_margin: dict[str, float]
    """Per finger 3-5: how deep [m] its links could press into the handle at ψ (> 0: reaches)."""
    palm_gap: float = np.nan
    """Distance [m] between the handle and the palm's collision boxes (rh_C_palm0/1) at ψ (NaN: no ψ)."""
    power_palm_gap: float = np.nan
    """Distance [m] between the handle and the nearest of `POWER_PALM_GEOMS` at ψ (NaN: no ψ)."""
    handle_palm_tilt: float = np.nan
    """Angle [rad] between the handle's axis and the palm plane at ψ (0: parallel to the palm)."""
    handle_in_palm: np.ndarray | None = None
    """Heel and butt on the handle's axis in the palm frame at ψ (2, 3) [m] (x thumb side, −y palm
    normal, z along the fingers)."""

    @property
    def fingers_reach(self) -> bool:
        return all(v > 0.0 for v in self.reach_margin.values())


class PivotGeometryChecker:
    """Distance queries between the knife and the hand on a private copy of the model."""

    def __init__(self, model: mujoco.MjModel, knife_body: str = "knife", board_geom: str = "board") -> None:
        self.model = copy.copy(model)
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.data = mujoco.MjData(self.model)
        m = self.model
        body = m.body(knife_body)
        self._knife_qadr = int(m.jnt_qposadr[int(body.jntadr[0])])
        self._knife_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body.id]
        self._handle = m.geom(f"{knife_body}_handle").id
        self._board = m.geom(board_geom).id
        hand = [g for g in range(m.ngeom) if m.geom(g).name.startswith("rh_C_")]
        pinching = {m.geom(n).id for n in PINCHING_GEOMS}
        self._obstacles = [g for g in hand if g not in pinching]
        self._hand = hand
        self._palm_geoms = [m.geom(n).id for n in PALM_GEOMS]
        self._palm_body = m.body("rh_palm").id
        self._power_palm = [m.geom(n).id for n in POWER_PALM_GEOMS]
        self._fromto = np.zeros(6)
        self._rot: np.ndarray | None = None
        self._quat = np.zeros(4)
        self._reach_depth = jit.compiled(reach_depth)

    def _distance(self, g1: int, g2: int) -> float:
        return float(mujoco.mj_geomDistance(self.model, self.data, g1, g2, _DISTANCE_CUTOFF, self._fromto))

    def _set(self, qpos: np.ndarray, knife_pos: np.ndarray, knife_rot: np.ndarray) -> None:
        self.data.qpos[:] = qpos
        self.data.qpos[self._knife_qadr : self._knife_qadr + 3] = knife_pos
        if self._rot is None or not np.array_equal(self._rot, knife_rot):  # the reach sweeps keep one pose
            self._rot = np.array(knife_rot)
            self._quat = Rotation.from_matrix(knife_rot).as_quat(scalar_first=True)
        self.data.qpos[self._knife_qadr + 3 : self._knife_qadr + 7] = self._quat
        mujoco.mj_kinematics(self.model, self.data)

    def path_clearance(self, start: np.ndarray, end: np.ndarray, knife_pos: np.ndarray, knife_rot: np.ndarray, *,
                       samples: int = PATH_SAMPLES) -> tuple[float, str]:
        """The least distance [m] between the hand and the knife (at its pose) along the straight
        joint-space path from qpos `start` to `end` (the path of a joint move,
        `control.joint_move.JointMove`), sampled at `samples` evenly spaced postures after `start`, and
        the name of the hand geom that comes nearest; the least sampled gap is refined between its
        neighbouring samples (a bounded scalar minimisation)."""
        def nearest(s: float) -> tuple[float, int]:
            self._set(start + s * (end - start), knife_pos, knife_rot)
            return min((self._distance(g, k), g) for g in self._hand for k in self._knife_geoms)

        grid = np.linspace(0.0, 1.0, samples + 1)
        gaps = [nearest(s) for s in grid[1:]]
        i = int(np.argmin([gap for gap, _ in gaps]))
        # between the samples the gap can dip lower: its minimum near the nearest sample
        lo, hi = grid[i], grid[min(i + 2, samples)]
        found = minimize_scalar(lambda s: nearest(s)[0], bounds=(lo, hi), method="bounded",
                                options={"xatol": PATH_TOLERANCE})
        best = min(gaps[i], nearest(float(found.x)))
        return best[0], self.model.geom(best[1]).name

    def check(
        self,
        qpos: np.ndarray,
        knife_pos: np.ndarray,
        knife_rot: np.ndarray,
        p1: np.ndarray,
        p2: np.ndarray,
        butt: np.ndarray,
        reach_grid: tuple[int, int, int] = REACH_GRID,
        advance: bool = False,
        clearance: dict[str, float] | None = None,
    ) -> PivotGeometry:
        """Sweep the pivot from the pinch posture `qpos` (robot joints set, knife at its pose).

        Args:
            qpos: full qpos with the robot in the pinch posture.
            knife_pos, knife_rot: knife pose at the pinch (world).
            p1, p2: world contact points (ℓ through them).
            butt: the handle's end in the knife frame (to pick the sense that lifts it).
            reach_grid: samples of the reach check (`REACH_GRID`; `SEARCH_REACH_GRID` in a search).
            advance: find ψ by conservative advancement (`_first_within`, the search) rather than
                on the `PIVOT_STEP` grid (the fixed families; both bisect the touch).
            clearance: `start_clearance` of the same posture and pose, if the caller has it.
        """
        if clearance is None:
            clearance = self.start_clearance(qpos, knife_pos, knife_rot)
        self._set(qpos, knife_pos, knife_rot)
        axis = (p2 - p1) / np.linalg.norm(p2 - p1)
        butt_w = knife_pos + knife_rot @ butt
        if np.cross(axis, butt_w - p1)[2] < 0:  # turn so that the butt rises
            axis = -axis
        # the fastest a handle point moves per radian about ℓ: its bounding sphere's farthest point
        centre = self.data.geom_xpos[self._handle] - p1
        speed = float(np.linalg.norm(centre - axis * (axis @ centre)) + self.model.geom_rbound[self._handle])

        def nearest(angle: float) -> tuple[float, int]:
            pos, rot = _turned(knife_pos, knife_rot, p1, axis, angle)
            self._set(qpos, pos, rot)
            return min((self._distance(g, self._handle), g) for g in self._obstacles)

        gap = lambda angle: nearest(angle)[0]  # noqa: E731
        if advance:
            psi_near = _first_within(gap, PSI_TOLERANCE, speed, 0.0)
            psi = _first_within(gap, 0.0, speed, psi_near) if np.isfinite(psi_near) else np.nan
        else:
            psi_near, psi = _on_grid(gap)
        stop = self.model.geom(nearest(psi)[1]).name if np.isfinite(psi) else ""
        reach = {}
        gap_palm, power_gap, tilt, in_palm = np.nan, np.nan, np.nan, None
        if np.isfinite(psi):
            pos, rot = _turned(knife_pos, knife_rot, p1, axis, psi)
            gap_palm, tilt, in_palm = self.palm_measures(qpos, pos, rot, butt)
            power_gap = min(self._distance(self._handle, g) for g in self._power_palm)
            reach = {f: self._reach(qpos, pos, rot, f, reach_grid) for f in WRAP_FINGERS}
        return PivotGeometry(psi=psi, psi_near=psi_near, stop_geom=stop, rotation_axis=axis, start_clearance=clearance,
                             reach_margin=reach, palm_gap=gap_palm, power_palm_gap=power_gap, handle_palm_tilt=tilt,
                             handle_in_palm=in_palm)

    def start_clearance(self, qpos: np.ndarray, knife_pos: np.ndarray, knife_rot: np.ndarray) -> dict[str, float]:
        """{"hand-knife": the least distance [m] of the hand's links other than the pinching pads
        from the knife, "hand-board": of the whole hand from the board} in the pinch posture `qpos`
        with the knife at its pose: `PivotGeometry.start_clearance`, without the pivot's sweep."""
        self._set(qpos, knife_pos, knife_rot)
        return {
            "hand-knife": min(self._distance(g, k) for g in self._obstacles for k in self._knife_geoms),
            "hand-board": min(self._distance(g, self._board) for g in self._hand),
        }

    def palm_measures(self, qpos: np.ndarray, knife_pos: np.ndarray, knife_rot: np.ndarray,
                      butt: np.ndarray) -> tuple[float, float, np.ndarray]:
        """Handle-palm gap [m], the handle's tilt out of the palm plane [rad], and heel and butt
        in the palm frame (2, 3) [m], for the knife at (knife_pos, knife_rot) and the hand at `qpos`."""
        self._set(qpos, knife_pos, knife_rot)
        gap = min(self._distance(self._handle, g) for g in self._palm_geoms)
        palm_rot = self.data.xmat[self._palm_body].reshape(3, 3)
        palm_pos = self.data.xpos[self._palm_body]
        axis = knife_rot[:, 0]
        tilt = float(np.arcsin(min(1.0, abs(axis @ palm_rot[:, 1]))))
        ends = np.array([knife_pos, knife_pos + knife_rot @ butt])
        return gap, tilt, (ends - palm_pos) @ palm_rot

    def _reach(self, qpos: np.ndarray, knife_pos: np.ndarray, knife_rot: np.ndarray, finger: str,
               grid: tuple[int, int, int] = REACH_GRID) -> float:
        """Deepest penetration into the handle over a grid of the finger's flexion [m] (one
        compiled loop, `reach_depth`)."""
        m = self.model
        prefix = f"rh_{finger.upper()}"
        geoms = np.array([g for g in self._hand if m.geom(g).name.split("_C_")[1].startswith(finger)], dtype=np.int64)
        adr = np.array([int(m.joint(f"{prefix}J{k}").qposadr[0]) for k in (4, 3, 2, 1)], dtype=np.int64)
        abduction = m.joint(f"{prefix}J4").range
        j4s = np.linspace(abduction[0], abduction[1], grid[0])
        j3s = np.linspace(0.0, m.joint(f"{prefix}J3").range[1], grid[1])
        j2s = np.linspace(0.0, m.joint(f"{prefix}J2").range[1], grid[2])
        self._set(qpos, knife_pos, knife_rot)  # the knife's pose and the rest of the hand, once
        return float(self._reach_depth(m._address, self.data._address, self.data.qpos, adr, j4s, j3s, j2s, geoms,
                                       self._handle, _DISTANCE_CUTOFF, self._fromto))


def reach_depth(m, d, qpos, adr, j4s, j3s, j2s, geoms, handle, cutoff, fromto) -> float:
    """The deepest penetration [m] of the geoms `geoms` into the geom `handle` over the grid
    `j4s` × `j3s` × `j2s` of a finger's joints (qpos addresses `adr`: J4, J3, J2 and J1 = J2), the
    rest of the simulation's qpos as it is (MuJoCo's kinematics and mj_geomDistance up to `cutoff`
    on the addresses m, d; the least distance and the greatest depth as Python's min and max)."""
    best = -np.inf
    for a in range(j4s.shape[0]):
        for b in range(j3s.shape[0]):
            for c in range(j2s.shape[0]):
                qpos[adr[0]], qpos[adr[1]] = j4s[a], j3s[b]
                qpos[adr[2]] = j2s[c]
                qpos[adr[3]] = j2s[c]
                mj_kinematics(m, d)
                nearest = mj_geomDistance(m, d, geoms[0], handle, cutoff, fromto)
                for i in range(1, geoms.shape[0]):
                    dist = mj_geomDistance(m, d, geoms[i], handle, cutoff, fromto)
                    if dist < nearest:
                        nearest = dist
                depth = -nearest
                if depth > best:
                    best = depth
    return best


def _on_grid(gap) -> tuple[float, float]:
    """(ψ_near, ψ) on the `PIVOT_STEP` grid, each bisected between two steps (NaN: not met)."""
    psi, psi_near = np.nan, np.nan
    for angle in np.arange(PIVOT_STEP, PSI_MAX + 1e-12, PIVOT_STEP):
        g = gap(angle)
        if np.isnan(psi_near) and g <= PSI_TOLERANCE:
            psi_near = _crossing(lambda a: gap(a) - PSI_TOLERANCE, angle - PIVOT_STEP, angle)
        if g <= 0.0:
            psi = _crossing(gap, angle - PIVOT_STEP, angle)
            break
    return psi_near, psi


def _first_within(gap, target: float, speed: float, start: float) -> float:
    """The first pivot angle after `start` [rad] at which `gap(angle)` [m] is at most `target`
    [m], NaN if none up to `PSI_MAX`. Conservative advancement: the gap falls at most `speed`
    [m/rad] (the fastest handle point about ℓ), so a step of (gap − target) / speed cannot pass
    the crossing; steps of at least `PIVOT_STEP`, the crossing bisected (`_crossing`)."""
    angle, g = start, gap(start)
    if g <= target:
        return float(start)
    while angle < PSI_MAX:
        nxt = min(angle + max((g - target) / speed, PIVOT_STEP), PSI_MAX)
        g = gap(nxt)
        if g <= target:
            return _crossing(lambda a: gap(a) - target, angle, nxt)
        angle = nxt
    return np.nan


def _crossing(gap, clear: float, touching: float) -> float:
    """The pivot angle in [clear, touching] at which `gap(angle)` reaches 0, by bisection to
    `PSI_RESOLUTION` (the first angle found touching): ψ is then a continuous function of the
    pinch's posture, not a step of the sweep's grid."""
    while touching - clear > PSI_RESOLUTION:
        mid = 0.5 * (clear + touching)
        if gap(mid) <= 0.0:
            touching = mid
        else:
            clear = mid
    return float(touching)


def _turned(pos: np.ndarray, rot: np.ndarray, point: np.ndarray, axis: np.ndarray, angle: float) -> tuple[np.ndarray, np.ndarray]:
    turn = Rotation.from_rotvec(axis * angle).as_matrix()
    return point + turn @ (pos - point), turn @ rot


__all__ = ["PATH_SAMPLES", "PivotGeometry", "PivotGeometryChecker", "PINCHING_GEOMS", "PALM_GEOMS", "POWER_PALM_GEOMS", "REACH_GRID",
           "SEARCH_REACH_GRID", "PIVOT_STEP", "PSI_MAX", "PSI_RESOLUTION",
           "PSI_TOLERANCE"]
