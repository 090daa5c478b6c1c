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


def test_tasks_lists_the_shipped_and_the_users_folders(capsys, tmp_path, pushcube):
    import shutil

    shutil.copytree(pushcube.directory, tmp_path / "mypush", ignore=shutil.ignore_patterns("policy.zip"))
    assert main(["--domains", str(tmp_path), "tasks", "--json"]) == 0
    tasks = {t["name"]: t for t in json.loads(capsys.readouterr().out)["tasks"]}
    assert {"pushcube", "pullcube", "pickcube", "mypush"} <= set(tasks)
    assert tasks["pushcube"]["env_id"] == "PushCube-v1" and tasks["pushcube"]["objects"] == ["cube"]
    assert tasks["mypush"]["path"] == str(tmp_path / "mypush")
    assert main(["ground", "--task", "nosuch", "--seed", "0"]) == 2
    assert "found tasks" in capsys.readouterr().err


def test_settings_overlay(capsys, tmp_path):
    from invman.tasks.config import load_task
    from invman.tasks.overrides import setting_overlay

    config = load_task("pushcube", overlay=setting_overlay(["base=none", "residual.sac.gamma=0.9"]))
    assert config.residual.base == "none" and config.residual.sac.gamma == 0.9
    overlay = tmp_path / "short.toml"
    overlay.write_text("[residual]\ncritic_warmup = 20\n")
    argv = ["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "0:1", "--config-overlay", str(overlay)]
    assert main([*argv, "--set", "nosuch=1"]) == 2
    assert "unknown setting" in capsys.readouterr().err
    assert main([*argv, "--set", "episode_steps=0"]) == 2
    assert "episode_steps must be >= 1" in capsys.readouterr().err


def test_file_errors_are_one_line(capsys, tmp_path):
    undecodable = tmp_path / "demos.json"
    undecodable.write_bytes(b"\xff\xfe{")
    cases = [
        ["extract", str(tmp_path), "--skill", "push"],  # a folder where a file belongs
        ["extract", str(undecodable), "--skill", "push"],  # not UTF-8
        ["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "0:1", "--out", str(tmp_path)],
        ["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "²:5"],
        ["run", "--task", "pushcube", "--seed", "-1"],
        ["run", "--task", "pushcube", "--seed", "0", "--perturbation", "nan"],
        ["plan", str(PDDL / "hanoi-domain.pddl"), str(PDDL / "hanoi-3.pddl"), "--timeout", "inf"],
    ]
    for argv in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "error:" in err and "Traceback" not in err, (argv, err)


def test_a_closed_stdout_ends_quietly(pushcube, monkeypatch, capsys):
    """``invman extract --json | head``: the reader goes away; the command stops quietly."""
    import sys

    class ClosedPipe:
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

    demos = str(pushcube.directory / "generated" / "demos.json")
    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    assert main(["extract", demos, "--json"]) == 0
    assert "Traceback" not in capsys.readouterr().err


def test_plan_file_is_the_ipc_plan_format(capsys, tmp_path):
    plan_file = tmp_path / "plans" / "sas_plan"
    assert (
        main(["plan", str(PDDL / "hanoi-domain.pddl"), str(PDDL / "hanoi-3.pddl"), "--plan-file", str(plan_file)]) == 0
    )
    printed = [line.split(". ", 1)[1] for line in capsys.readouterr().out.splitlines() if ". (" in line]
    lines = plan_file.read_text().splitlines()
    assert lines[:-1] == printed and len(printed) == 7  # three discs: 2**3 - 1 moves
    assert lines[-1] == "; cost = 7 (unit cost)"
    # a folder where the plan file would go is refused before the search
    assert (
        main(["plan", str(PDDL / "hanoi-domain.pddl"), str(PDDL / "hanoi-3.pddl"), "--plan-file", str(tmp_path)]) == 2
    )
    assert "is a folder" in capsys.readouterr().err


def test_turncubes_generated_problem_names_the_turn_unreachable(capsys):
    from invman.tasks.config import load_task

    generated = load_task("turncube").directory / "generated"
    assert main(["plan", str(generated / "domain.pddl"), str(generated / "problem.pddl")]) == 0
    out = capsys.readouterr().out
    assert "(pick cube goal_)" in out and "(place cube src)" in out
    assert "unreachable (left for the residual learner): oriented(cube,src)" in out


def test_the_parser_builds_the_named_subcommand_alone_and_every_one_otherwise(capsys):
    from invman.cli.parser import SUBCOMMANDS, build_parser

    def built(argv):
        sub = next(a for a in build_parser(argv)._actions if a.dest == "command")
        return sorted(sub.choices)

    assert built(["plan", "d.pddl", "p.pddl"]) == ["plan"]
    assert built(["--domains", "plan", "tasks"]) == ["tasks"]  # the value of --domains is no command
    assert built(["--domains=extra", "eval"]) == ["eval"]
    for argv in (None, [], ["--help"], ["nope"], ["-x", "plan"]):
        assert built(argv) == sorted(SUBCOMMANDS), argv
    # what a call of one subcommand parses is the same with every one built
    argv = ["plan", "d.pddl", "p.pddl", "--planner", "pyperplan", "--timeout", "5"]
    assert vars(build_parser(argv).parse_args(argv)) == vars(build_parser().parse_args(argv))
    assert main(["bogus"]) == 2
    assert "invalid choice: 'bogus' (choose from 'ground'" in capsys.readouterr().err
