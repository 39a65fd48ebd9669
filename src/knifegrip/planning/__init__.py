"""planning layer of knifegrip: what to do, decided from a model of the world, never its live data.

The pivot path and its timing (`pivot_path`, `timing`, `pivot_point`); the pinch: its continuous
design (`pinch_design`), the margins it leaves both phases (`pinch_margins`), the search that
maximises the smallest (`pinch_search`), the hand's placement on the handle and the kinematic
checks (`placement`, `pivot_geometry`, `grasp_plan` with the fixed pinch families); the squeeze
window of a pinch within the motors' strength (`pinch_window`); the whole pinch plan of phase 1
and its settings (`pinch_plan`, `pinch_settings`); and the power grasp's palm goal
(`power_grasp`). It imports `knifegrip.mechanics`, `knifegrip.world`, `knifegrip.geometry` and
the base.
"""
