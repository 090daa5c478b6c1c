"""I(o) = Pre u Del u not Add, contradictions, and the fence/active split at a handoff."""

import pytest

from invman.errors import OperatorError
from invman.symbolic.inverse import inverse_target, split_handoff
from invman.symbolic.structs import Atom, InverseTarget, Literal, TargetLiteral
from tests.conftest import make_scene
from tests.invman.symbolic.test_extraction import paper_push


def test_inverse_target_is_pre_del_not_add(pushcube):
    extraction = paper_push(pushcube)
    target = inverse_target(extraction.operator, dict(extraction.binding), pushcube.predicates)
    assert sorted(target.strs()) == sorted(
        ["at_pose(cube,src)", "tcp_near(cube)", "gripper_open()", "not at_pose(cube,goal)"]
    )
    signs = {str(t.literal.atom): t.literal.sign for t in target.literals}
    assert signs["at_pose(cube,goal)"] == -1 and signs["at_pose(cube,src)"] == 1


def test_contradiction_is_a_clear_error():
    atom = Atom("at_pose", ("cube", "src"))
    with pytest.raises(OperatorError, match="both at_pose"):
        InverseTarget("x", (TargetLiteral(Literal(atom), 1.0), TargetLiteral(Literal(atom, False), 1.0)))


def test_handoff_split(pushcube):
    extraction = paper_push(pushcube)
    target = inverse_target(extraction.operator, dict(extraction.binding), pushcube.predicates)
    missed = make_scene(cube=(0.017, 0.0, 0.02))  # 17 mm off src, like the paper's prefix
    handoff = split_handoff(target, missed, pushcube.predicates, 0.5, pushcube.handoff.check)
    assert [str(x) for x in handoff.active] == ["at_pose(cube,src)"]
    assert handoff.valid  # within tau + eps of src
    far = make_scene(cube=(0.08, 0.0, 0.02))
    assert not split_handoff(target, far, pushcube.predicates, 0.5, pushcube.handoff.check).valid


def test_the_restored_placement_comes_from_the_at_pose_literal(pushcube):
    from invman.symbolic.inverse import restored_placement

    extraction = paper_push(pushcube)
    target = inverse_target(extraction.operator, dict(extraction.binding), pushcube.predicates)
    assert restored_placement(target) == ("cube", "src")
    without = InverseTarget("x", tuple(t for t in target.literals if t.literal.atom.predicate != "at_pose"))
    with pytest.raises(OperatorError, match="no at_pose"):
        restored_placement(without)


def test_an_add_atom_true_before_the_skill_is_waived_for_that_episode(pushcube):
    from invman.symbolic.inverse import episode_target

    extraction = paper_push(pushcube)
    target = inverse_target(extraction.operator, dict(extraction.binding), pushcube.predicates)
    # the goal region already covers the cube at the start: the push did not add at_pose(cube, goal)
    covered = make_scene(goal=(0.0, 0.0, 0.02))
    episode = episode_target(target, covered, pushcube.predicates)
    assert [str(lit) for lit in episode.waived] == ["not at_pose(cube,goal)"]
    assert "not at_pose(cube,goal)" not in [str(t) for t in episode.required]
    assert episode.strs() == target.strs()  # the literals stay (the observation keeps their terms)
    # a start where the atom is false waives nothing, and a positive literal is never waived
    assert episode_target(target, make_scene(), pushcube.predicates).waived == ()
    # the waived literal is no fence and no active literal, and fails no check, wherever the cube ends
    on_goal = make_scene(cube=(0.0, 0.0, 0.02), goal=(0.0, 0.0, 0.02))
    split = split_handoff(episode, on_goal, pushcube.predicates, 0.5, ("not at_pose(cube,goal)",))
    assert split.valid and "not at_pose(cube,goal)" not in [str(x) for x in (*split.fence, *split.active)]
    unwaived = split_handoff(target, on_goal, pushcube.predicates, 0.5)
    assert "not at_pose(cube,goal)" in [str(x) for x in unwaived.active]


def test_waiving_a_literal_outside_the_target_is_an_error(pushcube):
    extraction = paper_push(pushcube)
    target = inverse_target(extraction.operator, dict(extraction.binding), pushcube.predicates)
    with pytest.raises(OperatorError, match="waives"):
        InverseTarget(target.operator, target.literals, waived=(Literal(Atom("on", ("cube", "cube"))),))


def test_a_symmetric_literal_with_its_arguments_swapped_restates_the_first():
    from invman.symbolic.inverse import restatements

    def term(text):
        return TargetLiteral(Literal.parse(text), 0.02)

    target = InverseTarget(
        "x",
        (
            term("not next_to(a,b)"),
            term("on(c,a)"),
            term("not next_to(b,a)"),  # the same fact as the first
            term("on(a,c)"),  # on is not symmetric: a fact of its own
            term("next_to(a,c)"),
            term("not next_to(c,a)"),  # the other sign: not a restatement
            term("next_to(b,b)"),
        ),
    )
    assert restatements(target) == [False, False, True, False, False, False, False]
