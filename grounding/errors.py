"""The one error type of the grounding layer (it imports nothing from invman)."""


class GroundingError(ValueError):
    """Bad scene, predicate name, arity or threshold; the message names the bad value."""
