import math

import numpy as np
import pytest

from invman.errors import ConfigError
from invman.residual.reward import ResidualReward

# literals: at_pose(cube,src) [active], not at_pose(cube,goal) [fence], gripper_open() [fence]
SIGNS = np.array([1.0, -1.0, 1.0])
SCALES = np.array([0.02, 0.02, 0.02])
ACTIVE = np.array([True, False, False])


def reward(variant):
    return ResidualReward(variant, SIGNS, SCALES, ACTIVE)


def test_ours_by_hand():
    margins = np.array([-0.01, -0.1, 0.02])  # 2 cm off src; 20 cm outside the goal region; open
    assert reward("ours")(margins) == pytest.approx(math.tanh(-0.5))  # fences kept: no penalty
    violated = np.array([-0.01, 0.01, -0.01])  # pushed into the goal region, gripper closed
    expected = math.tanh(-0.5) + math.tanh(-0.5) + math.tanh(-0.5)
    assert reward("ours")(violated) == pytest.approx(expected)


def test_negated_literal_sign():
    inside_goal = np.array([0.0, 0.02, 0.02])  # at_pose(cube,goal) margin +0.02: the negation fails
    assert reward("ours")(inside_goal) == pytest.approx(math.tanh(-1.0))


def test_two_sided_pays_for_kept_fences_and_unbounded_is_linear():
    margins = np.array([-0.01, -0.1, 0.02])
    assert reward("two_sided")(margins) == pytest.approx(math.tanh(-0.5) + math.tanh(5.0) + math.tanh(1.0))
    far = np.array([-1.0, -0.1, 0.02])
    assert reward("unbounded")(far) == pytest.approx(-50.0)
    assert reward("ours")(far) == pytest.approx(math.tanh(-50.0))


def test_vectorised_over_states():
    batch = np.array([[-0.01, -0.1, 0.02], [0.01, -0.1, 0.02]])
    np.testing.assert_allclose(reward("ours")(batch), [math.tanh(-0.5), math.tanh(0.5)])


def test_unknown_variant():
    with pytest.raises(ConfigError, match="valid are"):
        ResidualReward("shaped", SIGNS, SCALES, ACTIVE)


def test_a_waived_literal_is_neither_paid_nor_penalised():
    counted = np.array([True, False, True])  # the episode waives not at_pose(cube,goal)
    inside_goal = np.array([-0.01, 0.02, 0.02])  # the negation fails, as it did at the start
    waived = ResidualReward("ours", SIGNS, SCALES, ACTIVE, counted)
    assert waived(inside_goal) == pytest.approx(math.tanh(-0.5))
    assert reward("ours")(inside_goal) == pytest.approx(math.tanh(-0.5) + math.tanh(-1.0))
    np.testing.assert_allclose(waived(np.stack([inside_goal] * 2)), [math.tanh(-0.5)] * 2)
