import pytest

from invman.demos import Demo, load_demos, save_demos
from invman.errors import DemoError, OperatorError
from invman.extraction import extract_operator
from invman.inverse import inverse_target, split_handoff
from invman.pipeline import demos_path
from invman.structs import Atom, InverseTarget, Literal, Operator, TargetLiteral
from tests.conftest import make_scene


def paper_push(pushcube):
    _, demos = load_demos(demos_path(pushcube))
    return extract_operator(demos, pushcube.predicates, "push", 0.5, ["o", "from", "to"])


def test_three_pushcube_demos_give_the_papers_push(pushcube):
    extraction = paper_push(pushcube)
    op = extraction.operator
    assert extraction.demos == 3
    assert {str(a) for a in op.pre} == {"at_pose(?o,?from)", "tcp_near(?o)", "gripper_open()"}
    assert {str(a) for a in op.add} == {"at_pose(?o,?to)"}
    assert {str(a) for a in op.delete} == {"at_pose(?o,?from)"}
    assert extraction.binding == {"o": "cube", "from": "src", "to": "goal"}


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


def test_demo_file_errors(tmp_path):
    with pytest.raises(DemoError, match="does not exist"):
        load_demos(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(DemoError, match="not valid JSON"):
        load_demos(bad)
    bad.write_text('{"task": "pushcube", "demos": [{"skill": "push"}]}')
    with pytest.raises(DemoError, match=r"demos\[0\]"):
        load_demos(bad)


def test_demo_round_trip(tmp_path):
    demo = Demo("push", {"o": "cube"}, make_scene(), make_scene(cube=(0.2, 0, 0.02)), seed=1, success=True)
    save_demos(tmp_path / "d.json", "pushcube", [demo])
    assert load_demos(tmp_path / "d.json")[1] == [demo]


def test_operator_pddl_str():
    op = Operator("push", (("?o", "block"),), frozenset({Atom("tcp_near", ("?o",))}), frozenset(), frozenset())
    assert "(:action push" in op.pddl_str() and "(tcp_near ?o)" in op.pddl_str()
