"""The PDDL features by name: those invman's reader turns into a task, and those only other planners take.

A module of its own, with nothing to import, because every planner class names what it takes when
it is defined; the reader that needs the grammar is imported where files are read.
"""

# the features invman's reader turns into a PlanningTask; the rest are named in UnsupportedFeatures
FRAGMENT = frozenset({"strips", "typing", "negative-preconditions", "equality", "either-types", "constants"})
BEYOND = frozenset(
    {
        "disjunctive-preconditions",
        "existential-preconditions",
        "universal-preconditions",
        "conditional-effects",
        "universal-effects",
        "action-costs",
        "numeric-fluents",
        "durative-actions",
        "derived-predicates",
    }
)
