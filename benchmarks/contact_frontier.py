"""The contact-physics frontier: what the default episode's physics costs under each candidate
setting, against the soft-finger contract and the episode's outcome.

    PYTHONPATH=src python benchmarks/contact_frontier.py [--candidates NAME,NAME,...] [--repeats 5]
        [--callgrind] [--out docs/contact_frontier.md] [--json results.json]
    PYTHONPATH=src python benchmarks/contact_frontier.py --knives [--phases lift|all]
        [--candidates ...] [--out F.md] [--json F.json]
    PYTHONPATH=src python benchmarks/contact_frontier.py --list
    PYTHONPATH=src python benchmarks/contact_frontier.py ...the same flags... --render F.json --out F.md

The tables of docs/contact_frontier.md and docs/contact_frontier_knives.md come from

    PYTHONPATH=src python benchmarks/contact_frontier.py --callgrind --repeats 3 \
        --candidates "reference,sparse 1-contact,sparse" --out docs/contact_frontier.md

(about 15 minutes on a shared two-core machine; ``--callgrind`` needs valgrind; every candidate,
without ``--candidates``, well over an hour), and (about 10 minutes)

    PYTHONPATH=src python benchmarks/contact_frontier.py --knives --phases all --repeats 1 \
        --candidates "reference,sparse 1-contact" --out docs/contact_frontier_knives.md

A candidate is a set of `ContactSettings` values (solver options, `multiccd`, the hand's contact
dimensions...) written over `REFERENCE` (the settings this frontier started from). Each is run as
if its values were `ContactSettings`' defaults: the class's default arguments are swapped for the
duration, so the unchanged contract file and the unchanged default scenario build with it. For
each candidate:

* **contract**: `tests/test_soft_finger_contract.py` run by pytest (passed/total), and its
  measurements (`measure_contract`, `measure_coupled` over its rigs and cases): the worst
  |ratio - 1| of the torsion and sliding ratios (two-contact and per-contact; the test allows
  0.10), the worst creep over its bound (twist creep / 0.1 rad/s, slide creep / 0.5 mm/s; the
  test needs < 1), the worst coupled-slip error (allowed 0.05);
* **episode**: the default scenario (`run_scenario(Scenario())`: phases "all", disturbance test
  on) through `knifegrip.step_recorder`; its outcome and key metrics from the report;
* **cost**: the recorded episode (up to the disturbance test's first restore) replayed open loop
  through `mj_step` (it retraces the episode bit for bit: ``counts.retraced``), per step: main-solver
  iterations (`solver_niter`), line-search evaluations (sum of `solver[i].neval`), contacts
  (`ncon`) and constraint rows (`nefc`), phase 1 and phase 2 separately; and the wall time of
  the replay per step, the median over `--repeats` rounds, each round replaying every candidate
  once (interleaved, so a busy spell on the shared machine hits all of them).

``--knives`` runs the built-in knives (phases ``--phases``, default "lift": grasp formation; "all"
includes the disturbance test) under the candidates and writes their outcomes. The tables go to
``--out`` (markdown; docs/contact_model.md links them) and, with ``--json``, every number to a JSON
file (rewritten after each candidate, so a crash keeps what was measured); ``--render`` rewrites
the tables of such a file without measuring.

Candidates with ``pairs`` or ``link_condim`` are explored without a product change: every
`MjSpec.compile` inside them first adds explicit contact pairs (`pair_hook`), in the contract's rig
and in the scene alike.
"""

from __future__ import annotations

import sys

WINDOWS, WINDOW_STEPS = 10, 60
"""--callgrind: per phase, this many windows of this many steps, evenly spread over the phase."""


def _step_windows(job: str, phase: str) -> None:
    """The --callgrind subprocess (imports only MuJoCo and NumPy, to keep valgrind's start short):
    step the windows of `phase` from their saved states."""
    import pickle  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    import mujoco  # noqa: PLC0415

    d = pickle.loads(Path(job).read_bytes())
    model = d["model"]
    data = mujoco.MjData(model)
    for k0 in d["windows"][phase]:
        state, qfrc, xfrc = d["states"][k0]
        mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        data.qfrc_applied[:], data.xfrc_applied[:] = qfrc, xfrc
        for k in range(k0, k0 + WINDOW_STEPS):
            if k in d["applied"] and k != k0:
                data.qfrc_applied[:], data.xfrc_applied[:] = d["applied"][k]
            data.ctrl[:] = d["ctrl"][k]
            mujoco.mj_step(model, data)


if __name__ == "__main__" and sys.argv[1:2] == ["--_windows"]:
    _step_windows(*sys.argv[2:4])
    sys.exit(0)

import argparse
import contextlib
import dataclasses
import importlib.util
import json
import math
import os
import pickle
import statistics
import subprocess
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pytest

from knifegrip import bench, step_recorder
from knifegrip.geometry import BUILTIN_KNIVES
from knifegrip.phases.pivot_run import PHASES
from knifegrip.world.contact import ContactSettings

ROOT = Path(__file__).resolve().parents[1]
CONTRACT_FILE = ROOT / "tests" / "test_soft_finger_contract.py"

REFERENCE: dict = {
    "cone": "elliptic", "impratio": 3000.0, "solref": (0.005, 1.0), "solimp": (0.7, 0.7, 0.001, 0.5, 2.0),
    "noslip_iterations": 0, "solver": "newton", "iterations": 50, "tolerance": 1e-8, "ls_iterations": 50,
    "ls_tolerance": 0.01, "warmstart": True, "jacobian": "auto", "multiccd": True,
    "integrator": "implicitfast", "timestep": 0.002,
}
"""The settings the frontier starts from (the contact model of docs/contact_model.md before this
measurement): every candidate is these with its own changes."""


@dataclass(frozen=True)
class Candidate:
    name: str
    changes: dict
    note: str = ""
    pairs: tuple[float, float] | None = None
    """Friction stiffened per contact pair instead: every hand(pad)-knife(handle) geom pair an
    explicit `<pair>` with this `solreffriction` (and the knife geom's friction, condim, solref,
    solimp), their dynamic collisions excluded (`pair_hook`)."""
    link_condim: int | None = None
    """Explored without a product change: the knife's contacts with the hand's links other than
    the five distal ones made explicit pairs of this condim (`pair_hook`)."""

    @property
    def fields(self) -> dict:
        known = {f.name for f in dataclasses.fields(ContactSettings)}
        return {k: v for k, v in {**REFERENCE, **self.changes}.items() if k in known}


SPARSE = {"jacobian": "sparse"}
CANDIDATES: tuple[Candidate, ...] = (
    Candidate("reference", {}, "impratio 3000, dense Jacobian (MuJoCo's auto below 60 dofs), multi-point CCD"),
    Candidate("sparse", SPARSE, "the same problem, sparse Jacobian and Hessian factor"),
    Candidate("sparse tol1e-6", {**SPARSE, "tolerance": 1e-6}),
    Candidate("sparse tol1e-7", {**SPARSE, "tolerance": 1e-7}),
    Candidate("sparse ls_tol0.1", {**SPARSE, "ls_tolerance": 0.1}),
    Candidate("sparse ls_it10", {**SPARSE, "ls_iterations": 10}),
    Candidate("sparse no-warmstart", {**SPARSE, "warmstart": False}),
    Candidate("sparse imp1000", {**SPARSE, "impratio": 1000.0}),
    Candidate("sparse imp500", {**SPARSE, "impratio": 500.0}),
    Candidate("sparse imp300", {**SPARSE, "impratio": 300.0}),
    Candidate("sparse imp100 noslip3", {**SPARSE, "impratio": 100.0, "noslip_iterations": 3}),
    Candidate("sparse imp10 noslip5", {**SPARSE, "impratio": 10.0, "noslip_iterations": 5}),
    Candidate("sparse 1-contact", {**SPARSE, "multiccd": False},
              "multiccd off: capsule/box-mesh pairs make one contact (the chosen settings)"),
    Candidate("sparse 1-contact imp2000", {**SPARSE, "multiccd": False, "impratio": 2000.0}),
    Candidate("sparse 1-contact imp1500", {**SPARSE, "multiccd": False, "impratio": 1500.0}),
    Candidate("sparse 1-contact imp1000", {**SPARSE, "multiccd": False, "impratio": 1000.0}),
    Candidate("sparse 1-contact links-condim3", {**SPARSE, "multiccd": False}, link_condim=3),
    Candidate("sparse links-condim3", SPARSE, link_condim=3),
    Candidate("pairs imp1 Bx3000", {**SPARSE, "impratio": 1.0}, pairs=(0.0, -1.2e6),
              note="solreffriction (0, -1.2e6): the friction rows' damping B 3000 times today's, R as at impratio 1"),
    Candidate("pairs imp1 B-limit", {**SPARSE, "impratio": 1.0},
              pairs=(0.0, -700.0), note="solreffriction (0, -700): B = 1000 1/s, h B = 2"),
    Candidate("pairs imp1000 tc4ms", {**SPARSE, "impratio": 1000.0},
              pairs=(0.004, 1.0), note="solreffriction (0.004, 1): MuJoCo's 2-step floor, B 1.25 times the normal's"),
)
BY_NAME = {c.name: c for c in CANDIDATES}


# ------------------------------------------------------------------------------ the candidate's physics

@contextlib.contextmanager
def as_defaults(values: dict) -> Iterator[None]:
    """`ContactSettings()` gives `values` (others: the class's own defaults) inside the block."""
    init = ContactSettings.__init__
    names = [f.name for f in dataclasses.fields(ContactSettings)]
    old = init.__defaults__
    assert len(old) == len(names)
    init.__defaults__ = tuple(values.get(n, d) for n, d in zip(names, old))
    try:
        ContactSettings()  # validates the candidate
        yield
    finally:
        init.__defaults__ = old


@contextlib.contextmanager
def compile_hook(c: Candidate) -> Iterator[None]:
    """Every `MjSpec.compile` inside the block runs `pair_hook` first (for a `pairs` candidate)."""
    if c.pairs is None and c.link_condim is None:
        yield
        return
    original = mujoco.MjSpec.compile

    def compile_with_pairs(spec, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003
        pair_hook(spec, c.pairs, c.link_condim)
        return original(spec, *args, **kwargs)

    mujoco.MjSpec.compile = compile_with_pairs
    try:
        yield
    finally:
        mujoco.MjSpec.compile = original


def pair_hook(spec: mujoco.MjSpec, solreffriction: tuple[float, float] | None, link_condim: int | None) -> None:
    """Explicit pairs between the knife's geoms (priority 1: the knife, the rig's handle) and the
    hand's collision geoms (scene ``rh_C_*``, rig ``pad_*``; only the non-distal links with
    `link_condim`) with the knife geom's contact parameters, `solreffriction` (if given) and
    `link_condim` (if given); the body pairs excluded from dynamic collisions. Idempotent."""
    if any(p.name.startswith("frontier_") for p in spec.pairs):
        return
    knives = [g for g in spec.geoms if g.priority == 1]
    hands = [g for g in spec.geoms if g.name.startswith(("rh_C_", "pad_")) and (g.contype or g.conaffinity)]
    if link_condim is not None:
        hands = [g for g in hands if g.name.startswith("rh_C_") and not g.name.endswith("distal")]
    excluded = set()
    for k in knives:
        for h in hands:
            condim = link_condim or k.condim
            spec.add_pair(name=f"frontier_{h.name}_{k.name}", geomname1=k.name, geomname2=h.name, condim=condim,
                          friction=[k.friction[0], k.friction[0], k.friction[1] if condim >= 4 else 0.0, 0.0, 0.0],
                          solref=list(k.solref), solimp=list(k.solimp),
                          solreffriction=list(solreffriction or (0.0, 0.0)))
            bodies = (k.parent.name, h.parent.name)
            if bodies not in excluded:
                excluded.add(bodies)
                spec.add_exclude(bodyname1=bodies[0], bodyname2=bodies[1])


def _contract_module():
    spec = importlib.util.spec_from_file_location("soft_finger_contract", CONTRACT_FILE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


class _Tally:
    def __init__(self) -> None:
        self.passed, self.failed = 0, []

    def pytest_runtest_logreport(self, report) -> None:  # noqa: ANN001
        if report.when == "call" or report.outcome == "failed":
            if report.passed:
                self.passed += 1
            elif report.failed:
                self.failed.append(report.nodeid.split("::", 1)[-1])


def contract(c: Candidate) -> dict:
    """The contract file under pytest, and its measured ratios, for candidate `c`."""
    tally = _Tally()
    # pytest would reuse the module imported for the previous candidate, with its measurements
    # cached by settings (and the pair hooks are not in the settings)
    sys.modules.pop(CONTRACT_FILE.stem, None)
    with as_defaults(c.fields), compile_hook(c), contextlib.redirect_stdout(sys.stderr):
        code = pytest.main([str(CONTRACT_FILE), "-q", "--tb=no", "--no-header", "-p", "no:cacheprovider"],
                           plugins=[tally])
        t = _contract_module()
        base = ContactSettings()
        torsion = sliding = creep = coupled = 0.0
        kept, iters = True, 0
        for rig in t.RIGS:
            for mu, eta in t.CASES:
                r = t.measure_contract(dataclasses.replace(base, mu=mu, eta=eta), anvil=rig == "anvil")
                torsion = max(torsion, *(_err(x) for x in (r.torsion_ratio, *r.torsion_ratio_per_contact)))
                sliding = max(sliding, *(_err(x) for x in (r.sliding_ratio, *r.sliding_ratio_per_contact)))
                creep = max(creep, r.twist_creep / t.TWIST_CREEP_MAX, r.slide_creep / t.SLIDE_CREEP_MAX)
                kept &= r.contacts_kept
                iters = max(iters, r.max_iterations)
        for mu, eta in t.CASES:
            s = dataclasses.replace(base, mu=mu, eta=eta)
            reading = t.measure_coupled(s, anvil=True)
            expected = t.coupled_slip_speed(s, t.COUPLED_LOAD, t.TWIST_RATE)
            coupled = max(coupled, *(abs(v / expected - 1) for v in reading.contact_slip))
    total = tally.passed + len(tally.failed)
    return {"pytest_exit": int(code), "passed": tally.passed, "total": total, "failed": tally.failed,
            "worst_torsion_error": torsion, "worst_sliding_error": sliding, "worst_creep_over_bound": creep,
            "worst_coupled_error": coupled, "contacts_kept": bool(kept), "rig_max_iterations": iters}


def _err(x: float) -> float:
    return abs(x - 1.0) if math.isfinite(x) else math.inf


# ------------------------------------------------------------------------------------- the episode

@dataclass
class Recording:
    model: mujoco.MjModel
    n: int
    """Steps before the disturbance test (its first restore), or all steps."""
    initial: np.ndarray
    ctrl: np.ndarray
    applied: dict
    phase2: np.ndarray
    """Step k is in phase 2 (not one of phase 1's phases)."""
    expected: np.ndarray | None
    """The episode's integration state after step n - 1 (the replay must end on it)."""


def episode(c: Candidate, knife: str = "chef", phases: str = "all", disturbance: bool = True) -> tuple[dict, Recording]:
    """The scenario's episode under `c`, recorded by `knifegrip.step_recorder`."""
    scen = bench.scenario(knife, phases=phases, disturbance=disturbance)
    original = step_recorder.StepRecorder.mj_setState

    def keeping_the_state_before_the_first_restore(self, model, data, state, spec):  # noqa: ANN001
        if data is self.data and self.n > 0 and getattr(self, "before_restore", None) is None:
            self.before_restore = self.final.copy()
        original(self, model, data, state, spec)

    step_recorder.StepRecorder.mj_setState = keeping_the_state_before_the_first_restore
    try:
        with as_defaults(c.fields), compile_hook(c):
            ins = step_recorder.instrumented(scen)
    finally:
        step_recorder.StepRecorder.mj_setState = original
    rec = ins.recorder
    n = min([rec.n, *rec.restores])
    phase = np.array(rec.tick_phase[:n])
    recording = Recording(model=rec.model, n=n, initial=rec.initial.copy(), ctrl=rec.ctrl[:n].copy(),
                          applied={k: v for k, v in rec.applied.items() if k < n}, phase2=~np.isin(phase, PHASES),
                          expected=getattr(rec, "before_restore", None) if n < rec.n else rec.final.copy())
    return ins.report, recording


def _replay(r: Recording, each=None) -> tuple[np.ndarray, mujoco.MjData]:
    """Open-loop replay of `r`; per-step wall time [s]; `each(k, data)` after step k."""
    model, data = r.model, mujoco.MjData(r.model)
    mujoco.mj_setState(model, data, r.initial, step_recorder.STATE)
    wall = np.zeros(r.n)
    step, clock = mujoco.mj_step, time.perf_counter
    for k in range(r.n):
        if k in r.applied:
            data.qfrc_applied[:], data.xfrc_applied[:] = r.applied[k]
        data.ctrl[:] = r.ctrl[k]
        t0 = clock()
        step(model, data)
        wall[k] = clock() - t0
        if each is not None:
            each(k, data)
    return wall, data


def _windows(r: Recording) -> dict[str, list[int]]:
    out = {}
    for name, sel in (("phase 1", ~r.phase2), ("phase 2", r.phase2)):
        ks = np.flatnonzero(sel)
        ks = ks[ks + WINDOW_STEPS <= r.n]
        out[name] = [int(ks[round(i * (len(ks) - 1) / max(1, WINDOWS - 1))]) for i in range(WINDOWS)] if len(ks) else []
    return out


def counts(r: Recording) -> dict:
    """Per-step solver work, contacts and rows of the replayed episode, by phase (and the states at
    the starts of the --callgrind windows, in r.window_states)."""
    rows = np.zeros((r.n, 4))
    starts = {k - 1: k for ks in _windows(r).values() for k in ks}
    r.window_states = {0: (r.initial, np.zeros(r.model.nv), np.zeros((r.model.nbody, 6)))}
    size = mujoco.mj_stateSize(r.model, step_recorder.STATE)

    def each(k: int, data: mujoco.MjData) -> None:
        it = int(data.solver_niter[0])
        evals = sum(int(data.solver[i].neval) for i in range(min(it, mujoco.mjNSOLVER)))
        rows[k] = (it, evals, data.ncon, data.nefc)
        if k in starts:
            state = np.zeros(size)
            mujoco.mj_getState(r.model, data, state, step_recorder.STATE)
            r.window_states[starts[k]] = (state, data.qfrc_applied.copy(), data.xfrc_applied.copy())

    _, data = _replay(r, each)
    end = np.zeros(mujoco.mj_stateSize(r.model, step_recorder.STATE))
    mujoco.mj_getState(r.model, data, end, step_recorder.STATE)
    out = {"retraced": r.expected is not None and bool(np.array_equal(end, r.expected))}
    for name, sel in (("phase 1", ~r.phase2), ("phase 2", r.phase2)):
        v = rows[sel]
        if not len(v):  # the episode ended before this phase
            out[name] = {"steps": 0, **dict.fromkeys(("iterations", "iterations_p95", "evaluations", "contacts",
                                                      "rows"), math.nan)}
            continue
        out[name] = {"steps": int(sel.sum()), "iterations": float(v[:, 0].mean()),
                     "iterations_p95": float(np.percentile(v[:, 0], 95)), "evaluations": float(v[:, 1].mean()),
                     "contacts": float(v[:, 2].mean()), "rows": float(v[:, 3].mean())}
    return out


def instructions(r: Recording) -> dict:
    """Instructions per `mj_step` (valgrind's callgrind, inside mj_step only) over the windows of
    each phase: load-independent, unlike the wall clock."""
    windows = _windows(r)
    with tempfile.TemporaryDirectory() as tmp:
        job = Path(tmp) / "windows.pkl"
        job.write_bytes(pickle.dumps({"model": r.model, "ctrl": r.ctrl, "states": r.window_states,
                                      "applied": r.applied, "windows": windows}))
        out = {}
        for name, ks in windows.items():
            if not ks:
                out[name] = math.nan
                continue
            cg = Path(tmp) / "callgrind.out"
            subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={cg}", "--toggle-collect=mj_step",
                            sys.executable, __file__, "--_windows", str(job), name],
                           check=True, capture_output=True, env={**os.environ, "PYTHONPATH": os.environ.get("PYTHONPATH", "")})
            total = next(int(line.split()[1]) for line in cg.read_text().splitlines() if line.startswith("summary:"))
            out[name] = total / (len(ks) * WINDOW_STEPS)
    return out


def wall_us(r: Recording) -> dict:
    wall, _ = _replay(r)
    return {name: 1e6 * float(wall[sel].mean()) if sel.any() else math.nan
            for name, sel in (("phase 1", ~r.phase2), ("phase 2", r.phase2), ("all", np.ones(r.n, dtype=bool)))}


METRICS = ("tip_slip_max_m", "tip_lift_max_m", "pivot_angle_error_deg", "force_rms_error_N", "squeeze_N",
           "phase2_knife_motion_m", "phase2_knife_motion_deg", "lift_height_m", "hold_drift_m", "hold_drift_deg",
           "present_pose_error_deg", "mujoco_warnings", "phase2_mujoco_warnings")


def outcome(report: dict) -> dict:
    m = report.get("metrics", {})
    out = {"success": bool(report["success"]), "failure_phase": report.get("failure_phase"),
           "reason": report.get("reason", "")}
    out.update({k: m.get(k) for k in METRICS})
    out["disturbance_limits"] = m.get("disturbance_limits")
    return out


# ------------------------------------------------------------------------------------------ tables

def _f(x, scale: float = 1.0, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x * scale:.{digits}f}"


def _changes(c: Candidate) -> str:
    text = ", ".join(f"{k} {v}" for k, v in c.changes.items()) or "(reference)"
    return (text + (f", pairs with solreffriction {c.pairs}" if c.pairs else "")
            + (f", condim {c.link_condim} on the non-distal links' knife contacts (pairs)" if c.link_condim else ""))


def frontier_table(results: list[dict]) -> str:
    head = ("| candidate | contract (pytest) | worst ratio err | worst creep / bound | "
            "ph1 iter / evals / contacts / rows | ph1 µs | ph2 iter / evals / contacts / rows | ph2 µs | "
            "M instr. ph1 / ph2 | episode | tip slip [mm] | ph2 motion [mm / °] | hold drift [mm / °] | disturbance min F [N] / τ [N m] |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in results:
        k, cst, w, o = r["contract"], r["counts"], r["wall_us"], r["outcome"]
        ratio = max(k["worst_torsion_error"], k["worst_sliding_error"])
        limits = o["disturbance_limits"] or {}
        forces = [v for d, v in limits.items() if d.endswith("_N")]
        torques = [v for d, v in limits.items() if d.endswith("_Nm")]
        ep = "success" if o["success"] else f"fails ({o['failure_phase']})"
        p1, p2 = cst["phase 1"], cst["phase 2"]
        lines.append(
            f"| {r['name']} | {k['passed']}/{k['total']} | {_f(ratio, digits=3)} | {_f(k['worst_creep_over_bound'])} | "
            f"{_work(p1)} | {_f(w['phase 1'], digits=0)} | {_work(p2)} | "
            f"{_f(w['phase 2'], digits=0)} | {_instr(r)} | {ep} | {_f(o['tip_slip_max_m'], 1e3)} | "
            f"{_f(o['phase2_knife_motion_m'], 1e3)} / {_f(o['phase2_knife_motion_deg'])} | "
            f"{_f(o['hold_drift_m'], 1e3, 3)} / {_f(o['hold_drift_deg'])} | "
            f"{_f(min(forces) if forces else None, digits=1)} / {_f(min(torques) if torques else None)} |")
    return "\n".join(lines)


def _work(p: dict) -> str:
    return (f"{_f(p['iterations'])} / {_f(p['evaluations'], digits=1)} / {_f(p['contacts'], digits=1)} / "
            f"{_f(p['rows'], digits=0)}")


def _instr(r: dict) -> str:
    i = r.get("instructions")
    return f"{_f(i['phase 1'], 1e-6)} / {_f(i['phase 2'], 1e-6)}" if i else "-"


def disturbance_table(results: list[dict]) -> str:
    dirs = None
    lines = []
    for r in results:
        limits = r["outcome"]["disturbance_limits"]
        if not limits:
            continue
        if dirs is None:
            dirs = list(limits)
            lines.append("| candidate | " + " | ".join(dirs) + " |")
            lines.append("|---|" + "---|" * len(dirs))
        lines.append(f"| {r['name']} | " + " | ".join(f"{limits[d]:.3g}" for d in dirs) + " |")
    return "\n".join(lines)


def contract_table(results: list[dict]) -> str:
    lines = ["| candidate | changes | passed | failed tests | torsion err | sliding err | creep / bound | "
             "coupled err | rig contacts kept | rig max iterations |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        k = r["contract"]
        failed = ", ".join(k["failed"][:4]) + (f" (+{len(k['failed']) - 4})" if len(k["failed"]) > 4 else "")
        lines.append(f"| {r['name']} | {_changes(BY_NAME[r['name']]) if r['name'] in BY_NAME else ''} | "
                     f"{k['passed']}/{k['total']} | {failed or '-'} | {_f(k['worst_torsion_error'], digits=3)} | "
                     f"{_f(k['worst_sliding_error'], digits=3)} | {_f(k['worst_creep_over_bound'])} | "
                     f"{_f(k['worst_coupled_error'], digits=3)} | {'yes' if k['contacts_kept'] else 'no'} | "
                     f"{k['rig_max_iterations']} |")
    return "\n".join(lines)


def knives_table(rows: list[dict]) -> str:
    lines = ["| candidate | knife | outcome | tip slip [mm] | ph2 motion [mm / °] | lift [mm] | hold drift [mm / °] | "
             "present error [°] | disturbance min F [N] / τ [N m] | ph1 / ph2 µs | ph2 iter / evals / contacts |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        o = r["outcome"]
        ep = "success" if o["success"] else f"fails ({o['failure_phase']}): {o['reason']}"
        p2 = r["counts"]["phase 2"]
        limits = o["disturbance_limits"] or {}
        forces = [v for d, v in limits.items() if d.endswith("_N")]
        torques = [v for d, v in limits.items() if d.endswith("_Nm")]
        lines.append(f"| {r['name']} | {r['knife']} | {ep} | {_f(o['tip_slip_max_m'], 1e3)} | "
                     f"{_f(o['phase2_knife_motion_m'], 1e3)} / {_f(o['phase2_knife_motion_deg'])} | "
                     f"{_f(o['lift_height_m'], 1e3, 0)} | {_f(o['hold_drift_m'], 1e3, 3)} / {_f(o['hold_drift_deg'])} | "
                     f"{_f(o['present_pose_error_deg'])} | "
                     f"{_f(min(forces) if forces else None, digits=1)} / {_f(min(torques) if torques else None)} | "
                     f"{_f(r['wall_us']['phase 1'], digits=0)} / {_f(r['wall_us']['phase 2'], digits=0)} | "
                     f"{_f(p2['iterations'])} / {_f(p2['evaluations'], digits=1)} / {_f(p2['contacts'], digits=1)} |")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------- main

def _median_walls(recordings: list[Recording], repeats: int, say) -> list[dict]:
    walls: list[list[dict]] = [[] for _ in recordings]
    for rep in range(repeats):
        say(f"timing round {rep + 1}/{repeats}")
        for i, r in enumerate(recordings):
            walls[i].append(wall_us(r))
    return [{k: statistics.median(w[k] for w in ws) for k in ws[0]} for ws in walls]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--candidates", help="comma-separated names (default: all); see --list")
    p.add_argument("--repeats", type=int, default=5, help="interleaved timing rounds (median)")
    p.add_argument("--knives", action="store_true", help="the built-in knives instead of the default episode")
    p.add_argument("--phases", default="lift", help="with --knives: the scenario's phases")
    p.add_argument("--out", help="write the markdown tables here")
    p.add_argument("--json", help="write every number here")
    p.add_argument("--list", action="store_true", help="list the candidates and exit")
    p.add_argument("--callgrind", action="store_true",
                   help="also count instructions per step under valgrind (windows of each phase; slow)")
    p.add_argument("--render", metavar="F.json",
                   help="measure nothing: write the tables of a --json file saved by the same command")
    args = p.parse_args()
    if args.list:
        for c in CANDIDATES:
            print(f"{c.name}: {_changes(c)}")
        return 0
    chosen = [BY_NAME[n.strip()] for n in args.candidates.split(",")] if args.candidates else list(CANDIDATES)

    def say(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    results, recordings = [], []
    knives = list(BUILTIN_KNIVES) if args.knives else ["chef"]
    if args.render:
        results, chosen = json.loads(Path(args.render).read_text()), []
    for c in chosen:
        for knife in knives:
            say(f"{c.name}: {knife}")
            row = {"name": c.name, "changes": c.changes, "settings": c.fields, "knife": knife}
            if not args.knives:
                t0 = time.perf_counter()
                row["contract"] = contract(c)
                say(f"  contract {row['contract']['passed']}/{row['contract']['total']} "
                    f"({time.perf_counter() - t0:.0f} s)")
            t0 = time.perf_counter()
            report, rec = (episode(c, knife, phases=args.phases, disturbance=args.phases == "all") if args.knives
                           else episode(c))
            row["outcome"] = outcome(report)
            row["counts"] = counts(rec)
            say(f"  episode {'success' if report['success'] else 'FAILS ' + str(report.get('failure_phase'))} "
                f"({time.perf_counter() - t0:.0f} s); phase 2 {row['counts']['phase 2']['iterations']:.2f} it, "
                f"{row['counts']['phase 2']['evaluations']:.1f} evals")
            if args.callgrind:
                t0 = time.perf_counter()
                row["instructions"] = instructions(rec)
                say(f"  callgrind: phase 2 {row['instructions']['phase 2'] / 1e6:.2f} M instructions per step "
                    f"({time.perf_counter() - t0:.0f} s)")
            results.append(row)
            recordings.append(rec)
            if args.json:  # so far, without the wall times (a later crash keeps these)
                Path(args.json).write_text(json.dumps(results, indent=1, default=float))
    if not args.render:
        for row, w in zip(results, _median_walls(recordings, args.repeats, say)):
            row["wall_us"] = w
    flags = ((" --knives --phases " + args.phases if args.knives else "")
             + (f' --candidates "{args.candidates}"' if args.candidates else "")
             + (" --callgrind" if args.callgrind else "") + f" --repeats {args.repeats}")
    header = (f"Measured by `PYTHONPATH=src python benchmarks/contact_frontier.py{flags}` "
              f"(MuJoCo {mujoco.__version__}). Counts and instructions are per step and exact; wall times "
              f"[µs per step] are medians of {args.repeats} interleaved replays on a shared 2-core machine, "
              f"noisy to ±30 % and worse.\n")
    if args.knives:
        text = header + "\n" + knives_table(results) + "\n"
    else:
        text = (header + "\n### Frontier (default chef episode, phases all with the disturbance test)\n\n"
                + frontier_table(results) + "\n\n### Contract details\n\n" + contract_table(results)
                + "\n\n### Disturbance limits (N, N m; search ends 20 N, 1 N m)\n\n" + disturbance_table(results) + "\n")
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    if args.json and not args.render:
        Path(args.json).write_text(json.dumps(results, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
