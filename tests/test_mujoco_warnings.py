"""MuJoCo's warnings reach Python's logging (knifegrip.mujoco_warnings), never a MUJOCO_LOG.TXT."""

import mujoco
import pytest

from knifegrip.mujoco_warnings import LOGGER

BALL = '<mujoco><worldbody><body><freejoint/><geom size=".1"/></body></worldbody></mujoco>'


def _diverge() -> mujoco.MjData:
    """One step of a ball with an absurd velocity: MuJoCo warns that the simulation is unstable."""
    model = mujoco.MjModel.from_xml_string(BALL)
    data = mujoco.MjData(model)
    data.qvel[:] = 1e300
    mujoco.mj_step(model, data)
    return data


def _mujoco_records(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == LOGGER.name]


def test_a_warning_is_a_log_record_and_is_still_counted(tmp_path, monkeypatch, caplog):
    monkeypatch.chdir(tmp_path)
    with caplog.at_level("WARNING", logger=LOGGER.name):
        data = _diverge()  # conftest installed the handler, as the command line does
    records = _mujoco_records(caplog)
    assert len(records) == 1 and "unstable" in records[0]
    assert sum(w.number for w in data.warning) == 1  # what the episode reports
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT


def test_the_command_line_installs_the_handler(tmp_path, monkeypatch, capsys, caplog):
    from knifegrip.cli import main

    monkeypatch.chdir(tmp_path)
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(None)  # MuJoCo's default handler
    try:
        assert main(["knives", "--json"]) == 0
        with caplog.at_level("WARNING", logger=LOGGER.name):
            _diverge()
    finally:
        mujoco.set_mju_user_warning(previous)
    assert len(_mujoco_records(caplog)) == 1
    assert capsys.readouterr().out.lstrip().startswith("[")  # stdout stays the JSON
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("quiet", [False, True])
def test_quiet_keeps_them_off_stderr_without_logging_configured(quiet, capsys, monkeypatch):
    from knifegrip.mujoco_warnings import route_mujoco_warnings

    monkeypatch.setattr(LOGGER, "handlers", [])
    monkeypatch.setattr(LOGGER, "propagate", False)  # as if nothing configured logging (pytest does)
    route_mujoco_warnings(quiet=quiet)
    _diverge()
    err = capsys.readouterr().err
    assert ("MuJoCo warning" in err) is not quiet
