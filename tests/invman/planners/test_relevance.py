"""The relevant part of a ground task: the same shortest plans, on random small STRIPS tasks too."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from invman.planners.bfs import breadth_first_search
from invman.planners.grounded import GroundAction, GroundTask, simulate
from invman.planners.relevance import relevant_part
from invman.symbolic.structs import Atom

FACTS = [Atom("p", (str(i),)) for i in range(7)]
subsets = st.frozensets(st.sampled_from(FACTS), max_size=3)


@st.composite
def tasks(draw: st.DrawFn) -> GroundTask:
    actions = []
    for index in range(draw(st.integers(1, 7))):
        pre, absent, add, delete = draw(subsets), draw(subsets), draw(subsets), draw(subsets)
        actions.append(GroundAction(f"(a{index})", pre, absent - pre, add, delete))
    goal_positive = draw(st.frozensets(st.sampled_from(FACTS), min_size=1, max_size=3))
    goal_negative = draw(subsets) - goal_positive
    return GroundTask(draw(subsets), goal_positive, goal_negative, tuple(actions))


@settings(max_examples=400, deadline=None)
@given(tasks())
def test_pruning_keeps_every_shortest_plan_length_and_the_plan_holds_on_the_full_task(task):
    full = breadth_first_search(task)
    pruned = breadth_first_search(relevant_part(task))
    assert (full is None) == (pruned is None)
    if pruned is not None:
        assert len(pruned) == len(full)
        assert task.satisfied(simulate(task, pruned))


@settings(max_examples=200, deadline=None)
@given(tasks())
def test_no_goal_literal_is_removed_unless_it_is_decided_for_good(task):
    pruned = relevant_part(task)
    deleted = {atom for action in task.actions for atom in action.delete}
    added = {atom for action in task.actions for atom in action.add}
    always = {atom for atom in task.init if atom not in deleted}
    for atom in task.goal_positive - pruned.goal_positive:
        assert atom in always
    for atom in task.goal_negative - pruned.goal_negative:
        assert atom not in task.init and atom not in added


def _blocks_with_a_lamp() -> GroundTask:
    """Two cubes to stack and a lamp the goal does not care about, toggled by its own actions."""
    a, b, lamp = Atom("on", ("a", "b")), Atom("clear", ("b",)), Atom("lit", ("lamp",))
    table = Atom("table", ())  # always true: no action deletes it
    return GroundTask(
        init=frozenset({b, table}),
        goal_positive=frozenset({a}),
        goal_negative=frozenset(),
        actions=(
            GroundAction("(stack a b)", frozenset({b, table}), frozenset(), frozenset({a}), frozenset({b})),
            GroundAction("(switch_off)", frozenset({lamp}), frozenset(), frozenset(), frozenset({lamp})),
            GroundAction("(switch_on)", frozenset(), frozenset({lamp}), frozenset({lamp}), frozenset()),
        ),
    )


def test_the_lamp_and_the_static_table_leave_the_task():
    pruned = relevant_part(_blocks_with_a_lamp())
    assert [action.name for action in pruned.actions] == ["(stack a b)"]
    assert pruned.actions[0].pre == frozenset({Atom("clear", ("b",))})
    assert pruned.init == frozenset({Atom("clear", ("b",))})


def test_an_action_that_takes_a_resource_and_gives_it_back_changes_only_what_it_really_changes():
    """As rovers' communicate_* with channel_free: deleting and adding the same fact, and adding a
    precondition, change nothing; what is left (a report no goal wants) is irrelevant."""
    at, free, sent, goal = Atom("at", ("w",)), Atom("free", ()), Atom("sent", ()), Atom("done", ())
    task = GroundTask(
        init=frozenset({at, free}),
        goal_positive=frozenset({goal}),
        goal_negative=frozenset(),
        actions=(
            GroundAction("(finish)", frozenset({at, free}), frozenset(), frozenset({goal}), frozenset()),
            GroundAction("(go)", frozenset({free}), frozenset(), frozenset(), frozenset({at})),
            GroundAction(
                "(report)", frozenset({at, free}), frozenset(), frozenset({sent, free, at}), frozenset({free})
            ),
        ),
    )
    pruned = relevant_part(task)
    assert [action.name for action in pruned.actions] == ["(finish)", "(go)"]
    assert breadth_first_search(pruned) == breadth_first_search(task) == ["(finish)"]


def test_bfs_reports_its_expansions():
    stats: dict[str, int] = {}
    assert breadth_first_search(relevant_part(_blocks_with_a_lamp()), stats=stats) == ["(stack a b)"]
    assert stats == {"expanded": 1, "generated": 1}


SHIPPED_PLANS = {
    "pushcube": ["(pick cube goal_)", "(place cube src)"],
    "pullcube": ["(pick cube goal_)", "(place cube src)"],
    "pickcube": ["(put cube goal_ src)"],
    "turncube": ["(pick cube goal_)", "(place cube src)"],
    "stackcube": ["(unstack cubea cubeb)", "(place cubea srca)"],
    "stackpyramid": [
        "(lift_off_pair cubec cubea cubeb)",
        "(place cubec srcc)",
        "(pick_beside cubea cubeb)",
        "(place cubea srca)",
    ],
}


def test_the_shipped_inverse_plans_are_the_same_step_for_step():
    from invman.planners.registry import get_planner
    from invman.tasks.search import SHIPPED_DOMAINS

    for task, expected in SHIPPED_PLANS.items():
        generated = SHIPPED_DOMAINS / task / "generated"
        result = get_planner("bfs").solve(generated / "domain.pddl", generated / "problem.pddl")
        assert list(result.plan) == expected, task
