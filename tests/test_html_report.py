"""report.html: thresholds from PivotLimits, self-contained, and it loads in real headless Chromium."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from knifegrip.cli import main
from knifegrip.phases.pivot_run import PHASES
from knifegrip.record.episode_log import EpisodeLog
from knifegrip.report.html import write_html_report
from knifegrip.report.pivot_report import PivotLimits
from knifegrip.report.plots import PLOTS
from knifegrip.report.render import RenderError

pytestmark = pytest.mark.xdist_group("test_html_report")
"""On one xdist worker: the browser tests share one headless Chromium."""

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync")

METRICS = {"knife_motion_before_pivot_m": 0.0004, "tip_slip_max_m": 0.0057, "f0_min_N": 0.4, "board_contact_lost_s": 0.004,
           "pinch_contact_lost_s": 0.0, "pivot_angle_error_deg": 0.64, "handle_palm_contact": True,
           "torque_saturation_fraction": 0.0, "force_rms_error_N": 0.46}


def pivot_report(**extra) -> dict:
    """A phase-1 report as `knifegrip run` writes it (the fields the page reads)."""
    bounds = np.linspace(0.0, 8.4, len(PHASES) + 1)
    phases = [{"name": n, "success": True, "t_start": float(a), "t_end": float(b), "reason": ""}
              for n, a, b in zip(PHASES, bounds[:-1], bounds[1:])]
    return {"success": False, "reason": "the point slid 5.7 mm on the board (limit 5 mm)", "phases": phases,
            "metrics": dict(METRICS), "knife": {"name": "chef<script>", "mass_kg": 0.1956},
            "params": {"mu": 1.0, "mu_board": 0.05, "eta": 0.005, "seed": 0}, "timing": {"wall_s": 4.0, "sim_s": 8.4},
            **extra}


class _Rows(HTMLParser):
    """Text of the cells of each row of the table with id `table_id`; every src and href."""

    def __init__(self, table_id: str) -> None:
        super().__init__()
        self.table_id, self.rows, self.links = table_id, [], []
        self._in, self._cell = False, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.links += [a[k] for k in ("src", "href") if k in a]
        if tag == "table" and a.get("id") == self.table_id:
            self._in = True
        elif self._in and tag == "tr":
            self.rows.append([])
        elif self._in and tag in ("td", "th"):
            self._cell = ""

    def handle_endtag(self, tag):
        if tag == "table":
            self._in = False
        elif self._in and tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append(self._cell.strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


def _parse(path: Path, table_id: str = "metrics") -> _Rows:
    parser = _Rows(table_id)
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def _verdicts(path: Path) -> dict[str, tuple[str, str, str]]:
    rows = _parse(path).rows[1:]
    return {re.search(r"\((\w+)\)$", r[0]).group(1): tuple(r[1:]) for r in rows if r[0].endswith(")")}


def test_metrics_are_judged_against_pivot_limits(tmp_path) -> None:
    page = write_html_report(pivot_report(), tmp_path)
    v = _verdicts(page)
    d = PivotLimits()
    assert v["tip_slip_max_m"] == ("5.7 mm", f"≤ {1000 * d.tip_slip_m:g} mm", "fail")
    assert v["pinch_contact_lost_s"] == ("0 ms", f"≤ {1000 * d.contact_loss_s:g} ms", "pass")
    assert v["pivot_angle_error_deg"][1:] == (f"≤ {d.pivot_angle_error_deg:g} °", "pass")
    assert v["board_contact_lost_s"] == ("4 ms", f"≤ {1000 * d.contact_loss_s:g} ms", "pass")
    assert "f0_min_N" not in v  # shown, but judged by the length of its zeros, as `judge` does
    assert v["handle_palm_contact"] == ("yes", "yes", "pass")
    assert v["torque_saturation_fraction"][1:] == ("", "information")  # shown, not judged: no limit beside it
    assert len(v) == 7
    # the limits the run was judged with (report["scenario"]["limits"]) win over the defaults
    v = _verdicts(write_html_report(pivot_report(scenario={"limits": {"tip_slip_m": 0.01}}), tmp_path))
    assert v["tip_slip_max_m"] == ("5.7 mm", "≤ 10 mm", "pass")
    bad = pivot_report()
    bad["metrics"].update(board_contact_lost_s=0.012, handle_palm_contact=False, torque_saturation_fraction=0.002)
    v = _verdicts(write_html_report(bad, tmp_path))
    assert [v[k][2] for k in ("board_contact_lost_s", "handle_palm_contact")] == ["fail"] * 2
    # a saturated motor is information, never a "fail" (or a bound it seems to miss) on a run the
    # judge passed (PivotLimits)
    assert v["torque_saturation_fraction"] == ("0.2 %", "", "information")


def test_page_is_self_contained_and_escaped(tmp_path) -> None:
    page = write_html_report(pivot_report(), tmp_path)
    text = page.read_text(encoding="utf-8")
    assert "chef<script>" not in text and "chef&lt;script&gt;" in text
    links = _parse(page).links
    assert links and all(link.startswith("data:") for link in links)
    (tmp_path / "episode.mp4").write_bytes(b"")
    links = _parse(write_html_report(pivot_report(), tmp_path)).links
    assert {link for link in links if not link.startswith("data:")} == {"episode.mp4"}


def test_page_says_why_there_is_no_picture(tmp_path) -> None:
    report = pivot_report(final_grasp={"file": None, "error": "cannot render offscreen with MUJOCO_GL=egl (no device)"})
    text = write_html_report(report, tmp_path).read_text(encoding="utf-8")
    assert "No picture: cannot render offscreen with MUJOCO_GL=egl (no device)." in text


def test_run_without_rendering_still_writes_the_page(tmp_path, capsys, monkeypatch) -> None:
    def no_gl(*args, **kwargs):
        raise RenderError("cannot render offscreen with MUJOCO_GL=egl (no device)")

    monkeypatch.setattr("knifegrip.report.outputs.render_final_grasp", no_gl)
    assert main(["run", "--phases", "settle", "--quiet", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err.strip() == "knifegrip: no picture of the final state: cannot render offscreen with MUJOCO_GL=egl (no device)"
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["final_grasp"] == {"file": None, "error": "cannot render offscreen with MUJOCO_GL=egl (no device)"}
    assert "report.html" in report["outputs"] and "final_grasp.png" not in report["outputs"]
    assert "No picture: cannot render offscreen" in (tmp_path / "report.html").read_text(encoding="utf-8")


def _synthetic_run(out: Path) -> None:
    """A run directory with a short phase-1 time series and its report (no simulation)."""
    n = 200
    log = EpisodeLog(n, phase_names=PHASES)
    log.t[:] = np.arange(n) * 0.002
    log.phase[:] = np.arange(n) * len(PHASES) // n
    log.f0[:] = 1.0
    log.f0_des[100:] = 1.0
    log.tip[:] = 0.0
    log.pivot_angle[100:] = np.linspace(0, 0.5, n - 100)
    log.pivot_angle_des[100:] = np.linspace(0, 0.5, n - 100)
    log.palm_pos[:] = 0.3
    log.palm_pos_des[:] = 0.3
    log.commit(n - 1)
    log.save(out / "timeseries.npz", meta={"knife": "chef"})
    (out / "report.json").write_text(json.dumps(pivot_report()))


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} is absent (the CI installs the Debian packages chromium and chromium-driver)")
    from selenium import webdriver  # noqa: PLC0415
    from selenium.webdriver.chrome.options import Options  # noqa: PLC0415
    from selenium.webdriver.chrome.service import Service  # noqa: PLC0415

    options = Options()
    options.binary_location = str(CHROMIUM)
    for flag in (*FLAGS, "--window-size=1200,900", f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    yield driver
    driver.quit()


def _load(browser, page: Path) -> list[dict]:
    """Open `page`; the console's error entries (anything SEVERE, uncaught exceptions included)."""
    browser.get(page.resolve().as_uri())
    browser.execute_script("return document.readyState")
    return [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]


def _shown_rows(browser, table_id: str) -> list[str]:
    from selenium.webdriver.common.by import By  # noqa: PLC0415

    table = browser.find_element(By.ID, table_id)
    assert table.is_displayed()
    return [row.text for row in table.find_elements(By.TAG_NAME, "tr") if row.is_displayed()]


def test_run_page_loads_in_chromium_without_console_errors(browser, tmp_path) -> None:
    assert main(["run", "--phases", "settle", "--video", "--quiet", "--out", str(tmp_path)]) == 0
    assert _load(browser, tmp_path / "report.html") == []
    rows = _shown_rows(browser, "metrics")
    assert rows[0].split() == ["metric", "value", "threshold", "result"]
    assert any(r.startswith("settle_knife_motion_m") for r in rows)
    assert _shown_rows(browser, "phases")[1].startswith("settle")
    loaded = "const i = document.getElementById('final-grasp'); return i.complete && i.naturalWidth;"
    assert browser.execute_script(loaded) == 960
    assert browser.execute_script("return document.getElementById('video-link').getAttribute('href')") == "episode.mp4"


def test_phase1_page_shows_pass_and_fail_in_chromium(browser, tmp_path) -> None:
    _synthetic_run(tmp_path)
    assert main(["plot", str(tmp_path), "--quiet"]) == 0
    assert _load(browser, tmp_path / "report.html") == []
    rows = _shown_rows(browser, "metrics")
    slip = next(r for r in rows if "(tip_slip_max_m)" in r)
    assert slip.endswith("5.7 mm ≤ 5 mm fail")
    assert sum(r.endswith(" pass") for r in rows) == 5
    assert sum(r.endswith(" information") for r in rows) == 1  # the motors' saturation, not judged
    plots = browser.execute_script(
        "return Array.from(document.querySelectorAll('.plots img')).filter(i => i.complete && i.naturalWidth > 0).length")
    assert plots == len([p for p in PLOTS if (tmp_path / p).exists()]) >= 3
    assert browser.execute_script("return document.getElementById('final-grasp-missing') !== null")


def test_console_errors_are_seen(browser, tmp_path) -> None:
    """The check above can fail: a page that throws and loads a missing file is caught."""
    page = tmp_path / "broken.html"
    page.write_text('<!DOCTYPE html><html><body><img src="missing.png"><script>throw new Error("boom")</script></body></html>')
    errors = _load(browser, page)
    assert any("boom" in e["message"] for e in errors)
    assert any("missing.png" in e["message"] for e in errors)
