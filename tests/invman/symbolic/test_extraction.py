from invman.pipeline import demos_path
from invman.symbolic.extraction import extract_operator
from invman.tasks.demos import load_demos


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


def test_pullcubes_committed_demos_give_the_pull_operator():
    from invman.tasks.config import load_task

    pullcube = load_task("pullcube")
    _, demos = load_demos(demos_path(pullcube))
    operator = extract_operator(demos, pullcube.predicates, "pull", 0.5, ["o", "from", "to"]).operator
    assert {str(a) for a in operator.pre} == {"at_pose(?o,?from)", "tcp_near(?o)", "gripper_open()"}
    assert {str(a) for a in operator.add} == {"at_pose(?o,?to)"}
    assert {str(a) for a in operator.delete} == {"at_pose(?o,?from)"}


def test_pickcubes_committed_demos_show_the_held_object():
    from invman.tasks.config import load_task

    pickcube = load_task("pickcube")
    _, demos = load_demos(demos_path(pickcube))
    operator = extract_operator(demos, pickcube.predicates, "lift_to", 0.5, ["o", "from", "to"]).operator
    assert {str(a) for a in operator.pre} == {"at_pose(?o,?from)", "tcp_near(?o)", "gripper_open()"}
    assert {str(a) for a in operator.add} == {"at_pose(?o,?to)", "holding(?o)"}
    assert {str(a) for a in operator.delete} == {"at_pose(?o,?from)", "gripper_open()"}
    from invman.pipeline import forward_operator, target_for

    literals = {str(t.literal) for t in target_for(pickcube, forward_operator(pickcube)).literals}
    assert {"at_pose(cube,src)", "not holding(cube)", "gripper_open()", "not at_pose(cube,goal)"} <= literals
