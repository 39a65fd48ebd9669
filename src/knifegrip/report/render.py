"""Offscreen pictures of the scene with `mujoco.Renderer`, contacts and their forces drawn.

Rendering reads `mjData` only. It draws with its own copy of the model, whose visual settings
(shadow map, one shadow-casting light, contact marker sizes, force arrow scale) suit pictures
of a hand on a knife; the simulation's model is never touched.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from knifegrip.errors import InputError
from knifegrip.report import offload
from knifegrip.report.gl import NO_RENDERING_HINT, one_line

if TYPE_CHECKING:
    from knifegrip.world.scene import Camera

DEFAULT_CAMERA: Camera = "hand"
"""The scene's camera that frames the hand and the knife from the pinch to the end of the pivot."""
WIDTH, HEIGHT = 960, 720
"""Default picture size [px]."""
SHADOW_SIZE = 1024
"""Shadow map size [px] (the scene's 4096 is slow in software GL for no visible gain)."""
CONTACT_WIDTH, CONTACT_HEIGHT = 0.05, 0.02
"""Contact marker disc radius and thickness, as fractions of the model's mean body size."""
FORCE_WIDTH = 0.03
"""Force arrow radius, as a fraction of the model's mean body size."""
FORCE_SCALE = 0.03
"""Force arrow length per newton, relative to the model's mean body size over its mean mass."""
STILL_SAMPLES = 4
"""Multisamples of a still picture (antialiased edges)."""
LONGEST_ARROW = 0.06
"""Length of the longest contact-force arrow in the final picture [m]: the forces are drawn to
the scale at which the largest one of that state is this long (a 20 N squeeze drawn at the
video's scale reached from the picture's top edge to the board)."""
RENDER_TIMEOUT_S = 300.0
"""Longest the final picture's process may take [s] (a hung driver counts as no picture)."""
FRAME_MARGIN = 1.5
"""The final picture's camera stands this many times the hand-and-knife extent away [-]."""


class RenderError(InputError):
    """Offscreen rendering is impossible here, or a camera does not exist."""


def picture_model(model: mujoco.MjModel, *, samples: int = STILL_SAMPLES,
                  force_scale: float | None = None) -> mujoco.MjModel:
    """A copy of `model` with the visual settings of the pictures (same sizes, same bodies),
    with `samples` multisamples per pixel; `force_scale`: MuJoCo's `vis.map.force` (arrow length
    = force × it / the model's mean mass), None for `FORCE_SCALE`."""
    pic = copy.copy(model)
    pic.vis.quality.shadowsize = SHADOW_SIZE
    pic.vis.quality.offsamples = samples
    pic.vis.scale.contactwidth = CONTACT_WIDTH
    pic.vis.scale.contactheight = CONTACT_HEIGHT
    pic.vis.scale.forcewidth = FORCE_WIDTH
    pic.vis.map.force = FORCE_SCALE if force_scale is None else force_scale
    # One shadow-casting light: every further one costs another full shadow pass per frame
    # (in software GL it doubles the frame time) and its soft second shadow adds nothing.
    casting = np.flatnonzero(pic.light_castshadow)
    pic.light_castshadow[casting[1:]] = 0
    return pic


def contact_option() -> mujoco.MjvOption:
    """Visual options that draw contact points and contact forces."""
    opt = mujoco.MjvOption()
    opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] = True
    opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] = True
    return opt


def camera_names(model: mujoco.MjModel) -> list[str]:
    return [model.camera(i).name for i in range(model.ncam)]


def check_camera(model: mujoco.MjModel, camera: str) -> None:
    """Raises:
        RenderError: `model` has no camera named `camera` (the message lists those it has)."""
    names = camera_names(model)
    if camera not in names:
        raise RenderError(f"unknown camera {camera!r}; the scene has {', '.join(names)}.")


def offscreen(model: mujoco.MjModel, *, width: int = WIDTH, height: int = HEIGHT,
              samples: int = STILL_SAMPLES, force_scale: float | None = None) -> mujoco.Renderer:
    """A renderer of `width` x `height` px on `picture_model(model, samples=, force_scale=)`.

    Raises:
        RenderError: no offscreen GL context can be made (the message says which backend failed).
    """
    backend = os.environ.get("MUJOCO_GL", "default")
    try:
        # Make the context first: a Renderer whose context failed half-way spews errors when
        # it is garbage collected.
        mujoco.GLContext(8, 8).free()
    except Exception as err:  # noqa: BLE001 (any driver failure)
        raise RenderError(f"cannot render offscreen with MUJOCO_GL={backend} ({one_line(err)}); {NO_RENDERING_HINT}.") from None
    try:
        return mujoco.Renderer(picture_model(model, samples=samples, force_scale=force_scale), height=height,
                               width=width)
    except Exception as err:  # noqa: BLE001
        raise RenderError(f"cannot render offscreen with MUJOCO_GL={backend} ({one_line(err)}); {NO_RENDERING_HINT}.") from None


def draw(renderer: mujoco.Renderer, data: mujoco.MjData, camera: str | mujoco.MjvCamera,
         option: mujoco.MjvOption) -> NDArray[np.uint8]:
    """One RGB frame (height x width x 3) of `data` seen from `camera`; reads `data` only."""
    renderer.update_scene(data, camera=camera, scene_option=option)
    return renderer.render()


def render_final_grasp(model: mujoco.MjModel, data: mujoco.MjData, path: Path, camera: str = DEFAULT_CAMERA) -> Path:
    """Write a PNG of the state in `data` (contacts and forces drawn) to `path`.

    The picture is drawn in a process of its own (`knifegrip.report.offload`): a software GL
    context and its renderer take ~150-200 MB, which then never add to the episode's process. The state is passed as MuJoCo's integration state, kinematics and
    contacts recomputed there, so the picture shows exactly that state and `data` is untouched.

    Raises:
        RenderError: rendering is impossible here, or `camera` does not exist.
    """
    check_camera(model, camera)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    _, failure = offload.finish(offload.start(__name__, (model, state, str(path), camera)), timeout=RENDER_TIMEOUT_S)
    if failure is not None:
        raise RenderError(failure if failure.startswith("cannot render") else
                          f"cannot render offscreen ({failure}); {NO_RENDERING_HINT}.")
    return Path(path)


def render_state(model: mujoco.MjModel, state: np.ndarray, path: str, camera: str) -> None:
    """Draw the integration state `state` of `model` seen from `camera` into the PNG `path`
    (`render_final_grasp`'s work, run in its own process by ``python -m knifegrip.report.render``).

    Raises:
        RenderError: rendering is impossible here.
    """
    from PIL import Image  # noqa: PLC0415

    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(model, data)
    renderer = offscreen(model, force_scale=_arrow_scale(model, data))
    try:
        frame = draw(renderer, data, framing(model, data, camera), contact_option())
    finally:
        renderer.close()
    Image.fromarray(frame).save(path)


def framing(model: mujoco.MjModel, data: mujoco.MjData, camera: str) -> mujoco.MjvCamera:
    """A free camera that looks from the direction of the scene's `camera` at the knife and the
    hand, far enough (`FRAME_MARGIN`) for both to be in the picture wherever the episode left
    them (the scene's cameras are fixed, and the hand ends phase 2 far above where it pinched)."""
    cam = model.camera(camera).id
    view = -data.cam_xmat[cam].reshape(3, 3)[:, 2]  # a camera looks along its -z
    knife = model.body("knife").id
    palm = model.body("rh_palm").id
    hand = [b for b in range(model.nbody) if _descends(model, b, palm)]  # the palm and the fingers
    points = [data.xipos[knife], *(data.xpos[b] for b in hand)]
    points += [data.geom_xpos[g] for g in range(model.ngeom) if model.geom_bodyid[g] == knife]
    points = np.array(points)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    extent = float(np.max(np.linalg.norm(points - centre, axis=1)))
    free = mujoco.MjvCamera()
    free.type = mujoco.mjtCamera.mjCAMERA_FREE
    free.lookat[:] = centre
    free.distance = FRAME_MARGIN * 2.0 * max(extent, 0.1) / np.tan(np.radians(model.cam_fovy[cam]) / 2.0) / 2.0
    free.azimuth = float(np.degrees(np.arctan2(view[1], view[0])))
    free.elevation = float(np.degrees(np.arcsin(np.clip(view[2], -1.0, 1.0))))
    return free


def _descends(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > root:
        body = int(model.body_parentid[body])
    return body == root


def _arrow_scale(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """`vis.map.force` at which the largest contact force of `data` is drawn `LONGEST_ARROW` long."""
    wrench, largest = np.zeros(6), 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, wrench)
        largest = max(largest, float(np.linalg.norm(wrench[:3])))
    return FORCE_SCALE if largest <= 0.0 else LONGEST_ARROW * float(model.stat.meanmass) / largest


__all__ = [
    "DEFAULT_CAMERA",
    "RenderError",
    "camera_names",
    "check_camera",
    "contact_option",
    "draw",
    "framing",
    "offscreen",
    "picture_model",
    "render_final_grasp",
    "render_state",
]


if __name__ == "__main__":  # `render_final_grasp`'s process (report/offload.py)
    try:
        render_state(*offload.job())
    except RenderError as err:
        offload.fail(str(err))
