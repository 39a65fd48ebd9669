"""The palm seat and rewrap on the paring knife: its 95 mm handle ends the tighten 0.3 mm off the
palm with the ring and little fingers off it; seated and rewrapped, the palm and five digits hold it."""

from __future__ import annotations

from dataclasses import replace

import pytest

from knifegrip.phases.grasp_run import run_power_grasp
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.pivot_run import run_pivot
from knifegrip.record.grasp_links import PALM_LINKS
from knifegrip.scenario import Scenario
from knifegrip.world.scene import compile_scene

pytestmark = pytest.mark.xdist_group("test_palm_seat")
"""On one xdist worker: the module's tests share the paring's phase 2."""


def _paring(settings: GraspSettings | None = None, stop_after: str = "hold"):
    scenario = Scenario(knife="paring")
    scene = compile_scene(scenario.scene_config())
    pivot = run_pivot(scene, scenario.pivot_settings())
    assert pivot.success, pivot.reason
    return scene, run_power_grasp(scene, pivot, settings or scenario.grasp.to_settings(), stop_after=stop_after)


@pytest.fixture(scope="module")
def paring_phase2():
    return _paring()


def test_the_palm_seat_and_rewrap_make_the_paring_grasp_a_power_grasp(paring_phase2):
    _, grasp = paring_phase2
    names = [p.name for p in grasp.phases]
    assert names.index("tighten") < names.index("palm_seat") < names.index("rewrap") < names.index("lift")
    seat = next(p for p in grasp.phases if p.name == "palm_seat")
    assert "the palm touches the handle" in seat.reason
    assert grasp.metrics["seat"]["travel_m"] <= 0.003 + 1e-9  # a guarded move, not a push
    assert set(grasp.metrics["seat"]["rewrap"]) == {"rf", "lf"}  # the two fingers that lost the handle
    assert grasp.success and grasp.grasp_type == "power"
    assert grasp.metrics["grasp_route"] == "pinch kept, fingers 3-5 and palm wrapped"
    assert grasp.metrics["grasp_shape"] == "palm and 5 digits (th ff mf rf lf)"
    assert set(PALM_LINKS) & set(grasp.metrics["power_grasp_links"])


def test_the_knife_stays_still_on_the_board_through_the_tighten_the_seat_and_the_rewrap(paring_phase2):
    _, grasp = paring_phase2
    m = grasp.metrics
    for phase in ("tighten", "palm_seat", "rewrap"):  # issue 4: 5 mm / 5° relative to the board
        assert m[f"{phase}_knife_motion_m"] < 0.005 and m[f"{phase}_knife_motion_deg"] < 5.0
    # The three together are not bounded: the tighten's press starts the paring sliding on the
    # board and the palm's touch in the seat stops it (from the tighten's start to the end of the
    # rewrap 5.8 mm); once the palm holds it, the rewrap moves it less than a millimetre.
    assert m["rewrap_knife_motion_m"] < 0.001


def test_the_palm_keeps_the_paring_knife_through_the_lift_present_and_hold(paring_phase2):
    _, grasp = paring_phase2
    m = grasp.metrics
    assert m["lift_height_m"] >= 0.10 and m["present_pose_error_deg"] <= 10.0
    assert m["hold_drift_m"] < 0.005 and m["hold_drift_deg"] < 3.0
    assert set(PALM_LINKS) & set(m["hold_links"]) and "rh_C_thdistal" in m["hold_links"]


def test_without_the_seat_the_paring_grasp_has_no_palm():
    _, grasp = _paring(GraspSettings(seat=False), stop_after="grasp")
    assert grasp.success and grasp.grasp_type == "fallback pinch-wrap"
    assert grasp.metrics["grasp_shape"].startswith("no palm")
    assert not {"palm_seat", "rewrap"} & {p.name for p in grasp.phases}


def test_a_tall_box_handle_is_seated_on_the_palm_past_the_few_millimetres_a_fixed_travel_allowed():
    # A 29 mm high box handle: the tightened grasp ends with the palm off it, and the handle gives
    # a little with the palm before it touches. The seat moves on until the touch (no fixed cap)
    # and the grasp is a power grasp; stopped after 3 mm it stays a pinch-wrap.
    from knifegrip.geometry import BladeSpec, HandleSpec, KnifeSpec
    from knifegrip.world.scene import SceneConfig

    knife = KnifeSpec(name="tall-box", blade=BladeSpec(length=0.125, height=0.0547, thickness=0.0033, tip="square"),
                      handle=HandleSpec(length=0.126, height=0.0289, thickness=0.0175, shape="box", density=1330.0))
    scenario = Scenario(knife="chef")
    scene = compile_scene(SceneConfig(knife=knife))
    pivot = run_pivot(scene, scenario.pivot_settings())
    assert pivot.success, pivot.reason
    grasp = run_power_grasp(scene, pivot, scenario.grasp.to_settings(), stop_after="grasp")
    seat = grasp.metrics["seat"]
    assert grasp.grasp_type == "power" and seat["travel_m"] > 0.003
    capped = run_power_grasp(scene, run_pivot(scene, scenario.pivot_settings()),
                             replace(scenario.grasp.to_settings(), seat_travel=0.003), stop_after="grasp")
    assert capped.grasp_type != "power"
