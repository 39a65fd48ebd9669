"""Resting pose K0: on the board, a local minimum of h, what touches, and MuJoCo agrees."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.spatial import ConvexHull

from knifegrip.geometry import (
    BUILTIN_KNIVES,
    BladeSpec,
    HandleSpec,
    KnifeSpec,
    handle_end,
    knife_solids,
    mass_properties,
    point_p0,
    rest_height,
    resting_pose,
)
from knifegrip.geometry.resting import RestingPose
from knifegrip.world.contact import ContactSettings, apply_physics_options, configure_board_geom, configure_knife_geom

NAMES = sorted(BUILTIN_KNIVES)
POINTED = sorted(n for n, s in BUILTIN_KNIVES.items() if s.blade.tip == "pointed")
SQUARE = sorted(n for n, s in BUILTIN_KNIVES.items() if s.blade.tip == "square")

# A user knife the paper's strategy does not apply to: the old paring knife, handle-heavy
# (centre of mass 7 mm behind the heel), lies on its handle with its point in the air.
HANDLE_HEAVY = KnifeSpec(
    name="handle-heavy-paring",
    blade=BladeSpec(length=0.090, height=0.022, thickness=0.0018, tip="pointed"),
    handle=HandleSpec(length=0.100, height=0.021, thickness=0.017, shape="oval", density=900.0),
)


def _world(pose: RestingPose, points: np.ndarray) -> np.ndarray:
    return points @ pose.rotation.T + pose.position


def _all_vertices(spec: KnifeSpec) -> np.ndarray:
    return np.vstack([s.hull_points() for s in knife_solids(spec)])


@pytest.mark.parametrize("on_point", [False, True])
@pytest.mark.parametrize("name", NAMES)
def test_lowest_vertex_touches_the_board(name: str, on_point: bool) -> None:
    spec = BUILTIN_KNIVES[name]
    pose = resting_pose(spec, yaw=0.7, on_point=on_point)
    z = _world(pose, _all_vertices(spec))[:, 2]
    assert z.min() == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(_world(pose, pose.contacts)[:, 2], 0.0, atol=1e-9)
    assert np.linalg.det(pose.rotation) == pytest.approx(1.0)
    np.testing.assert_allclose(pose.rotation.T @ [0, 0, 1], pose.up, atol=1e-15)
    assert pose.com_height == pytest.approx(rest_height(spec, pose.up), abs=1e-15)


@pytest.mark.parametrize("name", NAMES)
def test_rest_is_a_local_minimum_of_the_com_height(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    pose = resting_pose(spec)
    h0 = pose.com_height
    helper = np.array([1.0, 0, 0]) if abs(pose.up[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(pose.up, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(pose.up, e1)
    for angle in (1e-4, 1e-3, 1e-2):
        for phi in np.linspace(0, 2 * np.pi, 24, endpoint=False):
            axis = np.cos(phi) * e1 + np.sin(phi) * e2
            tilted = np.cos(angle) * pose.up + np.sin(angle) * axis
            assert rest_height(spec, tilted) > h0, (angle, phi)


@pytest.mark.parametrize("name", SQUARE)
def test_square_tips_rest_on_their_front_edge(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    pose = resting_pose(spec)
    assert pose.point_on_board and pose.point_height == 0.0
    assert pose.contact_parts == ("blade", "handle")
    front = pose.contacts[np.isclose(pose.contacts[:, 0], spec.blade.length, rtol=0, atol=1e-12)]
    assert len(front) == 2  # both corners of the lower face: a line contact through p0
    p0_low = point_p0(spec) - [0, 0, spec.blade.thickness / 2]
    assert _world(pose, p0_low[None, :])[0, 2] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_every_builtin_rests_stably_on_its_point(name: str) -> None:
    pose = resting_pose(BUILTIN_KNIVES[name])
    assert pose.point_on_board and pose.point_height == 0.0
    assert pose.support_margin >= 1e-3


@pytest.mark.parametrize("name", POINTED)
def test_pointed_knives_rest_on_the_handle_heel_and_point(name: str) -> None:
    # A blade thinner than the handle: the knife lies tilted on the front of the handle and
    # on its straight edge, which touches from the heel's corner to the point p0.
    spec = BUILTIN_KNIVES[name]
    pose = resting_pose(spec)
    assert pose.contact_parts == ("blade", "handle")
    blade = pose.contacts[np.abs(pose.contacts[:, 2]) <= spec.blade.thickness / 2 + 1e-12]
    handle = pose.contacts[np.abs(pose.contacts[:, 2]) > spec.blade.thickness / 2 + 1e-12]
    p0_low = point_p0(spec) - [0, 0, spec.blade.thickness / 2]
    heel = np.array([0.0, spec.handle.height / 2 - spec.blade.height, -spec.blade.thickness / 2])
    assert len(blade) == 2
    np.testing.assert_allclose(blade[np.argsort(blade[:, 0])], [heel, p0_low], atol=1e-12)
    np.testing.assert_allclose(handle[:, 0], 0.0, atol=1e-12)  # the handle's front ring


@pytest.mark.parametrize("yaw", [0.0, 1.1])
@pytest.mark.parametrize("name", NAMES + ["handle-heavy"])
def test_support_margin_is_the_com_distance_inside_the_contact_hull(name: str, yaw: float) -> None:
    spec = HANDLE_HEAVY if name == "handle-heavy" else BUILTIN_KNIVES[name]
    pose = resting_pose(spec, yaw=yaw)
    xy = _world(pose, pose.contacts)[:, :2]
    com = _world(pose, mass_properties(spec).com[None, :])[0, :2]
    ring = xy[ConvexHull(xy).vertices]  # counter-clockwise in the world's xy
    edges = np.roll(ring, -1, axis=0) - ring
    rel = com - ring
    side = (edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]) / np.linalg.norm(edges, axis=1)
    if np.all(side >= 0):
        assert pose.support_margin == pytest.approx(side.min(), abs=1e-12)
    else:
        assert pose.support_margin < 0 or pose.support_margin == pytest.approx(0.0, abs=1e-9)


def test_a_handle_heavy_knife_rests_with_its_point_in_the_air() -> None:
    assert mass_properties(HANDLE_HEAVY).com[0] < -5e-3
    pose = resting_pose(HANDLE_HEAVY)
    assert pose.contact_parts == ("handle",) and not pose.point_on_board
    assert pose.point_height > 5e-3
    assert pose.support_margin < 1e-4  # lying on its round handle: it rocks


def test_on_point_rocks_a_knife_onto_p0() -> None:
    free, held = resting_pose(HANDLE_HEAVY), resting_pose(HANDLE_HEAVY, on_point=True)
    assert held.point_on_board and held.point_height == 0.0
    assert held.com_height > free.com_height  # not a free rest: the pinch holds it there
    angle = np.degrees(np.arccos(np.clip(free.up @ held.up, -1, 1)))
    assert 0.1 < angle < 15
    assert held.contact_parts == ("blade", "handle")
    np.testing.assert_allclose(held.contacts.max(axis=0)[0], HANDLE_HEAVY.blade.length)


@pytest.mark.parametrize("name", NAMES)
def test_on_point_leaves_a_knife_already_on_its_point(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    free, held = resting_pose(spec), resting_pose(spec, on_point=True)
    np.testing.assert_allclose(held.up, free.up, atol=1e-15)
    assert held.support_margin == free.support_margin


def test_yaw_turns_about_world_z_only() -> None:
    spec = BUILTIN_KNIVES["chef"]
    a, b = resting_pose(spec), resting_pose(spec, yaw=np.pi / 3)
    v = _all_vertices(spec)
    np.testing.assert_allclose(_world(a, v)[:, 2], _world(b, v)[:, 2], atol=1e-15)
    heading = b.rotation @ [1, 0, 0]
    assert np.degrees(np.arctan2(heading[1], heading[0])) == pytest.approx(60.0)
    assert abs(float((a.rotation @ [1, 0, 0])[1])) < 1e-15


@pytest.mark.parametrize("name", ["chef", "cleaver"])
def test_quaternion_is_mujocos(name: str) -> None:
    pose = resting_pose(BUILTIN_KNIVES[name], yaw=-2.0)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, pose.quaternion())
    np.testing.assert_allclose(mat.reshape(3, 3), pose.rotation, atol=1e-14)


def _board_and_knife(spec: KnifeSpec) -> mujoco.MjModel:
    s = mujoco.MjSpec()
    s.option.timestep = 0.001
    s.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], solref=[0.004, 1])
    body = s.worldbody.add_body(name="knife")
    body.add_freejoint()
    for solid in knife_solids(spec):
        if solid.kind == "box":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=solid.pos, size=solid.size, density=solid.density, solref=[0.004, 1])
        else:
            s.add_mesh(name=solid.name, uservert=solid.vertices.ravel().tolist())
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=solid.name, density=solid.density, solref=[0.004, 1])
    return s.compile()


@pytest.mark.parametrize("name", NAMES)
def test_mujoco_keeps_the_knife_at_its_resting_pose(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    pose = resting_pose(spec)
    model = _board_and_knife(spec)
    data = mujoco.MjData(model)
    data.qpos[:3] = pose.position
    data.qpos[3:7] = pose.quaternion()
    mujoco.mj_step(model, data, nstep=500)
    rot = data.xmat[1].reshape(3, 3)
    angle = np.degrees(np.arccos(np.clip((rot.T @ [0, 0, 1]) @ pose.up, -1, 1)))
    assert angle < 0.5
    p0 = rot @ (point_p0(spec) - [0, 0, spec.blade.thickness / 2]) + data.xpos[1]
    assert p0[2] == pytest.approx(pose.point_height, abs=3e-4)  # MuJoCo's soft contact sinks ~0.1 mm


def _scene_like(spec: KnifeSpec, pose: RestingPose, settings: ContactSettings) -> mujoco.MjModel:
    """The knife alone on a box board, with the real scene's contact and solver settings."""
    s = mujoco.MjSpec()
    apply_physics_options(s, settings)
    board = s.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0, 0, -0.0125], size=[0.3, 0.2, 0.0125]
    )  # top face at z = 0
    configure_board_geom(board, settings)  # priority 2, condim 3, friction mu_board
    body = s.worldbody.add_body(name="knife", pos=pose.position.tolist(), quat=pose.quaternion().tolist())
    body.add_freejoint()
    for solid in knife_solids(spec):
        if solid.kind == "box":
            geom = body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_BOX, pos=solid.pos, size=solid.size, density=solid.density
            )
        else:
            mesh = s.add_mesh(name=solid.name)
            mesh.uservert = solid.vertices.ravel().tolist()
            mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_EXACT
            geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=solid.name, density=solid.density)
        configure_knife_geom(geom, settings)  # priority 1, condim 4, friction (mu, eta, 0)
    return s.compile()


@pytest.mark.parametrize("name", NAMES)
def test_knife_settles_on_a_slippery_board_without_walking(name: str) -> None:
    # the episode's board: mu 0.05, elliptic cone, impratio 3000, 2 ms steps; 0.5 s from rest
    settings = ContactSettings(mu=1.0, eta=0.005, mu_board=0.05)
    assert (settings.cone, settings.impratio, settings.timestep) == ("elliptic", 3000.0, 0.002)
    spec = BUILTIN_KNIVES[name]
    pose = resting_pose(spec)
    model = _scene_like(spec, pose, settings)
    assert model.geom_priority.tolist() == [2, 1, 1] and model.geom_condim.tolist() == [3, 4, 4]
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)

    def ends() -> np.ndarray:
        rot = data.xmat[1].reshape(3, 3)
        return np.array([rot @ p + data.xpos[1] for p in (point_p0(spec), handle_end(spec))])

    start = ends()
    mujoco.mj_step(model, data, nstep=round(0.5 / settings.timestep))
    moved = np.linalg.norm(ends() - start, axis=1)
    assert np.all(moved < 1e-3), moved
