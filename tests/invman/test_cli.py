import json

from invman.cli import main
from tests.conftest import PDDL


def test_plan_json_shape(capsys, pushcube):
    directory = pushcube.directory / "generated"
    assert (
        main(["plan", str(directory / "domain.pddl"), str(directory / "problem.pddl"), "--planner", "bfs", "--json"])
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"planner", "status", "plan", "unreachable", "time_s"}
    assert data["plan"] == ["(pick cube goal_)", "(place cube src)"]


def test_extract_json_shape(capsys, pushcube):
    assert main(["extract", str(pushcube.directory / "generated" / "demos.json"), "--skill", "push", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"name", "parameters", "pre", "add", "del", "evidence"}
    assert data["add"] == ["at_pose(?o,?to)"]


def test_user_errors_exit_2_with_one_line(capsys, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("not json")
    cases = [
        ["extract", str(bad), "--skill", "push"],
        ["ground", "--task", "nope", "--seed", "0"],
        ["plan", str(PDDL / "hanoi-domain.pddl"), str(PDDL / "hanoi-3.pddl"), "--planner", "nope"],
        ["plan", str(PDDL / "blocksworld-domain.pddl"), str(PDDL / "malformed.pddl")],
        ["demos", "--task", "pushcube", "-n", "0", "--seed", "0", "--out", str(tmp_path / "d.json")],
    ]
    for argv in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "error:" in err and "Traceback" not in err
    assert not (tmp_path / "d.json").exists()


def test_planners_lists_availability(capsys):
    assert main(["planners", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["planners"]
    assert {"bfs", "pyperplan", "up:fast-downward"} <= {r["name"] for r in rows}
