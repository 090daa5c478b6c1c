"""invman's own PDDL reader: the classic suite, the feature scan, errors that name the file."""

from __future__ import annotations

from pathlib import Path

import pytest

from invman.errors import PddlError
from invman.pddl.reader import FRAGMENT, UnsupportedFeatures, read_files, read_task
from invman.pddl.writer import plain_texts
from tests.conftest import FIXTURES

IPC = FIXTURES / "ipc"
FEATURES = FIXTURES / "features"


def _suite() -> list[tuple[Path, Path]]:
    return [(d / "domain.pddl", p) for d in sorted(IPC.iterdir()) if d.is_dir() for p in sorted(d.glob("task*.pddl"))]


@pytest.mark.parametrize(("domain", "problem"), _suite(), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_classic_problem_reads_and_round_trips(domain, problem, tmp_path):
    task, features = read_files(domain, problem)
    assert features <= FRAGMENT and task.operators and task.goal
    domain_text, problem_text = plain_texts(task)
    (tmp_path / "d.pddl").write_text(domain_text)
    (tmp_path / "p.pddl").write_text(problem_text)
    again = read_task(tmp_path / "d.pddl", tmp_path / "p.pddl")
    assert (again.operators, again.init, again.goal, again.objects) == (
        task.operators,
        task.init,
        task.goal,
        task.objects,
    )


@pytest.mark.parametrize(
    ("probe", "expected"),
    [
        ("equality", {"equality"}),
        ("conditional", {"conditional-effects", "universal-effects"}),
        ("costs", {"action-costs"}),
        ("sametype", set()),
    ],
)
def test_features_are_named(probe, expected):
    _, features = read_files(FEATURES / f"{probe}-domain.pddl", FEATURES / f"{probe}-problem.pddl")
    assert expected <= features
    if features - FRAGMENT:
        with pytest.raises(UnsupportedFeatures, match=sorted(features - FRAGMENT)[0]):
            read_task(FEATURES / f"{probe}-domain.pddl", FEATURES / f"{probe}-problem.pddl")


def test_either_types_empty_preconditions_and_same_names():
    zeno, features = read_files(IPC / "zenotravel" / "domain.pddl", IPC / "zenotravel" / "task01.pddl")
    assert "either-types" in features and ("at", ("(either person aircraft)", "city")) in zeno.predicates
    movie = read_task(IPC / "movie" / "domain.pddl", IPC / "movie" / "task01.pddl")
    reset = next(op for op in movie.operators if op.name == "reset-counter")
    assert not reset.pre and ":precondition (and)\n" in plain_texts(movie)[0]
    carts = read_task(FEATURES / "sametype-domain.pddl", FEATURES / "sametype-problem.pddl")
    assert ("cart", "cart") in carts.objects


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("(define (domain d) (:predicates (p))", "unclosed"),
        ("(define (domain d))) ", "unmatched"),
        ("(define (problem d))", r"expected \(domain NAME\)"),
        ("(define (domain d) (:action a :parameters (x) :effect (p)))", "must start with '?'"),
        ("(define (domain d) (:frobnicate))", "unknown section"),
    ],
)
def test_malformed_domains_name_the_file_and_the_fault(tmp_path, text, message):
    (tmp_path / "domain.pddl").write_text(text)
    (tmp_path / "problem.pddl").write_text("(define (problem p) (:domain d) (:init) (:goal (and)))")
    with pytest.raises(PddlError, match=message) as caught:
        read_task(tmp_path / "domain.pddl", tmp_path / "problem.pddl")
    assert "domain.pddl" in str(caught.value)
