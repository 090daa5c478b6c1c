"""Class 1, files: folders where files belong, unreadable or undecodable files, unwritable outputs."""

from __future__ import annotations

import os

import pytest

from tests.conftest import PDDL


@pytest.fixture
def undecodable(tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"task": "pushcube", "demos": [\xff\xfe]}')
    return path


def test_folders_where_files_belong(refused, tmp_path):
    refused(["extract", tmp_path, "--skill", "push"], "is a folder")
    refused(["emit", "--task", "pushcube", "--demos", tmp_path, "--out", tmp_path / "out"], "is a folder")
    refused(["plan", tmp_path, PDDL / "hanoi-3.pddl"], "is a folder")
    refused(["eval", "--task", "pushcube", "--method", "policy", "--seeds", "0:1", "--policy", tmp_path], "is a folder")
    refused(["run", "--task", "pushcube", "--seed", "0", "--policy", tmp_path], "is a folder")
    refused(["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "0:1", "--out", tmp_path], "is a folder")
    refused(["--domains", tmp_path, "ground", "--task", tmp_path / "missing", "--seed", "0"], "unknown task")


def test_undecodable_files(refused, tmp_path, undecodable):
    refused(["extract", undecodable, "--skill", "push"], "not UTF-8")
    bad_pddl = tmp_path / "domain.pddl"
    bad_pddl.write_bytes(b"(define (domain \xff))")
    refused(["plan", bad_pddl, PDDL / "hanoi-3.pddl"], "not UTF-8")
    refused(["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "0:1", "--config-overlay", undecodable])


def test_a_plan_file_with_undecodable_bytes(refused, tmp_path):
    command = "cmd:printf '(move \\377)\\n' > {plan}; true {domain} {problem}"
    refused(["plan", PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl", "--planner", command], "not UTF-8")


def test_outputs_that_cannot_be_written(refused, tmp_path, pushcube):
    existing = tmp_path / "a-file"
    existing.write_text("x")
    refused(["emit", "--task", "pushcube", "--out", existing], "is an existing file")
    refused(["train", "--task", "pushcube", "--steps", "6000", "--seed", "0", "--out", existing], "is an existing file")
    refused(["run", "--task", "pushcube", "--seed", "0", "--out", existing], "is an existing file")
    refused(["demos", "--task", "pushcube", "-n", "1", "--seed", "0", "--out", existing / "d.json"], "is a file")
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        refused(["emit", "--task", "pushcube", "--out", locked / "pddl"], "not writable")


def test_emit_writes_its_three_files_as_one_set(tmp_path, pushcube, monkeypatch):
    """A failure part-way leaves the old set whole: every file is staged before any is replaced."""
    from invman.cli import main

    out = tmp_path / "pddl"
    assert main(["emit", "--task", "pushcube", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    import invman.runtime.atomic

    real = invman.runtime.atomic._staged
    calls = []

    def fail_third(path, text):
        calls.append(path)
        if len(calls) == 3:
            raise OSError(28, "No space left on device", str(path))
        return real(path, text + "\n; changed")

    monkeypatch.setattr(invman.runtime.atomic, "_staged", fail_third)
    assert main(["emit", "--task", "pushcube", "--out", str(out), "--negations", "keep"]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_task_search_folder_that_is_not_a_folder(refused, tmp_path, monkeypatch):
    # skipped in silence, a mistyped --domains would hand over the shipped task of the same name
    refused(["--domains", tmp_path / "nosuch", "tasks"], "--domains")
    refused(["--domains", PDDL / "hanoi-3.pddl", "tasks"], "is a file")
    monkeypatch.setenv("INVMAN_DOMAINS", str(tmp_path / "gone"))
    refused(["tasks"], "$INVMAN_DOMAINS entry")


def test_an_output_that_is_an_input_of_the_same_call_is_refused(refused, tmp_path, pushcube):
    import shutil

    domain, problem = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    shutil.copy(pushcube.directory / "generated" / "domain.pddl", domain)
    shutil.copy(pushcube.directory / "generated" / "problem.pddl", problem)
    before = domain.read_text()
    refused(["plan", domain, problem, "--plan-file", domain], "would overwrite")
    link = tmp_path / "link.pddl"
    link.symlink_to(problem)
    refused(["plan", domain, problem, "--plan-file", link], "would overwrite")
    assert domain.read_text() == before and link.is_symlink()
    policy = pushcube.directory / "policy.zip"
    refused(["select", "--task", "pushcube", "--policies", policy, "--copy-to", policy], "lies in the task folder")


def test_an_output_through_a_link_writes_its_target_and_keeps_the_link(tmp_path):
    from invman.runtime.atomic import write_text

    target = tmp_path / "plans" / "plan.txt"
    target.parent.mkdir()
    target.write_text("old")
    link = tmp_path / "plan.txt"
    link.symlink_to(target)
    write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"


def test_a_handoff_pool_given_as_input_is_never_replaced(refused, tmp_path, pushcube):
    import torch

    from invman.residual.handoffs import cache_key

    pool = tmp_path / "handoffs.pt"
    key = {**cache_key(pushcube, "handoff"), "task": "pullcube"}
    torch.save({"key": key, "snapshots": [{"seed": 1, "state": {}, "pose_positions": {}, "waived": []}]}, pool)
    before = pool.read_bytes()
    policy = pushcube.directory / "policy.zip"
    refused(["select", "--task", "pushcube", "--policies", policy, "--handoffs", pool], "made for task 'pullcube'")
    assert pool.read_bytes() == before


def test_a_missing_handoff_pool_given_to_the_gym_id_is_named_not_made(tmp_path):
    import gymnasium as gym

    import invman.envs  # noqa: F401  (the ids)

    missing = tmp_path / "typo" / "handoffs.pt"
    with pytest.raises(gym.error.Error, match="does not exist"):
        gym.make("invman/PushCube-Residual-v0", handoffs=str(missing))
    assert not missing.parent.exists()


def test_a_formula_nested_past_any_domain_is_refused_in_one_line(refused, tmp_path):
    deep = "(and " * 10_000 + "(clear ?x)" + ")" * 10_000
    domain = tmp_path / "domain.pddl"
    domain.write_text(
        "(define (domain deep) (:requirements :strips) (:predicates (clear ?x))\n"
        f"  (:action a :parameters (?x) :precondition {deep} :effect (not (clear ?x))))\n"
    )
    problem = tmp_path / "problem.pddl"
    problem.write_text("(define (problem p) (:domain deep) (:objects o) (:init (clear o)) (:goal (not (clear o))))\n")
    refused(["plan", domain, problem], "nested deeper than")
