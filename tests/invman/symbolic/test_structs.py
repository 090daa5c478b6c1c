"""Operators as plain data: their PDDL text."""

from invman.symbolic.structs import Atom, Operator


def test_operator_pddl_str():
    op = Operator("push", (("?o", "block"),), frozenset({Atom("tcp_near", ("?o",))}), frozenset(), frozenset())
    assert "(:action push" in op.pddl_str() and "(tcp_near ?o)" in op.pddl_str()
