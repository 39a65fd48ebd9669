"""The final picture frames the hand and the knife wherever the episode left them, its force arrows
to the state's own scale (report/render.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from knifegrip.geometry import handle_end, point_p0, resolve_knife
from knifegrip.report.render import DEFAULT_CAMERA, framing
from knifegrip.world.scene import SceneConfig, compile_scene


def _in_view(model, data, camera: mujoco.MjvCamera, points: np.ndarray) -> bool:
    """Whether every point projects inside the picture of `camera` (its OpenGL frustum)."""
    scene = mujoco.MjvScene(model, maxgeom=2000)
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
    gl = scene.camera[0]
    forward, up = np.array(gl.forward), np.array(gl.up)
    right = np.cross(forward, up)
    half_h = 0.5 * (gl.frustum_top - gl.frustum_bottom) / gl.frustum_near
    half_w = half_h * 960 / 720
    for p in points:
        v = p - np.array(gl.pos)
        depth = v @ forward
        if depth <= 0 or abs((v @ right) / depth) > half_w or abs((v @ up) / depth) > half_h:
            return False
    return True


@pytest.mark.parametrize("lift", [0.0, 0.3])
def test_the_final_picture_frames_the_whole_hand_and_the_whole_knife(lift):
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    model, data = scene.model, scene.make_data()
    knife = model.jnt_qposadr[model.body_jntadr[scene.knife_body_id]]
    data.qpos[knife + 2] += lift  # a knife held high up, as phase 2 leaves it (a picture, no episode)
    mujoco.mj_forward(model, data)
    R, x = data.xmat[scene.knife_body_id].reshape(3, 3), data.xpos[scene.knife_body_id]
    spec = scene.config.knife
    hand = [data.xpos[b] for b in range(model.nbody)
            if model.body(b).name.startswith(("rh_palm", "rh_ff", "rh_mf", "rh_rf", "rh_lf", "rh_th"))]
    points = np.array([x + R @ point_p0(spec), x + R @ handle_end(spec), *hand])
    assert _in_view(model, data, framing(model, data, DEFAULT_CAMERA), points)
