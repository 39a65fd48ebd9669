"""The right Shadow Dexterous Hand E-series, with Shadow's names and torque motors.

`add_shadow_hand` grafts the OpenAI hand shipped with gymnasium-robotics (``hand/reach.xml``
= ``robot.xml`` + ``shared.xml`` + ``shared_asset.xml``, read as files through
`importlib.util.find_spec`; no environment is created) onto a mount site or frame of an existing
`mujoco.MjSpec`, forearm included, and turns it into the model of Xue & Jia (Sec. IV, fn. 6):

* **Shadow's names.** Shadow numbers joints from the fingertip starting at 1 (J1 distal,
  J2 middle, J3 MCP, J4 abduction, LFJ5 metacarpal, WRJ1 pitch, WRJ2 yaw); the gym model
  starts at 0, so **every gym joint name is one lower** than Shadow's for the same joint:
  gym ``FFJ0`` = ``rh_FFJ1``, gym ``THJ4`` = ``rh_THJ5``, gym ``WRJ1`` = ``rh_WRJ2``
  (`GYM_TO_SHADOW`; shadow_hand.md §1). Bodies keep the gym names with ``rh_``
  (``rh_forearm`` … ``rh_thdistal``, as in Shadow's URDF); geoms are ``rh_C_<body>``
  (collision) and ``rh_V_<body>`` (visual mesh); motors are named after their joint.
* **Torque motors** (gear 1, no bias) replace the 20 position actuators; limits in
  `HAND_TORQUE_LIMITS`.
* **Coupling** J1 = J2 of FF, MF, RF, LF by stiff joint equality constraints replaces the
  gym's 44 fixed tendons; the J2 motor drives the pair (the real hand's single "J0" motor).
* **Fingertips**: the gym's distal capsules (condim 4), a site ``rh_<f>tip`` at the centre of
  each tip cap (the paper's "tip center", fn. 4) and the surface as data (`FINGERTIPS`).

Placement: the forearm mesh origin (the centre of its base plate) is at the mount, the
fingers point along the mount's +z at q = 0, the palm faces the mount's −y and the thumb is on
its +x side; the wrist-yaw axis is at (0, −0.01, 0.216) m in the mount frame.

Joint ranges, damping 0.1 / armature 0.001 / frictionloss 0.001 / limit margin 0.01 (wrist:
damping 0.5, armature 0.005), masses and collision primitives are the gym model's, unchanged.
The ranges differ from the real hand (shadow_hand.md §1): ?FJ3 is 0…1.571 (real −15°…90°),
THJ2 ±0.524 (real ±40°), THJ1 −1.571…0 (sign flipped; real −15°…90°), WRJ2 −0.489…0.14
(real −30°…10°). The joint margin makes each limit act from 0.01 rad inside the range: a joint
left at a range end (q = 0 for J1–J3) settles ≈ 0.01 rad inside it, and a motor at full torque
stops ≈ 0.003 rad short of the limit.
"""

from __future__ import annotations

import functools
import importlib.util
import types
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from knifegrip.errors import KnifegripError
from knifegrip.world.collision import HAND_CONAFFINITY, HAND_CONTYPE

PREFIX = "rh_"
"""Name prefix of every element the hand adds to the scene."""

FINGERS: tuple[str, ...] = ("th", "ff", "mf", "rf", "lf")
"""Finger keys in the paper's order: finger 1 = thumb, 2 = index ("first") … 5 = little."""

FINGER_JOINTS: Mapping[str, tuple[str, ...]] = types.MappingProxyType(
    {
        "th": ("rh_THJ5", "rh_THJ4", "rh_THJ3", "rh_THJ2", "rh_THJ1"),
        "ff": ("rh_FFJ4", "rh_FFJ3", "rh_FFJ2", "rh_FFJ1"),
        "mf": ("rh_MFJ4", "rh_MFJ3", "rh_MFJ2", "rh_MFJ1"),
        "rf": ("rh_RFJ4", "rh_RFJ3", "rh_RFJ2", "rh_RFJ1"),
        "lf": ("rh_LFJ5", "rh_LFJ4", "rh_LFJ3", "rh_LFJ2", "rh_LFJ1"),
    }
)
"""Joints of each finger from the palm outwards (base/abduction … J1 distal)."""

WRIST_JOINTS: tuple[str, ...] = ("rh_WRJ2", "rh_WRJ1")
"""Wrist yaw (proximal, radial/ulnar, axis y) and pitch (distal, flex/extend, axis x)."""

HAND_JOINTS: tuple[str, ...] = (
    *WRIST_JOINTS,
    *(j for f in ("ff", "mf", "rf", "lf", "th") for j in FINGER_JOINTS[f]),
)
"""All 24 hand joints in kinematic-tree order (the order of their qpos/qvel entries)."""

COUPLED_JOINTS: Mapping[str, str] = types.MappingProxyType(
    {f"rh_{f}J1": f"rh_{f}J2" for f in ("FF", "MF", "RF", "LF")}
)
"""Distal joint J1 -> middle joint J2 that it follows 1:1. J1 has no motor."""

ACTUATED_JOINTS: tuple[str, ...] = tuple(j for j in HAND_JOINTS if j not in COUPLED_JOINTS)
"""The 20 joints that carry a motor (motor name = joint name), in `HAND_JOINTS` order."""

_FINGER_LIMITS = {"J4": 0.9, "J3": 0.9, "J2": 0.7245}
HAND_TORQUE_LIMITS: Mapping[str, float] = types.MappingProxyType(
    {
        "rh_WRJ2": 4.785,
        "rh_WRJ1": 2.175,
        **{
            f"rh_{f}{j}": tau
            for f in ("FF", "MF", "RF", "LF")
            for j, tau in _FINGER_LIMITS.items()
        },
        "rh_LFJ5": 0.9,
        "rh_THJ5": 2.3722,
        "rh_THJ4": 1.45,
        "rh_THJ3": 0.99,
        "rh_THJ2": 0.99,
        "rh_THJ1": 0.81,
    }
)
"""Symmetric motor limit per actuated joint [N·m]: ctrlrange = forcerange = ±limit, gear 1.

Source: the ``forcerange`` of the gym model's position actuators (gymnasium-robotics 1.4.2
``hand/shared.xml``, OpenAI's hand; shadow_hand.md §3)::

    motor (Shadow)        gym actuator   limit [N·m]
    WRJ2 wrist yaw        A_WRJ1         4.785
    WRJ1 wrist pitch      A_WRJ0         2.175
    ?FJ4 abduction        A_?FJ3         0.9
    ?FJ3 MCP flexion      A_?FJ2         0.9
    ?FJ2 PIP (+ J1)       A_?FJ1         0.7245
    LFJ5 metacarpal       A_LFJ4         0.9
    THJ5 base rotation    A_THJ4         2.3722
    THJ4 proximal         A_THJ3         1.45
    THJ3 hub              A_THJ2         0.99
    THJ2 middle           A_THJ1         0.99
    THJ1 distal           A_THJ0         0.81
"""

GYM_TO_SHADOW: Mapping[str, str] = types.MappingProxyType(
    {
        "robot0:WRJ1": "rh_WRJ2",
        "robot0:WRJ0": "rh_WRJ1",
        **{f"robot0:{f}J{i}": f"rh_{f}J{i + 1}" for f in ("FF", "MF", "RF") for i in range(4)},
        **{f"robot0:{f}J{i}": f"rh_{f}J{i + 1}" for f in ("LF", "TH") for i in range(5)},
    }
)
"""Gym joint name -> Shadow joint name (index + 1). Gym actuator ``A_X`` drove gym joint X."""

DISTAL_BODIES: Mapping[str, str] = types.MappingProxyType({f: f"rh_{f}distal" for f in FINGERS})
"""Distal link of each finger."""

FINGERTIP_SITES: Mapping[str, str] = types.MappingProxyType({f: f"rh_{f}tip" for f in FINGERS})
"""Fingertip site of each finger, at `FingertipSurface.tip_center` with the distal body's axes."""

COUPLING_SOLREF: tuple[float, float] = (0.005, 1.0)
"""J1 = J2 equality solref (time constant [s], damping ratio); MuJoCo's default is 0.02 1."""

COUPLING_SOLIMP: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
"""J1 = J2 equality solimp: impedance 0.99 at zero violation rising to 0.999 at 0.001 rad.

With these the distal joint lags the middle one by < 2e-4 rad, flexing at full torque or holding
0.3 N·m on the distal link; MuJoCo's defaults give 0.012–0.014 rad (tests/test_shadow_hand.py).
"""

FOREARM_OFFSET: tuple[float, float, float] = (0.0, -0.01, -0.04)
"""Forearm body origin in the mount frame [m]. The gym places the forearm mesh (origin =
base-plate centre, bottom face of the mesh) at (0, 0.01, 0.04) in the forearm frame."""


@dataclass(frozen=True)
class FingertipSurface:
    """Smooth contact surface of one fingertip, in the frame of its distal body (paper σ_i).

    The surface is the capsule collision geom of the distal link: a cylinder of `radius`
    around the segment ``pos ± half_length·axis``, closed by hemispheres. Contacts on the
    fingertip occur on the end cap, a sphere of `radius` about `tip_center` (= the site):
    the cap point with outward unit normal m (m·axis ≥ 0) is ``tip_center + radius·m``.

    Attributes:
        finger: finger key, one of `FINGERS`.
        body: distal body, the frame of all vectors here.
        geom: collision geom.
        site: fingertip site (at `tip_center`, axes = body axes).
        geom_type: MuJoCo geom type (capsule).
        size: MuJoCo geom size (radius, half-length, 0) [m].
        pos: geom centre [m].
        quat: geom orientation (w, x, y, z).
        axis: unit capsule axis, from the distal joint towards the tip.
        tip_center: centre of the tip hemisphere [m].
        pad_normal: outward unit normal of the pad (palmar side): the direction the tip moves
            when the distal joint flexes.
    """

    finger: str
    body: str
    geom: str
    site: str
    geom_type: mujoco.mjtGeom
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    axis: tuple[float, float, float]
    tip_center: tuple[float, float, float]
    pad_normal: tuple[float, float, float]

    @property
    def radius(self) -> float:
        """Capsule radius [m]."""
        return self.size[0]

    @property
    def half_length(self) -> float:
        """Half-length of the capsule's cylinder [m]."""
        return self.size[1]

    def surface_point(self, normal: ArrayLike) -> NDArray[np.float64]:
        """Point of the surface whose outward normal is `normal` (body frame) [m].

        Unique on the caps; for a normal perpendicular to the axis (the cylinder, where a whole
        segment shares the normal) the midpoint of that segment is returned.

        Raises:
            ValueError: if `normal` is not a finite nonzero 3-vector.
        """
        m = np.asarray(normal, dtype=float)
        norm = float(np.linalg.norm(m)) if m.shape == (3,) else 0.0
        if not np.isfinite(norm) or norm == 0.0:
            raise ValueError(f"normal must be a finite nonzero 3-vector, got {normal!r}")
        m = m / norm
        axis = np.asarray(self.axis)
        along = float(m @ axis)
        end = float(np.sign(along)) if abs(along) > 1e-12 else 0.0
        return np.asarray(self.pos) + end * self.half_length * axis + self.radius * m


def _fingertip(finger: str, radius: float, half_length: float,
               pad_normal: tuple[float, float, float]) -> FingertipSurface:
    """Gym distal capsule: from the distal joint (z = 0) to z = 2·half_length, axis +z."""
    return FingertipSurface(
        finger=finger,
        body=f"{PREFIX}{finger}distal",
        geom=f"{PREFIX}C_{finger}distal",
        site=f"{PREFIX}{finger}tip",
        geom_type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=(radius, half_length, 0.0),
        pos=(0.0, 0.0, half_length),
        quat=(1.0, 0.0, 0.0, 0.0),
        axis=(0.0, 0.0, 1.0),
        tip_center=(0.0, 0.0, 2.0 * half_length),
        pad_normal=pad_normal,
    )


FINGERTIPS: Mapping[str, FingertipSurface] = types.MappingProxyType(
    {
        # Thumb: THJ1 turns about +y with q < 0 when flexing (gym range -1.571…0): tip to -x.
        "th": _fingertip("th", 0.00918, 0.013, (-1.0, 0.0, 0.0)),
        # Fingers: J1 turns about +x with q > 0 when flexing: the tip moves to -y.
        **{f: _fingertip(f, 0.00705, 0.012, (0.0, -1.0, 0.0)) for f in ("ff", "mf", "rf", "lf")},
    }
)
"""Fingertip surface of each finger (capsules r 0.00705 m, hl 0.012 m; thumb r 0.00918, hl 0.013).

Capsules rather than ellipsoids: they are the gym model's own tip primitives, so the surface
the planner solves on is exactly the one the simulator collides, and MuJoCo collides capsules
analytically against planes, boxes, capsules and spheres (ellipsoids go through the general
convex solver). The tip cap is a sphere, smooth with a unique point per normal, which is all
the antipodal solve needs (paper Sec. II-B).
"""

_MESH_DIR = ("stls", "hand")
_GYM_CLASSES = ("robot0:asset_class", "robot0:DC_Hand", "robot0:D_Vizual", "robot0:D_Touch",
                "robot0:free")
_PLACEHOLDER_GEOMS = ("robot0:V_thbase", "robot0:V_thhub")
"""Mesh-less 1 mm boxes of the gym model that were collidable (contype 1, conaffinity 1)."""
_KEPT_MATERIALS = ("robot0:MatViz", "robot0:MatColl")


@functools.cache
def _assets_dir() -> Path:
    """``gymnasium_robotics/envs/assets`` of the installed package.

    Raises:
        KnifegripError: if the hand model files are not on the file system.
    """
    # importlib.resources.files() would execute gymnasium_robotics/__init__.py, which imports
    # gymnasium, registers every environment and prints a notice on stdout; find_spec resolves
    # the same installed package directory without running it.
    found = importlib.util.find_spec("gymnasium_robotics")
    if found is None or not found.submodule_search_locations:
        raise KnifegripError("gymnasium-robotics is not installed; it provides the Shadow Hand model")
    path = Path(found.submodule_search_locations[0]) / "envs" / "assets"
    if not (path / "hand" / "reach.xml").is_file() or not path.joinpath(*_MESH_DIR).is_dir():
        raise KnifegripError(
            f"the Shadow Hand model files of gymnasium-robotics are not at {path}; "
            "install gymnasium-robotics as a regular (unzipped) package"
        )
    return path


def _strip(name: str) -> str:
    return name.removeprefix("robot0:")


def _load_gym_hand() -> tuple[mujoco.MjSpec, list[tuple[str, str]]]:
    """The gym hand renamed to Shadow's names without the prefix, and its contact pairs."""
    assets = _assets_dir()
    hand = mujoco.MjSpec.from_file(str(assets / "hand" / "reach.xml"))
    pairs: list[tuple[str, str]] = []
    for pair in hand.pairs:
        names = (_strip(pair.geomname1), _strip(pair.geomname2))
        if names not in pairs:  # the gym lists C_lfdistal-C_rfdistal twice
            pairs.append(names)

    # Non-tree elements are dropped rather than carried into the scene by the attach:
    # * 44 fixed tendons. Four (T_?FJ1c) couple gym J0/J1 by a ±0.001 length *limit*, which
    #   MuJoCo's docs advise against (both sides can bind) and which the paper replaces by
    #   equality constraints over joint angles (fn. 6); they become joint equalities below.
    #   The other 40 are OpenAI's tendon-space bookkeeping of the real hand (single-joint and
    #   J0+J1 "u"/"d" tendons): no stiffness, damping, friction or actuator, and length
    #   ranges wider than the joint ranges allow, so they never bind and act on nothing.
    # * 20 position actuators (become torque motors), 29 sensors and the 5 touch sites
    #   (sensors belong to the scene's sensing module), the pairs (re-added with new names).
    for group in (hand.tendons, hand.actuators, hand.sensors, hand.pairs):
        for element in list(group):
            hand.delete(element)
    for site in list(hand.sites):
        if site.name.startswith("robot0:Tch_"):
            hand.delete(site)
    for name in _PLACEHOLDER_GEOMS:
        hand.delete(hand.geom(name))
    # reach.xml's scene assets (skybox, floor and object textures/materials) stay behind.
    for texture in list(hand.textures):
        hand.delete(texture)
    for material in list(hand.materials):
        if material.name not in _KEPT_MATERIALS:
            hand.delete(material)

    # Absolute mesh paths: the scene compiles, and its to_xml() reloads, from any directory.
    hand.meshdir = ""
    for mesh in hand.meshes:
        mesh.file = str(assets.joinpath(*_MESH_DIR, Path(mesh.file).name))
        mesh.name = _strip(mesh.name)
    for material in hand.materials:
        material.name = _strip(material.name)
    # The default classes keep their gym names (attached as "rh_robot0:…"): renaming a class
    # before attaching makes MjSpec.to_xml() segfault in mujoco 4.0.1. Their geom material is
    # not re-prefixed by the attach, so it is cleared; every geom names its material itself.
    for class_name in _GYM_CLASSES:
        hand.find_default(class_name).geom.material = ""

    for body in hand.bodies:
        body.name = _strip(body.name)
    for joint in hand.joints:
        joint.name = GYM_TO_SHADOW[joint.name].removeprefix(PREFIX)
        joint.userdata = []  # OpenAI's joint ids, read by nothing
    for geom in hand.geoms:  # references are by name: rename them together
        geom.name = _strip(geom.name)
        geom.meshname = _strip(geom.meshname)
        geom.material = _strip(geom.material)
        collides = geom.name.startswith("C_")
        geom.contype = HAND_CONTYPE if collides else 0
        geom.conaffinity = HAND_CONAFFINITY if collides else 0
    for finger, tip in FINGERTIPS.items():
        hand.geom(tip.geom.removeprefix(PREFIX)).condim = 4
        site = hand.site(f"robot0:S_{finger}tip")
        site.name = tip.site.removeprefix(PREFIX)
        site.pos = tip.tip_center
        site.userdata = []
    return hand, pairs


def _adopt_globals(child: mujoco.MjSpec, parent: mujoco.MjSpec) -> None:
    """Copy the parent's <option>/<size> into the child: the scene's win and attaching the
    child reports no "Attach conflict" (gym: iterations 20, njmax 500, nuser_* …)."""
    for name in ("timestep", "iterations", "ls_iterations", "ls_tolerance", "noslip_iterations", "tolerance",
                 "impratio", "cone", "solver", "jacobian", "integrator", "enableflags", "disableflags"):
        setattr(child.option, name, getattr(parent.option, name))
    for name in ("njmax", "nconmax", "nstack", "memory", "nuserdata", "nkey", "nuser_body",
                 "nuser_jnt", "nuser_geom", "nuser_site", "nuser_cam", "nuser_tendon",
                 "nuser_actuator", "nuser_sensor"):
        setattr(child, name, getattr(parent, name))


@dataclass(frozen=True)
class ShadowHandSpec:
    """The hand's elements inside the scene spec (their names are the module constants).

    Attributes:
        forearm: root body ``rh_forearm`` (4 kg, no joint: fixed to the mount).
        palm: body ``rh_palm`` (origin on the wrist-pitch axis, z toward the fingers).
        motors: the 20 torque motors, in `ACTUATED_JOINTS` order.
        couplings: the 4 J1 = J2 joint equalities (FF, MF, RF, LF).
        pairs: the 18 explicit finger–finger/thumb–palm contact pairs (condim 1).
        fingertips: fingertip surfaces, keyed by `FINGERS`.
    """

    forearm: mujoco.MjsBody
    palm: mujoco.MjsBody
    motors: tuple[mujoco.MjsActuator, ...]
    couplings: tuple[mujoco.MjsEquality, ...]
    pairs: tuple[mujoco.MjsPair, ...]
    fingertips: Mapping[str, FingertipSurface]


def add_shadow_hand(
    spec: mujoco.MjSpec,
    mount: mujoco.MjsSite | mujoco.MjsFrame,
    *,
    coupling_solref: tuple[float, float] = COUPLING_SOLREF,
    coupling_solimp: tuple[float, float, float, float, float] = COUPLING_SOLIMP,
) -> ShadowHandSpec:
    """Attach the right Shadow Hand, forearm included, to `mount` (a site or frame of `spec`).

    The forearm base sits at the mount, the fingers point along its +z, the palm faces its −y.
    The scene keeps its own <option>/<size>. Adds 24 joints (`HAND_JOINTS`), 20 torque motors
    (`HAND_TORQUE_LIMITS`), 4 joint equalities J1 = J2 with `coupling_solref` (time constant
    [s], damping ratio) and `coupling_solimp`, 18 contact pairs, 12 meshes and 2 materials.

    Raises:
        TypeError: if `mount` is neither an MjsSite nor an MjsFrame.
        ValueError: if `spec` already has a hand or the coupling parameters are invalid.
        KnifegripError: if the gymnasium-robotics model files cannot be found.
    """
    if not isinstance(mount, (mujoco.MjsSite, mujoco.MjsFrame)):
        raise TypeError(f"mount must be an MjsSite or MjsFrame, got {type(mount).__name__}")
    if spec.body(f"{PREFIX}forearm") is not None:
        raise ValueError(f"spec already has a body '{PREFIX}forearm'; add the hand only once")
    if len(coupling_solref) != 2 or not (coupling_solref[0] > 0 and coupling_solref[1] > 0):
        raise ValueError(
            f"coupling_solref must be (timeconst > 0, dampratio > 0), got {coupling_solref}"
        )
    if len(coupling_solimp) != 5 or not all(0 < d < 1 for d in coupling_solimp[:2]):
        raise ValueError(
            f"coupling_solimp must be 5 numbers with d0, dwidth in (0, 1), got {coupling_solimp}"
        )

    hand, gym_pairs = _load_gym_hand()
    _adopt_globals(hand, spec)
    forearm = hand.body("forearm")
    forearm.pos = FOREARM_OFFSET
    forearm.quat = (1.0, 0.0, 0.0, 0.0)
    mount.attach_body(forearm, PREFIX, "")

    pairs = tuple(
        spec.add_pair(
            name=f"{PREFIX}{g1}__{g2}", geomname1=PREFIX + g1, geomname2=PREFIX + g2, condim=1
        )
        for g1, g2 in gym_pairs
    )
    couplings = tuple(
        spec.add_equality(
            name=f"{distal}_{middle.removeprefix(PREFIX)}",
            type=mujoco.mjtEq.mjEQ_JOINT,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            name1=distal,
            name2=middle,
            data=[0.0, 1.0] + [0.0] * 10,  # polycoef 0 1 0 0 0: q(J1) = q(J2); rest unused
            solref=list(coupling_solref),
            solimp=list(coupling_solimp),
        )
        for distal, middle in COUPLED_JOINTS.items()
    )
    motors = tuple(
        spec.add_actuator(
            name=joint,
            target=joint,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ctrlrange=[-HAND_TORQUE_LIMITS[joint], HAND_TORQUE_LIMITS[joint]],
            forcerange=[-HAND_TORQUE_LIMITS[joint], HAND_TORQUE_LIMITS[joint]],
        )
        for joint in ACTUATED_JOINTS
    )
    return ShadowHandSpec(
        forearm=spec.body(f"{PREFIX}forearm"),
        palm=spec.body(f"{PREFIX}palm"),
        motors=motors,
        couplings=couplings,
        pairs=pairs,
        fingertips=FINGERTIPS,
    )


def hand_collision_geoms(model: mujoco.MjModel) -> list[str]:
    """Names of the Shadow Hand's collision geoms, in model order: each one has tactile sensing
    (the rows of `Reading.tactile_*`)."""
    return [model.geom(i).name for i in range(model.ngeom) if model.geom(i).name.startswith(f"{PREFIX}C_")]


def hand_dofs(model: mujoco.MjModel) -> np.ndarray:
    """The model's dof address of each of `HAND_JOINTS`, in that order (the hand's joint vector)."""
    return np.array([int(model.joint(name).dofadr[0]) for name in HAND_JOINTS])
