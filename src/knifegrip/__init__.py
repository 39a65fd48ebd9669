"""knifegrip: pick up a kitchen knife from a cutting board with a Shadow Hand on a UR10.

Implements Xue & Jia, "Gripping a Kitchen Knife on the Cutting Board", in MuJoCo.
The package is layered one way only::

    geometry -> planning -> mechanics -> control -> sim -> cli, report

and each layer imports only from the layers before it.
"""

__version__ = "0.1.0"
