"""control layer of knifegrip: the controllers and the only door from the simulation to them.

The sensing boundary (`sensing`: what a controller may know), the controller's private robot
model (`robot_model`), the arm's task-space law (`arm_controller`), the hybrid finger law of the
pinch (`finger_controller`), joint holds and moves (`joint_hold`, `joint_move`), the wrap's closer
(`wrap`), fingertips held in place (`tip_hold`), and the wiring of a compiled scene to them
(`wiring`). Controllers read `Reading`s and their private model only.
"""
