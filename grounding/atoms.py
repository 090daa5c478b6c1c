"""Ground every typed atom of a scene and score it: the point where grounding meets invman."""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from grounding.errors import GroundingError

if TYPE_CHECKING:  # numpy comes with them; parsing and writing atoms (invman plan) needs neither
    from grounding.predicates import SoftPredicate
    from grounding.scene import SceneGraph

_ATOM = re.compile(r"^\s*([A-Za-z_][\w-]*)\s*\(\s*([^()]*)\)\s*$")


def atom_str(name: str, args: tuple[str, ...]) -> str:
    """Write an atom as ``name(arg,arg)``."""
    return f"{name}({','.join(args)})"


def parse_atom(text: str) -> tuple[str, tuple[str, ...]]:
    """Parse ``name(arg,arg)`` into its name and arguments."""
    match = _ATOM.match(text)
    if not match:
        raise GroundingError(f"malformed atom {text!r}; write it as name(arg,arg) or name()")
    args = tuple(a.strip() for a in match.group(2).split(",") if a.strip())
    return match.group(1), args


@dataclass(frozen=True)
class ScoredAtom:
    """A ground atom with its soft score V_p and margin m_p at one state."""

    predicate: str
    args: tuple[str, ...]
    score: float
    margin: float

    @property
    def atom(self) -> str:
        """The atom written ``name(arg,arg)``."""
        return atom_str(self.predicate, self.args)


def ground_arguments(predicate: SoftPredicate, scene: SceneGraph) -> list[tuple[str, ...]]:
    """Every tuple of distinct scene objects whose types match the predicate's parameters."""
    return typed_arguments(predicate.param_types, scene)


def typed_arguments(types: tuple[str, ...], scene: SceneGraph) -> list[tuple[str, ...]]:
    """Every tuple of distinct scene objects of these types, in scene order."""
    pools = [[o.name for o in scene.of_type(t)] for t in types]
    return [args for args in itertools.product(*pools) if len(set(args)) == len(args)]


def ground_atoms(scene: SceneGraph, predicates: Mapping[str, SoftPredicate]) -> list[ScoredAtom]:
    """Score every ground atom of every predicate over the scene's typed objects."""
    from grounding.predicates import SceneArrays

    arrays = SceneArrays.from_scene(scene)
    atoms = []
    for predicate in predicates.values():
        for args in ground_arguments(predicate, scene):
            margin = float(predicate.margin(arrays, args))
            atoms.append(ScoredAtom(predicate.name, args, float(predicate.score(arrays, args)), margin))
    return atoms


def score_atom(scene: SceneGraph, predicates: Mapping[str, SoftPredicate], atom: str) -> ScoredAtom:
    """Score one atom written ``name(arg,arg)``; unknown names or a wrong arity raise."""
    name, args = parse_atom(atom)
    if name not in predicates:
        raise GroundingError(f"unknown predicate {name!r}; known are {sorted(predicates)}")
    predicate = predicates[name]
    from grounding.predicates import SceneArrays

    arrays = SceneArrays.from_scene(scene)
    margin = float(predicate.margin(arrays, args))
    return ScoredAtom(name, args, float(predicate.score(arrays, args)), margin)
