"""The base controller as a function of the observation; on the simulator, the residual is added to it."""

from __future__ import annotations

import numpy as np
import pytest

from invman.errors import ConfigError
from invman.residual.base_controller import (
    ARRIVE,
    AT_GOAL,
    LET_GO,
    PLACED,
    PLACED_SEVERAL,
    SETTLE,
    TRAVEL,
    ResidualActions,
    base_controller,
    composed,
    holding_action,
    restoring_action,
)
from invman.residual.env import ResidualEnv
from invman.residual.observation import ObservationLayout
from invman.residual.train import replay_buffer
from invman.sim.arm import finger_entry

GOAL_SCALE, TIME_LEFT, TOOL_SCALE = (
    ObservationLayout.GOAL_SCALE,
    ObservationLayout.time_left_at(1),
    ObservationLayout.TOOL_SCALE,
)


def _obs(tcp_minus_obj, width, obj, goal=(0.0, 0.0, 0.02), time_left=1.0):
    observation = np.zeros(10, dtype=np.float32)
    observation[:3] = np.asarray(tcp_minus_obj) / TOOL_SCALE
    observation[3] = width
    observation[TIME_LEFT] = time_left
    return {
        "observation": observation,
        "achieved_goal": (np.asarray(obj) / GOAL_SCALE).astype(np.float32),
        "desired_goal": (np.asarray(goal) / GOAL_SCALE).astype(np.float32),
    }


def test_the_phase_follows_from_the_observation():
    away = (0.02, 0.0, 0.02)  # the cube 2 cm from the goal in x
    # hand above the cube, open: descend onto it (down, fingers open)
    action = restoring_action(_obs((0.0, 0.0, 0.05), 1.0, away))
    assert action[2] < -0.9 and action[3] == 1.0
    # hand around the cube, still open: close without moving
    action = restoring_action(_obs((0.0, 0.0, 0.001), 1.0, away))
    np.testing.assert_allclose(action[:3], 0.0, atol=1e-6)
    assert action[3] == -1.0
    # holding it (fingers at the cube's 4 cm): carry it toward the goal (-x), fingers closed
    action = restoring_action(_obs((0.0, 0.0, 0.0), 0.5, away))
    assert action[0] < -0.5 and action[3] == -1.0
    # holding it at the goal: open without moving
    at_goal = (AT_GOAL / 2, 0.0, 0.02)
    action = restoring_action(_obs((0.0, 0.0, 0.0), 0.5, at_goal))
    assert action[3] == 1.0 and np.abs(action[:3]).max() < 1e-6
    # let go near the goal: back off upwards instead of grasping again
    placed = (PLACED / 2, 0.0, 0.02)
    action = restoring_action(_obs((0.0, 0.0, 0.0), 1.0, placed))
    assert action[2] > 0.9 and action[3] == 1.0
    # the same open hand with the cube beyond PLACED: grasp it again
    action = restoring_action(_obs((0.0, 0.0, 0.0), 1.0, (2 * PLACED, 0.0, 0.02)))
    assert action[3] == -1.0


def test_it_lets_go_when_the_budget_runs_out():
    away = (0.02, 0.0, 0.02)
    late = LET_GO / 2
    # still carrying the cube 2 cm short: open in place (rising while closed would lift and drop it)
    action = restoring_action(_obs((0.0, 0.0, 0.0), 0.5, away, time_left=late))
    assert action[3] == 1.0 and np.abs(action[:3]).max() < 1e-6
    # fingers open around it, far from the goal: back off upwards instead of grasping again
    action = restoring_action(_obs((0.0, 0.0, 0.0), 1.0, away, time_left=late))
    assert action[2] > 0.9 and action[3] == 1.0
    # hand above it: no new descent
    action = restoring_action(_obs((0.0, 0.0, 0.05), 1.0, away, time_left=late))
    assert action[2] >= 0.0 and action[3] == 1.0
    # the same states with time left: carry, grasp again, descend
    assert restoring_action(_obs((0.0, 0.0, 0.0), 0.5, away))[3] == -1.0
    assert restoring_action(_obs((0.0, 0.0, 0.0), 1.0, away))[3] == -1.0
    assert restoring_action(_obs((0.0, 0.0, 0.05), 1.0, away))[2] < -0.9


def test_the_hand_never_rises_with_its_fingers_shut():
    # unseen PickCube seed 897: the cube slipped 6.2 mm off the TCP in a closed grasp (past NEAR,
    # where the fingers close) 0.6 mm from its goal; the base backed off upwards with the fingers
    # still shut, lifted the cube and dropped it 28 mm away
    slipped = (0.005, 0.0011, 0.0037)
    assert np.linalg.norm(slipped) > 0.006
    placed = ((AT_GOAL + PLACED) / 2, 0.0, 0.02)
    for width in (0.6, 0.1):  # holding it, or shut on nothing
        for obj, time_left in ((placed, 1.0), ((0.02, 0.0, 0.02), LET_GO / 2)):
            action = restoring_action(_obs(slipped, width, obj, time_left=time_left))
            assert action[3] == 1.0 and np.abs(action[:3]).max() < 1e-6  # open in place first
    # the fingers open: back off upwards
    action = restoring_action(_obs(slipped, 0.8, placed))
    assert action[2] > 0.9 and action[3] == 1.0


def test_actions_stay_in_the_action_box():
    rng = np.random.default_rng(0)
    for _ in range(200):
        obs = _obs(rng.uniform(-0.2, 0.2, 3), rng.uniform(0, 1), rng.uniform(-0.1, 0.1, 3), time_left=rng.uniform())
        action = restoring_action(obs)
        assert action.shape == (4,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0)


def test_the_residual_is_added_to_the_base_and_clipped_where_the_base_closes_the_hand():
    act = composed("restore", 0.1, lambda _: np.array([1.0, -1.0, 0.5, 1.0]))
    carrying = _obs((0.0, 0.0, 0.0), 0.5, (0.02, 0.0, 0.02))  # fingers closed round the cube, 2 cm from its goal
    base = restoring_action(carrying)
    assert base[3] == -1.0
    np.testing.assert_allclose(act(carrying), np.clip(base + [0.1, -0.1, 0.05, 0.1], -1, 1), atol=1e-6)
    # above the cube with the fingers open, letting go, backing off: the base acts alone
    above = _obs((0.0, 0.0, 0.05), 1.0, (0.02, 0.0, 0.02))
    letting_go = _obs((0.0, 0.0, 0.0), 0.5, (AT_GOAL / 2, 0.0, 0.02))
    backing_off = _obs((0.0, 0.0, 0.0), 1.0, (AT_GOAL / 2, 0.0, 0.02))
    for obs in (above, letting_go, backing_off):
        assert restoring_action(obs)[3] == 1.0
        np.testing.assert_array_equal(act(obs), restoring_action(obs))
    assert composed("none", 1.0, lambda _: np.array([2.0, 0.0, 0.0, -3.0]))(above).tolist() == [1.0, 0.0, 0.0, -1.0]
    # with no base the scale is the TCP's reach; the gripper's absolute target is not narrowed by it
    reached = composed("none", 0.25, lambda _: np.array([1.0, -0.4, 0.2, 0.9]))(above)
    np.testing.assert_allclose(reached, [0.25, -0.1, 0.05, 0.9], atol=1e-6)


@pytest.mark.parametrize("width", [1.0, 0.74, 0.3])
def test_a_delta_gripper_moves_the_fingers_target_from_their_width_and_a_base_decides_as_before(width):
    above = _obs((0.0, 0.0, 0.05), width, (0.02, 0.0, 0.02))
    here = finger_entry(width * ObservationLayout.WIDTH_SCALE)
    for entry in (0.8, 0.0, -0.5):
        residual = np.array([1.0, -0.4, 0.2, entry])
        moved = composed("none", 0.25, lambda _, r=residual: r, "delta")(above)
        np.testing.assert_allclose(moved, [0.25, -0.1, 0.05, min(1.0, here + 0.25 * entry)], atol=1e-6)
    assert composed("none", 0.25, lambda _: np.array([1.0, -0.4, 0.2, 0.3]))(above)[3] == np.float32(0.3)
    carrying = _obs((0.0, 0.0, 0.0), 0.5, (0.02, 0.0, 0.02))
    residual = np.array([1.0, -0.4, 0.2, -0.7])
    for obs in (above, carrying):  # over a base the setting changes nothing
        np.testing.assert_array_equal(
            composed("restore", 0.1, lambda _: residual, "delta")(obs),
            composed("restore", 0.1, lambda _: residual)(obs),
        )


def test_the_finger_entry_of_a_width_is_maniskills_linear_map():
    assert finger_entry(0.08) == pytest.approx(1.0)  # fully open: both fingers at upper
    assert finger_entry(-0.02) == pytest.approx(-1.0)  # both at lower
    assert finger_entry(0.0591) == pytest.approx(0.582)  # StackCube seed 96's end: its entry was 0.58


def test_unknown_base_controller_is_refused():
    with pytest.raises(
        ConfigError, match=r"unknown base controller 'scripted'; valid are \['none', 'restore', 'restore_hold'\]"
    ):
        base_controller("scripted")


def test_a_wrists_turn_is_the_residuals_whole_wherever_the_base_acts():
    act = composed("restore", 0.1, lambda _: np.array([1.0, -1.0, 0.5, 1.0, -0.7]))
    carrying = _obs((0.0, 0.0, 0.0), 0.5, (0.02, 0.0, 0.02))
    above = _obs((0.0, 0.0, 0.05), 1.0, (0.02, 0.0, 0.02))
    np.testing.assert_allclose(act(carrying)[:4], np.clip(restoring_action(carrying) + [0.1, -0.1, 0.05, 0.1], -1, 1))
    np.testing.assert_array_equal(act(above)[:4], restoring_action(above))  # the base alone, open
    assert act(carrying)[4] == pytest.approx(-0.7) and act(above)[4] == pytest.approx(-0.7)  # unscaled, everywhere


def test_the_holding_base_keeps_the_object_at_its_goal_until_the_release_window():
    at_goal = _obs((0.0, 0.0, 0.0), 0.5, (AT_GOAL / 2, 0.0, 0.02))
    assert restoring_action(at_goal)[3] == 1.0  # restore lets go on arrival
    assert holding_action(at_goal)[3] == -1.0  # restore_hold keeps hold of it ...
    late = _obs((0.0, 0.0, 0.0), 0.5, (AT_GOAL / 2, 0.0, 0.02), time_left=LET_GO / 2)
    assert holding_action(late)[3] == 1.0  # ... until the release window
    carrying = _obs((0.0, 0.0, 0.0), 0.5, (0.02, 0.0, 0.02))
    np.testing.assert_array_equal(holding_action(carrying), restoring_action(carrying))


@pytest.mark.sim
def test_sac_acts_on_the_residual_and_relabels_through_the_env(pushcube, handoff_setup):
    from invman.residual.learner import ResidualSAC

    world, handoffs, target = handoff_setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    wrapped = ResidualActions(env, "restore", 0.1)
    obs, _ = wrapped.reset(options={"handoff": 0, "offset": [0.01, 0.0]})
    before = env.status()["distance_mm"]
    for _ in range(pushcube.residual.episode_steps):  # a zero residual: the base alone restores the cube
        obs, _, _, truncated, info = wrapped.step(np.zeros(4))
    assert truncated and info["success"] and info["distance_mm"] < min(2.0, before)
    model = ResidualSAC(
        "MultiInputPolicy", wrapped, seed=0, device="cpu", learning_starts=60, residual_scale=0.1, **replay_buffer(4)
    )
    model.learn(60)
    assert np.abs(model.replay_buffer.actions[:60]).max() < 1.0  # residuals stored, not the composed actions
    model.replay_buffer.sample(8)  # relabelled samples get their rewards from the env's compute_reward


def _two(tcp, width, objects, goals, time_left=1.0):
    """An observation of two restored objects, from world positions: as in the env, each object and
    its goal are given in that object's own frame (its goal pose at the episode's start)."""
    objects, goals = np.asarray(objects, dtype=np.float64), np.asarray(goals, dtype=np.float64)
    observation = np.zeros(ObservationLayout.literals_at(2), dtype=np.float32)
    observation[:6] = ((np.asarray(tcp) - objects) / TOOL_SCALE).reshape(-1)
    observation[ObservationLayout.width_at(2)] = width
    observation[ObservationLayout.time_left_at(2)] = time_left
    return {
        "observation": observation,
        "achieved_goal": ((objects - goals).reshape(-1) / GOAL_SCALE).astype(np.float32),
        "desired_goal": np.zeros(6, dtype=np.float32),
    }


GOALS = [(0.0, 0.0, 0.02), (0.1, 0.0, 0.02)]


def test_with_two_objects_it_goes_high_to_the_nearest_and_comes_down_over_it():
    # neither placed, the hand high over the second: go for the second, the nearer one
    action = restoring_action(_two((0.1, 0.0, 0.07), 1.0, [(0.02, 0.0, 0.02), (0.12, 0.0, 0.02)], GOALS))
    assert action[0] > 0 and action[3] == 1.0
    # 6 cm away from it in xy, 2 cm above the table: rise while travelling, no faster than TRAVEL
    action = restoring_action(_two((0.06, 0.0, 0.04), 1.0, [(0.02, 0.05, 0.02), (0.12, 0.0, 0.02)], GOALS))
    assert action[2] > 0.5 and action[0] == pytest.approx(TRAVEL)
    # over it: come down, slowly in the last centimetres; at its centre: close
    action = restoring_action(_two((0.12, 0.0, 0.03), 1.0, [(0.02, 0.05, 0.02), (0.12, 0.0, 0.02)], GOALS))
    assert action[2] == pytest.approx(-SETTLE) and action[3] == 1.0
    action = restoring_action(_two((0.12, 0.0, 0.022), 1.0, [(0.02, 0.05, 0.02), (0.12, 0.0, 0.02)], GOALS))
    assert action[3] == -1.0


def test_with_two_objects_it_carries_each_to_its_own_goal_and_rises_off_it_for_the_other():
    placed = [(PLACED_SEVERAL / 2, 0.0, 0.02), (0.12, 0.0, 0.02)]
    # the first placed, the open hand low over it: rise straight up before going for the second
    action = restoring_action(_two((0.0, 0.0, 0.02), 1.0, placed, GOALS))
    assert action[2] > 0.9 and abs(action[0]) < 1e-6 and action[3] == 1.0
    # high enough above it: go for the second
    action = restoring_action(_two((0.0, 0.0, 0.07), 1.0, placed, GOALS))
    assert action[0] > 0 and action[3] == 1.0
    # holding the second, 2 cm beyond its goal: carry it 2 cm back (-x), whatever lies between the frames
    action = restoring_action(_two((0.12, 0.0, 0.02), 0.5, placed, GOALS))
    assert action[0] == pytest.approx(-0.02 * 30.0) and action[3] == -1.0  # GAIN x 2 cm
    # fingers opening round a placed one: open in place (rising now would drag it); closed on nothing: open
    for width in (0.8, 0.1):
        action = restoring_action(_two((0.0, 0.0, 0.02), width, placed, GOALS))
        assert np.allclose(action[:3], 0.0) and action[3] == 1.0


def test_with_two_objects_it_goes_back_for_one_the_first_pass_left_beyond_placed():
    # both within PLACED_SEVERAL, the second beyond PLACED: the open hand over the first goes for it
    rough = [(PLACED / 2, 0.0, 0.02), (0.1 + (PLACED + PLACED_SEVERAL) / 2, 0.0, 0.02)]
    action = restoring_action(_two((0.0, 0.0, 0.07), 1.0, rough, GOALS))
    assert action[0] > 0 and action[3] == 1.0
    # both within PLACED: nothing left to do but rise off the nearer one
    placed = [(PLACED / 2, 0.0, 0.02), (0.1 + PLACED / 2, 0.0, 0.02)]
    action = restoring_action(_two((0.0, 0.0, 0.04), 1.0, placed, GOALS))
    assert action[2] > 0 and np.allclose(action[:2], 0.0)


def test_with_two_objects_the_hand_slows_as_it_arrives_over_one():
    # 1 cm from the second in xy, high over it: a target step no longer than that centimetre
    objects = [(0.02, 0.05, 0.02), (0.12, 0.0, 0.02)]
    action = restoring_action(_two((0.11, 0.0, 0.07), 1.0, objects, GOALS))
    assert float(np.linalg.norm(action[:2])) == pytest.approx(ARRIVE * 0.01) and action[0] > 0


def test_what_the_base_does_not_restore_is_named_with_its_handoff_count():
    from invman.residual.base_controller import left_to_the_residual

    class Handoffs:  # the env surface left_to_the_residual reads
        objects, poses = ["cubeA"], ["srcA"]
        handoffs = [0, 1, 2]
        literal_names = ["at_pose(cubeA,srcA)", "gripper_open()", "not next_to(cubeA,cubeB)"]
        active_mask = np.zeros(3, dtype=bool)

        def reset(self, options):
            index = options["handoff"]
            self.active_mask = np.array([True, index == 0, index > 0])

    env = Handoffs()
    assert left_to_the_residual("restore", env) == {"not next_to(cubeA,cubeB)": 2}
    assert left_to_the_residual("none", env) == {
        "at_pose(cubeA,srcA)": 3,
        "gripper_open()": 1,
        "not next_to(cubeA,cubeB)": 2,
    }


def test_with_two_objects_a_placed_neighbour_nearer_than_clear_does_not_keep_the_hand_off_the_other():
    # the first placed; the second 4.5 cm from it, its goal 2 cm on. The hand, 1.1 cm from the second
    # and 3.4 cm above both, is nearer to the second: it goes on to it rather than rising off the first
    # (rising there, at every descent, livelocked the hand until the budget ran out)
    objects, goals = [(0.0, 0.0, 0.02), (0.045, 0.0, 0.02)], [(0.0, 0.0, 0.02), (0.065, 0.0, 0.02)]
    action = restoring_action(_two((0.034, 0.0, 0.054), 1.0, objects, goals))
    assert action[0] > 0 and action[3] == 1.0
    # nearer to the placed one, as low: rise off it first, as before
    action = restoring_action(_two((0.01, 0.0, 0.054), 1.0, objects, goals))
    assert action[2] > 0 and np.allclose(action[:2], 0.0)
