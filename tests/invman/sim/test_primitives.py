"""Real ManiSkill PushCube-v1 on CPU: the scene adapter, the primitives, and the operators of pick/place."""

from __future__ import annotations

import numpy as np
import pytest

from invman.errors import ConfigError
from invman.pddl.reader import read_operators
from invman.sim.primitives import Primitives
from invman.sim.world import World
from invman.symbolic.extraction import extract_operator
from invman.tasks.demos import Demo

pytestmark = pytest.mark.sim
SEED = 5  # goal x = 0.266: beyond top-down reach, so the pitched-wrist path is exercised


@pytest.fixture(scope="module")
def world(pushcube):
    w = World(pushcube)
    yield w
    w.close()


def test_adapter_matches_env(world):
    scene = world.reset(SEED)
    u = world.unwrapped
    np.testing.assert_allclose(scene.get("cube").position, u.obj.pose.p[0].numpy(), atol=1e-7)
    np.testing.assert_allclose(scene.robot.tcp_position, u.agent.tcp.pose.p[0].numpy(), atol=1e-7)
    np.testing.assert_allclose(scene.get("goal").position[:2], u.goal_region.pose.p[0, :2].numpy(), atol=1e-7)
    np.testing.assert_allclose(scene.get("src").position, u.obj.pose.p[0].numpy(), atol=1e-7)
    assert scene.robot.gripper_width == pytest.approx(float(u.agent.robot.get_qpos()[0, -2:].sum()))


def test_push_pick_place_and_their_operators(world, pushcube):
    world.reset(SEED)
    primitives = Primitives(world)
    pushed = primitives.push("cube", "src", "goal")
    assert pushed.success and world.success(), pushed
    before_pick = world.scene()
    picked = primitives.pick("cube", "goal")
    assert picked.success, picked
    assert world.unwrapped.agent.is_grasping(world.unwrapped.obj).item()
    holding = world.scene()
    placed = primitives.place("cube", "src")
    assert placed.success, placed
    after_place = world.scene()
    assert np.linalg.norm((world.position("cube") - world.position("src"))[:2]) < 0.01

    schemas = read_operators(pushcube.primitives_pddl).operators
    schema = {op.name: op for op in schemas}
    demos = [
        Demo("pick", {"o": "cube", "p": "goal"}, before_pick, holding),
        Demo("place", {"o": "cube", "p": "src"}, holding, after_place),
    ]
    for name in ("pick", "place"):
        learned = extract_operator(demos, pushcube.predicates, name, 0.5).operator
        written = schema[name]
        assert learned.add <= written.add, name
        assert learned.delete == written.delete, name
        assert written.pre <= learned.pre, name
        assert written.add - learned.add <= learned.pre, name  # true before, kept true


def test_a_slide_goes_from_its_source_pose_toward_its_goal_pose():
    from invman.sim.primitives import _slide_direction

    # PushCube's goal lies on the cube's x line: exactly +x (float32 rounding across it is snapped away)
    np.testing.assert_array_equal(
        _slide_direction(np.array([0.0, 0.1, 0.02]), np.array([0.2, 0.1 + 1e-9, 0.02])), [1, 0]
    )
    np.testing.assert_array_equal(_slide_direction(np.array([0.0, 0.0, 0.02]), np.array([-0.2, 0.0, 0.02])), [-1, 0])
    # any other direction is followed as it is
    np.testing.assert_allclose(_slide_direction(np.zeros(3), np.array([0.1, 0.1, 0.0])), [2**-0.5, 2**-0.5])
    with pytest.raises(ConfigError, match="coincide"):
        _slide_direction(np.zeros(3), np.zeros(3))


def _moved_mm(world: World, name: str, before: np.ndarray) -> float:
    return float(np.linalg.norm(world.position(name) - before) * 1000)


def test_placing_beside_a_neighbour_leaves_it_where_it_stands():
    """StackCube's held-out seed 80 sets cubeA back on srcA 6.8 cm from cubeB, in line with the fingers
    as they grasped it: unturned, the opening fingers pushed cubeB off its place."""
    from invman.tasks.config import load_task

    world = World(load_task("stackcube"))
    try:
        world.reset(80)
        primitives = Primitives(world)
        assert primitives.stack("cubeA", "srcA", "cubeB", "srcB").success
        cube_b = world.position("cubeB").copy()
        assert primitives.unstack("cubeA", "cubeB").success
        placed = primitives.place("cubeA", "srcA")
        assert placed.success, placed
        assert _moved_mm(world, "cubeB", cube_b) < 2.0
    finally:
        world.close()


def test_lifting_a_cube_off_two_leaves_them_where_they_stand():
    """StackPyramid's held-out seed 35: descending onto cubeC at the free-space speed, the fingertips
    came down on cubeB's edge and the closing grasp dragged it along."""
    from invman.sim.forward import run_forward
    from invman.tasks.config import load_task

    config = load_task("stackpyramid")
    world = World(config)
    try:
        world.reset(35)
        primitives = Primitives(world)
        assert run_forward(primitives, config).success
        supports = {name: world.position(name).copy() for name in ("cubeA", "cubeB")}
        lifted = primitives.lift_off_pair("cubeC", "cubeA", "cubeB")
        assert lifted.success, lifted
        for name, before in supports.items():
            assert _moved_mm(world, name, before) < 2.0, name
    finally:
        world.close()
