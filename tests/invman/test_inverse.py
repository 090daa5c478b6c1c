"""I(o) = Pre u Del u not Add, contradictions, and the fence/active split at a handoff."""

import pytest

from invman.errors import OperatorError
from invman.inverse import inverse_target, split_handoff
from invman.structs import Atom, InverseTarget, Literal, TargetLiteral
from tests.conftest import make_scene
from tests.invman.test_extraction import paper_push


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
    from invman.inverse import restored_placement

    extraction = paper_push(pushcube)
    target = inverse_target(extraction.operator, dict(extraction.binding), pushcube.predicates)
    assert restored_placement(target) == ("cube", "src")
    without = InverseTarget("x", tuple(t for t in target.literals if t.literal.atom.predicate != "at_pose"))
    with pytest.raises(OperatorError, match="no at_pose"):
        restored_placement(without)
