"""Symbolic structures: atoms, literals, STRIPS operators, inverse targets (frozen, with pddl_str)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from grounding.atoms import parse_atom
from invman.errors import OperatorError


@dataclass(frozen=True, order=True)
class Atom:
    """A predicate applied to arguments: constants (``cube``) or variables (``?o``)."""

    predicate: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.predicate}({','.join(self.args)})"

    def pddl_str(self) -> str:
        """``(name a b)``."""
        return "(" + " ".join((self.predicate, *self.args)) + ")"

    @classmethod
    def parse(cls, text: str) -> Atom:
        """Parse ``name(a,b)``."""
        name, args = parse_atom(text)
        return cls(name, args)

    def substitute(self, mapping: Mapping[str, str]) -> Atom:
        """Replace arguments found in ``mapping``."""
        return Atom(self.predicate, tuple(mapping.get(a, a) for a in self.args))


@dataclass(frozen=True, order=True)
class Literal:
    """An atom or its negation, written ``name(a)`` or ``not name(a)``."""

    atom: Atom
    positive: bool = True

    def __str__(self) -> str:
        return str(self.atom) if self.positive else f"not {self.atom}"

    def pddl_str(self) -> str:
        """``(name a)`` or ``(not (name a))``."""
        return self.atom.pddl_str() if self.positive else f"(not {self.atom.pddl_str()})"

    @property
    def sign(self) -> int:
        """sigma_p of Eq. 3: +1 for an atom, -1 for its negation."""
        return 1 if self.positive else -1

    @classmethod
    def parse(cls, text: str) -> Literal:
        """Parse ``name(a,b)`` or ``not name(a,b)``."""
        text = text.strip()
        if text.startswith("not "):
            return cls(Atom.parse(text[4:]), positive=False)
        return cls(Atom.parse(text))


@dataclass(frozen=True)
class Operator:
    """A lifted STRIPS operator <Pre, Add, Del>, with optional negative preconditions."""

    name: str
    parameters: tuple[tuple[str, str], ...]  # (?var, type)
    pre: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]
    pre_negative: frozenset[Atom] = field(default_factory=frozenset)

    def pddl_str(self) -> str:
        """The operator as a PDDL ``:action`` block."""
        params = " ".join(f"{v} - {t}" for v, t in self.parameters)
        pre = [a.pddl_str() for a in sorted(self.pre)] + [f"(not {a.pddl_str()})" for a in sorted(self.pre_negative)]
        eff = [a.pddl_str() for a in sorted(self.add)] + [f"(not {a.pddl_str()})" for a in sorted(self.delete)]
        return (
            f"(:action {self.name}\n  :parameters ({params})\n"
            f"  :precondition (and {' '.join(pre)})\n  :effect (and {' '.join(eff)}))"
        )

    def strips_str(self) -> str:
        """The operator in the paper's STRIPS notation."""
        args = ", ".join(v for v, _ in self.parameters)

        def join(atoms: Iterable[Atom]) -> str:
            return " & ".join(str(a) for a in sorted(atoms)) or "(none)"

        return (
            f"{self.name.upper()}({args})\n  Pre: {join(self.pre)}\n  Add: {join(self.add)}\n  Del: {join(self.delete)}"
        )


@dataclass(frozen=True)
class TargetLiteral:
    """One term (p, sigma_p, c_p) of the inverse target: a ground literal and its scale."""

    literal: Literal
    scale: float

    def __str__(self) -> str:
        return str(self.literal)


@dataclass(frozen=True)
class InverseTarget:
    """I(o) = Pre u Del u not Add, ground; ``literals`` are unique and never contradict."""

    operator: str
    literals: tuple[TargetLiteral, ...]
    # the literals the forward skill deleted (Del): what the inverse must re-establish, not merely keep
    restores: tuple[Literal, ...] = ()
    # the literals this episode does not ask for (``inverse.episode_target``): a not-a whose atom a
    # already held before the forward skill ran, which the skill therefore did not add; empty for the
    # task's I(o)
    waived: tuple[Literal, ...] = ()

    def __post_init__(self) -> None:
        seen: dict[Atom, bool] = {}
        for term in self.literals:
            atom, positive = term.literal.atom, term.literal.positive
            if seen.get(atom, positive) != positive:
                raise OperatorError(
                    f"inverse target of {self.operator} contradicts itself: it asks for both {atom} and not {atom}"
                )
            seen[atom] = positive
        stray = [str(lit) for lit in self.waived if lit not in {t.literal for t in self.literals}]
        if stray:
            raise OperatorError(f"inverse target of {self.operator} waives {stray}, which are not among {self.strs()}")

    @property
    def required(self) -> tuple[TargetLiteral, ...]:
        """The terms an episode must meet: every literal of I(o) but the waived ones."""
        return tuple(t for t in self.literals if t.literal not in self.waived)

    def strs(self) -> list[str]:
        """Literals written ``name(a)`` / ``not name(a)``."""
        return [str(t) for t in self.literals]
