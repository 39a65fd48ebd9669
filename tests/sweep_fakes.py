"""Stand-in episodes for the sweep tests (importable by spawned workers: they get the test's sys.path).

The report follows the shape of `run_scenario`'s, computed from μ alone, in microseconds.
"""

import os

RAISES_AT_MU = 1.5
KILLS_WORKER_AT_MU = 1.75


def fake_episode(scenario) -> dict:
    if scenario.mu == RAISES_AT_MU:
        raise ValueError(f"boom at mu {scenario.mu}")
    if scenario.mu == KILLS_WORKER_AT_MU:
        os._exit(3)  # a worker that dies (as in a crash inside MuJoCo)
    success = scenario.mu >= 1.0
    reason = "pivot completed: every invariant held" if success else f"the point slid {10 * scenario.mu:.1f} mm on the board"
    return {
        "success": success,
        "reason": reason,
        "phases": [{"name": "pivot", "success": True, "t_start": 0.0, "t_end": 1.0, "reason": ""}],
        "metrics": {"tip_slip_max_m": 0.01 * scenario.mu, "handle_palm_contact": success, "window_N": [1.0, 2.0]},
        "timing": {"wall_s": 0.0, "sim_s": 1.0, "realtime_factor": None},
    }
