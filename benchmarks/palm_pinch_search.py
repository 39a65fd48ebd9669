"""Kinematic search for a thumb-index pinch whose pivot ends with the handle at the palm.

    PYTHONPATH=src python benchmarks/palm_pinch_search.py screen [--knife chef] > screen.jsonl
    PYTHONPATH=src python benchmarks/palm_pinch_search.py family A B C [--posture NAME] [--fractions ...]

What it measures, per pinch candidate and knife (knife at its default scene pose, as
tests/test_grasp_plan.py builds it; no dynamics, the knife frozen, distance queries on the
hand's collision geoms, exactly the planner's own pipeline: `level_pinch`, `PlacementSolver`,
`PivotGeometryChecker`):

* (a) the placement converges and clears the knife (≥ 5 mm) and the board (≥ 2 mm);
* (b) the pivot about ℓ is unobstructed until the handle meets a hand link at ψ in 25-75°
  (and does not graze it: the planner's `MAX_PSI_SPREAD`);
* (c) at ψ: the handle's distance to the palm boxes (`PivotGeometry.palm_gap`), its tilt out of
  the palm plane, heel and butt in the palm frame (x toward thumb/index, −y the palm normal,
  z along the fingers; knuckles at z ≈ 95 mm, the palm box ends at z = 87 mm), and the reach
  margins of fingers 3-5 (`PivotGeometry.reach_margin`);
* the thumb's and index's joint margins to their limits, and where the contacts sit on the
  fingertip caps (θ from the capsule axis, 35°-85° allowed, 90° = flat pad).

A pinch family is (ℓ's direction, the knife's direction) in the palm frame, the nominal finger
posture and the ℓ positions along the handle. ℓ = thumb → index:
  ℓ = (sin a cos b, sin b, cos a cos b): a the azimuth from the finger axis z toward the thumb
  side x, b the elevation toward +y (b < 0: the index further from the palm than the thumb, ℓ
  tilted toward the palm normal);
the knife's axis (butt → point) ⟂ ℓ at heading c about ℓ: c = 0 is the direction in the palm
  plane ⟂ ℓ on the thumb side (a = b = 0: +x, the point toward the thumb), c = 90° is toward
  the palm normal's side (−y).
The current default (grasp_plan.LINE_IN_PALM, POINT_IN_PALM) is a ≈ 21.7°, b ≈ 3.4°, c ≈ −1°.

Subcommands:
* `screen`: a coarse (a, b, c) grid on one knife without the reach sweep, one JSON line each;
* `refine`: a given (a, b, c, ℓ position, posture) grid on one knife, reach included;
* `family`: one family on all seven knives, the ℓ positions tried in order as the planner does,
  one markdown row per knife;
* `bound`: hand kinematics only, how close to the palm any thumb-index antipodal pinch can hold
  a handle (the reason no family puts the handle flat on the palm; see docs/palm_pinch_search.md).

    PYTHONPATH=src python benchmarks/palm_pinch_search.py refine --knife paring --a -30 -15 0 \\
        --b 0 10 20 --c -30 -15 0 --fractions 0.15 0.25 0.35 > paring.jsonl
    PYTHONPATH=src python benchmarks/palm_pinch_search.py family -15 10 0 --fractions 0.15 0.25 0.35
    PYTHONPATH=src python benchmarks/palm_pinch_search.py bound --width 0.024
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time

import numpy as np

from knifegrip.geometry import BUILTIN_KNIVES, handle_end, resolve_knife
from knifegrip.planning.grasp_plan import (
    MIN_REACH,
    _problem,
    palm_rotation_for,
    placement_qpos,
)
from knifegrip.planning.handle_pinch import level_pinch
from knifegrip.planning.pivot_geometry import PivotGeometryChecker, _turned
from knifegrip.planning.placement import NOMINAL_FINGERS, PLACEMENT_JOINTS, PlacementSolver
from knifegrip.world.scene import SceneConfig, compile_scene

POSTURES = {
    # wrist 2, thumb THJ5..THJ1, index FFJ4, FFJ3, FFJ2 (= FFJ1)
    "default": NOMINAL_FINGERS,
    "curled": np.array([0.0, 0.0, 0.3, 1.0, 0.0, 0.0, -0.5, 0.0, 1.3, 1.2]),
    "hooked": np.array([0.0, 0.0, 0.3, 1.0, 0.0, 0.0, -0.5, 0.0, 0.5, 1.4]),
    "knuckle": np.array([0.0, 0.0, 0.3, 1.0, 0.0, 0.0, -0.5, 0.0, 1.5, 0.6]),
}
"""Nominal wrist/thumb/index postures tried (the solver meets them softly)."""

FRACTIONS = (0.1, 0.2, 0.35, 0.5, 0.65)
"""ℓ positions tried, as fractions of the handle behind the heel (0 = at the bolster)."""


def line_and_point(a_deg: float, b_deg: float, c_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """ℓ (thumb → index) and the knife's axis (butt → point) in the palm frame; see the docstring."""
    a, b, c = np.radians([a_deg, b_deg, c_deg])
    line = np.array([np.sin(a) * np.cos(b), np.sin(b), np.cos(a) * np.cos(b)])
    u = np.cross(np.array([0.0, 1.0, 0.0]), line)  # in the palm plane, ⟂ ℓ (x for ℓ = z)
    u /= np.linalg.norm(u)
    v = np.cross(line, u)  # ⟂ both; for ℓ = z it is −y... check sign below
    if v[1] > 0:
        v = -v
    return line, np.cos(c) * u + np.sin(c) * v


def angles_of(line: np.ndarray, point: np.ndarray) -> tuple[float, float, float]:
    """Inverse of `line_and_point` (for the default family)."""
    line = line / np.linalg.norm(line)
    b = np.arcsin(line[1])
    a = np.arctan2(line[0], line[2])
    l_, u0 = line_and_point(np.degrees(a), np.degrees(b), 0.0)
    _, v0 = line_and_point(np.degrees(a), np.degrees(b), 90.0)
    p = point - line * (line @ point)
    c = np.arctan2(p @ v0, p @ u0)
    return float(np.degrees(a)), float(np.degrees(b)), float(np.degrees(c))


class Bench:
    """One knife at its default pose, with the planner's solver and checker."""

    def __init__(self, knife: str) -> None:
        self.knife = knife
        self.scene = compile_scene(SceneConfig(knife=resolve_knife(knife)))
        data = self.scene.make_data()
        self.kpos = data.xpos[self.scene.knife_body_id].copy()
        self.krot = data.xmat[self.scene.knife_body_id].reshape(3, 3).copy()
        self.qpos0 = data.qpos.copy()
        self.arm0 = np.array(self.scene.config.arm_home)
        self.solver = PlacementSolver(self.scene.model, self.qpos0)
        self.checker = PivotGeometryChecker(self.scene.model)
        self.spec = self.scene.config.knife
        m = self.scene.model
        self._ranges = {n: m.jnt_range[m.joint(n).id] for n in PLACEMENT_JOINTS[6:]}
        self._lfmc = m.geom("rh_C_lfmetacarpal").id
        d = self.scene.make_data()
        import mujoco

        mujoco.mj_kinematics(m, d)
        palm = m.body("rh_palm").id
        rp, pp = d.xmat[palm].reshape(3, 3), d.xpos[palm]
        self.knuckles = {f: rp.T @ (d.xpos[m.body(f"rh_{f}proximal").id] - pp) for f in ("mf", "rf", "lf")}
        """Knuckles (proximal joints) of fingers 3-5 in the palm frame [m] (fingers straight)."""

    def evaluate(self, line: np.ndarray, point: np.ndarray, fraction: float, posture: np.ndarray,
                 reach: bool = True, align: bool = False) -> dict:
        """Every measure of the docstring for one candidate (reach only if asked and ψ exists).

        `align`: request the palm orientation from the pinch's own ℓ (plan_grasp's `align_line`).
        """
        palm_rot, on_spine = palm_rotation_for(self.krot, line, point)
        out: dict = {"knife": self.knife, "fraction": fraction,
                     "palm_normal_down": float(-(palm_rot @ np.array([0.0, -1.0, 0.0]))[2])}
        if out["palm_normal_down"] < 0.2:  # palm facing up or sideways: no approach from above
            out["problem"] = "palm not facing the board"
            return out
        height = float(self.kpos[2] - self.scene.config.board.top_z)
        behind = fraction * self.spec.handle.length
        pinch = level_pinch(self.spec, self.krot, height, behind, on_spine)
        if align:
            palm_rot, _ = palm_rotation_for(self.krot, line, point, pinch.p2 - pinch.p1)
        targets = tuple((self.kpos + self.krot @ p, self.krot @ n) for p, n in ((pinch.p1, pinch.n1), (pinch.p2, pinch.n2)))
        grasp = self.solver.solve(targets, palm_rot, self.arm0, posture=posture)
        ell = targets[1][0] - targets[0][0]
        out["realized_line"] = (grasp.palm_rotation.T @ ell / np.linalg.norm(ell)).round(4).tolist()
        out["realized_point"] = (grasp.palm_rotation.T @ self.krot[:, 0]).round(4).tolist()
        out["section_deg"] = round(float(np.degrees(pinch.section_angle)), 2)
        out.update(converged=grasp.converged, pos_err_mm=1000 * float(grasp.position_error_m.max()),
                   palm_ori_err_deg=float(np.degrees(grasp.palm_orientation_error_rad)),
                   cap_theta_deg=np.degrees(grasp.cap_angles[:, 0]).round(1).tolist())
        margins = {n: float(min(q - lo, hi - q)) for n, q, (lo, hi) in zip(PLACEMENT_JOINTS[6:], grasp.q[6:], self._ranges.values())}
        out["th_margin_rad"] = min(v for n, v in margins.items() if n.startswith("rh_TH"))
        out["ff_margin_rad"] = min(v for n, v in margins.items() if n.startswith("rh_FF"))
        out["tight_joints"] = sorted(n for n, v in margins.items() if v < 0.12)
        if not grasp.converged:
            out["problem"] = "placement does not converge"
            return out
        qpos = placement_qpos(self.scene, self.qpos0, grasp)
        if reach:
            g = self.checker.check(qpos, self.kpos, self.krot, targets[0][0], targets[1][0], handle_end(self.spec))
        else:
            g = _check_without_reach(self.checker, qpos, self.kpos, self.krot, targets[0][0], targets[1][0], handle_end(self.spec))
        out.update(
            clear_knife_mm=1000 * g.start_clearance["hand-knife"], clear_board_mm=1000 * g.start_clearance["hand-board"],
            psi_deg=float(np.degrees(g.psi)), psi_near_deg=float(np.degrees(g.psi_near)), stop=g.stop_geom,
            palm_gap_mm=1000 * g.palm_gap, tilt_deg=float(np.degrees(g.handle_palm_tilt)),
            reach_mm={f: round(1000 * v, 1) for f, v in g.reach_margin.items()},
            heel_palm_mm=None if g.handle_in_palm is None else (1000 * g.handle_in_palm[0]).round(1).tolist(),
            butt_palm_mm=None if g.handle_in_palm is None else (1000 * g.handle_in_palm[1]).round(1).tolist(),
        )
        out["lfmc_gap_mm"] = np.nan
        if g.handle_in_palm is not None:  # how far each knuckle of 3-5 is from the handle's axis
            heel, butt = g.handle_in_palm
            out["knuckle_to_axis_mm"] = {f: round(1000 * _to_segment(k, heel, butt), 1) for f, k in self.knuckles.items()}
        if np.isfinite(g.psi):  # the little finger's metacarpal: the palm's ulnar (hypothenar) edge
            pos, rot = _turned(self.kpos, self.krot, targets[0][0], g.rotation_axis, g.psi)
            self.checker._set(qpos, pos, rot)
            out["lfmc_gap_mm"] = 1000 * self.checker._distance(self.checker._handle, self._lfmc)
        out["problem"] = _problem(g) if reach else _problem_without_reach(g)
        return out


def _to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - a - t * (b - a)))


def _check_without_reach(checker: PivotGeometryChecker, *args):
    """`checker.check` with the reach sweep skipped (for the screen's first pass)."""
    saved = checker._reach
    checker._reach = lambda *a, **k: np.nan
    try:
        return checker.check(*args)
    finally:
        checker._reach = saved


def _problem_without_reach(g) -> str:
    from dataclasses import replace

    return _problem(replace(g, reach_margin={f: 1.0 for f in g.reach_margin}))


def palm_gap(r: dict) -> float:
    """The handle's distance to the palm at ψ [mm]: the palm boxes or the little finger's metacarpal."""
    return min(r.get("palm_gap_mm", np.inf), r.get("lfmc_gap_mm", np.inf))


def passes(r: dict, max_gap_mm: float = 5.0) -> bool:
    return (not r.get("problem")) and palm_gap(r) <= max_gap_mm \
        and all(v >= 1000 * MIN_REACH for v in r.get("reach_mm", {}).values())


def screen(knife: str, out=sys.stdout) -> None:
    bench = Bench(knife)
    a_values = (-30, 0, 15, 30, 45, 60, 75, 90)
    b_values = (-60, -40, -20, 0, 20)
    c_values = tuple(range(-150, 181, 30))
    t0 = time.time()
    for (a, b, c), name in itertools.product(itertools.product(a_values, b_values, c_values), ("default",)):
        line, point = line_and_point(a, b, c)
        for fraction in (0.2, 0.5):
            r = bench.evaluate(line, point, fraction, POSTURES[name], reach=False)
            r.update(a=a, b=b, c=c, posture=name)
            print(json.dumps(r), file=out, flush=True)
    print(f"# {time.time() - t0:.0f} s", file=sys.stderr)


def refine(knife: str, a_values, b_values, c_values, fractions, postures, out=sys.stdout) -> None:
    """Every (a, b, c, fraction, posture) of the grid, reach included, one JSON line each."""
    bench = Bench(knife)
    for a, b, c, fraction, name in itertools.product(a_values, b_values, c_values, fractions, postures):
        line, point = line_and_point(a, b, c)
        r = bench.evaluate(line, point, fraction, POSTURES[name])
        r.update(a=a, b=b, c=c, posture=name)
        print(json.dumps(r), file=out, flush=True)


def family(a: float, b: float, c: float, posture: str, fractions, out=sys.stdout) -> list[dict]:
    """One family on all seven knives: ℓ positions tried in order, the first that passes the
    planner's checks (`_problem`) is the knife's pinch, as `plan_grasp(candidates=fractions)` would
    choose it. Prints a markdown row per knife and returns every evaluation."""
    line, point = line_and_point(a, b, c)
    print(f"family a={a:g} b={b:g} c={c:g} posture={posture} fractions={list(fractions)}: "
          f"ℓ={np.round(line, 3).tolist()} point={np.round(point, 3).tolist()}", file=out)
    print("| knife | behind heel | ψ | stop | palm gap (box / lf metacarpal) | tilt | reach mf rf lf | knuckle→axis mf rf lf "
          "| clearance knife / board | thumb / index margin | cap θ th / ff | tight joints | verdict |", file=out)
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|", file=out)
    rows = []
    for knife in BUILTIN_KNIVES:
        bench = Bench(knife)
        chosen = None
        for fraction in fractions:
            r = bench.evaluate(line, point, fraction, POSTURES[posture])
            rows.append(r)
            if "psi_deg" in r and not r["problem"]:
                chosen = r
                break
        r = chosen or rows[-1]
        if "psi_deg" not in r:
            print(f"| {knife} | – | – | – | – | – | – | – | – | – | – | – | {r['problem']} |", file=out)
            continue
        reach = " ".join(f"{v:.1f}" for v in r["reach_mm"].values()) or "–"
        knuckles = " ".join(f"{v:.0f}" for v in (r.get("knuckle_to_axis_mm") or {}).values()) or "–"
        on = "palm box" if r["palm_gap_mm"] <= 5.0 else "lf metacarpal"
        verdict = r["problem"] or (f"pass, ≤ 5 mm from the {on}" if passes(r) else "pass (checks only)")
        print(f"| {knife} | {1000 * r['fraction'] * bench.spec.handle.length:.1f} mm ({r['fraction']:g}) | {r['psi_deg']:.1f}° "
              f"| {r['stop'][5:]} | {r['palm_gap_mm']:.1f} / {r['lfmc_gap_mm']:.1f} mm | {r['tilt_deg']:.1f}° | {reach} | {knuckles} "
              f"| {r['clear_knife_mm']:.1f} / {r['clear_board_mm']:.1f} mm | {r['th_margin_rad']:.2f} / {r['ff_margin_rad']:.2f} rad "
              f"| {r['cap_theta_deg'][0]:.0f}° / {r['cap_theta_deg'][1]:.0f}° | {' '.join(j[3:] for j in r['tight_joints'])} | {verdict} |",
              file=out, flush=True)
    return rows


def pinch_bound(width: float = 0.024, starts: int = 40, seed: int = 1, out=sys.stdout) -> list[tuple]:
    """How close to the palm any thumb-index antipodal pinch can hold a handle of `width` [m].

    Hand kinematics only (palm frame; no knife, board or arm): the thumb's five joints (≥ 0.10 rad
    inside their limits), the index's FFJ4, FFJ3, FFJ2 = FFJ1 (≥ 0.05 rad inside) and the contact
    points' (θ, φ) on the tip caps (the planner's ranges), subject to the antipodal pinch
    (index contact = thumb contact + width·n_thumb, n_index = −n_thumb). Maximises the handle
    centre's y (toward the palm; the palm box's face is at y = −11.1 mm) by SLSQP from `starts`
    random starts; prints the best ones (centre, ℓ = n_thumb, joints).
    """
    import mujoco
    from scipy.optimize import minimize

    from knifegrip.planning.placement import CAP_PHI_RANGE, CAP_THETA_RANGE, cap_point
    from knifegrip.world.shadow_hand import FINGERTIPS

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = scene.make_data().qpos
    palm = m.body("rh_palm").id
    names = ["rh_THJ5", "rh_THJ4", "rh_THJ3", "rh_THJ2", "rh_THJ1", "rh_FFJ4", "rh_FFJ3", "rh_FFJ2"]
    ids = [m.joint(n).id for n in names]
    lo, hi = m.jnt_range[ids].T.copy()
    lo[:5] += 0.10
    hi[:5] -= 0.10
    lo[5:] += 0.05
    hi[5:] -= 0.05
    lo = np.r_[lo, [CAP_THETA_RANGE[0], CAP_PHI_RANGE[0]] * 2]
    hi = np.r_[hi, [CAP_THETA_RANGE[1], CAP_PHI_RANGE[1]] * 2]
    bodies = [m.body(FINGERTIPS[f].body).id for f in ("th", "ff")]
    ff1 = m.jnt_qposadr[m.joint("rh_FFJ1").id]

    def frames(x):
        for j, v in zip(ids, x[:8]):
            d.qpos[m.jnt_qposadr[j]] = v
        d.qpos[ff1] = x[7]
        mujoco.mj_kinematics(m, d)
        rp, pp = d.xmat[palm].reshape(3, 3), d.xpos[palm]
        result = []
        for k, (f, b) in enumerate(zip(("th", "ff"), bodies)):
            r = d.xmat[b].reshape(3, 3)
            lp, ln = cap_point(f, x[8 + 2 * k], x[9 + 2 * k])
            result.append((rp.T @ (d.xpos[b] + r @ lp - pp), rp.T @ (r @ ln)))
        return result

    def pinch(x):
        (pt, nt), (pf, nf) = frames(x)
        return np.r_[1000 * (pf - pt - width * nt), 10 * (nf + nt)]

    def centre(x):
        (pt, nt), (pf, _) = frames(x)
        return (pt + pf) / 2, nt

    rng = np.random.default_rng(seed)
    found = []
    for _ in range(starts):
        r = minimize(lambda x: -1000 * centre(x)[0][1], rng.uniform(lo, hi), method="SLSQP", bounds=list(zip(lo, hi)),
                     constraints=[{"type": "eq", "fun": pinch}], options={"maxiter": 300, "ftol": 1e-6})
        if np.abs(pinch(r.x)).max() < 0.05:
            c, ell = centre(r.x)
            found.append((float(c[1]), c, ell, r.x))
    found.sort(key=lambda t: -t[0])
    print(f"handle width {1000 * width:.0f} mm: {len(found)} of {starts} starts feasible", file=out)
    for _, c, ell, x in found[:6]:
        print(f"  centre {np.round(1000 * c, 1).tolist()} mm, ℓ {np.round(ell, 2).tolist()}, "
              f"thumb {np.round(x[:5], 2).tolist()}, index {np.round(x[5:8], 2).tolist()}, "
              f"caps θ/φ {np.round(np.degrees(x[8:]), 0).tolist()}°", file=out)
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("screen")
    s.add_argument("--knife", default="chef")
    g = sub.add_parser("refine")
    g.add_argument("--knife", default="chef")
    for k in ("a", "b", "c", "fractions"):
        g.add_argument(f"--{k}", type=float, nargs="+", required=True)
    g.add_argument("--postures", nargs="+", default=["default"])
    bnd = sub.add_parser("bound")
    bnd.add_argument("--width", type=float, default=0.024)
    bnd.add_argument("--starts", type=int, default=40)
    f = sub.add_parser("family")
    f.add_argument("a", type=float)
    f.add_argument("b", type=float)
    f.add_argument("c", type=float)
    f.add_argument("--posture", default="default", choices=sorted(POSTURES))
    f.add_argument("--fractions", type=float, nargs="+", default=list(FRACTIONS))
    args = ap.parse_args()
    if args.cmd == "screen":
        screen(args.knife)
    elif args.cmd == "bound":
        pinch_bound(args.width, args.starts)
    elif args.cmd == "refine":
        refine(args.knife, args.a, args.b, args.c, args.fractions, args.postures)
    else:
        family(args.a, args.b, args.c, args.posture, args.fractions)


if __name__ == "__main__":
    main()
