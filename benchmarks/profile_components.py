"""Cost of one episode's control loop by component, from a py-spy sampling profile.

    py-spy record --nonblocking -r 1000 -f raw -o /tmp/spy.txt -- python benchmarks/profile_components.py --run 3
    python benchmarks/profile_components.py /tmp/spy.txt

Every sample inside `run_pivot` is attributed to the first component found on its stack
(innermost frames first); planning and set-up (grasp plan, squeeze window, path planning,
controller construction, wiring) are left out of the percentages. Samples in `run_pivot`'s own
lines are split by line: the `mj_step` line is physics (native code has no Python frame), the
rest is the runner's own bookkeeping (logging, phase logic, early-stop checks).
"""

from __future__ import annotations

import argparse
import collections
import sys

PLANNING = ("plan_grasp", "squeeze_window", "plan_pivot", "ArmController.__init__", "PinchController.__init__",
            "wire ", "_fingertip_points", "_max_probe_motion", "mass_properties", "point_p0", "handle_end",
            "ContactTruth.__init__", "EpisodeLog.__init__", "make_data")
COMPONENTS = (  # (component, frame prefixes), checked in order
    ("sensing", ("Sensors.read",)),
    ("robot model update", ("RobotModel.update", "JointHold.joint_torques")),
    ("arm target p_a(t) (runner)", ("_arm_target", "_PalmPath.target")),
    ("arm controller", ("ArmController.joint_torques", "_JointTracker.torques")),
    ("finger controller", ("PinchController.joint_torques",)),
    ("contact-force solve", ("solve_contact_forces", "_at_squeeze")),
    ("desired path", ("PivotPath.sample",)),
    ("logging: truth forces", ("ContactTruth.forces",)),
    ("actuation", ("ActuatorMap.ctrl",)),
    ("logging: angles (scipy Rotation)", ("_pivot_angle", "_log_angles", "Rotation.")),
    ("logging: runner lines", ("EpisodeLog.commit",)),
)


def classify(stack: list[str], step_line: str, log_lines: tuple[int, int]) -> str | None:
    inside = [i for i, f in enumerate(stack) if f.startswith("run_pivot ")]
    if not inside:
        return None
    frames = stack[inside[0]:]
    if any(f.startswith(p) for f in frames for p in PLANNING):
        return "planning / set-up"
    for name, prefixes in COMPONENTS:
        if any(f.startswith(p) for f in frames[1:] for p in prefixes):
            return name
    if len(frames) == 1 and frames[0].endswith(f":{step_line})"):
        return "mj_step (physics)"
    if log_lines[0] <= _line(frames[0]) <= log_lines[1]:
        return "logging: runner lines"
    return "runner's own lines (phases, targets, checks)"


def _line(frame: str) -> int:
    return int(frame.rsplit(":", 1)[1].rstrip(")"))


def _runner_lines() -> tuple[str, tuple[int, int]]:
    """The `mj_step` line of `run_pivot` and its logging block (truth forces .. commit)."""
    import inspect  # noqa: PLC0415

    from knifegrip.sim import pivot_episode  # noqa: PLC0415

    lines, start = inspect.getsourcelines(pivot_episode.run_pivot)

    def at(text: str) -> int:
        return start + next(i for i, line in enumerate(lines) if text in line)

    return str(at("mujoco.mj_step(model, data)")), (at("forces = truth.forces(data)"), at("log.commit(tick)"))


def report(path: str) -> None:
    counts: collections.Counter[str] = collections.Counter()
    step, log_lines = _runner_lines()
    for line in open(path):
        stack, n = line.rsplit(" ", 1)
        name = classify(stack.split(";"), step, log_lines)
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
    p.add_argument("--run", type=int, default=0, metavar="N", help="run N default chef episodes (to be profiled)")
    args = p.parse_args()
    if args.run:
        from knifegrip.geometry import resolve_knife  # noqa: PLC0415
        from knifegrip.sim.pivot_episode import PivotSettings, run_pivot  # noqa: PLC0415
        from knifegrip.sim.scene import SceneConfig, compile_scene  # noqa: PLC0415

        scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
        for _ in range(args.run):
            run_pivot(scene, PivotSettings())
    if args.profile:
        report(args.profile)
    return 0


if __name__ == "__main__":
    sys.exit(main())
