"""Demonstrations -> a lifted STRIPS operator, with the evidence for every literal (paper §Method)."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from grounding import SoftPredicate, ground_atoms
from invman.errors import DemoError
from invman.symbolic.structs import Atom, Operator
from invman.tasks.demos import Demo


@dataclass(frozen=True)
class AtomEvidence:
    """Mean and spread of one lifted atom's score at the demos' starts and ends, and the verdict."""

    atom: Atom
    start_mean: float
    start_std: float
    end_mean: float
    end_std: float
    role: str  # "pre", "add", "del", "pre+del" or "-"

    def to_dict(self) -> dict[str, object]:
        """Return a JSON-ready dict."""
        return {
            "atom": str(self.atom),
            "start_mean": round(self.start_mean, 4),
            "start_std": round(self.start_std, 4),
            "end_mean": round(self.end_mean, 4),
            "end_std": round(self.end_std, 4),
            "role": self.role,
        }


@dataclass(frozen=True)
class Extraction:
    """The extracted operator and the evidence that chose each literal."""

    operator: Operator
    evidence: tuple[AtomEvidence, ...]
    binding: Mapping[str, str]
    theta: float
    demos: int
    steps: tuple[Extraction, ...] = ()  # a sequence's: each step's own extraction (invman.symbolic.composition)

    def to_dict(self) -> dict[str, object]:
        """The ``invman extract --json`` shape."""
        op = self.operator
        return {
            "name": op.name,
            "parameters": [{"name": v, "type": t} for v, t in op.parameters],
            "binding": dict(self.binding),
            "pre": [str(a) for a in sorted(op.pre)],
            "add": [str(a) for a in sorted(op.add)],
            "del": [str(a) for a in sorted(op.delete)],
            "theta": self.theta,
            "demos": self.demos,
            "evidence": [e.to_dict() for e in self.evidence],
            **({"steps": [step.to_dict() for step in self.steps]} if self.steps else {}),
        }


def _parameter_types(demo: Demo) -> dict[str, str]:
    return {name: demo.start.get(obj).type for name, obj in demo.binding.items()}


def extract_operator(
    demos: Sequence[Demo],
    predicates: Mapping[str, SoftPredicate],
    skill: str,
    theta: float = 0.5,
    parameter_order: Sequence[str] | None = None,
) -> Extraction:
    """Score every atom at each demo's start and end, lift to the skill's parameters, choose Pre/Add/Del.

    Pre: mean start score >= theta. Add: start < theta <= end. Del: end < theta <= start. Atoms that
    mention objects outside the binding are not liftable and are left out of the operator.
    """
    chosen = [d for d in demos if d.skill == skill]
    if not chosen:
        raise DemoError(f"no demos of skill {skill!r}; the file has skills {sorted({d.skill for d in demos})}")
    start_scores: dict[Atom, list[float]] = defaultdict(list)
    end_scores: dict[Atom, list[float]] = defaultdict(list)
    for demo in chosen:
        lift = {obj: f"?{name}" for name, obj in demo.binding.items()}
        for scene, scores in ((demo.start, start_scores), (demo.end, end_scores)):
            for scored in ground_atoms(scene, predicates):
                if all(a in lift for a in scored.args):
                    scores[Atom(scored.predicate, tuple(lift[a] for a in scored.args))].append(scored.score)
    pre, add, delete, evidence = set(), set(), set(), []
    for atom in sorted(start_scores):
        starts, ends = np.asarray(start_scores[atom]), np.asarray(end_scores.get(atom, []))
        if len(starts) != len(chosen) or len(ends) != len(chosen):
            continue  # not grounded in every demo
        s_mean, e_mean = float(starts.mean()), float(ends.mean())
        roles = []
        if s_mean >= theta:
            pre.add(atom)
            roles.append("pre")
        if s_mean < theta <= e_mean:
            add.add(atom)
            roles.append("add")
        if e_mean < theta <= s_mean:
            delete.add(atom)
            roles.append("del")
        evidence.append(
            AtomEvidence(atom, s_mean, float(starts.std()), e_mean, float(ends.std()), "+".join(roles) or "-")
        )
    types = _parameter_types(chosen[0])
    order = list(parameter_order) if parameter_order else list(chosen[0].binding)
    operator = Operator(
        name=skill,
        parameters=tuple((f"?{n}", types[n]) for n in order),
        pre=frozenset(pre),
        add=frozenset(add),
        delete=frozenset(delete),
    )
    return Extraction(operator, tuple(evidence), dict(chosen[0].binding), theta, len(chosen))
