"""The whole default episode on thirteen everyday kitchen knives that are not built in.

    .venv/bin/python benchmarks/everyday_knives.py [--workers 2] [--no-disturbance] [--write docs/everyday_knives.md]

The knives are the kinds people own beside the built-ins (chef, santoku, paring, utility, bread,
cleaver, nakiri), each at a typical catalogue size: a blade's length, height at the heel and spine
thickness, and a handle's length, height and thickness (../shared/reference/knives.md gives the
ranges). They were written down once, from those catalogue sizes, and no default was set on them:
they measure how the strategy does on knives it was not developed on. Each runs `knifegrip run`'s
episode (μ = 1, μ_board = 0.05, η = 0.005, the disturbance test unless ``--no-disturbance``);
the table has `random_knives.py`'s columns.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from random_knives import EPISODE_HEADER, knife_row

from knifegrip.geometry import BladeSpec, HandleSpec, KnifeSpec

MM = 1e-3
# name: (blade length, height, thickness, tip), (handle length, height, thickness, shape) [mm]
EVERYDAY = {
    "carving": ((220, 35, 2.5, "pointed"), (125, 24, 20, "oval")),
    "slicing": ((250, 30, 2.0, "pointed"), (120, 22, 18, "oval")),
    "fillet": ((180, 20, 1.5, "pointed"), (120, 22, 18, "oval")),
    "boning": ((150, 22, 2.0, "pointed"), (120, 24, 19, "oval")),
    "petty": ((130, 25, 1.8, "pointed"), (105, 21, 16, "oval")),
    "steak": ((120, 20, 2.0, "pointed"), (110, 22, 15, "oval")),
    "tomato": ((130, 25, 1.8, "pointed"), (105, 22, 16, "oval")),
    "gyuto": ((210, 47, 2.2, "pointed"), (130, 24, 19, "oval")),
    "bunka": ((170, 48, 2.2, "pointed"), (130, 24, 18, "oval")),
    "deba": ((165, 50, 6.0, "pointed"), (135, 26, 22, "oval")),
    "small-santoku": ((140, 40, 2.0, "pointed"), (115, 22, 17, "oval")),
    "box-utility": ((140, 28, 2.0, "pointed"), (110, 24, 18, "box")),
    "vegetable-cleaver": ((200, 95, 2.5, "square"), (110, 25, 22, "oval")),
}  # fmt: skip


def everyday_knife(name: str) -> KnifeSpec:
    """The knife `name` of `EVERYDAY` (steel blade, wooden handle: the file format's densities)."""
    (bl, bh, bt, tip), (hl, hh, ht, shape) = EVERYDAY[name]
    return KnifeSpec(name=name, blade=BladeSpec(length=bl * MM, height=bh * MM, thickness=bt * MM, tip=tip),
                     handle=HandleSpec(length=hl * MM, height=hh * MM, thickness=ht * MM, shape=shape))


def row(name: str, disturbance: bool) -> str:
    return knife_row(everyday_knife(name), name, disturbance)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-disturbance", action="store_true", help="leave the disturbance test out")
    parser.add_argument("--write", type=Path, help="also write the table there, under a title")
    args = parser.parse_args()
    lines = [EPISODE_HEADER.format(first="knife")]
    print(lines[0], flush=True)
    with ProcessPoolExecutor(args.workers) as pool:
        for line in pool.map(row, EVERYDAY, [not args.no_disturbance] * len(EVERYDAY)):
            print(line, flush=True)
            lines.append(line)
    passed = sum("| pass |" in line for line in lines)
    print(f"\n{passed} of {len(EVERYDAY)} meet every criterion.")
    if args.write:
        args.write.write_text(
            "# Everyday knives\n\nWritten by `.venv/bin/python benchmarks/everyday_knives.py --write "
            f"{args.write}` (the script's docstring says what it runs).\n\n" + "\n".join(lines)
            + f"\n\n{passed} of {len(EVERYDAY)} meet every criterion.\n")


if __name__ == "__main__":
    sys.exit(main())
