"""The scene: table, cutting board, UR10, F/T sensor, Shadow Hand and a free knife.

Everything is assembled with `mujoco.MjSpec`; no monolithic XML is written by hand. The
world frame has z up, the floor at z = 0 and the arm's base on the table top; the cutting
board lies on the table in front of the arm. The knife is one free body held by nothing but
contact: it starts in its resting pose K0 on the board (see `knifegrip.geometry.resting`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

import mujoco
import numpy as np

from knifegrip.geometry import KnifeSpec, handle_end, knife_solids, point_p0, resting_pose
from knifegrip.world import collision
from knifegrip.world.contact import (
    ContactSettings,
    apply_physics_options,
    configure_board_geom,
    configure_knife_geom,
)
from knifegrip.world.shadow_hand import HAND_JOINTS, add_shadow_hand
from knifegrip.world.ur10 import UR10_JOINTS, add_ur10

TABLE_TOP_Z = 0.74
"""Height of the table top above the floor [m] (a kitchen counter is 0.85-0.95 m; a lab table 0.74 m)."""

FT_SENSOR_MASS = 0.1
"""Mass of the 6-axis F/T sensor [kg] (a small ATI-class sensor: Mini45 0.092 kg)."""
FT_SENSOR_RADIUS = 0.0325
"""Radius of the sensor housing [m] (fits the ISO 9409-1-50 flange, outer diameter 63 mm)."""
FT_SENSOR_THICKNESS = 0.0157
"""Thickness of the sensor housing along the flange normal [m] (Mini45: 15.7 mm)."""

KNIFE_BODY = "knife"
BOARD_GEOM = "board"
BOARD_SURFACE_GEOM = "board_surface"
FT_SITE = "ft_site"
HAND_MOUNT_SITE = "hand_mount"
FORCE_SENSOR = "ft_force"
TORQUE_SENSOR = "ft_torque"


@dataclass(frozen=True)
class BoardGeometry:
    """The cutting board: a box lying on the table [m]."""

    center_xy: tuple[float, float] = (0.80, 0.0)
    """Centre of the board in the world, relative to the arm's base axis [m]."""
    size: tuple[float, float, float] = (0.50, 0.35, 0.025)
    """Full length, width and thickness [m]: a large board (18 x 24 in boards exist, knives.md
    §3) that holds the longest knife (bread, 0.36 m) with room for the +-2 cm offsets."""

    @property
    def top_z(self) -> float:
        return TABLE_TOP_Z + self.size[2]


@dataclass(frozen=True)
class SceneConfig:
    """Everything the compiled scene depends on."""

    knife: KnifeSpec
    contact: ContactSettings = field(default_factory=ContactSettings)
    board: BoardGeometry = field(default_factory=BoardGeometry)
    knife_yaw_deg: float = 0.0
    """Heading of the knife's axis (butt to point) about world z, relative to world +x [deg]."""
    knife_offset_m: tuple[float, float] = (0.0, 0.0)
    """Offset of the knife's middle (halfway from butt to point) from the board's centre,
    in world x and y [m]."""
    arm_home: tuple[float, ...] = (0.0, -1.9, 1.9, -1.57, -1.57, 0.0)
    """Arm joint angles of the home keyframe [rad]: hand held high above the board."""


@dataclass(frozen=True)
class KnifePlacement:
    """Where the knife starts: its settled pose K0 in the world."""

    position: np.ndarray
    """Knife-frame origin in the world [m]."""
    quat: np.ndarray
    """Knife-frame orientation (w, x, y, z)."""
    point_on_board: bool


def knife_placement(config: SceneConfig) -> KnifePlacement:
    """Resting pose K0 of the knife on the board, with its point at the requested place."""
    rest = resting_pose(config.knife, yaw=np.deg2rad(config.knife_yaw_deg))
    middle_k = (point_p0(config.knife) + handle_end(config.knife)) / 2
    middle = rest.rotation @ middle_k  # relative to the knife origin
    position = np.array(
        [
            config.board.center_xy[0] + config.knife_offset_m[0] - middle[0],
            config.board.center_xy[1] + config.knife_offset_m[1] - middle[1],
            config.board.top_z + rest.position[2],
        ]
    )
    return KnifePlacement(position=position, quat=rest.quaternion(), point_on_board=rest.point_on_board)


def _add_table_and_board(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    world = spec.worldbody
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3.0, 3.0, 0.05],
        rgba=[0.55, 0.55, 0.58, 1.0],
        contype=collision.WORLD_CONTYPE,
        conaffinity=collision.WORLD_CONAFFINITY,
    )
    # The table spans from behind the arm's base to beyond the board.
    table_half = np.array([0.75, 0.6, 0.02])
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0.45, 0.0, TABLE_TOP_Z - table_half[2]],
        size=table_half.tolist(),
        rgba=[0.75, 0.75, 0.72, 1.0],
        contype=collision.WORLD_CONTYPE,
        conaffinity=collision.WORLD_CONAFFINITY,
    )
    b = config.board
    # The board is a static body of its own so that its box can be excluded from the knife's
    # collisions: box-mesh contacts take their normal from the mesh's facet, which on a
    # tessellated handle leans 1-2 deg off vertical and, on a frictionless board, pushes the
    # knife sideways at g sin(1.5 deg). The knife touches the board's top face as a plane
    # instead (plane-convex contacts use the plane's normal); the plane touches nothing else,
    # and the box still stops the hand and the arm.
    board_body = world.add_body(name=BOARD_GEOM, pos=[b.center_xy[0], b.center_xy[1], TABLE_TOP_Z + b.size[2] / 2])
    board = board_body.add_geom(
        name=BOARD_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[b.size[0] / 2, b.size[1] / 2, b.size[2] / 2],
        rgba=[0.80, 0.62, 0.40, 1.0],
        contype=collision.WORLD_CONTYPE,
        conaffinity=collision.WORLD_CONAFFINITY,
    )
    configure_board_geom(board, config.contact)
    surface = world.add_geom(
        name=BOARD_SURFACE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=[b.center_xy[0], b.center_xy[1], b.top_z],
        size=[b.size[0] / 2, b.size[1] / 2, 0.05],
        rgba=[0.0, 0.0, 0.0, 0.0],  # drawn by the box
        contype=collision.SURFACE_CONTYPE,
        conaffinity=collision.SURFACE_CONAFFINITY,
    )
    configure_board_geom(surface, config.contact)


def _add_knife(spec: mujoco.MjSpec, config: SceneConfig) -> KnifePlacement:
    placement = knife_placement(config)
    body = spec.worldbody.add_body(
        name=KNIFE_BODY, pos=placement.position.tolist(), quat=placement.quat.tolist()
    )
    body.add_freejoint(name="knife_free")
    for solid in knife_solids(config.knife):
        name = f"knife_{solid.name}"
        rgba = [0.78, 0.80, 0.83, 1.0] if solid.name == "blade" else [0.25, 0.15, 0.08, 1.0]
        if solid.kind == "box":
            geom = body.add_geom(
                name=name,
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=np.asarray(solid.pos).tolist(),
                size=np.asarray(solid.size).tolist(),
                density=solid.density,
                rgba=rgba,
            )
        else:
            mesh = spec.add_mesh(name=f"{name}_mesh")
            mesh.uservert = np.asarray(solid.vertices, dtype=float).reshape(-1).tolist()
            # The mesh is convex by construction; exact volume integration gives its true
            # inertia (the default "convex" treatment would equal it, stated for clarity).
            mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_EXACT
            geom = body.add_geom(
                name=name,
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=mesh.name,
                pos=np.asarray(solid.pos).tolist(),
                density=solid.density,
                rgba=rgba,
            )
        geom.contype = collision.WORLD_CONTYPE
        geom.conaffinity = collision.KNIFE_CONAFFINITY
        configure_knife_geom(geom, config.contact)
    body.add_site(name="knife_point", pos=point_p0(config.knife).tolist(), size=[0.002, 0, 0])
    return placement


def _add_ft_sensor(spec: mujoco.MjSpec, flange: mujoco.MjsSite) -> mujoco.MjsSite:
    """Sensor housing on the flange; returns the site the hand is mounted on.

    The force and torque sensors sit on one site at the housing's arm-side face, in the
    sensor body: they read the wrench that the arm exerts on everything below it (sensor
    housing, hand adapter, forearm and hand), in the site frame (mujoco_notes.md §5).
    """
    body = flange.parent.add_body(name="ft_sensor", pos=list(flange.pos), quat=list(flange.quat))
    half = FT_SENSOR_THICKNESS / 2
    body.add_geom(
        name="ft_housing",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        pos=[0, 0, half],
        size=[FT_SENSOR_RADIUS, half, 0],
        mass=FT_SENSOR_MASS,
        rgba=[0.15, 0.15, 0.15, 1.0],
        contype=collision.ARM_CONTYPE,
        conaffinity=collision.ARM_CONAFFINITY,
    )
    body.add_site(name=FT_SITE, pos=[0, 0, 0])
    spec.add_sensor(
        name=FORCE_SENSOR,
        type=mujoco.mjtSensor.mjSENS_FORCE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=FT_SITE,
    )
    spec.add_sensor(
        name=TORQUE_SENSOR,
        type=mujoco.mjtSensor.mjSENS_TORQUE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=FT_SITE,
    )
    return body.add_site(name=HAND_MOUNT_SITE, pos=[0, 0, FT_SENSOR_THICKNESS])


Camera = Literal["hand", "side", "top", "front", "overview"]
"""The scene's fixed cameras (all in the world body, so they watch and never touch anything)."""
CAMERAS: tuple[str, ...] = get_args(Camera)


def _add_cameras_and_light(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    world = spec.worldbody
    bx, by = config.board.center_xy
    top = config.board.top_z
    world.add_light(name="key", pos=[bx - 0.3, by - 0.6, top + 1.5], dir=[0.2, 0.4, -1.0])
    world.add_light(name="fill", pos=[bx + 0.6, by + 0.6, top + 1.2], dir=[-0.4, -0.4, -1.0])
    _look_at_camera(world, "side", eye=[bx, by - 0.75, top + 0.35], target=[bx, by, top + 0.05])
    _look_at_camera(world, "top", eye=[bx + 1e-3, by, top + 0.9], target=[bx, by, top])
    _look_at_camera(world, "front", eye=[bx + 0.8, by - 0.2, top + 0.4], target=[bx, by, top + 0.08])
    _look_at_camera(world, "overview", eye=[bx + 1.2, by - 1.6, top + 0.9], target=[bx - 0.3, by, top + 0.2])
    # Frames the pinch and the pivot: aimed a little above the knife's middle, toward the handle.
    kx, ky = bx + config.knife_offset_m[0], by + config.knife_offset_m[1]
    _look_at_camera(world, "hand", eye=[kx + 0.50, ky - 0.48, top + 0.40], target=[kx - 0.04, ky, top + 0.10])


def _look_at_camera(body: mujoco.MjsBody, name: str, *, eye, target) -> None:
    eye = np.asarray(eye, dtype=float)
    forward = np.asarray(target, dtype=float) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    # MuJoCo cameras look along their -z axis with +y up.
    mat = np.column_stack([right, up, -forward])
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, mat.reshape(-1))
    body.add_camera(name=name, pos=eye.tolist(), quat=quat.tolist(), fovy=45.0)


def build_scene_spec(config: SceneConfig) -> mujoco.MjSpec:
    """The uncompiled scene (without the home keyframe, which needs the compiled layout)."""
    spec = mujoco.MjSpec()
    spec.modelname = f"knifegrip_{config.knife.name}"
    spec.compiler.degree = False
    apply_physics_options(spec, config.contact)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    _add_table_and_board(spec, config)
    # UR's DH base frame has the arm's zero pose stretched along its -x axis; turning the
    # base by pi about z (ROS's base_link convention) makes the arm reach toward the board.
    arm = add_ur10(spec.worldbody, pos=(0.0, 0.0, TABLE_TOP_Z), quat=(0.0, 0.0, 0.0, 1.0))
    mount = _add_ft_sensor(spec, arm.flange)
    add_shadow_hand(spec, mount)
    _add_knife(spec, config)
    spec.add_exclude(bodyname1=BOARD_GEOM, bodyname2=KNIFE_BODY)  # the knife meets the board's plane
    _add_cameras_and_light(spec, config)
    return spec


@dataclass(frozen=True)
class Scene:
    """A compiled scene with the indices of the parts the rest of the package needs."""

    config: SceneConfig
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    placement: KnifePlacement
    knife_body_id: int
    arm_joint_ids: np.ndarray
    hand_joint_ids: np.ndarray

    def make_data(self) -> mujoco.MjData:
        """Fresh data at the home keyframe (robot at home, knife resting at K0)."""
        data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, data, self.model.key("home").id)
        mujoco.mj_forward(self.model, data)
        return data


def compile_scene(config: SceneConfig) -> Scene:
    """Build and compile the scene, with a `home` keyframe: arm at home, knife at K0."""
    spec = build_scene_spec(config)
    model = spec.compile()
    arm_ids = np.array([model.joint(n).id for n in UR10_JOINTS])
    hand_ids = np.array([model.joint(n).id for n in HAND_JOINTS])
    qpos = model.qpos0.copy()  # the knife's free joint starts at its body pose, K0
    qpos[model.jnt_qposadr[arm_ids]] = config.arm_home
    spec.add_key(name="home", qpos=qpos.tolist())
    model = spec.compile()
    return Scene(
        config=config,
        spec=spec,
        model=model,
        placement=knife_placement(config),
        knife_body_id=model.body(KNIFE_BODY).id,
        arm_joint_ids=arm_ids,
        hand_joint_ids=hand_ids,
    )


def warning_count(data: mujoco.MjData) -> int:
    """How many warnings MuJoCo has raised on `data` (an unstable step, a full contact buffer...).
    MuJoCo's reset on a diverged step clears the counters before counting its own warning."""
    return int(sum(w.number for w in data.warning))


__all__ = [
    "CAMERAS",
    "BoardGeometry",
    "Camera",
    "KnifePlacement",
    "Scene",
    "SceneConfig",
    "build_scene_spec",
    "compile_scene",
    "knife_placement",
    "warning_count",
]
