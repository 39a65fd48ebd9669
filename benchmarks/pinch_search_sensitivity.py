"""The pinch search's defaults changed by ±50 %: does any built-in knife's plan verdict change?

    PYTHONPATH=src .venv/bin/python benchmarks/pinch_search_sensitivity.py [--cases chef:1 ...] > table.md

Each case is planned by the search alone (`pinch_families=(SEARCH,)`) from its keyframe (the robot
at home, the knife resting at K0; no simulation step) at the defaults and with one default of
`knifegrip.planning.pinch_search` or the design box (`knifegrip.planning.pinch_design.DESIGN_BOUNDS`, each variable's range about the nominal
design) scaled by 0.5 and 1.5. A verdict is "planned" (with its smallest margin and binding
constraint) or "refused" (the constraint named). The table also gives each plan's CPU time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

CASES = ("chef:1", "santoku:1", "paring:1", "utility:1", "bread:1", "cleaver:1", "nakiri:1", "chef:0.5", "chef:2")
SCALED = ("SEARCH_SAMPLES", "REFINE_EVALUATIONS", "REFINE_STEP", "SEARCH_EVALUATIONS", "FINAL_CANDIDATES", "BOX")


def plan_once(case: str) -> str:
    from knifegrip.geometry import mass_properties, resolve_knife  # noqa: PLC0415
    from knifegrip.mechanics.contact_forces import ContactForceParams  # noqa: PLC0415
    from knifegrip.planning.grasp_plan import GraspPlanError  # noqa: PLC0415
    from knifegrip.planning.pinch_plan import PinchPlanSettings, SqueezeRefusal, plan_pinch  # noqa: PLC0415
    from knifegrip.planning.pinch_settings import SEARCH  # noqa: PLC0415
    from knifegrip.world.contact import ContactSettings  # noqa: PLC0415
    from knifegrip.world.motors import ActuatorMap  # noqa: PLC0415
    from knifegrip.world.scene import SceneConfig, compile_scene  # noqa: PLC0415
    from knifegrip.world.shadow_hand import COUPLED_JOINTS, HAND_JOINTS  # noqa: PLC0415
    from knifegrip.world.ur10 import UR10_JOINTS  # noqa: PLC0415

    knife, mu = case.split(":")
    scene = compile_scene(SceneConfig(knife=resolve_knife(knife), contact=ContactSettings(mu=float(mu))))
    data = scene.make_data()
    k = scene.knife_body_id
    motors = ActuatorMap.from_model(scene.model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS)
    params = ContactForceParams(mass=mass_properties(scene.config.knife).mass, mu=float(mu),
                                eta=scene.config.contact.eta, kappa=0.8)
    t = time.process_time()
    try:
        planned = plan_pinch(scene, motors, params, PinchPlanSettings(pinch_families=(SEARCH,)), data.xpos[k].copy(),
                             data.xmat[k].reshape(3, 3).copy(), data.qpos.copy(), np.array(scene.config.arm_home))
        m = planned.plan.margins
        binding = min(m, key=m.get)
        verdict = f"planned ({binding} {m[binding]:.2f})"
    except (GraspPlanError, SqueezeRefusal) as exc:
        verdict = f"refused ({str(exc).split(') ')[-1][:60]})"
    return f"{verdict} {time.process_time() - t:.1f}s"


def main() -> None:
    from knifegrip.planning import pinch_design, pinch_search  # noqa: PLC0415

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="*", default=list(CASES))
    args = parser.parse_args()
    print("| change | " + " | ".join(args.cases) + " |")
    print("|---|" + "---|" * len(args.cases))
    box = pinch_design.DESIGN_BOUNDS.copy()
    centre = pinch_design.NOMINAL.vector()
    for name, scale in [("defaults", 1.0)] + [(n, s) for n in SCALED for s in (0.5, 1.5)]:
        saved = None if name in ("defaults", "BOX") else getattr(pinch_search, name)
        if name == "BOX":
            pinch_design.DESIGN_BOUNDS[:] = centre[:, None] + scale * (box - centre[:, None])
            pinch_design.DESIGN_BOUNDS[4:, 0] = 0.0  # the lowerings start at the level pinch
        elif saved is not None:
            value = saved * scale
            setattr(pinch_search, name, type(saved)(max(1, round(value))) if isinstance(saved, int) else value)
        try:
            print(f"| {name} × {scale:g} | " + " | ".join(plan_once(c) for c in args.cases) + " |", flush=True)
        finally:
            pinch_design.DESIGN_BOUNDS[:] = box
            if saved is not None:
                setattr(pinch_search, name, saved)


if __name__ == "__main__":
    main()
