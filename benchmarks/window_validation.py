"""Validate the squeeze-window model (issue 3, part 3b) against the simulated pivot.

    .venv/bin/python benchmarks/window_validation.py table [--delta 0.15] [CASE ...] > table.md
    .venv/bin/python benchmarks/window_validation.py bisect [--points 10 --steps 5] [CASE ...] > bounds.md
    .venv/bin/python benchmarks/window_validation.py windows [--gain 2 --margin-fraction 0.6] [CASE ...]

A CASE is ``knife:mu:mu_board:eta`` (e.g. ``chef:1:0.05:0.005``); without any, the built-in list.

``table`` runs each case once at the episode's own squeeze, then with the squeeze forced to
F_min (1 -+ delta) and F_max (1 -+ delta) of the window the episode predicts
(`run.extra["window"]`), classifies every run by its failure mode and prints one markdown table.
``bisect`` measures the bounds: a log-spaced scan from 0.5 F_min to 1.5 F_max, then bisection in
log F where the mode changes from "falls out" (below) and to a board-support failure (above); it
also fits the creep gain k_c and the board margin that would put the model's bounds there.
``windows`` prints, without forced runs, the model's window as computed, with the handle's
normals instead of l (`_handle_normals`), and with a recalibrated gain and board margin.

Modes, first that applies: "falls out" (the knife left the fingers, a pinching finger lost the
handle for more than 10 ms, or a contact crept to within 0.5 mm of the face's edge); "point
lifts" (the point rose more than 2 mm above p0 before the hand's touch); "f0 = 0" (the board
lost the point for some ticks before the touch, the point within 2 mm: hops); "other" (another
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
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import brentq

from knifegrip.geometry import mass_properties, point_p0, resolve_knife
from knifegrip.mechanics.contact_forces import ContactForceParams
import knifegrip.mechanics.squeeze_window as squeeze_window_module
from knifegrip.mechanics.squeeze_window import (
    DEFAULT_CREEP_GAIN,
    F0_MARGIN_FRACTION,
    SqueezeWindow,
    predicted_creep,
    squeeze_window,
)
from knifegrip.planning.pivot_path import plan_pivot
from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics
from knifegrip.sim.contact import ContactSettings
from knifegrip.sim.episode_log import EpisodeLog
from knifegrip.sim.pivot_episode import PHASES, PivotRun, PivotSettings, run_pivot
from knifegrip.sim.scene import Scene, SceneConfig, compile_scene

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
    if "lifted" in run.reason or lift > LIFT:
        return "point lifts", f"lift {1000 * lift:.1f} mm, f0 = 0 for {f0_zero_ms:.0f} ms"
    if f0_zero_ms > 0:
        return "f0 = 0", f"hops: f0 = 0 for {f0_zero_ms:.0f} ms, lift {1000 * lift:.1f} mm"
    ok, reason = judge(run, metrics, PivotLimits(tip_slip_m=case.slip_limit))
    if ok:
        return "pass", ""
    if "slid" in reason:
        return "sway", reason
    return "other", reason


UPPER_MODES = ("point lifts", "f0 = 0")
"""Modes of the board bound: board support lost."""


@contextmanager
def _handle_normals(n1_k: np.ndarray) -> Iterator[None]:
    """What-if: the window model with the handle's inward normals R n_k at the contacts instead
    of its own n1 = -n2 along l. The two differ by the pinch's lean (a tilted section of an oval
    handle, `Pinch.lean`); the episode's desired forces and its thumb force use the handle's.
    A diagnostic of this benchmark only: it swaps the module's sampler while the block runs."""
    original = squeeze_window_module.pivot_path_samples

    def sampler(path, t, *, inertia):
        samples = original(path, t, inertia=inertia)
        n1 = samples.n1 if not len(samples.t) else path.sample_many(samples.t).R @ n1_k
        return dataclasses.replace(samples, n1=n1, n2=-n1)

    squeeze_window_module.pivot_path_samples = sampler
    try:
        yield
    finally:
        squeeze_window_module.pivot_path_samples = original


def settle_window(run: PivotRun, case: Case, creep_gain: float, *, f0_margin: float | None = None,
                  handle_normals: bool = False) -> SqueezeWindow:
    """The episode's window recomputed from its settle-time plan (bit for bit the episode's at
    the default gain and margin), at another creep gain or board margin, or with the handle's
    normals (see `_handle_normals`)."""
    spec = resolve_knife(case.knife)
    mp = mass_properties(spec)
    settings = PivotSettings()
    log = run.log
    i = int(np.flatnonzero(log.t[: log.n] >= settings.timing.settle - 1e-9)[0])
    R = log.R[i]
    k_pos = log.c[i] - R @ mp.com
    pinch = run.plan.pinch
    path = plan_pivot(R, k_pos, point_p0(spec), mp.com, pinch.p1, pinch.p2, phi=np.radians(settings.phi_deg),
                      psi=run.psi, t01=settings.timing.t01, t12=settings.timing.t12)
    params = ContactForceParams(mass=mp.mass, mu=case.mu, eta=case.eta, kappa=settings.kappa)
    w = run.extra["window"]
    # The episode passes the handle's normals since c4de2b3 (`handle_normals` is kept for the
    # older what-if and now changes nothing).
    return squeeze_window(params, path, inertia=mp.inertia, edge_margin=w.edge_margin,
                          creep_gain=creep_gain, f0_margin=f0_margin, normals=(pinch.n1, pinch.n2))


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
    if squeeze is None and run.path is not None and not run.reason.startswith("refused"):
        again = settle_window(run, case, DEFAULT_CREEP_GAIN)
        if (again.f_min, again.f_max) != (window.f_min, window.f_max):
            raise RuntimeError(f"{case.label}: the recomputed window differs from the episode's")
        out["f_max_bare"] = settle_window(run, case, DEFAULT_CREEP_GAIN, f0_margin=0.0).f_max
        out["lean_deg"] = math.degrees(run.plan.pinch.lean)
        leaned = settle_window(run, case, DEFAULT_CREEP_GAIN, handle_normals=True)
        out["window_normals"] = dataclasses.asdict(leaned)
        out["fit"] = [(g, settle_window(run, case, g).f_min_creep,
                       settle_window(run, case, g, handle_normals=True).f_min_creep) for g in FIT_GAINS]
    elif squeeze is None:  # refused before lifting: the episode's own window is all there is
        out["f_max_bare"] = math.nan
        out["lean_deg"] = math.degrees(run.plan.pinch.lean) if run.plan is not None else math.nan
        out["window_normals"] = dataclasses.asdict(window)
        out["fit"] = []
    return out


FIT_GAINS = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
"""Creep gains at which the creep bound is recomputed to fit the measured lower bound [1]."""


def _fmt(v: float | None, spec: str = ".2f") -> str:
    return "–" if v is None or not math.isfinite(v) else format(v, spec)


def _expected(label: str, window: dict) -> str:
    if label == "F_min(1−δ)":
        return "falls out" if window["lower_limit"] in ("creep", "cone") else "?"
    if label == "F_max(1+δ)":
        return "point lifts / f0 = 0" if window["upper_limit"] == "f0" else "falls out"
    return "pass"


def _expected_at(f: float, window: dict) -> str:
    """What a window predicts at the squeeze f [N]."""
    if f < window["f_min"]:
        return _expected("F_min(1−δ)", window)
    if f > window["f_max"]:
        return _expected("F_max(1+δ)", window)
    return "pass"


def _match(expected: str, mode: str) -> str:
    if mode == expected or (expected == "point lifts / f0 = 0" and mode in UPPER_MODES):
        return "yes"
    if expected == "pass" and mode == "sway":
        return "partly (sway)"
    return "**no**"


def _window_text(r: dict) -> str:
    w, v = r["window"], r["window_normals"]
    return (f"{w['f_min']:.2f}–{w['f_max']:.2f} ({w['lower_limit']}/{w['upper_limit']}; "
            f"f0 = 0 at {r['f_max_bare']:.2f}; edge {1000 * w['edge_margin']:.1f} mm; lean {r['lean_deg']:.1f}°: "
            f"{v['f_min']:.2f}–{v['f_max']:.2f})")


def _row(r: dict, label: str, window: str, expected: str, leaned: dict) -> str:
    outcome = "success" if r["mode"] == "pass" else "fail"
    creep = " / ".join(_fmt(1000 * r[k], ".1f") for k in
                       ("creep_path_m", "creep_edge_m", "creep_law_m", "model_creep_unit_gain_m"))
    s = (f"{_fmt(r['s_thumb_meas'])} ({_fmt(r['s_thumb_des'])}) / "
         f"{_fmt(r['s_index_meas'])} ({_fmt(r['s_index_des'])})")
    mode = r["mode"] + (f": {r['detail']}" if r["detail"] else "")
    return (f"| {r['case'].label} | {window} | {label} | {r['squeeze']:.2f} | {outcome} | {mode} | {expected} | "
            f"{_match(expected, r['mode'])} | {_match(_expected_at(r['squeeze'], leaned), r['mode'])} | {creep} | {_fmt(1000 * r['edge_min_m'], '.1f')} | {s} | "
            f"{_fmt(r['tip_slip_mm'], '.1f')} | {_fmt(r['f0_min'])} |")


TABLE_HEAD = (
    "| case | predicted window [N] | run | F [N] | outcome | mode | expected | match | match, handle normals | "
    "creep path / to edge / law / model k_c=1 [mm] | edge left [mm] | s thumb / index, meas (des) | slip [mm] | "
    "f0 min [N] |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
)
TABLE_KEY = (
    "Window: predicted [F_min, F_max] per finger (binding lower/upper bound; the squeeze where the "
    "desired f0 reaches 0; the contact's distance to the face's edge; the pinch's lean, the angle between "
    "l and the handle's normal, and the window the model gives with the handle's normals instead of l, "
    "whose prediction the 'match, handle normals' column checks). Creep of the worse contact over "
    "the handle from K1 to the hand's touch: measured path length / measured move toward the face's edge "
    "/ MuJoCo's coupled law from the measured forces and spins / the window model at k_c = 1 from the "
    "desired forces. Edge left: least distance of a contact to the face's edge. s: 95th percentile of "
    "|f_t| / (μ f_n) in the pivot, measured (desired). Slip: the point on the board; f0 min: before the touch."
)


def table(cases: list[Case], delta: float) -> None:
    with ProcessPoolExecutor(max_workers=WORKERS) as pool:
        chosen = list(pool.map(one, [(c, None) for c in cases]))
        jobs, labels = [], []
        for c, r in zip(cases, chosen):
            w = r["window"]
            for label, f in (("F_min(1−δ)", w["f_min"] * (1 - delta)), ("F_min(1+δ)", w["f_min"] * (1 + delta)),
                             ("F_max(1−δ)", w["f_max"] * (1 - delta)), ("F_max(1+δ)", w["f_max"] * (1 + delta))):
                jobs.append((c, f))
                labels.append(label)
        forced = list(pool.map(one, jobs))
    print(f"δ = {delta:g}. {TABLE_KEY}\n")
    print(TABLE_HEAD)
    windows = {r["case"]: _window_text(r) for r in chosen}
    leaned = {r["case"]: r["window_normals"] for r in chosen}
    rows = [(r, "chosen") for r in chosen] + list(zip(forced, labels))
    rows.sort(key=lambda e: (cases.index(e[0]["case"]), e[0]["squeeze"]))
    for r, label in rows:
        expected = "pass" if label == "chosen" else _expected(label, r["window"])
        print(_row(r, label, windows[r["case"]], expected, leaned[r["case"]]), flush=True)
    judged = [(r, lab) for r, lab in zip(forced, labels)]
    hits = sum(_match(_expected(lab, r["window"]), r["mode"]) == "yes" for r, lab in judged)
    hits_n = sum(_match(_expected_at(r["squeeze"], leaned[r["case"]]), r["mode"]) == "yes" for r, _ in judged)
    wall = sum(r["wall_s"] for r in chosen + forced)
    print(f"\nForced runs matching the prediction: {hits} of {len(judged)} "
          f"({hits_n} of {len(judged)} against the window with the handle's normals). "
          f"{len(chosen) + len(forced)} episodes, {wall:.0f} s of episode wall time.")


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
    """One case: its own run, a log scan from 0.5 F_min to 1.5 F_max, then bisection of the lower
    transition (last 'falls out' to the first other mode) and of the upper one (from the first run
    above it with neither failure to the next board-support failure). The upper bound is left
    open when no run has neither failure (the measured window is empty)."""
    case, points, steps = job
    chosen = {**one((case, None)), "label": "chosen"}
    w = chosen["window"]
    lo, hi = 0.5 * w["f_min"], 1.5 * w["f_max"]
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
    print(f"Scan: {points} squeezes, log-spaced from 0.5 F_min to 1.5 F_max, then {steps} bisection steps in log F "
          "on each transition: lower = 'falls out' below / anything else above, upper = no board-support failure "
          "below / 'point lifts' or 'f0 = 0' above. k_c fit: the creep gain at which the model's creep bound "
          "equals the measured lower bound (whatever the binding bound). f0 margin fit: the board "
          "margin at which the model's F_max equals the measured upper bound.\n")
    print("| case | predicted [F_min, F_max] [N] | with handle normals [N] | measured lower [N] | measured upper [N] | "
          "lower / F_min | upper / F_max | k_c fit (handle normals) | f0 margin fit [N] (model's) | scan (F: mode) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for c, m in zip(cases, measured):
        r = m["chosen"]
        w, v = r["window"], r["window_normals"]
        lo, hi = m["lower"], m["upper"]
        f_lo = math.sqrt(lo[0] * lo[1]) if lo else math.nan
        f_hi = math.sqrt(hi[0] * hi[1]) if hi else math.nan
        fit = _fit_gain([(g, f) for g, f, _ in r["fit"]], f_lo)
        fit_n = _fit_gain([(g, f) for g, _, f in r["fit"]], f_lo)
        # F_max is linear in the board margin m: F_max(m) = F_bare - m (F_bare - F_max(m0)) / m0.
        m0 = w["f0_margin"]
        margin = m0 * (r["f_max_bare"] - f_hi) / (r["f_max_bare"] - w["f_max"]) if w["upper_limit"] == "f0" else math.nan
        scan = "; ".join(f"{s['squeeze']:.2f}: {s['mode']}" for s in sorted(m["runs"], key=lambda e: e["squeeze"]))

        def bracket(b: tuple[float, float] | None) -> str:
            return f"{math.sqrt(b[0] * b[1]):.2f} ({b[0]:.2f}–{b[1]:.2f})" if b else "–"

        print(f"| {c.label} | {w['f_min']:.2f}–{w['f_max']:.2f} ({w['lower_limit']}/{w['upper_limit']}) | "
              f"{v['f_min']:.2f}–{v['f_max']:.2f} ({v['lower_limit']}/{v['upper_limit']}) | {bracket(lo)} | "
              f"{bracket(hi)} | {_fmt(f_lo / w['f_min'])} | {_fmt(f_hi / w['f_max'])} | {_fmt(fit)} ({_fmt(fit_n)}) | "
              f"{_fmt(margin, '.3f')} ({m0:.3f}) | {scan} |", flush=True)
    print("\nCreep bound F_min_creep [N] of the settle-time plan against k_c (with the handle's normals in "
          "parentheses):\n")
    print("| case | " + " | ".join(f"k_c = {g:g}" for g in FIT_GAINS) + " |")
    print("|---|" + "---|" * len(FIT_GAINS))
    for c, m in zip(cases, measured):
        print(f"| {c.label} | " + " | ".join(f"{_fmt(f)} ({_fmt(fn)})" for _, f, fn in m["chosen"]["fit"]) + " |")
    print("\nEvery run of the scan and the refinement:\n")
    print(TABLE_HEAD)
    runs = sorted((s for m in measured for s in [m["chosen"], *m["runs"]]),
                  key=lambda e: (cases.index(e["case"]), e["squeeze"]))
    windows = {m["chosen"]["case"]: _window_text(m["chosen"]) for m in measured}
    leaned = {m["chosen"]["case"]: m["chosen"]["window_normals"] for m in measured}
    for s in runs:
        print(_row(s, s.get("label", "scan"), windows[s["case"]], _expected_at(s["squeeze"], s["window"]), leaned[s["case"]]))
    wall = sum(s["wall_s"] for s in runs)
    print(f"\n{len(runs)} episodes, {wall:.0f} s of episode wall time.")


def windows(cases: list[Case], gain: float, margin_fraction: float) -> None:
    """The model's window per case as the episode computes it, with the handle's normals, and
    with those normals, creep gain `gain` and board margin `margin_fraction` f0(F = 0)."""
    with ProcessPoolExecutor(max_workers=WORKERS) as pool:
        chosen = list(pool.map(_variants, [(c, gain, margin_fraction) for c in cases]))
    print(f"Model variants (no forced runs): as the episode computes it (k_c = {DEFAULT_CREEP_GAIN:g}, board margin "
          f"{F0_MARGIN_FRACTION:g} f0(0)); with the handle's normals; with the handle's normals, k_c = {gain:g} and "
          f"margin {margin_fraction:g} f0(0).\n")
    print("| case | lean [°] | f0(0) [N] | as computed [N] | handle normals [N] | recalibrated [N] |")
    print("|---|---|---|---|---|---|")
    for c, (lean, f00, ws) in zip(cases, chosen):
        text = [f"{w.f_min:.2f}–{w.f_max:.2f} ({w.lower_limit}/{w.upper_limit})" + ("" if w.feasible else ", empty")
                for w in ws]
        print(f"| {c.label} | {lean:.1f} | {f00:.3f} | " + " | ".join(text) + " |")


def _variants(job: tuple[Case, float, float]) -> tuple[float, float, list[SqueezeWindow]]:
    case, gain, fraction = job
    run = run_pivot(case.scene(), PivotSettings())
    base = run.extra["window"]
    f0_zero = base.f0_margin / F0_MARGIN_FRACTION  # ContactForceParams.f0_min = 0: no floor
    return math.degrees(run.plan.pinch.lean), f0_zero, [
        settle_window(run, case, DEFAULT_CREEP_GAIN),
        settle_window(run, case, DEFAULT_CREEP_GAIN, handle_normals=True),
        settle_window(run, case, gain, f0_margin=fraction * f0_zero, handle_normals=True),
    ]


def _fit_gain(curve: list[tuple[float, float]], bound: float) -> float:
    """k_c at which the creep bound equals `bound` [N], interpolated in log-log on the curve."""
    finite = [c for c in curve if math.isfinite(c[1])]
    g = np.log([c[0] for c in finite])
    f = np.array([c[1] for c in finite])
    if not (math.isfinite(bound) and len(finite) >= 2 and f[0] <= bound <= f[-1]):
        return math.nan
    lf = np.log(f)
    return float(np.exp(brentq(lambda x: np.interp(x, g, lf) - math.log(bound), g[0], g[-1])))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("table", "bisect", "windows"))
    parser.add_argument("cases", nargs="*", help="knife:mu:mu_board:eta")
    parser.add_argument("--delta", type=float, default=0.15, help="table: relative offset from each bound")
    parser.add_argument("--points", type=int, default=10, help="bisect: squeezes of the scan")
    parser.add_argument("--steps", type=int, default=5, help="bisect: bisection steps per bound")
    parser.add_argument("--gain", type=float, default=2.0, help="windows: creep gain of the recalibrated model")
    parser.add_argument("--margin-fraction", type=float, default=0.6,
                        help="windows: board margin of the recalibrated model, as a fraction of f0(F = 0)")
    args = parser.parse_intermixed_args()
    cases = [Case.parse(c) for c in (args.cases or CASES)]
    if args.mode == "table":
        table(cases, args.delta)
    elif args.mode == "bisect":
        bisect(cases, args.points, args.steps)
    else:
        windows(cases, args.gain, args.margin_fraction)


if __name__ == "__main__":
    sys.exit(main())
