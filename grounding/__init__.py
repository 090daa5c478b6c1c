"""Continuous world -> soft symbols: scene graphs, soft predicates, scored ground atoms."""

from grounding.atoms import ScoredAtom, ground_atoms
from grounding.errors import GroundingError
from grounding.predicates import SoftPredicate
from grounding.repertoire import build_repertoire
from grounding.scene import ObjectState, RobotState, SceneGraph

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
