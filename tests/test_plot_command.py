"""`knifegrip plot DIR`: the plots and report.html again from the run's files; bad files are exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from knifegrip.cli import main
from knifegrip.phases.pivot_run import PHASES
from knifegrip.record.episode_log import EpisodeLog
from knifegrip.report.plots import PLOTS


def _run_dir(path):
    n = 120
    log = EpisodeLog(n, phase_names=PHASES)
    log.t[:] = np.arange(n) * 0.002
    log.phase[:] = np.arange(n) * len(PHASES) // n
    log.f0[:] = 1.0
    log.tip[:] = 0.0
    log.pivot_angle[60:] = np.linspace(0.0, 0.5, n - 60)
    log.pivot_angle_des[60:] = np.linspace(0.0, 0.5, n - 60)
    log.commit(n - 1)
    log.save(path / "timeseries.npz", meta={"knife": "chef"})
    report = {"success": True, "reason": "pivot completed", "phases": [], "metrics": {"tip_slip_max_m": 0.001},
              "knife": {"name": "chef"}}
    (path / "report.json").write_text(json.dumps(report))
    return path


def test_plot_rewrites_the_plots_and_the_page(tmp_path, capsys) -> None:
    _run_dir(tmp_path)
    assert main(["plot", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    written = [p for p in PLOTS if (tmp_path / p).exists()]
    assert {"contact_forces.png", "pivot_angle.png", "tip_slip.png"} <= set(written)
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert page.count('src="data:image/png;base64,') == len(written)
    assert "report.html" in out and all(p in out for p in written)


def _one_sentence(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("knifegrip: error:") and "\n" not in err and "Traceback" not in err
    return err


@pytest.mark.parametrize(
    ("damage", "word"),
    [
        (lambda d: (d / "timeseries.npz").unlink(), "timeseries.npz"),
        (lambda d: (d / "timeseries.npz").write_bytes(b"not a zip file"), "timeseries.npz"),
        (lambda d: (d / "report.json").unlink(), "report.json"),
        (lambda d: (d / "report.json").write_text("{ nope"), "report.json"),
        (lambda d: (d / "report.json").write_text("[1, 2]"), "report.json"),
    ],
    ids=["no-npz", "bad-npz", "no-report", "bad-json", "not-object"],
)
def test_missing_or_malformed_files_are_exit_2(tmp_path, capsys, damage, word) -> None:
    damage(_run_dir(tmp_path))
    assert main(["plot", str(tmp_path)]) == 2
    assert word in _one_sentence(capsys)
    assert not (tmp_path / "report.html").exists()


def test_plot_of_a_directory_that_does_not_exist_is_exit_2(tmp_path, capsys) -> None:
    assert main(["plot", str(tmp_path / "nowhere")]) == 2
    assert "timeseries.npz" in _one_sentence(capsys)
