"""knifegrip: pick up a kitchen knife from a cutting board with a Shadow Hand on a UR10.

Implements Xue & Jia, "Gripping a Kitchen Knife on the Cutting Board", in MuJoCo.
The package is layered one way only::

    base (errors, jit, _kernels, mujoco_c) -> geometry -> world -> mechanics -> planning
        -> control -> record -> phases -> report -> scenario, episode, sweep, bench, cli

and each layer imports only from the layers before it (tests/test_layering.py).
"""

__version__ = "0.1.0"
