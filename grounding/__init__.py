"""Continuous world -> soft symbols: scene graphs, soft predicates, scored ground atoms.

The names below are imported on first use, so that what needs only the errors or the atom syntax
(``invman plan`` reads PDDL through ``invman.symbolic.structs``) does not load numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_WHERE = {
    "GroundingError": "grounding.errors",
    "ObjectState": "grounding.scene",
    "RobotState": "grounding.scene",
    "SceneGraph": "grounding.scene",
    "ScoredAtom": "grounding.atoms",
    "SoftPredicate": "grounding.predicates",
    "build_repertoire": "grounding.repertoire",
    "ground_atoms": "grounding.atoms",
}
__all__ = [
    "GroundingError",
    "ObjectState",
    "RobotState",
    "SceneGraph",
    "ScoredAtom",
    "SoftPredicate",
    "build_repertoire",
    "ground_atoms",
]

if TYPE_CHECKING:
    from grounding.atoms import ScoredAtom, ground_atoms
    from grounding.errors import GroundingError
    from grounding.predicates import SoftPredicate
    from grounding.repertoire import build_repertoire
    from grounding.scene import ObjectState, RobotState, SceneGraph


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'grounding' has no attribute {name!r}")
