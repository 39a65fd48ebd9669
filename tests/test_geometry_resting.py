"""Resting pose K0: on the board, a local minimum of h, what touches, and MuJoCo agrees."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from knifegrip.geometry import BUILTIN_KNIVES, KnifeSpec, knife_solids, point_p0, rest_height, resting_pose
from knifegrip.geometry.resting import RestingPose

NAMES = sorted(BUILTIN_KNIVES)
POINTED = sorted(n for n, s in BUILTIN_KNIVES.items() if s.blade.tip == "pointed")
SQUARE = sorted(n for n, s in BUILTIN_KNIVES.items() if s.blade.tip == "square")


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


@pytest.mark.parametrize("name", ["chef", "santoku", "utility"])
def test_pointed_knives_rest_on_the_curved_edge_with_the_point_just_up(name: str) -> None:
    # With a uniform blade thinner than the handle and c below the handle's axis, a pointed
    # knife rolls toward its edge: it rests on the handle and on the curved part of the
    # edge, and its point p0 hangs a little above the board.
    spec = BUILTIN_KNIVES[name]
    pose = resting_pose(spec)
    assert not pose.point_on_board
    assert 1e-4 < pose.point_height < 3e-3
    assert pose.contact_parts == ("blade", "handle")
    blade = pose.contacts[pose.contacts[:, 0] > 0]
    assert np.all(blade[:, 0] > spec.blade.length - 0.6 * spec.blade.length)  # on the tip curve
    assert np.all(blade[:, 0] < spec.blade.length - 0.01)  # ... well short of the point


def test_a_handle_heavy_paring_knife_rests_with_its_point_in_the_air() -> None:
    pose = resting_pose(BUILTIN_KNIVES["paring"])
    assert pose.contact_parts == ("handle",) and not pose.point_on_board
    assert pose.point_height > 5e-3


@pytest.mark.parametrize("name", POINTED)
def test_on_point_rocks_the_knife_onto_p0(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    free, held = resting_pose(spec), resting_pose(spec, on_point=True)
    assert held.point_on_board and held.point_height == 0.0
    assert held.com_height > free.com_height  # not a free rest: the pinch holds it there
    angle = np.degrees(np.arccos(np.clip(free.up @ held.up, -1, 1)))
    assert 0.1 < angle < 15
    assert "handle" in held.contact_parts
    np.testing.assert_allclose(held.contacts.max(axis=0)[0], spec.blade.length)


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


@pytest.mark.parametrize("name", [n for n in NAMES if n != "paring"])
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
