"""phases layer of knifegrip: the episode, phase by phase, on one phase machine.

`machine` is the loop both halves share; phase 1 is `pivot_run.run_pivot` (its episode
`pivot_episode`, its phases `pivot_phases` and `pivot_turn`, its settings `pivot_settings`),
phase 2 `grasp_run.run_power_grasp` (its episode `grasp_episode` with its compiled tick
`grasp_kernels`, its phases `grasp_phases`, `seat` and `paper_route`, its settings
`grasp_settings`). Beside them: the settle check (`settle`), the disturbance test after the hold
(`disturbance`), the palm's trajectories (`poses`) and the tick observers' fan-out (`observers`).
It imports every layer below `knifegrip.report`.
"""
