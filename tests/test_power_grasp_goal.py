"""The palm's goal for the power grasp (`knifegrip.planning.power_grasp`): exact geometry."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from knifegrip.planning.power_grasp import aligned_palm_rotation, shortest_turn


@pytest.mark.parametrize("seed", range(5))
def test_goal_puts_the_palm_across_axis_on_the_handle_by_the_smallest_turn(seed):
    rng = np.random.default_rng(seed)
    palm, knife = Rotation.random(2, random_state=rng).as_matrix()
    goal = aligned_palm_rotation(palm, knife)
    np.testing.assert_allclose(goal.T @ goal, np.eye(3), atol=1e-12)
    assert np.linalg.det(goal) == pytest.approx(1.0)
    # the palm's x lies along the knife's x, in the sense nearer the palm's
    assert abs(goal[:, 0] @ knife[:, 0]) == pytest.approx(1.0, abs=1e-12)
    assert goal[:, 0] @ palm[:, 0] >= 0.0
    # the turn is the smallest: its angle is the angle between the two axes
    angle = Rotation.from_matrix(goal @ palm.T).magnitude()
    assert angle == pytest.approx(np.arccos(abs(palm[:, 0] @ knife[:, 0])), abs=1e-9)


def test_aligned_palm_is_its_own_goal():
    palm = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    knife = palm @ Rotation.from_rotvec([1.1, 0.0, 0.0]).as_matrix()  # same x, turned about it
    np.testing.assert_allclose(aligned_palm_rotation(palm, knife), palm, atol=1e-12)


def test_shortest_turn_keeps_the_common_normal():
    a, b = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.6, 0.8])
    R = shortest_turn(a, b)
    np.testing.assert_allclose(R @ a, b, atol=1e-12)
    n = np.cross(a, b) / np.linalg.norm(np.cross(a, b))
    np.testing.assert_allclose(R @ n, n, atol=1e-12)
