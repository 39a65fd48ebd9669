"""planning layer of knifegrip: what to do, decided from a model of the world, never its live data.

The pivot path and its timing (`pivot_path`, `timing`, `pivot_point`), the pinch search and the
hand's placement on the handle (`grasp_plan`, `placement`, `pivot_geometry`), the whole pinch
plan of phase 1 with its squeeze window, strength and cradle fallback (`pinch_plan`), and the
power grasp's palm goal (`power_grasp`). It imports `knifegrip.mechanics`, `knifegrip.world`,
`knifegrip.geometry` and the base.
"""
