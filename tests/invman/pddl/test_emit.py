import json
import re

import pytest
from pyperplan.pddl.parser import Parser

from invman.cli import main
from invman.errors import PddlError
from invman.pddl.negation import compile_negations
from invman.pddl.reader import read_task
from invman.planners.grounded import ground, simulate
from invman.tasks.config import load_task
from invman.tasks.search import available_tasks
from tests.conftest import PDDL

SHIPPED = available_tasks()


@pytest.mark.parametrize("task", SHIPPED)
def test_generated_files_regenerate_identically(tmp_path, task):
    config = load_task(task)
    assert main(["emit", "--task", task, "--out", str(tmp_path)]) == 0
    for name in ("domain.pddl", "problem.pddl", "bindings.json"):
        committed = (config.directory / "generated" / name).read_text()
        assert (tmp_path / name).read_text() == committed, (
            f"{name} differs: run invman emit --task {task} --out domains/{task}/generated"
        )


@pytest.mark.parametrize("task", SHIPPED)
def test_generated_files_parse_with_invman_and_pyperplan(task):
    config = load_task(task)
    directory = config.directory / "generated"
    primitives = config.primitives_pddl.read_text()
    actions = {*re.findall(r"\(:action (\S+)", primitives), config.forward_skill}
    parsed = read_task(directory / "domain.pddl", directory / "problem.pddl")
    assert {o.name for o in parsed.operators} == actions
    parser = Parser(str(directory / "domain.pddl"), str(directory / "problem.pddl"))
    domain = parser.parse_domain()
    problem = parser.parse_problem(domain)
    assert set(domain.actions) == actions
    assert {o.name.lower() for o in config.objects} <= set(problem.objects)
    bindings = json.loads((directory / "bindings.json").read_text())
    # every scene object and pose maps back (a PDDL keyword such as "goal" is renamed "goal_")
    scene = {entry["scene"] for entry in bindings["objects"].values()}
    assert {o.name for o in config.objects} | {p.name for p in config.poses} <= scene


def test_keep_negations_writes_native_negative_goal(tmp_path):
    assert main(["emit", "--task", "pushcube", "--out", str(tmp_path), "--negations", "keep"]) == 0
    text = (tmp_path / "problem.pddl").read_text()
    assert "(not (at_pose cube goal_))" in text and "not_at_pose" not in text


def test_negation_compilation_preserves_plans():
    task = read_task(PDDL / "blocksworld-domain.pddl", PDDL / "blocksworld-negative.pddl")
    compiled = compile_negations(task)
    assert not compiled.has_negations
    plan = ["(unstack a b)", "(put-down a)", "(unstack b c)", "(put-down b)", "(unstack c d)", "(put-down c)"]
    for t in (task, compiled):
        g = ground(t)
        assert g.satisfied(simulate(g, plan))
    assert not ground(compiled).satisfied(simulate(ground(compiled), plan[:4]))


def test_malformed_pddl_names_the_file():
    with pytest.raises(PddlError, match="malformed.pddl"):
        read_task(PDDL / "blocksworld-domain.pddl", PDDL / "malformed.pddl")
    with pytest.raises(PddlError, match="does not exist"):
        read_task(PDDL / "nope.pddl", PDDL / "malformed.pddl")


@pytest.mark.parametrize("planner", ["bfs", "pyperplan", "up:fast-downward"])
def test_every_planner_puts_pickcubes_held_cube_back_in_one_step(planner):
    from invman.planners.registry import get_planner

    directory = load_task("pickcube").directory / "generated"
    engine = get_planner(planner)
    if not engine.available():
        pytest.skip(f"{planner} is not installed")
    # put never targets the pose the cube is held at, so no planner can open the fingers in the air
    assert list(engine.solve(directory / "domain.pddl", directory / "problem.pddl").plan) == ["(put cube goal_ src)"]


@pytest.mark.parametrize("planner", ["bfs", "pyperplan", "up:fast-downward"])
def test_every_planner_takes_stackpyramids_top_cube_off_first(planner):
    from invman.planners.registry import get_planner

    directory = load_task("stackpyramid").directory / "generated"
    engine = get_planner(planner)
    if not engine.available():
        pytest.skip(f"{planner} is not installed")
    plan = list(engine.solve(directory / "domain.pddl", directory / "problem.pddl").plan)
    assert len(plan) == 4
    names = [step.strip("()").split()[:2] for step in plan]
    assert names.index(["lift_off_pair", "cubec"]) < names.index(["pick_beside", "cubea"])


def test_stackpyramid_in_the_wrong_order_is_rejected_by_every_validator():
    from invman.errors import PlannerError
    from invman.planners.base import validate_with_up
    from invman.planners.replay import replay

    directory = load_task("stackpyramid").directory / "generated"
    task = read_task(directory / "domain.pddl", directory / "problem.pddl")
    # cubeA first, while cubeC still rests on it: pick_beside needs clear(cubeA)
    wrong = [
        "(pick_beside cubea cubeb)",
        "(place cubea srca)",
        "(lift_off_pair cubec cubea cubeb)",
        "(place cubec srcc)",
    ]
    with pytest.raises(PlannerError, match="step 1 .*not applicable"):
        simulate(ground(task), wrong)
    with pytest.raises(PlannerError, match="fails validation"):
        validate_with_up(task, wrong)
    with pytest.raises(PlannerError, match=r"replay: step 1 \(pick_beside cubea cubeb\) needs .*clear cubea"):
        replay(task, wrong)
    right = [wrong[2], wrong[3], wrong[0], wrong[1]]
    assert ground(task).satisfied(simulate(ground(task), right))
    validate_with_up(task, right)
    replay(task, right)
    with pytest.raises(PlannerError, match="replay: the goal .* is not reached"):
        replay(task, right[:2])
    with pytest.raises(PlannerError, match="is no action of the task"):
        replay(task, ["(fly cubea)"])


def test_a_waived_literal_is_no_goal_of_the_episodes_problem(pushcube):
    from dataclasses import replace

    from invman.pddl.emit import inverse_task
    from invman.pipeline import forward_operator, target_for
    from invman.symbolic.structs import Literal
    from tests.conftest import make_scene

    extraction = forward_operator(pushcube)
    target = target_for(pushcube, extraction)
    waived = replace(target, waived=(Literal.parse("not at_pose(cube,goal)"),))
    goals = [
        {
            str(g)
            for g in inverse_task(
                "pushcube",
                pushcube.primitives_pddl,
                pushcube.predicates,
                extraction.operator,
                dict(extraction.binding),
                make_scene(),
                t,
                0.5,
            ).goal
        }
        for t in (target, waived)
    ]
    assert goals[0] - goals[1] == {"not at_pose(cube,goal)"}
