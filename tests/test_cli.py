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
