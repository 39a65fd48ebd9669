"""mechanics layer of knifegrip: the statics and dynamics of the pinch and the knife (paper II-C-II-E).

Desired contact forces of eq. (3) (`contact_forces`, solved in closed form by `contact_solve`),
the squeeze window along a pivot (`squeeze_lines`, `creep`, `squeeze_window`), re-timing
(`retiming`), the hand's reduced dynamics (`hand_dynamics`) and its statics, how hard the
motors can press (`pinch_strength`). It reads a planned path through the `PivotMotion` protocol
and imports only `knifegrip.world`, `knifegrip.geometry` and the base.
"""
