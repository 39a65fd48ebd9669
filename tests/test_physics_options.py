"""Solver and collision options of `ContactSettings` beyond the contact model itself: they reach
the compiled model (scene included) and bad values name their field."""

from __future__ import annotations

import math

import mujoco
import pytest

from knifegrip.errors import ParameterError
from knifegrip.world.contact import ContactSettings, apply_physics_options

DISABLE = mujoco.mjtDisableBit


def _compiled(settings: ContactSettings) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    apply_physics_options(spec, settings)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 1])
    return spec.compile()


@pytest.mark.parametrize(
    "settings",
    [
        ContactSettings(),
        ContactSettings(jacobian="dense", multiccd=True, warmstart=False, ls_iterations=7, ls_tolerance=0.3),
        ContactSettings(jacobian="auto", multiccd=False, warmstart=True),
    ],
)
def test_solver_and_collision_options_reach_the_model(settings: ContactSettings) -> None:
    opt = _compiled(settings).opt
    assert opt.ls_iterations == settings.ls_iterations
    assert opt.ls_tolerance == settings.ls_tolerance
    jacobians = {"dense": mujoco.mjtJacobian.mjJAC_DENSE, "sparse": mujoco.mjtJacobian.mjJAC_SPARSE,
                 "auto": mujoco.mjtJacobian.mjJAC_AUTO}
    assert opt.jacobian == jacobians[settings.jacobian]
    assert bool(opt.disableflags & DISABLE.mjDSBL_WARMSTART) == (not settings.warmstart)
    assert bool(opt.disableflags & DISABLE.mjDSBL_MULTICCD) == (not settings.multiccd)
    assert opt.impratio == settings.impratio


def test_flags_are_set_and_cleared_on_a_reused_spec() -> None:
    spec = mujoco.MjSpec()
    apply_physics_options(spec, ContactSettings(multiccd=False, warmstart=False))
    apply_physics_options(spec, ContactSettings(multiccd=True, warmstart=True))
    assert spec.option.disableflags & (DISABLE.mjDSBL_MULTICCD | DISABLE.mjDSBL_WARMSTART) == 0


def test_the_scene_keeps_the_options_through_the_hand_attachment() -> None:
    from knifegrip.geometry import resolve_knife  # noqa: PLC0415
    from knifegrip.world.scene import SceneConfig, compile_scene  # noqa: PLC0415

    settings = ContactSettings()
    opt = compile_scene(SceneConfig(knife=resolve_knife("paring"), contact=settings)).model.opt
    assert opt.jacobian == _compiled(settings).opt.jacobian
    assert opt.disableflags == _compiled(settings).opt.disableflags
    assert (opt.impratio, opt.ls_iterations, opt.ls_tolerance) == (
        settings.impratio, settings.ls_iterations, settings.ls_tolerance)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("ls_iterations", 0),
        ("ls_iterations", 2.5),
        ("ls_tolerance", 0.0),
        ("ls_tolerance", 2.0),
        ("ls_tolerance", math.inf),
        ("warmstart", 1),
        ("jacobian", "banded"),
        ("multiccd", "yes"),
    ],
)
def test_out_of_range_options_name_the_field(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field):
        ContactSettings(**{field: value})
