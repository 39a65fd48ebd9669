"""Print the foundation measurements quoted in the README (mass properties, settling, F/T, FK).

Run: .venv/bin/python benchmarks/foundation.py
"""
import numpy as np
from knifegrip.control.wiring import wire
from knifegrip.geometry import resolve_knife, BUILTIN_KNIVES, mass_properties
from knifegrip.phases.settle import hold_and_settle
from knifegrip.world.scene import SceneConfig, compile_scene
from knifegrip.world.ur10 import ur10_fk
print("| knife | mass [g] | mass err | com err [mm] | inertia err | settle motion [mm] | settle rot [deg] | F/T rel. err |")
print("|---|---|---|---|---|---|---|---|")
for n in BUILTIN_KNIVES:
    sc = compile_scene(SceneConfig(knife=resolve_knife(n)))
    m=sc.model; b=sc.knife_body_id; p=mass_properties(sc.config.knife)
    merr=abs(m.body_mass[b]-p.mass)/p.mass; cerr=np.linalg.norm(m.body_ipos[b]-p.com)*1e3
    ierr=np.max(np.abs(np.sort(m.body_inertia[b])-np.sort(p.principal()[0]))/np.sort(p.principal()[0]))
    r=hold_and_settle(sc, sc.make_data(), wire(sc), duration=0.5)
    w=m.body_subtreemass[m.body('ft_sensor').id]*9.81
    print(f"| {n} | {p.mass*1e3:.1f} | {merr*100:.3f} % | {cerr:.3f} | {ierr*100:.3f} % | {r.knife_motion_m*1e3:.3f} | {r.knife_rotation_deg:.3f} | {abs(r.ft_force_world[2]-w)/w*100:.4f} % |")
for q,ref in [((0,0,0,0,0,0),(-1.1843,-0.25614,0.0116)),((0,-np.pi/2,0,-np.pi/2,0,0),(0,-0.25614,1.4273))]:
    print("FK err mm", np.linalg.norm(ur10_fk(np.array(q))[:3,3]-ref)*1e3)
