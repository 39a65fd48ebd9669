"""Validate the squeeze-window model (issue 3, part 3b) against the simulated pivot.

    .venv/bin/python benchmarks/window_validation.py table [--delta 0.15] [CASE ...] > table.md
    .venv/bin/python benchmarks/window_validation.py bisect [--points 10 --steps 5] [CASE ...] > bounds.md

A CASE is ``knife:mu:mu_board:eta`` (e.g. ``chef:1:0.05:0.005``); without any, the built-in list.

What is validated are the **predicted bounds**: the squeezes at which the model predicts the pivot
to fail, i.e. the window without the episode's safety margins (the full friction cone, kappa = 1,
and f0 >= 0 on the board; `predicted_bounds`). The episode chooses its squeeze inside the narrower
operating window (kappa = 0.8, f0 >= 0.1 f0(0)).

``table`` runs each case once at the episode's own squeeze, then with the squeeze forced to
F_min (1 -+ delta) and F_max (1 -+ delta) of the predicted bounds, classifies every run by its
failure mode and prints one markdown table and a per-case verdict: a case meets issue 3's
criterion when all four forced runs do as predicted (pass inside, fall out below F_min, lose the
board above F_max). ``bisect`` measures the bounds: a log-spaced scan from 0.5 F_min to 1.5 F_max,
then bisection in log F where the mode changes from "falls out" (below) and to a board-support
failure (above); it also fits the creep gain k_c that would put the model's lower bound there.

Modes, first that applies: "falls out" (the knife left the fingers, a pinching finger lost the
handle for more than 10 ms, or a contact crept to within 0.5 mm of the face's edge); "point
lifts" (the point rose more than 2 mm above p0 before the hand's touch); "f0 = 0" (the board
lost the point for more than 10 ms at a stretch before the touch, the point within 2 mm: hops;
the judge's debounce, shorter zeros are the point's mesh vertices trading contact); "other" (another
invariant of the issue broke); "sway" (only the slip limit broke: 5 mm at the default
parameters, 10 mm elsewhere); "pass".

Every run also measures, with a read-only observer, the creep of each pinch contact over the
handle (its contact point in the knife frame from K1 to the hand's touch), and the creep MuJoCo's
coupled limit predicts from the measured forces and relative spin (docs/contact_model.md,
"Coupled limit"), next to the model's prediction from the desired forces of (3). Two workers.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import brentq

from knifegrip.geometry import mass_properties, resolve_knife
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.squeeze_window import (
    DEFAULT_CREEP_GAIN,
    SqueezeWindow,
    predicted_creep,
    squeeze_window,
    with_upper_bound,
)
from knifegrip.phases.pivot_run import PHASES, PivotRun, run_pivot
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.planning.pivot_path import plan_pivot
from knifegrip.record.episode_log import EpisodeLog
from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics
from knifegrip.world.contact import ContactSettings
from knifegrip.world.scene import Scene, SceneConfig, compile_scene

CASES = (
    "chef:1:0.05:0.005",  # the defaults: cone-limited below, board above
    "chef:2:0.05:0.005",
    "chef:1:0.05:0.01",  # creep-limited below
    "chef:2:0.05:0.02",  # creep-limited below, the narrowest window
    "chef:0.5:0.05:0.005",  # creep-limited below
    "bread:1:0.05:0.005",
    "cleaver:1:0.05:0.005",  # box handle: no lean
)
DEFAULTS = (1.0, 0.05, 0.005)  # mu, mu_board, eta of the issue's first done-when
WORKERS = 2
EDGE_CLEARANCE = 0.0005  # a contact this close to the face's edge has crept out [m]
LIFT = 0.002  # a point this far above p0 has lifted [m]
CONTACT_LOSS = 0.010  # [s], the issue's limit
_PINCH = ("rh_C_thdistal", "rh_C_ffdistal")


@dataclass(frozen=True)
class Case:
    knife: str
    mu: float
    mu_board: float
    eta: float

    @classmethod
    def parse(cls, text: str) -> Case:
        knife, *numbers = text.split(":")
        if len(numbers) != 3:
            raise SystemExit(f"case {text!r} must be knife:mu:mu_board:eta")
        return cls(knife, *(float(v) for v in numbers))

    @property
    def label(self) -> str:
        return f"{self.knife} μ={self.mu:g} μb={self.mu_board:g} η={self.eta:g}"

    @property
    def slip_limit(self) -> float:
        return 0.005 if (self.mu, self.mu_board, self.eta) == DEFAULTS else 0.010

    def scene(self) -> Scene:
        contact = ContactSettings(mu=self.mu, mu_board=self.mu_board, eta=self.eta)
        return compile_scene(SceneConfig(knife=resolve_knife(self.knife), contact=contact))


class PinchProbe:
    """Read-only observer: each pinch contact's point in the knife frame, its normal and
    tangential force and the knife's spin relative to the finger about the normal, every
    tick of the pivot phase."""

    def __init__(self, scene: Scene) -> None:
        model = scene.model
        self._model = model
        self._knife = scene.knife_body_id
        self._is_knife = (model.geom_bodyid == self._knife).tolist()
        pad = {model.geom(name).id: k for k, name in enumerate(_PINCH)}
        self._pad = [pad.get(g, -1) for g in range(model.ngeom)]
        self._finger_body = [int(model.geom_bodyid[model.geom(name).id]) for name in _PINCH]
        self._w = np.zeros(6)
        self.rows: list[tuple[float, int, float, float, float, float, float, float]] = []

    def __call__(self, data: mujoco.MjData, phase: str, log: EpisodeLog, tick: int) -> None:
        if phase != "pivot":
            return
        R = data.xmat[self._knife].reshape(3, 3)
        origin = data.xpos[self._knife]
        acc = [[0.0, np.zeros(3), np.zeros(3), np.zeros(3)] for _ in _PINCH]  # f_n, f_n*pos, f_t, n
        for i, (g1, g2) in enumerate(data.contact.geom.tolist()):
            if self._is_knife[g1] and self._pad[g2] >= 0:
                k = self._pad[g2]
            elif self._is_knife[g2] and self._pad[g1] >= 0:
                k = self._pad[g1]
            else:
                continue
            mujoco.mj_contactForce(self._model, data, i, self._w)
            frame = data.contact.frame[i].reshape(3, 3)
            fn = float(self._w[0])
            if fn <= 0.0:
                continue
            a = acc[k]
            a[0] += fn
            a[1] += fn * data.contact.pos[i]
            a[2] += self._w[1] * frame[1] + self._w[2] * frame[2]  # sign irrelevant: |f_t|
            a[3] += fn * frame[0]
        t = float(data.time)
        for k, (fn, fpos, ft, fnormal) in enumerate(acc):
            if fn <= 0.0:
                continue
            n = fnormal / np.linalg.norm(fnormal)
            p = (fpos / fn - origin) @ R
            spin = float((data.cvel[self._knife, :3] - data.cvel[self._finger_body[k], :3]) @ n)
            self.rows.append((t, k, fn, float(np.linalg.norm(ft)), spin, *p.tolist()))


def _creep_measurements(probe: PinchProbe, run: PivotRun, case: Case, half_thickness: float) -> dict:
    """Measured creep of the worse pad from K1 to the end of the turn (the hand's touch, else the
    pivot's end) and the coupled-limit creep from the measured forces and spins [m]: path length,
    net displacement, the most it moved toward the face's edge, the least distance left to the
    edge; nan where a pad was never seen."""
    rows = np.array(probe.rows) if probe.rows else np.zeros((0, 8))
    pivot = next((p for p in run.phases if p.name == "pivot"), None)
    out = {"creep_path_m": math.nan, "creep_net_m": math.nan, "creep_edge_m": math.nan,
           "edge_min_m": math.nan, "creep_law_m": math.nan}
    if pivot is None or not len(rows) or run.path is None:
        return out
    t_k1 = pivot.t_start + run.path.t1
    stop = run.extra.get("stopped_at_touch_s")
    t_end = pivot.t_start + stop if stop is not None else math.inf
    paths, nets, toward, edges, laws = [], [], [], [], []
    for k in (0, 1):
        r = rows[(rows[:, 1] == k) & (rows[:, 0] >= t_k1) & (rows[:, 0] <= t_end)]
        if len(r) < 2:
            continue
        p = r[:, 5:8]
        coarse = p[::10]  # 20 ms: the contact point jitters tick to tick as contacts come and go
        paths.append(float(np.sum(np.linalg.norm(np.diff(coarse, axis=0), axis=1))))
        nets.append(float(np.linalg.norm(p[-1] - p[0])))
        edge = half_thickness - np.abs(p[:, 2])
        edges.append(float(edge.min()))
        toward.append(float(edge[0] - edge.min()))
        s = np.clip(r[:, 3] / (case.mu * r[:, 2]), 0.0, 0.999)
        rate = s / np.sqrt(1.0 - s * s) * case.eta / case.mu * np.abs(r[:, 4])
        laws.append(float(np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(r[:, 0]))))
    if paths:
        out.update(creep_path_m=max(paths), creep_net_m=max(nets), creep_edge_m=max(toward),
                   edge_min_m=min(edges), creep_law_m=max(laws))
    return out


def _until_touch(run: PivotRun) -> np.ndarray:
    """Rows of the pivot phase before the first touch of a non-pinching hand link."""
    log, n = run.log, run.log.n
    pivot = log.phase[:n] == PHASES.index("pivot")
    touch = np.flatnonzero(pivot & log.palm_contact[:n])
    return pivot & (np.arange(n) < touch[0]) if len(touch) else pivot


def load_ratios(run: PivotRun, mu: float) -> dict:
    """95th percentile over the pivot (before the touch, both pads on) of each pad's load ratio
    s = |f_t| / (mu f_n), measured (normals of the knife's pose) and desired (eq. (3) at the
    squeeze, normals of the desired pose)."""
    log, n = run.log, run.log.n
    rows = _until_touch(run) & log.thumb_contact[:n] & log.index_contact[:n]
    out = {}
    if run.plan is None or not rows.any():
        return {f"s_{pad}_{kind}": math.nan for pad in ("thumb", "index") for kind in ("meas", "des")}
    for pad, n_k, f, f_des in (("thumb", run.plan.pinch.n1, log.f1, log.f1_des), ("index", run.plan.pinch.n2, log.f2, log.f2_des)):
        for kind, force, R in (("meas", f[:n][rows], log.R[:n][rows]), ("des", f_des[:n][rows], log.R_des[:n][rows])):
            normal = R @ n_k
            fn = np.einsum("ij,ij->i", force, normal)
            ft = np.linalg.norm(force - fn[:, None] * normal, axis=1)
            out[f"s_{pad}_{kind}"] = float(np.nanpercentile(ft / (mu * np.abs(fn)), 95))
    return out


def classify(run: PivotRun, metrics: dict, creep: dict, case: Case) -> tuple[str, str]:
    """(mode, detail): the failure mode of a run (see the module docstring)."""
    if "tip_slip_max_m" not in metrics:
        return "no pivot", run.reason
    log, n = run.log, run.log.n
    before_touch = _until_touch(run)
    f0_zero_ms = 2.0 * float(np.count_nonzero(~log.board_contact[:n][before_touch]))
    lift = float(np.max(log.tip[:n, 2][before_touch] - run.p0[2]))
    lost = metrics["pinch_contact_lost_s"]
    crept = math.isfinite(creep["edge_min_m"]) and creep["edge_min_m"] < EDGE_CLEARANCE
    if "left the fingers" in run.reason or lost > CONTACT_LOSS or crept:
        why = [run.reason] if "left the fingers" in run.reason else []
        why += [f"contact lost {1000 * lost:.0f} ms"] if lost > CONTACT_LOSS else []
        why += [f"crept to {1000 * creep['edge_min_m']:.1f} mm of the edge"] if crept else []
        return "falls out", "; ".join(why)
    # The board's support is lost as the judge counts it: f0 = 0 for longer than the pinch's
    # contact-loss debounce, not single 2 ms zeros while the point stays on the board.
    lost_board = metrics["board_contact_lost_s"]
    if "lifted" in run.reason or lift > LIFT:
        return "point lifts", f"lift {1000 * lift:.1f} mm, f0 = 0 for {f0_zero_ms:.0f} ms in all"
    if lost_board > CONTACT_LOSS:
        return "f0 = 0", (f"hops: f0 = 0 for {1000 * lost_board:.0f} ms at a stretch "
                          f"({f0_zero_ms:.0f} ms in all), lift {1000 * lift:.1f} mm")
    ok, reason = judge(run, metrics, PivotLimits(tip_slip_m=case.slip_limit))
    if ok:
        return "pass", ""
    if "slid" in reason:
        return "sway", reason
    return "other", reason


UPPER_MODES = ("point lifts", "f0 = 0")
"""Modes of the board bound: board support lost."""


def settle_window(run: PivotRun, case: Case, creep_gain: float, *, f0_margin: float | None = None,
                  kappa: float | None = None) -> SqueezeWindow:
    """The episode's window recomputed from its settle-time plan (bit for bit the episode's at
    the defaults), at another creep gain, board margin or cone fraction kappa."""
    spec = resolve_knife(case.knife)
    mp = mass_properties(spec)
    settings = PivotSettings()
    pinch = run.plan.pinch
    log = run.log
    i = int(np.searchsorted(log.t[: log.n], settings.timing.settle - 1e-9))
    path = run.path  # a run refused at the settle keeps the path its window was computed on
    if i < log.n:  # later the path is re-planned; the window is that of the settle-time plan
        R = log.R[i]
        k_pos = log.c[i] - R @ mp.com
        path = plan_pivot(R, k_pos, run.extra["point_k"], mp.com, pinch.p1, pinch.p2, phi=run.extra["phi"],
                          psi=run.psi, t01=settings.timing.t01, t12=settings.timing.t12)
    params = ContactForceParams(mass=mp.mass, mu=case.mu, eta=case.eta,
                                kappa=settings.kappa if kappa is None else kappa)
    return squeeze_window(params, path, inertia=mp.inertia, edge_margin=run.extra["window"].edge_margin,
                          creep_gain=creep_gain, f0_margin=f0_margin, normals=(pinch.n1, pinch.n2))


def predicted_bounds(run: PivotRun, case: Case) -> SqueezeWindow:
    """The squeezes at which the model predicts the pivot to fail: the window without the
    episode's safety margins (the full friction cone, kappa = 1, and f0 >= 0 on the board).
    The episode operates inside it, with kappa = 0.8 and a board margin of 0.1 f0(0)."""
    return settle_window(run, case, DEFAULT_CREEP_GAIN, f0_margin=0.0, kappa=1.0)


def one(job: tuple[Case, float | None]) -> dict:
    """Run one episode (squeeze None: the episode's choice) and measure it."""
    case, squeeze = job
    scene = case.scene()
    probe = PinchProbe(scene)
    run = run_pivot(scene, PivotSettings(squeeze=squeeze), observer=probe)
    metrics = pivot_metrics(run)
    window = run.extra["window"]
    spec = scene.config.knife
    creep = _creep_measurements(probe, run, case, spec.handle.thickness / 2)
    mode, detail = classify(run, metrics, creep, case)
    mp = mass_properties(spec)
    model_creep = math.nan
    if run.path is not None and run.squeeze > 0:
        params = ContactForceParams(mass=mp.mass, mu=case.mu, eta=case.eta, kappa=PivotSettings().kappa)
        model_creep = predicted_creep(params, run.path, run.squeeze, inertia=mp.inertia, creep_gain=1.0)
    out = {
        "case": case, "squeeze": run.squeeze, "mode": mode, "detail": detail,
        "window": dataclasses.asdict(window), "model_creep_unit_gain_m": model_creep,
        "tip_slip_mm": 1000 * metrics.get("tip_slip_max_m", math.nan),
        "f0_min": metrics.get("f0_min_N", math.nan), "wall_s": run.wall_s, **creep,
        **load_ratios(run, case.mu),
    }
    if squeeze is None and run.plan is not None and run.psi is not None:
        if run.path is not None:
            again = settle_window(run, case, DEFAULT_CREEP_GAIN)
            strength = run.extra["strength"]  # the episode's window also has the hand's bound
            again = with_upper_bound(again, strength.force, "strength", strength.reason())
            if (again.f_min, again.f_max) != (window.f_min, window.f_max):
                raise RuntimeError(f"{case.label}: the recomputed window differs from the episode's")
        out["predicted"] = dataclasses.asdict(predicted_bounds(run, case))
        out["fit"] = [(g, settle_window(run, case, g, f0_margin=0.0, kappa=1.0).f_min_creep) for g in FIT_GAINS]
    return out


FIT_GAINS = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
"""Creep gains at which the creep bound is recomputed to fit the measured lower bound [1]."""


def _fmt(v: float | None, spec: str = ".2f") -> str:
    return "–" if v is None or not math.isfinite(v) else format(v, spec)


def _expected_at(f: float, bounds: dict) -> str:
    """What the predicted bounds say happens at the squeeze f [N]."""
    if not bounds["feasible"]:
        return "no window"
    if f < bounds["f_min"]:
        return "falls out"
    if f > bounds["f_max"]:
        return "point lifts / f0 = 0" if bounds["upper_limit"] == "f0" else "falls out"
    return "pass"


def _match(expected: str, mode: str) -> bool:
    return mode == expected or (expected == "point lifts / f0 = 0" and mode in UPPER_MODES)


def _bounds_text(b: dict, w: dict) -> str:
    op = f"{w['f_min']:.2f}–{w['f_max']:.2f}" if w["feasible"] else "empty"
    pred = f"{b['f_min']:.2f}–{b['f_max']:.2f}" if b["feasible"] else "empty"
    return f"{pred} ({b['lower_limit']}/{b['upper_limit']}; operating {op})"


def _row(r: dict, label: str, bounds: dict, window: dict) -> str:
    expected = _expected_at(r["squeeze"], bounds) if label != "chosen" else "pass"
    creep = " / ".join(_fmt(1000 * r[k], ".1f") for k in
                       ("creep_path_m", "creep_edge_m", "creep_law_m", "model_creep_unit_gain_m"))
    s = (f"{_fmt(r['s_thumb_meas'])} ({_fmt(r['s_thumb_des'])}) / "
         f"{_fmt(r['s_index_meas'])} ({_fmt(r['s_index_des'])})")
    mode = r["mode"] + (f": {r['detail']}" if r["detail"] else "")
    match = "yes" if _match(expected, r["mode"]) else "**no**"
    return (f"| {r['case'].label} | {_bounds_text(bounds, window)} | {label} | {r['squeeze']:.2f} | {mode} | "
            f"{expected} | {match} | {creep} | {_fmt(1000 * r['edge_min_m'], '.1f')} | {s} | "
            f"{_fmt(r['tip_slip_mm'], '.1f')} | {_fmt(r['f0_min'])} |")


TABLE_HEAD = (
    "| case | predicted bounds [N] | run | F [N] | mode | expected | match | "
    "creep path / to edge / law / model k_c=1 [mm] | edge left [mm] | s thumb / index, meas (des) | slip [mm] | "
    "f0 min [N] |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|"
)
TABLE_KEY = (
    "Predicted bounds: the squeezes [F_min, F_max] per finger at which the model predicts failure (binding "
    "lower/upper bound), i.e. the window without the episode's safety margins (full cone kappa = 1, "
    "f0 >= 0), and the operating window the episode chooses in (kappa = 0.8, f0 >= 0.1 f0(0)). Creep of the "
    "worse contact over the handle from K1 to the hand's touch: measured path length / measured move toward "
    "the face's edge / MuJoCo's coupled law from the measured forces and spins / the window model at k_c = 1 "
    "from the desired forces. Edge left: least distance of a contact to the face's edge. s: 95th percentile "
    "of |f_t| / (mu f_n) in the pivot, measured (desired). Slip: the point on the board; f0 min: before the touch."
)
LABELS = ("F_min(1−δ)", "F_min(1+δ)", "F_max(1−δ)", "F_max(1+δ)")


def table(cases: list[Case], delta: float) -> None:
    """Each case at its own squeeze, then forced just outside and just inside each predicted bound."""
    with ProcessPoolExecutor(max_workers=WORKERS) as pool:
        chosen = list(pool.map(one, [(c, None) for c in cases]))
        jobs, labels = [], []
        for c, r in zip(cases, chosen):
            b = r.get("predicted")
            if b is None or not b["feasible"]:
                continue
            for label, f in zip(LABELS, (b["f_min"] * (1 - delta), b["f_min"] * (1 + delta),
                                         b["f_max"] * (1 - delta), b["f_max"] * (1 + delta))):
                jobs.append((c, f))
                labels.append(label)
        forced = list(pool.map(one, jobs))
    print(f"δ = {delta:g}. {TABLE_KEY}\n")
    print(TABLE_HEAD)
    info = {r["case"]: (r.get("predicted"), r["window"]) for r in chosen}
    rows = [(r, "chosen") for r in chosen] + list(zip(forced, labels))
    rows.sort(key=lambda e: (cases.index(e[0]["case"]), e[0]["squeeze"] if math.isfinite(e[0]["squeeze"]) else 0.0))
    for r, label in rows:
        bounds, window = info[r["case"]]
        if bounds is None:
            print(f"| {r['case'].label} | – | {label} | – | {r['mode']}: {r['detail']} | – | – | – | – | – | – | – |")
            continue
        print(_row(r, label, bounds, window), flush=True)
    print("\nPer case (all four forced runs as predicted = the case meets the criterion):\n")
    print("| case | predicted bounds [N] | " + " | ".join(LABELS) + " | meets |")
    print("|---|---|" + "---|" * (len(LABELS) + 1))
    met = 0
    for c in cases:
        bounds, window = info[c]
        mine = [(r, lab) for r, lab in zip(forced, labels) if r["case"] == c]
        if not mine:
            print(f"| {c.label} | no window | " + " | ".join("–" for _ in LABELS) + " | – |")
            continue
        marks = ["yes" if _match(_expected_at(r["squeeze"], bounds), r["mode"]) else f"**{r['mode']}**"
                 for r, _ in mine]
        ok = all(m == "yes" for m in marks)
        met += ok
        print(f"| {c.label} | {_bounds_text(bounds, window)} | " + " | ".join(marks) + f" | {'yes' if ok else 'no'} |")
    hits = sum(_match(_expected_at(r["squeeze"], info[r["case"]][0]), r["mode"]) for r in forced)
    wall = sum(r["wall_s"] for r in chosen + forced)
    print(f"\nForced runs matching the prediction: {hits} of {len(forced)}; cases meeting the criterion: "
          f"{met} of {len(cases)}. {len(chosen) + len(forced)} episodes, {wall:.0f} s of episode wall time.")


# --------------------------------------------------------------------------- measured bounds


def _is_below(mode: str) -> bool:
    return mode == "falls out"


def _is_above(mode: str) -> bool:
    return mode in UPPER_MODES


def _refine(case: Case, fails, inside: float, outside: float, steps: int, runs: list[dict]) -> tuple[float, float]:
    """Bisect in log F between `inside` (no such failure) and `outside` (`fails` of its mode);
    appends every run to `runs` and returns the final bracket (low, high) [N]."""
    for _ in range(steps):
        f = math.sqrt(inside * outside)
        r = one((case, f))
        runs.append(r)
        if fails(r["mode"]):
            outside = f
        else:
            inside = f
    return min(inside, outside), max(inside, outside)


def _measure(job: tuple[Case, int, int]) -> dict:
    """One case: its own run, a log scan from 0.5 F_min to 1.5 F_max of the predicted bounds, then
    bisection of the lower transition (last 'falls out' to the first other mode) and of the upper
    one (from the first run above it with neither failure to the next board-support failure). The
    upper bound is left open when no run has neither failure (the measured window is empty)."""
    case, points, steps = job
    chosen = {**one((case, None)), "label": "chosen"}
    b = chosen.get("predicted") or chosen["window"]
    lo, hi = 0.5 * b["f_min"], 1.5 * b["f_max"]
    grid = np.geomspace(lo, hi, points) if 0 < lo < hi < math.inf else np.geomspace(0.5, 20.0, points)
    runs = [one((case, float(f))) for f in grid]
    out = {"chosen": chosen, "runs": runs, "lower": None, "upper": None}
    scan = sorted(runs, key=lambda r: r["squeeze"])
    first_in = next((i for i, r in enumerate(scan) if not _is_below(r["mode"])), None)
    if first_in is None:
        return out
    if first_in > 0:
        out["lower"] = _refine(case, _is_below, scan[first_in]["squeeze"], scan[first_in - 1]["squeeze"], steps, runs)
    above = sorted((r for r in runs if r["squeeze"] >= (out["lower"][1] if out["lower"] else 0.0)),
                   key=lambda r: r["squeeze"])
    first_ok = next((j for j, r in enumerate(above) if not (_is_below(r["mode"]) or _is_above(r["mode"]))), None)
    if first_ok is None:
        return out  # no squeeze without either failure: the measured window is empty
    first_up = next((j for j in range(first_ok, len(above)) if _is_above(above[j]["mode"])), None)
    if first_up is not None:
        out["upper"] = _refine(case, _is_above, above[first_up - 1]["squeeze"], above[first_up]["squeeze"], steps, runs)
    return out


def bisect(cases: list[Case], points: int, steps: int) -> None:
    with ProcessPoolExecutor(max_workers=WORKERS) as pool:
        measured = list(pool.map(_measure, [(c, points, steps) for c in cases]))
    print(f"Scan: {points} squeezes, log-spaced from 0.5 F_min to 1.5 F_max of the predicted bounds, then {steps} "
          "bisection steps in log F on each transition: lower = 'falls out' below / anything else above, upper = "
          "no board-support failure below / 'point lifts' or 'f0 = 0' above. k_c fit: the creep gain at which "
          "the model's creep bound equals the measured lower bound.\n")
    print("| case | predicted [F_min, F_max] [N] | measured lower [N] | measured upper [N] | lower / F_min | "
          "upper / F_max | k_c fit | scan (F: mode) |")
    print("|---|---|---|---|---|---|---|---|")
    for c, m in zip(cases, measured):
        r = m["chosen"]
        b = r.get("predicted") or r["window"]
        lo, hi = m["lower"], m["upper"]
        f_lo = math.sqrt(lo[0] * lo[1]) if lo else math.nan
        f_hi = math.sqrt(hi[0] * hi[1]) if hi else math.nan
        fit = _fit_gain(r.get("fit", []), f_lo)
        scan = "; ".join(f"{s['squeeze']:.2f}: {s['mode']}" for s in sorted(m["runs"], key=lambda e: e["squeeze"]))

        def bracket(x: tuple[float, float] | None) -> str:
            return f"{math.sqrt(x[0] * x[1]):.2f} ({x[0]:.2f}–{x[1]:.2f})" if x else "–"

        print(f"| {c.label} | {_bounds_text(b, r['window'])} | {bracket(lo)} | {bracket(hi)} | "
              f"{_fmt(f_lo / b['f_min'])} | {_fmt(f_hi / b['f_max'])} | {_fmt(fit)} | {scan} |", flush=True)
    print("\nCreep bound F_min_creep [N] (kappa = 1, f0 >= 0) of the settle-time plan against k_c:\n")
    print("| case | " + " | ".join(f"k_c = {g:g}" for g in FIT_GAINS) + " |")
    print("|---|" + "---|" * len(FIT_GAINS))
    for c, m in zip(cases, measured):
        print(f"| {c.label} | " + " | ".join(_fmt(f) for _, f in m["chosen"].get("fit", [])) + " |")
    print("\nEvery run of the scan and the refinement:\n")
    print(TABLE_HEAD)
    runs = sorted((s for m in measured for s in [m["chosen"], *m["runs"]]),
                  key=lambda e: (cases.index(e["case"]), e["squeeze"]))
    info = {m["chosen"]["case"]: (m["chosen"].get("predicted") or m["chosen"]["window"], m["chosen"]["window"])
            for m in measured}
    for s in runs:
        print(_row(s, s.get("label", "scan"), *info[s["case"]]))
    wall = sum(s["wall_s"] for s in runs)
    print(f"\n{len(runs)} episodes, {wall:.0f} s of episode wall time.")


def _fit_gain(curve: list[tuple[float, float]], bound: float) -> float:
    """k_c at which the creep bound equals `bound` [N], interpolated in log-log on the curve."""
    finite = [c for c in curve if math.isfinite(c[1]) and c[1] > 0]
    if not (math.isfinite(bound) and len(finite) >= 2 and finite[0][1] <= bound <= finite[-1][1]):
        return math.nan
    g = np.log([c[0] for c in finite])
    lf = np.log([c[1] for c in finite])
    return float(np.exp(brentq(lambda x: np.interp(x, g, lf) - math.log(bound), g[0], g[-1])))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("table", "bisect"))
    parser.add_argument("cases", nargs="*", help="knife:mu:mu_board:eta")
    parser.add_argument("--delta", type=float, default=0.15, help="table: relative offset from each bound")
    parser.add_argument("--points", type=int, default=10, help="bisect: squeezes of the scan")
    parser.add_argument("--steps", type=int, default=5, help="bisect: bisection steps per bound")
    args = parser.parse_intermixed_args()
    cases = [Case.parse(c) for c in (args.cases or CASES)]
    if args.mode == "table":
        table(cases, args.delta)
    else:
        bisect(cases, args.points, args.steps)


if __name__ == "__main__":
    sys.exit(main())
