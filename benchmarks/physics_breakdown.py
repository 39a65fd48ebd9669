"""Where the bare physics of the default episode goes: MuJoCo's own stage timers, contacts,
constraint rows and solver iterations, phase 1 against phase 2.

    PYTHONPATH=src python benchmarks/physics_breakdown.py [--knife chef] [--json]

Records the default episode of `knifegrip run` (all phases) with the bench's step recorder,
then replays its `ctrl` open loop (the bench's bare physics) with MuJoCo's timers switched on:
`mjcb_time` is set to a tiny C clock (compiled here with the system's C compiler; a Python
callback would cost more than the stages it times). The replay must end bit for bit where the
episode ended, as in the bench. `--what-if` also steps every 40th state of the episode once
under other solver options, on copies of the model (what each would save per step; an
episode under the option would take another trajectory). Nothing here changes the product.
"""

from __future__ import annotations

import argparse
import collections
import copy
import ctypes
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

from knifegrip import bench, step_recorder
from knifegrip.phases.pivot_run import PHASES
from knifegrip.world.scene import KNIFE_BODY

_CLOCK = "#include <time.h>\ndouble knifegrip_now_us(void) { struct timespec t; " \
         "clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec * 1e6 + t.tv_nsec * 1e-3; }\n"
TIMERS = [mujoco.mjtTimer(i).name.removeprefix("mjTIMER_").lower() for i in range(mujoco.mjtTimer.mjNTIMER)]


def _clock() -> ctypes._CFuncPtr:
    """A C function returning a monotonic clock in microseconds, for `mjcb_time`."""
    tmp = Path(tempfile.mkdtemp())
    (tmp / "clock.c").write_text(_CLOCK)
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(tmp / "clock.so"), str(tmp / "clock.c")], check=True)
    fn = ctypes.CDLL(str(tmp / "clock.so")).knifegrip_now_us
    return ctypes.CFUNCTYPE(ctypes.c_double)(ctypes.cast(fn, ctypes.c_void_p).value)


def _pair_kind(model: mujoco.MjModel, g1: int, g2: int, knife_body: int) -> str:
    """A contact's kind: which bodies (knife, board, hand) and which geom types meet."""
    def name(g: int) -> str:
        body = model.geom_bodyid[g]
        who = "knife" if body == knife_body else "board" if model.geom(g).name == "board_surface" else "hand"
        return f"{who} {mujoco.mjtGeom(model.geom_type[g]).name.removeprefix('mjGEOM_').lower()}"
    return " - ".join(sorted((name(g1), name(g2))))


def _replayed(rec) -> Iterator[tuple[int, mujoco.MjData]]:
    """The recorded episode open loop, as the bench replays it: (k, data) before step k with
    its ctrl set (restores and applied forces at their steps); the caller steps."""
    model, n = rec.model, rec.n
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, rec.initial, step_recorder.STATE)
    events = sorted(set(rec.restores) | set(rec.applied))
    bounds = [0, *[k for k in events if 0 < k < n], n]
    for a, b in zip(bounds[:-1], bounds[1:]):
        if a in rec.restores:
            mujoco.mj_setState(model, data, rec.restores[a], step_recorder.STATE)
        if a in rec.applied:
            data.qfrc_applied[:], data.xfrc_applied[:] = rec.applied[a]
        for k in range(a, b):
            data.ctrl[:] = rec.ctrl[k]
            yield k, data


def replay(rec, knife_body: int) -> dict:
    """The recorded episode replayed with timers; per step: stage times, contacts, rows, iterations."""
    model, n = rec.model, rec.n
    nt = len(TIMERS)
    stages = np.zeros((n, nt))
    ncon, nefc, niter, nevals, wall = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    kinds: list[collections.Counter] = [collections.Counter() for _ in range(n)]
    before = np.zeros(nt)
    for k, data in _replayed(rec):
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        wall[k] = time.perf_counter() - t0
        now = np.array([data.timer[i].duration for i in range(nt)])
        stages[k], before = now - before, now
        ncon[k], nefc[k] = data.ncon, data.nefc
        niter[k], nevals[k] = _solver_work(data)
        for g1, g2 in data.contact.geom[:data.ncon]:
            kinds[k][_pair_kind(model, int(g1), int(g2), knife_body)] += 1
    final = np.zeros_like(rec.final)
    mujoco.mj_getState(model, data, final, step_recorder.STATE)
    return {"stages_us": stages, "ncon": ncon, "nefc": nefc, "niter": niter, "nevals": nevals, "wall_us": 1e6 * wall,
            "kinds": kinds, "retraced": bool(np.array_equal(final, rec.final))}


def _solver_work(data: mujoco.MjData) -> tuple[int, int]:
    """The last step's solver iterations and line-search cost evaluations (island 0; this scene
    has one island)."""
    it = int(data.solver_niter[0])
    return it, sum(int(data.solver[i].neval) for i in range(min(it, mujoco.mjNSOLVER)))


def summarise(rec, r: dict) -> dict:
    phase = np.array(rec.tick_phase[:rec.n])
    groups = {"phase 1": np.isin(phase, PHASES), "phase 2": ~np.isin(phase, PHASES)}
    groups["all"] = np.ones(rec.n, dtype=bool)
    out = {}
    for name, sel in groups.items():
        kinds = collections.Counter()
        for k in np.flatnonzero(sel):
            kinds.update(r["kinds"][k])
        steps = int(np.count_nonzero(sel))
        out[name] = {
            "steps": steps,
            "wall_us_per_step": float(np.mean(r["wall_us"][sel])),
            "stages_us_per_step": {t: float(np.mean(r["stages_us"][sel, i])) for i, t in enumerate(TIMERS)},
            "contacts_per_step": float(np.mean(r["ncon"][sel])),
            "constraint_rows_per_step": float(np.mean(r["nefc"][sel])),
            "solver_iterations_per_step": float(np.mean(r["niter"][sel])),
            "solver_iterations_p95": float(np.percentile(r["niter"][sel], 95)),
            "line_search_evaluations_per_step": float(np.mean(r["nevals"][sel])),
            "contact_kinds_per_step": {k: v / steps for k, v in kinds.most_common()},
        }
    return out


WHAT_IF = {
    "as is": lambda o: None,
    "impratio 1 (not 3000)": lambda o: setattr(o, "impratio", 1.0),
    "tolerance 1e-6 (not 1e-8)": lambda o: setattr(o, "tolerance", 1e-6),
    "iterations 3 (not 50)": lambda o: setattr(o, "iterations", 3),
    "pyramidal cone": lambda o: setattr(o, "cone", mujoco.mjtCone.mjCONE_PYRAMIDAL),
    "CG solver (not Newton)": lambda o: setattr(o, "solver", mujoco.mjtSolver.mjSOL_CG),
    "no warm start": lambda o: setattr(o, "disableflags", o.disableflags | mujoco.mjtDisableBit.mjDSBL_WARMSTART),
}
"""Options tried on copies of the model, one at a time (`what_if`); the product keeps its own."""


def sample_states(rec, every: int) -> dict[int, tuple]:
    """Every `every`-th step's state (with its ctrl and applied forces), replaying the episode."""
    model, out = rec.model, {}
    size = mujoco.mj_stateSize(model, step_recorder.STATE)
    for k, data in _replayed(rec):
        if k % every == 0:
            state = np.zeros(size)
            mujoco.mj_getState(model, data, state, step_recorder.STATE)
            out[k] = (state, data.ctrl.copy(), data.qfrc_applied.copy(), data.xfrc_applied.copy())
        mujoco.mj_step(model, data)
    return out


def what_if(rec, every: int = 40, sweeps: int = 5) -> dict:
    """One mj_step from each sampled state of the episode under each option of `WHAT_IF` (the
    same states, not an episode run under the option, which would take another trajectory):
    the least over `sweeps` of the mean time, and the mean iterations and evaluations."""
    samples = sample_states(rec, every)
    phase = np.array(rec.tick_phase[:rec.n])
    groups = {"phase 1": [k for k in samples if phase[k] in PHASES],
              "phase 2": [k for k in samples if phase[k] not in PHASES]}
    out = {}
    for name, change in WHAT_IF.items():
        model = copy.copy(rec.model)
        change(model.opt)
        data = mujoco.MjData(model)
        out[name] = {}
        for group, ks in groups.items():
            times, work = [], np.zeros(2)
            for sweep in range(sweeps):
                total = 0.0
                for k in ks:
                    state, ctrl, qfrc, xfrc = samples[k]
                    mujoco.mj_setState(model, data, state, step_recorder.STATE)
                    data.ctrl[:], data.qfrc_applied[:], data.xfrc_applied[:] = ctrl, qfrc, xfrc
                    t0 = time.perf_counter()
                    mujoco.mj_step(model, data)
                    total += time.perf_counter() - t0
                    if sweep == 0:
                        work += _solver_work(data)
                times.append(1e6 * total / len(ks))
            out[name][group] = {"us_per_step": min(times), "iterations": work[0] / len(ks),
                                "line_search_evaluations": work[1] / len(ks), "states": len(ks)}
    return out


def model_facts(model: mujoco.MjModel, knife_body: int) -> dict:
    o = model.opt
    knife = [g for g in range(model.ngeom) if model.geom_bodyid[g] == knife_body]
    meshes = {model.geom(g).name: int(model.mesh_vertnum[model.geom_dataid[g]]) for g in knife
              if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH}
    types = collections.Counter(mujoco.mjtGeom(t).name.removeprefix("mjGEOM_").lower() for t in model.geom_type)
    return {"timestep": o.timestep, "solver": mujoco.mjtSolver(o.solver).name, "iterations": o.iterations,
            "tolerance": o.tolerance, "ls_iterations": o.ls_iterations, "cone": mujoco.mjtCone(o.cone).name,
            "integrator": mujoco.mjtIntegrator(o.integrator).name, "noslip_iterations": o.noslip_iterations,
            "impratio": o.impratio, "nv": model.nv, "ngeom": model.ngeom, "geom_types": dict(types),
            "knife_mesh_vertices": meshes}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--knife", default="chef")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--what-if", action="store_true", help="also step sampled states under other solver options")
    args = p.parse_args()
    scen = bench.scenario(args.knife, phases="all")
    rec = step_recorder.instrumented(scen).recorder
    knife_body = rec.model.body(KNIFE_BODY).id
    mujoco.set_mjcb_time(_clock())
    try:
        r = replay(rec, knife_body)
    finally:
        mujoco.set_mjcb_time(None)
    result = {"retraced": r["retraced"], "model": model_facts(rec.model, knife_body), **summarise(rec, r)}
    if args.what_if:
        result["what_if"] = what_if(rec)
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        for name in ("phase 1", "phase 2", "all"):
            g = result[name]
            print(f"{name}: {g['steps']} steps, {g['wall_us_per_step']:.0f} us/step wall, "
                  f"{g['contacts_per_step']:.1f} contacts, {g['constraint_rows_per_step']:.0f} rows, "
                  f"{g['solver_iterations_per_step']:.1f} iterations (p95 {g['solver_iterations_p95']:.0f}), "
                  f"{g['line_search_evaluations_per_step']:.1f} line-search evaluations")
            for t, v in g["stages_us_per_step"].items():
                print(f"    {t:16s} {v:7.1f} us")
            for k, v in list(g["contact_kinds_per_step"].items())[:8]:
                print(f"    {k:40s} {v:5.2f} per step")
        for name, groups in result.get("what_if", {}).items():
            print(f"what if {name}: " + ", ".join(
                f"{g} {v['us_per_step']:.0f} us ({v['iterations']:.1f} it, {v['line_search_evaluations']:.0f} ev)"
                for g, v in groups.items()))
        print("model:", json.dumps(result["model"]))
        print("retraced bit for bit:", r["retraced"])
    return 0 if r["retraced"] else 1


if __name__ == "__main__":
    sys.exit(main())
