"""The scenario schema: defaults equal the library's, TOML round trips, overrides, errors by key."""

import json
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

from knifegrip.control.arm_controller import ArmControllerConfig
from knifegrip.errors import InputError
from knifegrip.geometry import BUILTIN_KNIVES
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.report.pivot_report import PivotLimits
from knifegrip.scenario import Scenario, load_scenario, override, scenario_from_mapping, scenario_to_toml
from knifegrip.world.contact import ContactSettings

KNIFE_FILE = Path(__file__).parent / "data" / "knives" / "my-chef.toml"

CHANGED = {
    "knife": "santoku", "knife_yaw_deg": -12.5, "knife_offset_m": [0.015, -0.02], "mu": 0.7, "mu_board": 0.0,
    "eta": 0.02, "squeeze_N": 3.25, "phases": "settle", "seed": 7, "timing.t12": 4.0, "timing.settle": 0.25,
    "arm.kp": [900.0, 900.0, 900.0, 1100.0, 1100.0, 1100.0], "arm.load": "model", "fingers.force_ki": 15.0,
    "pivot.behind_heel_fraction": 0.35, "pivot.phi_deg": 4.0, "limits.tip_slip_m": 0.01,
    "outputs.video": True, "outputs.camera": "top", "outputs.plots": False,
    "grasp.lift_squeeze_N": 11.0, "grasp.wrap_speed": 0.2, "grasp.try_release": False, "grasp.wrap_squeeze_N": 8.0,
}


def test_defaults_are_the_libraries_defaults() -> None:
    s = Scenario()
    assert s.pivot_settings() == PivotSettings()
    assert s.limits.to_limits() == PivotLimits()
    assert s.contact() == ContactSettings()
    assert s.arm.to_config() == ArmControllerConfig()
    assert s.grasp.to_settings() == GraspSettings()


@pytest.mark.parametrize("scenario", [Scenario(), override(Scenario(), CHANGED)], ids=["defaults", "changed"])
def test_toml_round_trip_is_equal_and_complete(tmp_path, scenario: Scenario) -> None:
    text = scenario_to_toml(scenario)
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert load_scenario(path) == scenario
    # every field is written (only unset optionals are left out, TOML has no null)
    data = tomllib.loads(text)
    assert set(data) == set(Scenario.model_fields) - {k for k, v in scenario.model_dump().items() if v is None}
    assert set(data["timing"]) == {"settle", "approach", "descend", "close", "preload", "t01", "t12", "hold"}


def test_override_changes_only_the_named_fields() -> None:
    base = Scenario()
    s = override(base, {"timing.t12": 4.0, "mu": 0.5})
    assert s.timing.t12 == 4.0 and s.mu == 0.5
    assert s.model_copy(update={"mu": base.mu, "timing": base.timing}) == base
    assert s.pivot_settings().timing.t12 == 4.0
    assert override(s, {}) == s


def test_changed_fields_reach_the_simulations_settings() -> None:
    s = override(Scenario(), CHANGED)
    settings = s.pivot_settings()
    assert settings.squeeze == 3.25 and settings.behind_heel_fraction == 0.35 and settings.phi_deg == 4.0
    assert settings.arm.kp == (900.0, 900.0, 900.0, 1100.0, 1100.0, 1100.0) and settings.arm.load == "model"
    assert settings.finger_gains.force_ki == 15.0 and settings.timing.settle == 0.25
    config = s.scene_config()
    assert config.knife.name == "santoku" and config.knife_yaw_deg == -12.5 and config.knife_offset_m == (0.015, -0.02)
    assert config.contact == ContactSettings(mu=0.7, mu_board=0.0, eta=0.02)
    assert s.limits.to_limits().tip_slip_m == 0.01
    grasp = s.grasp.to_settings()
    assert grasp == replace(GraspSettings(), lift_squeeze=11.0, wrap=replace(GraspSettings().wrap, speed=0.2),
                            try_release=False, wrap_squeeze=8.0)


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"colour": "red"}, "colour"),  # unknown key
        ({"timing": {"t13": 1.0}}, "timing.t13"),  # unknown key in a section
        ({"mu": "1.0"}, "mu"),  # wrong type: a string
        ({"seed": 1.5}, "seed"),
        ({"outputs": {"video": 1}}, "outputs.video"),  # wrong type: not a boolean
        ({"timing": 3.0}, "timing"),  # a number where a table belongs
        ({"arm": {"kp": [1.0, 2.0]}}, "arm.kp"),  # wrong length
        ({"mu": -1.0}, "mu"),  # out of range (ContactSettings' own check)
        ({"eta": 0.5}, "eta"),
        ({"mu_board": 2.0}, "mu_board"),
        ({"squeeze_N": 0.0}, "squeeze_N"),
        ({"knife_yaw_deg": 200.0}, "knife_yaw_deg"),
        ({"knife_offset_m": [0.1, 0.0]}, "knife_offset_m"),  # off the board
        ({"timing": {"t12": -1.0}}, "timing.t12"),
        ({"arm": {"kd": [1.0, 1.0, 1.0, 1.0, 1.0, -1.0]}}, "arm.kd"),  # ArmControllerConfig's check
        ({"pivot": {"kappa": 1.5}}, "pivot.kappa"),
        ({"phases": "present"}, "phases"),
        ({"knife": "spork"}, "knife"),
        ({"mu": float("nan")}, "mu"),
        ({"grasp": {"lift_squeeze_N": 0.0}}, "grasp.lift_squeeze_N"),
        ({"grasp": {"lift_wrap_torque_Nm": 3.0}}, "grasp.lift_wrap_torque_Nm"),
        ({"grasp": {"power_route": "yes"}}, "grasp.power_route"),
        ({"grasp": {"hold_stiffness_Nm_per_rad": 0.0}}, "grasp.hold_stiffness_Nm_per_rad"),
    ],
)
def test_errors_name_the_dotted_key(changes, key: str) -> None:
    with pytest.raises(InputError) as err:
        scenario_from_mapping(changes, source="s.toml")
    message = str(err.value)
    assert message.startswith((f"s.toml: {key} ", f"s.toml: {key}: ")), message
    assert "\n" not in message


@pytest.mark.parametrize("knife", sorted(BUILTIN_KNIVES))
def test_every_builtin_knife_fits_the_board_at_the_default_pose_and_2_cm_offsets(knife: str) -> None:
    for offset in ((0.0, 0.0), (0.02, 0.02), (-0.02, -0.02)):
        assert scenario_from_mapping({"knife": knife, "knife_offset_m": offset}).knife_offset_m == offset


def test_override_of_an_unknown_section_names_it() -> None:
    with pytest.raises(InputError, match=r"timingx is not a known section"):
        override(Scenario(), {"timingx.t12": 1.0})


def test_file_errors_name_the_file(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("mu = [\n")
    with pytest.raises(InputError, match=r"bad.toml: is not valid TOML"):
        load_scenario(bad)
    report = tmp_path / "report.json"
    report.write_text(json.dumps({"success": True}))
    with pytest.raises(InputError, match=r"report.json: .*\"scenario\""):
        load_scenario(report)
    with pytest.raises(InputError, match=r"cannot be read"):
        load_scenario(tmp_path / "missing.toml")


def test_report_json_scenario_loads_back_equal(tmp_path) -> None:
    s = override(Scenario(), CHANGED)
    path = tmp_path / "report.json"
    path.write_text(json.dumps({"scenario": s.model_dump(mode="json")}))
    assert load_scenario(path) == s


def test_knife_file_path_is_relative_to_the_scenario_file(tmp_path) -> None:
    (tmp_path / "knives").mkdir()
    (tmp_path / "knives" / "mine.toml").write_text(KNIFE_FILE.read_text())
    (tmp_path / "s.toml").write_text('knife = "knives/mine.toml"\n')
    s = load_scenario(tmp_path / "s.toml")
    assert s.knife == str((tmp_path / "knives" / "mine.toml").resolve())
    assert s.knife_spec().name == "my-chef"
