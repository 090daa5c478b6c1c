"""PDDL: the planning task as data, negation compilation, and files written and read through unified-planning."""
