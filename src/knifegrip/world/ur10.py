"""The UR10 (CB3) arm, built with `mujoco.MjSpec` from Universal Robots' published parameters.

Sources are in /work/shared/reference/ur10.md (cited as §n):

* kinematics: UR's standard DH table (§1-2), ``T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``;
* masses and centres of mass: UR's official DH/dynamics table (§3), CoM in DH frame i;
* inertia tensors: "extracted from URSim", UR ROS 2 description (§4), about the link CoM in
  DH frame i axes, used as full tensors;
* base (link 0) mass 4.0 kg: the ROS value, which ROS itself marks "might be incorrect" (§3);
  the base is welded to its parent, so its mass only enters the total;
* joint limits and torques (§5), collision radii (§7, Menagerie UR10e numbers used for the
  CB3, the closest published set).

Body layout: body ``i`` (``shoulder_link`` ... ``wrist_3_link``) sits at DH frame i-1 and
turns about its local z; its child sits at ``(a_i, 0, d_i)`` rotated by ``Rx(alpha_i)``, so the
MuJoCo chain is the DH chain exactly and link i's inertial is placed by that child transform.
The ``base`` body is UR's controller ``base`` frame (the DH frame 0), which ROS'
``base_link`` is rotated by pi about z from (§1). The site ``flange`` is DH frame 6
(z = flange normal, pointing away from the wrist).

The DH frames all lie in one plane per link; the physical links are offset sideways along
the shoulder, elbow and wrist-1 axes (ROS ``shoulder_offset`` 0.220941 m, net forearm offset
0.049041 m, §2). The collision capsules follow the physical links, not the DH plane.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from knifegrip.errors import ParameterError
from knifegrip.world.collision import ARM_CONAFFINITY, ARM_CONTYPE

# --- published parameters --------------------------------------------------------------------

UR10_JOINTS: tuple[str, ...] = (
    "shoulder_pan",
    "shoulder_lift",
    "elbow",
    "wrist_1",
    "wrist_2",
    "wrist_3",
)
"""Joint names, base to flange; the torque motors carry the same names."""

UR10_LINKS: tuple[str, ...] = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
"""Body names of links 1-6 (ROS names); link i turns with joint i."""

UR10_BASE = "base"
"""Body name of link 0: UR's controller base frame = DH frame 0."""
UR10_FLANGE = "flange"
"""Site name of DH frame 6, the tool flange."""

UR10_DH_D: tuple[float, ...] = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
"""DH offsets d_i [m] (§2)."""
UR10_DH_A: tuple[float, ...] = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
"""DH lengths a_i [m] (§2)."""
UR10_DH_ALPHA: tuple[float, ...] = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
"""DH twists alpha_i [rad] (§2)."""

UR10_LINK_MASSES: tuple[float, ...] = (7.1, 12.7, 4.27, 2.0, 2.0, 0.365)
"""Masses of links 1-6 [kg], UR's table (§3); sum 28.435 kg."""
UR10_LINK_COMS: tuple[tuple[float, float, float], ...] = (
    (0.021, 0.0, 0.027),
    (0.38, 0.0, 0.158),
    (0.24, 0.0, 0.068),
    (0.0, 0.007, 0.018),
    (0.0, 0.007, 0.018),
    (0.0, 0.0, -0.026),
)
"""Centre of mass of link i in DH frame i [m] (§3)."""
UR10_LINK_INERTIAS: tuple[tuple[float, float, float, float, float, float], ...] = (
    (0.03408, 0.03529, 0.02156, 0.00002, -0.00425, 0.00008),
    (0.02814, 0.77068, 0.76943, 0.00005, -0.01561, 0.00002),
    (0.01014, 0.30928, 0.30646, 0.00008, 0.00916, 0.0),
    (0.00296, 0.00222, 0.00258, -0.00001, 0.0, -0.00024),
    (0.00296, 0.00222, 0.00258, -0.00001, 0.0, -0.00024),
    (0.00040, 0.00041, 0.00034, 0.0, 0.0, 0.0),
)
"""Inertia of link i about its CoM, DH frame i axes [kg m^2], MuJoCo ``fullinertia`` order
(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) (§4)."""

UR10_BASE_MASS = 4.0
"""Mass of the base (link 0) [kg]: the ROS value (§3), not in UR's table."""
UR10_BASE_INERTIA: tuple[float, float, float] = (0.0061063308908, 0.0061063308908, 0.01125)
"""Diagonal inertia of the base [kg m^2]: ROS' cylinder r 0.075 m, length 0.038 m (as Menagerie)."""

UR10_TORQUE_LIMITS: tuple[float, ...] = (330.0, 330.0, 150.0, 56.0, 56.0, 56.0)
"""Maximum joint torques [N m] by joint size (4, 4, 3, 2, 2, 2) (§5)."""
UR10_SPEED_LIMITS: tuple[float, ...] = (
    math.radians(120), math.radians(120), math.pi, math.pi, math.pi, math.pi
)
"""Maximum joint speeds [rad/s] (§5); not enforced by the model, used to size the damping."""
UR10_POSITION_LIMITS: tuple[tuple[float, float], ...] = (
    (-2 * math.pi, 2 * math.pi),
    (-2 * math.pi, 2 * math.pi),
    (-math.pi, math.pi),
    (-2 * math.pi, 2 * math.pi),
    (-2 * math.pi, 2 * math.pi),
    (-2 * math.pi, 2 * math.pi),
)
"""Joint ranges [rad]: +-360 deg; the elbow +-180 deg as in ROS and Menagerie (§5: the
mechanical range is +-360 deg, but the shoulder blocks the forearm beyond about +-pi)."""

UR10_ARMATURE: tuple[float, ...] = (0.1,) * 6
"""Joint armature [kg m^2]. It stands for the gear-reduced rotor inertia n^2 J_rotor (a ~100:1
harmonic drive makes a ~1e-5 kg m^2 rotor look like ~0.1 kg m^2); UR publishes no value, so
this is Menagerie's UR10e value. It also keeps the light wrist links well conditioned."""
_DAMPING_FRACTION = 0.03
UR10_JOINT_DAMPING: tuple[float, ...] = tuple(
    _DAMPING_FRACTION * tau / w for tau, w in zip(UR10_TORQUE_LIMITS, UR10_SPEED_LIMITS)
)
"""Viscous joint damping [N m s/rad]: small on purpose, so the torque controller does the work;
at full joint speed it costs 3 % of the joint's torque limit (4.7, 4.7, 1.4, 0.53, 0.53,
0.53). Not an identified friction value (Menagerie's 350/200/30 suit its position servos)."""

SHOULDER_OFFSET = 0.220941
"""Sideways offset of the upper-arm centreline along the shoulder-lift axis [m] (§2)."""
FOREARM_OFFSET = SHOULDER_OFFSET - 0.1719
"""Net sideways offset of the forearm centreline (shoulder_offset + elbow_offset) [m] (§2)."""

COLLISION_GROUP = 3
"""Geom group of the collision capsules (hidden in the viewer by default, as in Menagerie)."""
VISUAL_GROUP = 1
"""Geom group of the visual copies (contype = conaffinity = 0)."""

_NAMESPACE = "ur10/"  # temporary prefix of the attach step, removed afterwards
_JOINT_COLOUR = (0.49, 0.678, 0.8, 1.0)  # UR blue caps
_LINK_COLOUR = (0.82, 0.82, 0.82, 1.0)  # aluminium tubes


@dataclass(frozen=True)
class Ur10Spec:
    """The arm's elements inside the parent spec (live references, edits change the spec)."""

    base: mujoco.MjsBody
    links: tuple[mujoco.MjsBody, ...]
    """Links 1-6, base to flange."""
    joints: tuple[mujoco.MjsJoint, ...]
    actuators: tuple[mujoco.MjsActuator, ...]
    flange: mujoco.MjsSite
    """DH frame 6; child bodies go into ``flange.parent`` (the ``wrist_3_link``)."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def actuator_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.actuators)


@dataclass(frozen=True)
class _Shape:
    """One collision shape of a link, in the link's body frame (DH frame i-1 turned by q_i) [m]."""

    name: str
    kind: str  # "capsule" or "cylinder"
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float
    colour: tuple[float, float, float, float]


def _link_shapes() -> tuple[tuple[_Shape, ...], ...]:
    """Collision shapes of links 1-6 (§7 radii; endpoints relative to the joints as in Menagerie).

    Every joint housing lies on its own joint's axis (the body's z), so it turns with either
    neighbour alike. The tubes run between the joint axes at the physical sideways offsets.
    """
    d1, _, _, d4, d5, d6 = UR10_DH_D
    a2, a3 = UR10_DH_A[1], UR10_DH_A[2]
    s, f = SHOULDER_OFFSET, FOREARM_OFFSET
    blue, grey = _JOINT_COLOUR, _LINK_COLOUR
    r_pan = 0.078
    return (
        # shoulder: vertical housing of the pan joint; its lower cap stays 2 mm above the base plane
        (
            _Shape(
                "shoulder_pan_housing", "capsule", (0, 0, r_pan + 0.002), (0, 0, d1), r_pan, blue
            ),
        ),
        # upper arm: shoulder-lift housing on the lift axis, tube from shoulder to elbow
        (
            _Shape(
                "shoulder_lift_housing", "capsule", (0, 0, s - 0.13), (0, 0, s + 0.03), 0.078, blue
            ),
            _Shape("upper_arm_tube", "capsule", (0, 0, s), (a2, 0, s), 0.06, grey),
        ),
        # forearm: elbow housing spanning the forearm and upper-arm planes, tube to wrist 1
        (
            _Shape("elbow_housing", "capsule", (0, 0, f + 0.015), (0, 0, s + 0.008), 0.058, blue),
            _Shape("forearm_tube", "capsule", (0, 0, f), (a3, 0, f), 0.043, grey),
        ),
        # wrist 1: housing on the wrist-1 axis from the forearm plane to the wrist-2 axis
        (_Shape("wrist_1_housing", "capsule", (0, 0, f - 0.01), (0, 0, d4 - 0.005), 0.05, blue),),
        # wrist 2: housing on the wrist-2 axis down to the wrist-3 axis
        (_Shape("wrist_2_housing", "capsule", (0, 0, -0.015), (0, 0, d5 - 0.005), 0.046, blue),),
        # wrist 3: housing whose cap reaches the flange plane, flat flange cylinder 40 mm long
        (
            _Shape("wrist_3_housing", "capsule", (0, 0, -0.015), (0, 0, d6 - 0.046), 0.046, blue),
            _Shape("flange_disc", "cylinder", (0, 0, d6 - 0.04), (0, 0, d6), 0.046, grey),
        ),
    )


def _rx_quat(alpha: float) -> list[float]:
    """Quaternion (w, x, y, z) of a rotation by alpha [rad] about x."""
    return [math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0]


def _rx(alpha: float) -> np.ndarray:
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _sym(ixx: float, iyy: float, izz: float, ixy: float, ixz: float, iyz: float) -> np.ndarray:
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _add_shape(body: mujoco.MjsBody, shape: _Shape) -> None:
    """Collision geom (arm bits, group 3) plus a visual copy (no contacts, group 1)."""
    capsule = shape.kind == "capsule"
    kind = mujoco.mjtGeom.mjGEOM_CAPSULE if capsule else mujoco.mjtGeom.mjGEOM_CYLINDER
    fromto = [*shape.start, *shape.end]
    body.add_geom(
        name=shape.name,
        type=kind,
        fromto=fromto,
        size=[shape.radius, 0.0, 0.0],
        contype=ARM_CONTYPE,
        conaffinity=ARM_CONAFFINITY,
        group=COLLISION_GROUP,
        rgba=list(shape.colour),
    )
    body.add_geom(
        name=f"{shape.name}_visual",
        type=kind,
        fromto=fromto,
        size=[shape.radius, 0.0, 0.0],
        contype=0,
        conaffinity=0,
        group=VISUAL_GROUP,
        rgba=list(shape.colour),
    )


def _vector(value: Sequence[float], name: str, size: int) -> np.ndarray:
    out = np.asarray(value, dtype=float)
    if out.shape != (size,) or not np.all(np.isfinite(out)):
        raise ParameterError(f"{name} must be {size} finite numbers, got {value!r}.")
    return out


def _build(
    pos: np.ndarray, quat: np.ndarray, damping: np.ndarray, armature: np.ndarray
) -> tuple[mujoco.MjSpec, Ur10Spec]:
    """The arm alone in its own spec (radians), names without any prefix."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    base = spec.worldbody.add_body(name=UR10_BASE, pos=pos.tolist(), quat=quat.tolist())
    base.explicitinertial = True
    base.mass = UR10_BASE_MASS
    base.inertia = list(UR10_BASE_INERTIA)
    # base casting: ROS' cylinder (r 0.075 m, 0.038 m high) standing on the base plane
    casting = _Shape("base_housing", "cylinder", (0, 0, 0), (0, 0, 0.038), 0.075, _LINK_COLOUR)
    _add_shape(base, casting)

    parent, child_pos, child_quat = base, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    links, joints = [], []
    for i, shapes in enumerate(_link_shapes()):
        body = parent.add_body(name=UR10_LINKS[i], pos=child_pos, quat=child_quat)
        lo, hi = UR10_POSITION_LIMITS[i]
        joints.append(
            body.add_joint(
                name=UR10_JOINTS[i],
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0.0, 0.0, 1.0],
                range=[lo, hi],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                damping=float(damping[i]),
                armature=float(armature[i]),
            )
        )
        # DH frame i in this body: translate (a_i, 0, d_i), then rotate Rx(alpha_i).
        p = np.array([UR10_DH_A[i], 0.0, UR10_DH_D[i]])
        r = _rx(UR10_DH_ALPHA[i])
        body.explicitinertial = True
        body.mass = UR10_LINK_MASSES[i]
        body.ipos = (p + r @ np.asarray(UR10_LINK_COMS[i])).tolist()
        inertia = r @ _sym(*UR10_LINK_INERTIAS[i]) @ r.T
        body.fullinertia = [
            inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]
        ]
        for shape in shapes:
            _add_shape(body, shape)
        links.append(body)
        parent, child_pos, child_quat = body, p.tolist(), _rx_quat(UR10_DH_ALPHA[i])
    flange = parent.add_site(name=UR10_FLANGE, pos=child_pos, quat=child_quat, size=[0.005, 0, 0])

    actuators = [
        spec.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ctrlrange=[-tau, tau],
            forcerange=[-tau, tau],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
        for name, tau in zip(UR10_JOINTS, UR10_TORQUE_LIMITS)
    ]
    return spec, Ur10Spec(base, tuple(links), tuple(joints), tuple(actuators), flange)


def add_ur10(
    parent: mujoco.MjsBody,
    *,
    pos: Sequence[float] = (0.0, 0.0, 0.0),
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    prefix: str = "",
    damping: Sequence[float] = UR10_JOINT_DAMPING,
    armature: Sequence[float] = UR10_ARMATURE,
) -> Ur10Spec:
    """Add the UR10 with its six torque motors under ``parent`` of an existing spec.

    Args:
        parent: body of the target spec the arm's base is fixed to.
        pos: base (DH frame 0) position in ``parent`` [m].
        quat: base orientation in ``parent`` (w, x, y, z), normalised here.
        prefix: prepended to every name (bodies, joints, geoms, site, actuators).
        damping: viscous damping per joint [N m s/rad].
        armature: armature per joint [kg m^2].

    Raises:
        ParameterError: a malformed pos, quat, damping or armature.
    """
    pos_v = _vector(pos, "pos", 3)
    quat_v = _vector(quat, "quat", 4)
    norm = float(np.linalg.norm(quat_v))
    if norm < 1e-9:
        raise ParameterError(f"quat must be a non-zero quaternion, got {quat!r}.")
    damping_v = _vector(damping, "damping", 6)
    armature_v = _vector(armature, "armature", 6)
    if np.any(damping_v < 0) or np.any(armature_v < 0):
        raise ParameterError("damping and armature must be non-negative.")

    # MjsBody gives no access to its spec, which the actuators need; so the arm is built in a
    # spec of its own and grafted on. Attaching with an empty prefix makes MuJoCo warn, hence
    # a temporary namespace that is replaced by `prefix` afterwards.
    _, arm = _build(pos_v, quat_v / norm, damping_v, armature_v)
    parent.add_frame().attach_body(arm.base, _NAMESPACE, "")
    for element in (
        arm.base,
        *arm.base.find_all("body"),
        *arm.base.find_all("joint"),
        *arm.base.find_all("geom"),
        *arm.base.find_all("site"),
        *arm.actuators,
    ):
        element.name = prefix + element.name.removeprefix(_NAMESPACE)
    for actuator in arm.actuators:
        actuator.target = prefix + actuator.target.removeprefix(_NAMESPACE)
    return arm


# --- pure-numpy kinematics -------------------------------------------------------------------


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha), 4x4."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def ur10_frames(q: Sequence[float]) -> np.ndarray:
    """DH frames 0-6 in the base frame, shape (7, 4, 4); frame 6 is the flange.

    Args:
        q: joint angles [rad], shape (6,).

    Raises:
        ParameterError: q is not 6 finite numbers.
    """
    q_v = _vector(q, "q", 6)
    frames = np.empty((7, 4, 4))
    frames[0] = np.eye(4)
    for i in range(6):
        frames[i + 1] = frames[i] @ _dh(q_v[i], UR10_DH_D[i], UR10_DH_A[i], UR10_DH_ALPHA[i])
    return frames


def ur10_fk(q: Sequence[float]) -> np.ndarray:
    """Flange pose (DH frame 6) in the base frame, 4x4 homogeneous [m].

    Args:
        q: joint angles [rad], shape (6,).

    Raises:
        ParameterError: q is not 6 finite numbers.
    """
    return ur10_frames(q)[6]


__all__ = [
    "FOREARM_OFFSET",
    "SHOULDER_OFFSET",
    "UR10_ARMATURE",
    "UR10_BASE",
    "UR10_BASE_MASS",
    "UR10_DH_A",
    "UR10_DH_ALPHA",
    "UR10_DH_D",
    "UR10_FLANGE",
    "UR10_JOINTS",
    "UR10_JOINT_DAMPING",
    "UR10_LINKS",
    "UR10_LINK_COMS",
    "UR10_LINK_INERTIAS",
    "UR10_LINK_MASSES",
    "UR10_POSITION_LIMITS",
    "UR10_SPEED_LIMITS",
    "UR10_TORQUE_LIMITS",
    "Ur10Spec",
    "add_ur10",
    "ur10_fk",
    "ur10_frames",
]
