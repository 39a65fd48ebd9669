"""Cost of one episode's control loop by component, from a py-spy sampling profile.

    py-spy record --nonblocking -r 1000 -f raw -o /tmp/spy.txt -- python benchmarks/profile_components.py --run 3
    python benchmarks/profile_components.py /tmp/spy.txt

Every sample inside the phase machine's loop (`PhaseMachine.run`, both phases) is attributed to the
first component found on its stack (innermost frames first); planning and set-up (grasp plan,
squeeze window, path planning, controller construction, wiring, loading the compiled kernels) are
left out of the percentages. Samples in the episodes' own tick lines are split by line: the
`mj_step` lines are physics (native code has no Python frame), the rest is the runners' own
bookkeeping (logging, phase logic, early-stop checks). `--run N` runs the default episode of `knifegrip run`
(phases 1 and 2); `--pivot` runs phase 1 alone (`run_pivot`), as rounds 1-3 did.
"""

from __future__ import annotations

import argparse
import collections
import sys

PLANNING = ("plan_grasp", "squeeze_window", "plan_pivot", "ArmController.__init__", "PinchController.__init__",
            "wire ", "fingertip_points", "_max_probe_motion", "mass_properties", "point_p0", "handle_end",
            "ContactTruth.__init__", "EpisodeLog.__init__", "make_data", "GraspEpisode.__init__", "PivotEpisode.__init__",
            "PivotTurn.__init__", "compile_tree", "_compile_for_args")
PHASE2_CLASSES = tuple(f"{name}." for name in ("Wrap", "Cage", "Release", "Reorient", "Enclose", "Tighten", "PalmSeat",
                                                "Rewrap", "Lift", "Present", "HoldPresent", "GraspPhase"))
"""Phase 2's phases' own frames (their completion conditions and checks)."""
COMPONENTS = (  # (component, frame prefixes), checked in order
    ("sensing", ("Sensors.read",)),
    ("robot model update", ("RobotModel.update", "JointHold.joint_torques")),
    ("arm target p_a(t) (runner)", ("PalmPath.target",)),
    ("phase 2: arm, carried pinch and motors (one kernel call)", ("GraspEpisode.carried_pinch",)),
    ("arm controller", ("ArmController.joint_torques", "JointMove.torques")),
    ("finger controller", ("PinchController.joint_torques",)),
    ("contact-force solve", ("solve_contact_forces", "at_squeeze")),
    ("desired path", ("PivotPath.sample",)),
    ("logging: truth forces", ("ContactTruth.forces",)),
    ("actuation", ("ActuatorMap.ctrl",)),
    ("logging: angles (scipy Rotation)", ("_pivot_angle", "_log_angles", "Rotation.")),
    ("phase 2: palm targets", ("TurnAbout.__call__",)),
    ("phase 2: pinch command, checks, wrap closer", ("GraspEpisode.pinch_command", "GraspEpisode.hand_torques",
                                                    "GraspEpisode.drift_in_palm", "GraspEpisode.knife_point",
                                                    "GraspEpisode.palm_pose", "GraspEpisode.board_gap", "WrapCloser.",
                                                    "GraspEpisode.off_board", "GraspEpisode.slipped_in_palm",
                                                    "GraspEpisode.moved_from", *PHASE2_CLASSES)),
    ("logging: runner lines", ("EpisodeLog.commit",)),
)


def classify(stack: list[str], step_line: str, log_lines: tuple[int, int], step2_line: str = "") -> str | None:
    inside = [i for i, f in enumerate(stack) if f.startswith("PhaseMachine.run ")]
    if not inside:
        return None
    frames = stack[inside[0]:]
    if any(f.startswith(p) for f in frames for p in PLANNING) or any("numba" in f for f in frames):
        return "planning / set-up"
    for name, prefixes in COMPONENTS:
        if any(f.startswith(p) for f in frames[1:] for p in prefixes):
            return name
    last = frames[-1]
    if (last.startswith("PivotEpisode.end_tick ") and last.endswith(f":{step_line})")) or (
            step2_line and last.startswith("GraspEpisode._finish ") and last.endswith(f":{step2_line})")):
        return "mj_step (physics)"
    if last.startswith("PivotEpisode.end_tick ") and log_lines[0] <= _line(last) <= log_lines[1]:
        return "logging: runner lines"
    return "runner's own lines (phases, targets, checks)"


def _line(frame: str) -> int:
    return int(frame.rsplit(":", 1)[1].rstrip(")"))


def _runner_lines() -> tuple[str, tuple[int, int]]:
    """The `mj_step` line of phase 1's tick (`PivotEpisode.end_tick`) and its logging block
    (truth forces .. commit)."""
    import inspect  # noqa: PLC0415

    from knifegrip.phases.pivot_run import PivotEpisode  # noqa: PLC0415

    lines, start = inspect.getsourcelines(PivotEpisode.end_tick)

    def at(text: str) -> int:
        return start + next(i for i, line in enumerate(lines) if text in line)

    return str(at("mujoco.mj_step(self.model, data)")), (at("forces = self.truth.forces(data)"), at("log.commit(tick)"))


def _phase2_step_line() -> str:
    """The line of phase 2's `mj_step` in `GraspEpisode._finish`."""
    import inspect  # noqa: PLC0415

    from knifegrip.phases.grasp_episode import GraspEpisode  # noqa: PLC0415

    lines, start = inspect.getsourcelines(GraspEpisode._finish)
    return str(start + next(i for i, line in enumerate(lines) if "mujoco.mj_step(self.model, self.data)" in line))


def report(path: str) -> None:
    counts: collections.Counter[str] = collections.Counter()
    step, log_lines = _runner_lines()
    step2 = _phase2_step_line()
    for line in open(path):
        stack, n = line.rsplit(" ", 1)
        name = classify(stack.split(";"), step, log_lines, step2)
        if name:
            counts[name] += int(n)
    loop = sum(v for k, v in counts.items() if k != "planning / set-up")
    print("| component | share of the control loop |\n|---|---|")
    for name, v in counts.most_common():
        if name != "planning / set-up":
            print(f"| {name} | {100 * v / loop:.1f} % |")
    print(f"\n(planning and set-up: {100 * counts['planning / set-up'] / (loop + counts['planning / set-up']):.0f} % "
          "of all samples, not included)")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("profile", nargs="?", help="py-spy raw output to summarise")
    p.add_argument("--run", type=int, default=0, metavar="N", help="run N default episodes (to be profiled)")
    p.add_argument("--pivot", action="store_true", help="phase 1 alone (run_pivot of the default chef)")
    args = p.parse_args()
    if args.run and args.pivot:
        from knifegrip.geometry import resolve_knife  # noqa: PLC0415
        from knifegrip.phases.pivot_settings import PivotSettings  # noqa: PLC0415
        from knifegrip.phases.pivot_run import run_pivot  # noqa: PLC0415
        from knifegrip.world.scene import SceneConfig, compile_scene  # noqa: PLC0415

        scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
        for _ in range(args.run):
            run_pivot(scene, PivotSettings())
    elif args.run:
        from knifegrip import bench  # noqa: PLC0415
        from knifegrip.episode import run_scenario  # noqa: PLC0415

        for _ in range(args.run):
            run_scenario(bench.scenario(), out=None)
    if args.profile:
        report(args.profile)
    return 0


if __name__ == "__main__":
    sys.exit(main())
