"""The episode tolerances (knifegrip.tolerances): a changed verdict or a number beyond its stated
tolerance is flagged, a number within it is not."""

from knifegrip.tolerances import (
    EPISODE_TOLERANCES,
    EXACT,
    Tolerance,
    compare_episodes,
    episode_quantities,
    tolerance_of,
)


def _episode(**changes) -> dict:
    """A successful episode summary in pin_report's shape, with some metrics changed."""
    base = {"success": True, "reason": "", "n_ticks": 4226, "squeeze": 3.33,
            "phases": [["settle", 0.0, 0.3, True, ""], ["pivot", 0.3, 8.15, True, ""], ["hold", 8.15, 8.45, True, ""]],
            "metrics": {"tip_slip_max_m": 4.8e-4, "squeeze_window_N": [1.54, 7.2], "handle_palm_contact": True,
                        "f0_min_hold_N": None, "mujoco_warnings": 0, "psi_deg": float("nan")}}
    metrics = {**base["metrics"], **changes.pop("metrics", {})}
    return {**base, **changes, "metrics": metrics}


def test_an_episode_agrees_with_itself():
    assert compare_episodes(_episode(), _episode()) == []  # NaN agrees with NaN, None with None


def test_a_changed_verdict_is_flagged():
    failed = _episode(success=False, reason="the point slid 6.0 mm on the board (limit 5 mm)")
    assert [line.split(":")[0] for line in compare_episodes(_episode(), failed)] == ["success", "reason"]
    phase = _episode(phases=[["settle", 0.0, 0.3, True, ""], ["pivot", 0.3, 8.15, False, "lost"],
                             ["hold", 8.15, 8.45, True, ""]])
    assert [line.split(":")[0] for line in compare_episodes(_episode(), phase)] == ["phases.pivot.success"]
    renamed = _episode(phases=[["settle", 0.0, 0.3, True, ""], ["pivot", 0.3, 8.15, True, ""]])
    assert {line.split(":")[0] for line in compare_episodes(_episode(), renamed)} == {
        "phases", "phases.hold.success", "phases.hold.t_start", "phases.hold.t_end"}
    flag = _episode(metrics={"handle_palm_contact": False})
    assert [line.split(":")[0] for line in compare_episodes(_episode(), flag)] == ["metrics.handle_palm_contact"]


def test_a_metric_within_its_tolerance_passes_and_beyond_it_is_flagged():
    slip = tolerance_of("metrics.tip_slip_max_m")
    assert slip.abs > 0.0 and slip.unit == "m"
    assert compare_episodes(_episode(), _episode(metrics={"tip_slip_max_m": 4.8e-4 + 0.9 * slip.abs})) == []
    lines = compare_episodes(_episode(), _episode(metrics={"tip_slip_max_m": 4.8e-4 + 1.1 * slip.abs}))
    assert len(lines) == 1 and lines[0].startswith("metrics.tip_slip_max_m: reference 0.00048")
    upper = tolerance_of("metrics.squeeze_window_N[1]")  # relative: planned before anything moves
    assert upper.rel > 0.0 and upper.abs == 0.0
    assert compare_episodes(_episode(), _episode(metrics={"squeeze_window_N": [1.54, 7.2 * (1 + 0.9 * upper.rel)]})) == []
    assert compare_episodes(_episode(), _episode(metrics={"squeeze_window_N": [1.54, 7.2 * (1 + 1.1 * upper.rel)]}))
    ticks = tolerance_of("n_ticks")
    assert compare_episodes(_episode(), _episode(n_ticks=4226 + int(ticks.abs))) == []
    assert compare_episodes(_episode(), _episode(n_ticks=4226 + int(ticks.abs) + 1))


def test_the_schedules_fixed_phase_times_are_exact_and_the_pivots_end_is_not():
    later = _episode(phases=[["settle", 0.0, 0.3, True, ""], ["pivot", 0.3, 8.25, True, ""], ["hold", 8.25, 8.55, True, ""]])
    assert compare_episodes(_episode(), later) == []
    shifted = _episode(phases=[["settle", 0.0, 0.302, True, ""], ["pivot", 0.302, 8.15, True, ""],
                               ["hold", 8.15, 8.45, True, ""]])
    assert {line.split(":")[0] for line in compare_episodes(_episode(), shifted)} == {
        "phases.settle.t_end", "phases.pivot.t_start"}


def test_a_missing_or_unknown_metric_is_flagged():
    missing = _episode()
    del missing["metrics"]["tip_slip_max_m"]
    assert compare_episodes(_episode(), missing) == ["metrics.tip_slip_max_m: only in the reference"]
    unknown = _episode(metrics={"new_metric_m": 1.0})
    lines = compare_episodes(unknown, unknown)
    assert lines == ["metrics.new_metric_m: no tolerance stated (knifegrip.tolerances.EPISODE_TOLERANCES)"]


def test_none_nan_and_flags_only_equal_themselves():
    tol = Tolerance(abs=1.0)
    assert tol.allows(None, None) and not tol.allows(None, 0.0) and not tol.allows(0.0, None)
    assert tol.allows(float("nan"), float("nan")) and not tol.allows(float("nan"), 0.0)
    assert not tol.allows(True, 1) and not tol.allows(0, False) and EXACT.allows(True, True)
    assert EXACT.allows(3, 3) and not EXACT.allows(3, 4) and Tolerance(rel=0.1).allows(10.0, 11.0)
    assert not Tolerance(rel=0.1).allows(10.0, 11.01)


def test_report_json_phases_are_read_like_pin_rows():
    rows = _episode()
    dicts = {**rows, "phases": [{"name": n, "t_start": a, "t_end": b, "success": ok, "reason": r}
                                for n, a, b, ok, r in rows["phases"]]}
    assert episode_quantities(dicts) == episode_quantities(rows)


def test_every_tolerance_says_where_it_comes_from():
    for pattern, tol in EPISODE_TOLERANCES.items():
        assert tol.doc, pattern
        assert tol.abs >= 0.0 and tol.rel >= 0.0, pattern
