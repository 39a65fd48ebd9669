"""The command line: bad input is one sentence and exit status 2; JSON outputs have their keys."""

import json

import pytest

from knifegrip.cli import main

GOOD = """name = "my-chef"
[blade]
length = 0.20
height = 0.045
thickness = 0.0022
tip = "pointed"
[handle]
length = 0.12
height = 0.025
thickness = 0.019
shape = "oval"
"""


def _bad_input(capsys, argv) -> str:
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("knifegrip: error:")
    assert "\n" not in err and "Traceback" not in err
    return err


def test_unknown_knife_is_one_sentence_and_exit_2(capsys) -> None:
    err = _bad_input(capsys, ["knives", "--file", "nope"])
    assert "chef" in err  # lists the valid names


@pytest.mark.parametrize(
    ("text", "word"),
    [
        ("name = 'x'\n[blade\n", "toml"),
        (GOOD.replace("length = 0.20", "length = -0.20"), "blade.length"),
        (GOOD.replace('tip = "pointed"', 'tip = "curvy"'), "blade.tip"),
        (GOOD.replace("height = 0.025", "height = 0.09"), "handle.height"),
        (GOOD.replace("[handle]", "colour = 'red'\n[handle]"), "colour"),
    ],
)
def test_malformed_knife_file_is_one_sentence_and_exit_2(capsys, tmp_path, text, word) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    err = _bad_input(capsys, ["knives", "--file", str(path)])
    assert "bad.toml" in err
    assert word.lower() in err.lower()


def test_out_of_range_friction_is_exit_2(capsys) -> None:
    err = _bad_input(capsys, ["scene", "--mu", "-1"])
    assert "mu" in err


def test_knives_json_has_the_documented_keys(capsys, tmp_path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(GOOD)
    assert main(["knives", "--json", "--file", str(path)]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["name"] for r in rows} >= {"chef", "santoku", "paring", "utility", "bread", "cleaver", "my-chef"}
    for r in rows:
        assert len(r["com_m"]) == 3
        assert len(r["inertia_kgm2"]) == 3 and all(len(row) == 3 for row in r["inertia_kgm2"])
        p1, p2 = r["antipodal_m"]
        assert len(p1) == 3 and len(p2) == 3
        assert len(r["handle_end_m"]) == 3
        assert r["mass_kg"] > 0


def test_scene_export_reloads_as_mjcf(tmp_path, capsys) -> None:
    import mujoco

    path = tmp_path / "scene.xml"
    assert main(["scene", "--knife", "cleaver", "--export", str(path)]) == 0
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nu == 26
    assert model.body("knife").id > 0


def test_print_config_loads_back_as_the_resolved_scenario(capsys, tmp_path) -> None:
    from knifegrip.scenario import Scenario, load_scenario, override

    config = tmp_path / "base.toml"
    config.write_text("mu = 0.8\nseed = 3\n[timing]\nt12 = 3.5\n")
    argv = ["run", "--config", str(config), "--print-config", "--eta", "0.02", "--knife-offset", "0.01", "-0.01",
            "--tip-slip-limit", "0.008", "--set", "timing.t12=4.0", "--set", "outputs.camera=top"]
    assert main(argv) == 0
    printed = tmp_path / "printed.toml"
    printed.write_text(capsys.readouterr().out)
    expected = override(Scenario(), {"mu": 0.8, "seed": 3, "eta": 0.02, "knife_offset_m": (0.01, -0.01),
                                     "limits.tip_slip_m": 0.008, "timing.t12": 4.0, "outputs.camera": "top"})
    assert load_scenario(printed) == expected


@pytest.mark.parametrize(
    ("text", "argv", "word"),
    [
        ("[timing]\nt13 = 1.0\n", [], "timing.t13"),
        ("mu = 'high'\n", [], "mu"),
        ("[limits]\ntip_slip_m = -0.1\n", [], "limits.tip_slip_m"),
        ("", ["--squeeze", "-1"], "squeeze_N"),
        ("", ["--set", "arm.kp=[1.0, 2.0]"], "arm.kp"),
        ("", ["--set", "timing"], "KEY=VALUE"),
    ],
)
def test_bad_scenario_is_one_sentence_naming_the_key_and_exit_2(capsys, tmp_path, text, argv, word) -> None:
    config = tmp_path / "bad.toml"
    config.write_text(text)
    err = _bad_input(capsys, ["run", "--config", str(config), "--out", str(tmp_path / "out"), *argv])
    assert word in err
    assert not (tmp_path / "out").exists()


def test_settle_run_writes_its_scenario_and_reruns_from_it(capsys, tmp_path) -> None:
    out = tmp_path / "a"
    assert main(["run", "--phases", "settle", "--knife", "paring", "--mu", "0.7", "--quiet", "--out", str(out)]) == 0
    assert capsys.readouterr().out == ""
    report = json.loads((out / "report.json").read_text())
    assert report["scenario"]["knife"] == "paring" and report["scenario"]["mu"] == 0.7
    assert {"knifegrip", "mujoco", "platform"} <= set(report["versions"])
    assert {"report.json", "scenario.toml", "scene.xml"} <= {p.name for p in out.iterdir()}
    assert main(["run", "--config", str(out / "scenario.toml"), "--json", "--out", str(tmp_path / "b")]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again == json.loads((tmp_path / "b" / "report.json").read_text())
    assert {k: v for k, v in again.items() if k != "timing"} == {k: v for k, v in report.items() if k != "timing"}


def _without_timing(report: dict) -> dict:
    from knifegrip.episode import TIMING_KEYS

    return {k: v for k, v in report.items() if k not in TIMING_KEYS}


def test_run_reruns_bit_for_bit_from_its_report_with_live_progress(capsys, tmp_path, monkeypatch) -> None:
    """One phase-1 episode with non-default fields; then its report.json as --config, with the
    live line forced on (TTY_COMPATIBLE=1): the same report (but timing) and the same arrays."""
    import numpy as np

    from knifegrip.scenario import load_scenario

    a, b = tmp_path / "a", tmp_path / "b"
    argv = ["run", "--mu", "0.9", "--set", "timing.hold=0.2", "--set", "outputs.plots=false", "--out", str(a)]
    assert main([*argv, "--quiet"]) in (0, 1)
    assert capsys.readouterr() == ("", "")
    first = json.loads((a / "report.json").read_text())
    assert first["scenario"]["mu"] == 0.9 and first["scenario"]["timing"]["hold"] == 0.2
    assert load_scenario(a / "scenario.toml") == load_scenario(a / "report.json")

    monkeypatch.setenv("TTY_COMPATIBLE", "1")
    code = main(["run", "--config", str(a / "report.json"), "--out", str(b)])
    out, err = capsys.readouterr()
    assert "pivot" in err and "real time" in err  # the live line, on stderr
    assert "phases" in out and "point slip" in out and str(b) in out  # the summary, on stdout
    second = json.loads((b / "report.json").read_text())
    assert code == (0 if second["success"] else 1)
    assert _without_timing(second) == _without_timing(first)
    with np.load(a / "timeseries.npz") as x, np.load(b / "timeseries.npz") as y:
        assert x.files == y.files
        for name in x.files:
            assert np.array_equal(x[name], y[name], equal_nan=x[name].dtype.kind == "f"), name


def test_a_run_never_shares_its_directory_with_another_runs_files(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    assert main(["run", "--phases", "pivot", "--quiet", "--set", "outputs.html=false", "--out", str(out)]) == 0
    assert (out / "timeseries.npz").exists() and (out / "tip_slip.png").exists()
    err = _bad_input(capsys, ["run", "--phases", "settle", "--quiet", "--out", str(out)])
    assert "--force" in err and (out / "timeseries.npz").exists()  # refused, nothing touched
    assert main(["run", "--phases", "settle", "--quiet", "--out", str(out), "--force"]) == 0
    # the settle-only run replaced the pivot's: none of its time series or plots is left beside it
    assert json.loads((out / "report.json").read_text())["phases"][-1]["name"] == "settle"
    assert not (out / "timeseries.npz").exists() and not (out / "tip_slip.png").exists()
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "mine.txt").write_text("x")
    assert "no run" in _bad_input(capsys, ["run", "--phases", "settle", "--out", str(tmp_path / "notes"), "--force"])
    assert (tmp_path / "notes" / "mine.txt").exists()


def test_without_out_each_run_writes_a_new_directory(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    for _ in range(2):
        assert main(["run", "--phases", "settle", "--quiet", "--knife", "paring"]) == 0
    made = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(made) == 2 and all(name.startswith("paring-") for name in made)


def test_the_knife_table_fits_80_columns_and_names_its_units(capsys, monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    assert main(["knives"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines and max(len(line) for line in lines) <= 80
    header = "\n".join(lines[:5])
    assert all(unit in header for unit in ("[g]", "[mm]", "[kg mm²]"))
    assert sum(line.split()[0] in ("chef", "paring", "cleaver") for line in lines if line.strip()) == 3
