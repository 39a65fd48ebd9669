"""world layer of knifegrip: the simulated cell's description, no behaviour.

The UR10 (`ur10`), the Shadow Hand (`shadow_hand`) and the fingertip points it presses with
(`fingertip`), the robot's motors (`motors`), the contact settings (`contact`) and collision
filter (`collision`), the compiled scene with its board and free knife (`scene`), and the one
loop that sums MuJoCo's contacts on the knife (`contact_sums`). Planning and control both read
it; it imports only `knifegrip.geometry` and the base (`errors`, `jit`).
"""
