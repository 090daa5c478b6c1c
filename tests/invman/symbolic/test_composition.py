"""The STRIPS composition of a skill sequence's operators."""

from __future__ import annotations

import pytest

from invman.errors import OperatorError
from invman.pipeline import forward_operator, target_for
from invman.symbolic.composition import compose
from invman.symbolic.extraction import Extraction
from invman.symbolic.structs import Atom, Operator
from invman.tasks.config import load_task


def _step(name, parameters, binding, pre=(), add=(), delete=()):
    def atoms(texts):
        return frozenset(Atom(p, tuple(args)) for p, *args in texts)

    operator = Operator(name, tuple(parameters), atoms(pre), atoms(add), atoms(delete))
    return Extraction(operator, (), binding, 0.5, 3)


def test_composition_follows_the_strips_formula_on_the_bound_objects():
    # step 1 moves a from p to q; step 2 (its own parameter names) moves a on from q to r
    first = _step(
        "one",
        [("?x", "block"), ("?f", "pose"), ("?t", "pose")],
        {"x": "a", "f": "p", "t": "q"},
        pre=[("at_pose", "?x", "?f"), ("gripper_open",)],
        add=[("at_pose", "?x", "?t")],
        delete=[("at_pose", "?x", "?f")],
    )
    second = _step(
        "two",
        [("?o", "block"), ("?from", "pose"), ("?to", "pose")],
        {"o": "a", "from": "q", "to": "r"},
        pre=[("at_pose", "?o", "?from"), ("clear", "?o")],
        add=[("at_pose", "?o", "?to")],
        delete=[("at_pose", "?o", "?from")],
    )
    composed = compose([first, second], "one_then_two")
    op = composed.operator
    assert op.parameters == (("?a", "block"), ("?p", "pose"), ("?q", "pose"), ("?r", "pose"))
    # Pre = Pre1 u (Pre2 \ Add1): at_pose(a, q) was made by step 1, so it is no precondition
    assert {str(a) for a in op.pre} == {"at_pose(?a,?p)", "gripper_open()", "clear(?a)"}
    # Add = (Add1 \ Del2) u Add2; Del = (Del1 \ Add2) u Del2
    assert {str(a) for a in op.add} == {"at_pose(?a,?r)"}
    assert {str(a) for a in op.delete} == {"at_pose(?a,?p)", "at_pose(?a,?q)"}
    assert composed.binding == {"a": "a", "p": "p", "q": "q", "r": "r"}
    assert [s.operator.name for s in composed.steps] == ["one", "two"]


def test_a_step_needing_what_an_earlier_step_deleted_is_refused_naming_it():
    first = _step("grab", [("?x", "block")], {"x": "a"}, pre=[("gripper_open",)], delete=[("gripper_open",)])
    second = _step("grab_again", [("?y", "block")], {"y": "b"}, pre=[("gripper_open",)])
    with pytest.raises(OperatorError, match=r"step 2 \(grab_again\) needs gripper_open\(\)"):
        compose([first, second], "grab_then_grab_again")


def test_stackpyramids_sequence_composes_its_two_committed_operators():
    config = load_task("stackpyramid")
    extraction = forward_operator(config)
    assert [s.operator.name for s in extraction.steps] == ["place_beside", "stack_on_pair"]
    op = extraction.operator
    assert op.name == config.forward_skill == "place_beside_then_stack_on_pair"
    assert {str(a) for a in op.add} == {
        "next_to(?cubeA,?cubeB)",
        "next_to(?cubeB,?cubeA)",
        "on(?cubeC,?cubeA)",
        "on(?cubeC,?cubeB)",
    }
    assert {str(a) for a in op.delete} == {
        "at_pose(?cubeA,?srcA)",
        "at_pose(?cubeC,?srcC)",
        "clear(?cubeA)",
        "clear(?cubeB)",
    }
    literals = {str(t.literal) for t in target_for(config, extraction).literals}
    # cubeB never moves: a fence; cubeA and cubeC are restored
    assert {"at_pose(cubeA,srcA)", "at_pose(cubeB,srcB)", "at_pose(cubeC,srcC)", "not on(cubeC,cubeA)"} <= literals


def test_stackcubes_operator_shows_the_stacking():
    config = load_task("stackcube")
    op = forward_operator(config).operator
    assert {str(a) for a in op.add} == {"on(?o,?base)"}
    assert {str(a) for a in op.delete} == {"at_pose(?o,?from)"}
    assert "at_pose(?base,?at)" in {str(a) for a in op.pre}
