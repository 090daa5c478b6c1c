"""Every name a PDDL file uses is declared: a typo is refused, naming it and what would be valid."""

from __future__ import annotations

import pytest

from invman.cli import main
from invman.errors import PddlError
from invman.pddl.reader import parse_domain, parse_problem

DOMAIN = """(define (domain bw) (:requirements :strips :typing)
 (:types block)
 (:constants table - block)
 (:predicates (on ?x - block ?y - block) (clear ?x - block) (handempty) (holding ?x - block))
 (:action pick :parameters (?x - block ?y - block)
  :precondition (and (on ?x ?y) (clear ?x) (handempty))
  :effect (and (holding ?x) (clear ?y) (not (on ?x ?y)) (not (handempty))))
 (:action drop :parameters (?x - block) :precondition (holding ?x)
  :effect (and (on ?x table) (handempty) (not (holding ?x)))))"""

PROBLEM = """(define (problem p) (:domain bw) (:objects a b - block)
 (:init (on a b) (on b table) (clear a) (handempty))
 (:goal (and (on b a))))"""


def test_the_well_formed_files_read():
    task, _ = parse_problem(PROBLEM, parse_domain(DOMAIN))
    assert {name for name, _ in task.objects} == {"a", "b", "table"}


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (":strips", ":stirps", "unknown requirement ':stirps'; did you mean ':strips'?"),
        (
            "?y - block)",
            "?y - blok)",
            "argument 2 of predicate 'on' has type 'blok', which is not declared; did you mean 'block'?",
        ),
        ("(?x - block ?y - block)\n", "(?x - block ?y - blocks)\n", "parameter ?y has type 'blocks'"),
        (
            "(clear ?y) (not",
            "(clear ?z) (not",
            "action pick: effect (clear ?z) names '?z', which is not a parameter of the action or a constant; valid are [?x, ?y, table]",
        ),
        ("(and (on ?x ?y) (clear", "(and (on ?x) (clear", "precondition (on ?x) gives 'on' 1 argument(s); it takes 2"),
        (":precondition (holding ?x)", ":precondition (hold ?x)", "uses predicate 'hold', which is not declared"),
        ("(handempty) (holding", "(clear ?y - block) (holding", "predicate 'clear' is declared more than once"),
        (":action drop", ":action pick", "action 'pick' is declared more than once"),
        ("(?x - block) :pre", "(?x - block ?x - block) :pre", "action drop: parameter '?x' is declared more than once"),
        ("table - block", "table - plate", "constant 'table' has type 'plate'"),
    ],
)
def test_a_domain_with_an_undeclared_or_repeated_name_is_refused(old, new, message):
    assert old in DOMAIN
    with pytest.raises(PddlError) as error:
        parse_domain(DOMAIN.replace(old, new, 1))
    assert str(error.value).startswith("domain") and message in str(error.value)  # the file, then the fault


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "(on b a)",
            "(on b c)",
            "goal atom (on b c) names 'c', which is not a declared object or constant; valid are [a, b, table]",
        ),
        (
            "(on b a)",
            "(onn b a)",
            "goal atom (onn b a) uses predicate 'onn', which is not declared; did you mean 'on'?",
        ),
        ("(on b a)", "(on b a a)", "goal atom (on b a a) gives 'on' 3 argument(s); it takes 2"),
        ("(clear a)", "(clear d)", "initial atom (clear d) names 'd'"),
        ("a b - block", "a b - blok", "object 'a' has type 'blok', which is not declared"),
        ("a b - block", "a b - block a", "object 'a' is declared twice, as 'block' and as 'object'"),
        (
            "(:domain bw)",
            "(:domain bw) (:requirements :typng)",
            "unknown requirement ':typng'; did you mean ':typing'?",
        ),
    ],
)
def test_a_problem_with_an_undeclared_name_is_refused(old, new, message):
    assert old in PROBLEM
    with pytest.raises(PddlError) as error:
        parse_problem(PROBLEM.replace(old, new, 1), parse_domain(DOMAIN))
    assert str(error.value).startswith("problem: ") and message in str(error.value)


def test_a_variable_needs_no_space_before_it():
    # (clear?x) is the predicate clear over ?x, as Fast Downward reads it (IPC's zenotravel has one)
    domain = parse_domain(DOMAIN.replace("(clear ?x) (handempty)", "(clear?x) (handempty)"))
    assert domain == parse_domain(DOMAIN)


def test_invman_plan_refuses_a_typo_instead_of_leaving_it_unreachable(tmp_path, capsys):
    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_text(PROBLEM.replace("(on b a)", "(on b c)"))
    assert main(["plan", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl")]) == 2
    err = capsys.readouterr().err
    assert "names 'c', which is not a declared object or constant" in err and "unreachable" not in err
