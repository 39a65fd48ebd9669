"""The wrap closer of fingers 3-5 (paper III-A): stop on contact, then a position or force law."""

from types import SimpleNamespace

import numpy as np
import pytest

from knifegrip.control.wrap import WrapCloser, WrapJoint, WrapSettings


def _reading(t: float, q: float, force: float) -> SimpleNamespace:
    return SimpleNamespace(time=t, hand_q=np.array([q]), tactile_normal_force=np.array([force]))


def _closer(force_law: bool) -> WrapCloser:
    return WrapCloser({"rf": [WrapJoint(0, None, 1.5, (0,))]}, np.zeros(1), WrapSettings(force_law=force_law))


@pytest.mark.parametrize("force_law", [False, True])
def test_a_joint_closes_at_its_speed_and_stops_on_a_touch(force_law):
    closer, s = _closer(force_law), WrapSettings()
    closer.update(_reading(0.0, 0.0, 0.0))
    assert closer.update(_reading(0.1, 0.02, 0.0))[0] == pytest.approx(s.speed * 0.1)
    assert closer.update(_reading(0.2, 0.03, 1.0))[0] == pytest.approx(0.03 + s.squeeze / s.kp)
    assert closer.done and closer.stop_reason["rf"] == ["contact"]


def test_without_the_force_law_the_stopped_joint_keeps_its_target():
    closer = _closer(False)
    closer.update(_reading(0.0, 0.0, 1.0))
    held = closer.update(_reading(0.1, 0.0, 1.0))[0]
    assert closer.update(_reading(0.2, -0.05, 5.0))[0] == held


def test_the_force_law_backs_off_above_and_presses_below_its_force():
    closer, s = _closer(True), WrapSettings(force_law=True)
    start = closer.update(_reading(0.0, 0.0, 1.0))[0]
    backed = closer.update(_reading(0.1, 0.0, s.press_force + 2.0))[0]
    assert backed == pytest.approx(start - s.press_gain * 2.0 * 0.1)
    pressed = closer.update(_reading(0.2, 0.0, 0.0))[0]
    assert pressed == pytest.approx(backed + s.press_gain * s.press_force * 0.1)


def test_the_longest_close_is_the_slowest_fingers_travel_at_its_speed_with_each_joints_lag():
    s = WrapSettings(speed=0.5, stall=0.3)
    joints = {"rf": [WrapJoint(0, None, 1.0, (0,)), WrapJoint(1, 2, 0.7, (1,))], "lf": [WrapJoint(3, None, 2.0, (2,))]}
    closer = WrapCloser(joints, np.array([0.0, 0.2, 0.2, 0.0]), s)
    assert closer.longest_close() == pytest.approx(max((1.0 + 0.3 + 0.5 + 0.3) / 0.5, (2.0 + 0.3) / 0.5))
