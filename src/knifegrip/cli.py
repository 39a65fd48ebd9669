"""The `knifegrip` command line.

Every user mistake (a malformed knife file, an unknown knife, a parameter out of range) ends
as one sentence on stderr and exit status 2; a grasp that fails is a result (exit 1), not a
crash.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from knifegrip import __version__
from knifegrip.errors import InputError

EXIT_OK = 0
EXIT_GRASP_FAILED = 1
EXIT_BAD_INPUT = 2


CAMERAS = "hand, side, top, front, overview"


def _default_gl_backend() -> bool:
    """Offscreen rendering needs a GL backend chosen before mujoco is imported: EGL when there
    is no display. True when this function made the choice (and may fall back to OSMesa)."""
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY") and "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = "egl"
        return True
    return False


def _renders(args: argparse.Namespace) -> str | None:
    """"required" when the command is pointless without pictures, "optional" when it renders."""
    if (args.command == "run" and args.video) or (args.command == "scene" and args.render):
        return "required"
    return "optional" if args.command == "run" else None


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own usage errors: exit 2 as well
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"knifegrip: error: {message}\n")


def _add_contact_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mu", type=float, default=None, help="knife-finger friction coefficient (default 1.0)")
    p.add_argument("--mu-board", type=float, default=None, help="knife-board friction (default 0.05)")
    p.add_argument("--eta", type=float, default=None, help="torsional friction coefficient [m] (default 0.005)")


def build_parser() -> argparse.ArgumentParser:
    from knifegrip.geometry.library import BUILTIN_KNIVES  # noqa: PLC0415 (their names, for the help)

    parser = _Parser(prog="knifegrip", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"knifegrip {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("knives", help="table of the built-in knives (and knife files) with their mass properties")
    p.add_argument("--file", action="append", default=[], metavar="F.toml", help="also list this knife file")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of a table")

    p = sub.add_parser("scene", help="build the scene: export MJCF, render a picture, or open the viewer")
    p.add_argument("--knife", default="chef", help="built-in knife name or a knife file (.toml)")
    _add_contact_flags(p)
    p.add_argument("--export", metavar="scene.xml", help="write the compiled scene as MJCF")
    p.add_argument("--render", metavar="scene.png", help="render the home pose offscreen to a PNG")
    p.add_argument("--camera", default="overview", help=f"camera for --render ({CAMERAS})")
    p.add_argument("--view", action="store_true", help="open the interactive viewer")

    p = sub.add_parser("run", help="run an episode and write its outputs",
                       description="Run the episode of a scenario: the defaults, or --config FILE, "
                                   "with each flag below overriding its one field.")
    p.add_argument("--config", metavar="FILE", help="scenario file (.toml) or a report.json to rerun")
    p.add_argument("--print-config", action="store_true",
                   help="print the resolved scenario as TOML (defaults included) and exit")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override any scenario field by its dotted key, e.g. --set timing.t12=4.0 (repeatable)")
    p.add_argument("--knife", default=None,
                   help=f"a built-in knife ({', '.join(BUILTIN_KNIVES)}) or a knife file (.toml) (default chef)")
    _add_contact_flags(p)
    p.add_argument("--seed", type=int, default=None, help="seed of the sensor models' noise (sensing.profile realistic); the episode is deterministic")
    p.add_argument("--phases", choices=("pivot", "settle", "grasp", "lift", "all"), default=None,
                   help="how far to run: settle (only let the knife settle), pivot (approach, pinch and pivot: phase 1), "
                        "grasp (phase 1 + phase 2 until the grasp is formed: wrap, cage, tighten and, where "
                        "needed, palm seat and rewrap), "
                        "lift (also lift, present and hold), all (also the disturbance test; the default)")
    p.add_argument("--disturbance", action=argparse.BooleanOptionalAction, default=None,
                   help="with --phases all: the disturbance test after the hold (12 pulse directions, default on)")
    p.add_argument("--squeeze", type=float, default=None, help="per-finger squeeze [N] (default: inside the squeeze window)")
    p.add_argument("--knife-yaw", type=float, default=None, help="heading of the knife on the board [deg] (default 0)")
    p.add_argument("--knife-offset", type=float, nargs=2, default=None, metavar=("DX", "DY"),
                   help="offset of the knife's middle from the board centre [m] (default 0 0)")
    p.add_argument("--tip-slip-limit", type=float, default=None, help="largest allowed point slip [m] (default 0.005)")
    p.add_argument("--json", action="store_true", help="print only the report, as JSON")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output directory (default: a new runs/<knife>-<date>-<time>); a run never shares "
                        "its directory: an existing non-empty DIR is refused unless --force")
    p.add_argument("--force", action="store_true",
                   help="replace the run in an existing --out DIR: its files are removed first")
    p.add_argument("--video", action=argparse.BooleanOptionalAction, default=None,
                   help="render the episode to DIR/episode.mp4, 30 fps H.264 (overrides outputs.video)")
    p.add_argument("--camera", default=None,
                   help=f"camera of the video, the final picture and the viewer ({CAMERAS}; overrides outputs.camera)")
    p.add_argument("--view", action="store_true",
                   help="play the episode live in the MuJoCo viewer (needs a display; never stored in the scenario)")
    p.add_argument("--speed", type=float, default=None, help="--view's playback speed, times real time (default 1)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes the disturbance test runs its directions in (default: every core this "
                        "process may use); the result does not depend on it")

    p = sub.add_parser("plot", help="regenerate the plots and report.html of a run from its timeseries.npz")
    p.add_argument("dir", metavar="DIR", help="a directory written by `knifegrip run`")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    _add_sweep_parsers(sub)

    from knifegrip.bench import add_arguments as add_bench_arguments  # noqa: PLC0415

    p = sub.add_parser("bench", help="time an episode, the bare physics, the controller and the solvers")
    add_bench_arguments(p)
    return parser


def _add_sweep_parsers(sub) -> None:
    p = sub.add_parser("sweep", help="run many scenarios from a sweep file into a SQLite database")
    p.add_argument("--config", required=True, metavar="SWEEP.toml", help="sweep file (seed, runs, [base], [axes])")
    p.add_argument("--out", required=True, metavar="RESULTS.db", help="results database (SQLite)")
    p.add_argument("--runs", type=int, default=None, help="number of random runs (overrides the file's `runs`)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local process pool (default) or Ray")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes / Ray CPUs (default: the number of cores; with --address: the cluster's)")
    p.add_argument("--address", default=None, help="Ray cluster to join (e.g. auto); default: a local Ray instance")
    p.add_argument("--resume", action="store_true", help="run only the runs the database does not hold yet")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no closing line")

    p = sub.add_parser("summarize", help="success rates, failure reasons, heat maps and exports of a sweep database")
    p.add_argument("db", metavar="RESULTS.db", help="results database written by `knifegrip sweep`")
    p.add_argument("--out", default=None, metavar="DIR", help="output directory (default: RESULTS_summary/ beside it)")


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    chose_egl = _default_gl_backend()  # first: building the parser imports mujoco (`knifegrip.bench`)
    args = build_parser().parse_args(argv)
    try:
        if chose_egl and _renders(args):
            from knifegrip.report.gl import egl_or_osmesa  # noqa: PLC0415

            rerun = egl_or_osmesa(argv, required=_renders(args) == "required")
            if rerun is not None:
                return rerun
        from knifegrip import commands  # noqa: PLC0415 (mujoco loads after MUJOCO_GL is set)
        from knifegrip.mujoco_warnings import route_mujoco_warnings  # noqa: PLC0415

        route_mujoco_warnings(quiet=bool(getattr(args, "quiet", False)))  # to stderr, not ./MUJOCO_LOG.TXT
        return commands.dispatch(args)
    except InputError as err:
        print(f"knifegrip: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
