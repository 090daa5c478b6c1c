"""Operator -> inverse target I(o) = Pre u Del u not Add (Eq. 2), ground per episode; handoff -> fence and active sets."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

from grounding import SceneGraph, SoftPredicate
from grounding.predicates import SceneArrays
from grounding.repertoire import SYMMETRIC
from invman.errors import OperatorError
from invman.symbolic.structs import InverseTarget, Literal, Operator, TargetLiteral


def inverse_target(
    operator: Operator, binding: Mapping[str, str], predicates: Mapping[str, SoftPredicate]
) -> InverseTarget:
    """Ground I(o) with the demo binding (parameter name without '?' -> object)."""
    mapping = {f"?{k}": v for k, v in binding.items()}
    missing = [v for v, _ in operator.parameters if v not in mapping]
    if missing:
        raise OperatorError(f"binding {dict(binding)} leaves parameter(s) {missing} of {operator.name} unbound")
    literals: list[Literal] = []
    for atom in sorted(operator.pre | operator.delete):
        literals.append(Literal(atom.substitute(mapping), True))
    for atom in sorted(operator.add):
        literals.append(Literal(atom.substitute(mapping), False))
    unique = list(dict.fromkeys(literals))
    for lit in unique:
        if lit.atom.predicate not in predicates:
            raise OperatorError(f"literal {lit} uses unknown predicate; known are {sorted(predicates)}")
    terms = tuple(TargetLiteral(lit, predicates[lit.atom.predicate].scale) for lit in unique)
    restores = tuple(Literal(atom.substitute(mapping), True) for atom in sorted(operator.delete))
    return InverseTarget(operator.name, terms, restores)


def episode_target(target: InverseTarget, start: SceneGraph, predicates: Mapping[str, SoftPredicate]) -> InverseTarget:
    """I(o) for one episode: ``target`` with every not-a waived whose atom a held at ``start``.

    Eq. 2 negates Add because, in the demonstrations, the skill made those atoms true. Where one was
    already true before the skill ran (StackPyramid's next_to(cubeA, cubeB) when the scene put the
    two sources close), the skill did not add it, and undoing the skill does not take it away: the
    scene before the skill had it. Asking for not-a there would ask for more than the undo, often on
    only part of the restoring poses' discs. A waived literal stays in the observation and in the
    reports; it is no goal of the plan, no fence, no term of the reward and no part of success.
    """
    held = [
        s.literal
        for s in literal_status(target, start, predicates)
        if not s.literal.positive and s.margin < 0  # the margin of not-a is negative where a holds
    ]
    return replace(target, waived=tuple(held))


def restatements(target: InverseTarget) -> list[bool]:
    """Per literal of I(o), in order: whether it restates an earlier one, a symmetric predicate's
    literal of the same sign with its two arguments swapped (``not next_to(cubeB, cubeA)`` after
    ``not next_to(cubeA, cubeB)``). A restatement holds exactly when its original does; counted
    as a literal of its own, Eq. 4 would pay for one fact twice and a fence would cost double."""
    seen: set[Literal] = set()
    repeats = []
    for term in target.literals:
        literal = term.literal
        swapped = replace(literal, atom=replace(literal.atom, args=literal.atom.args[::-1]))
        repeats.append(literal.atom.predicate in SYMMETRIC and swapped in seen)
        seen.add(literal)
    return repeats


def restored_placements(target: InverseTarget) -> list[tuple[str, str]]:
    """The (object, pose) of every ``at_pose`` literal the inverse must re-establish, in I(o) order.

    Those the forward skill deleted (the objects it moved); a target that records no deletions (one
    built by hand) restores every positive ``at_pose`` literal. An ``at_pose`` literal the forward skill
    left true (StackCube's base cube) is a fence, not a placement to restore.
    """
    candidates = [
        t.literal
        for t in target.literals
        if t.literal.positive and t.literal.atom.predicate == "at_pose" and len(t.literal.atom.args) == 2
    ]
    moved = [lit for lit in candidates if lit in target.restores] if target.restores else candidates
    if not moved:
        raise OperatorError(
            f"I(o) of {target.operator} has no at_pose(object, pose) literal to restore; it is {target.strs()}"
        )
    return [(lit.atom.args[0], lit.atom.args[1]) for lit in moved]


def restored_placement(target: InverseTarget) -> tuple[str, str]:
    """The first of ``restored_placements``: where a single-object summary measures its distance."""
    return restored_placements(target)[0]


@dataclass(frozen=True)
class LiteralStatus:
    """One target literal at a state: its margin (signed so > 0 means satisfied) and score."""

    literal: Literal
    margin: float  # sigma_p * m_p
    score: float  # V of the literal: V_p, or 1 - V_p for a negation

    def to_dict(self) -> dict[str, float | bool]:
        """Return a JSON-ready dict."""
        return {"margin": round(self.margin, 6), "score": round(self.score, 4), "holds": self.margin > 0}


def literal_status(
    target: InverseTarget, state: SceneGraph, predicates: Mapping[str, SoftPredicate]
) -> list[LiteralStatus]:
    """Evaluate every literal of I(o) at ``state``."""
    arrays = SceneArrays.from_scene(state)
    statuses = []
    for term in target.literals:
        lit = term.literal
        predicate = predicates[lit.atom.predicate]
        margin = float(predicate.margin(arrays, lit.atom.args))
        score = float(predicate.score(arrays, lit.atom.args))
        statuses.append(LiteralStatus(lit, lit.sign * margin, score if lit.positive else 1.0 - score))
    return statuses


@dataclass(frozen=True)
class Handoff:
    """The fence set F (restored by the plan, to keep) and the active set A (left for RL)."""

    fence: tuple[Literal, ...]
    active: tuple[Literal, ...]
    valid: bool
    failed_checks: tuple[str, ...]
    statuses: tuple[LiteralStatus, ...]


def split_handoff(
    target: InverseTarget,
    state: SceneGraph,
    predicates: Mapping[str, SoftPredicate],
    theta: float,
    check: tuple[str, ...] = (),
) -> Handoff:
    """F = {p : V_p(s_h) >= theta}, A = I \\ F; valid when every checked literal is within eps_p.

    A checked literal passes when it holds or misses by less than its predicate's tolerance
    (sigma_p * m_p > -eps_p), so a coarse restoration counts and a grossly wrong one does not. The
    literals ``target`` waives are in neither set and pass every check.
    """
    statuses = literal_status(target, state, predicates)
    by_text = {str(s.literal): s for s in statuses}
    failed = []
    for text in check:
        literal = Literal.parse(text)
        if str(literal) not in by_text:
            raise OperatorError(f"handoff check {text!r} is not a literal of I(o) = {sorted(by_text)}")
        status = by_text[str(literal)]
        if literal not in target.waived and status.margin <= -predicates[literal.atom.predicate].tolerance:
            failed.append(str(literal))
    required = [s for s in statuses if s.literal not in target.waived]
    fence = tuple(s.literal for s in required if s.score >= theta)
    active = tuple(s.literal for s in required if s.score < theta)
    return Handoff(fence, active, not failed, tuple(failed), tuple(statuses))
