"""A skill sequence's operator: the STRIPS composition of its steps' extracted operators.

For two steps, Pre = Pre1 u (Pre2 \\ Add1), Add = (Add1 \\ Del2) u Add2, Del = (Del1 \\ Add2) u Del2;
longer sequences fold left. The steps' operators are composed ground, with each step's demo binding,
because two steps name the same scene object by different parameters (StackPyramid: cubeA is
``?o`` of the first step and ``?left`` of the second). The composition is lifted back with one
parameter per scene object, named after it, so a reader sees which object each parameter stands for.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from invman.errors import OperatorError
from invman.symbolic.extraction import Extraction
from invman.symbolic.structs import Atom, Operator


def _ground(atoms: frozenset[Atom], binding: Mapping[str, str]) -> frozenset[Atom]:
    return frozenset(atom.substitute({f"?{k}": v for k, v in binding.items()}) for atom in atoms)


def compose(steps: Sequence[Extraction], name: str) -> Extraction:
    """The composition of ``steps`` (in execution order) as one extraction named ``name``.

    A step that needs a literal an earlier step deleted and no step since re-added cannot run after
    them: an OperatorError names the step and the literal.
    """
    if not steps:
        raise OperatorError("a skill sequence needs at least one step")
    pre: frozenset[Atom] = frozenset()
    add: frozenset[Atom] = frozenset()
    delete: frozenset[Atom] = frozenset()
    types: dict[str, str] = {}
    for index, step in enumerate(steps):
        op, binding = step.operator, step.binding
        for variable, kind in op.parameters:
            obj = binding[variable.removeprefix("?")]
            if types.setdefault(obj, kind) != kind:
                raise OperatorError(
                    f"sequence step {index + 1} ({op.name}) binds {obj!r} as a {kind}, an earlier step as a {types[obj]}"
                )
        step_pre, step_add, step_del = (_ground(atoms, binding) for atoms in (op.pre, op.add, op.delete))
        broken = sorted((step_pre & delete) - add)
        if broken:
            raise OperatorError(
                f"sequence step {index + 1} ({op.name}) needs {broken[0]}, which an earlier step deleted and "
                "no step re-added: the sequence cannot run in this order"
            )
        pre = pre | (step_pre - add)
        add = (add - step_del) | step_add
        delete = (delete - step_add) | step_del
    variables = {obj: f"?{obj}" for obj in types}
    lifted = {obj: variable for obj, variable in variables.items()}

    def lift(atoms: frozenset[Atom]) -> frozenset[Atom]:
        return frozenset(atom.substitute(lifted) for atom in atoms)

    operator = Operator(
        name=name,
        parameters=tuple((variables[obj], kind) for obj, kind in types.items()),
        pre=lift(pre),
        add=lift(add),
        delete=lift(delete),
    )
    return Extraction(
        operator,
        evidence=(),
        binding={obj: obj for obj in types},
        theta=steps[0].theta,
        demos=min(step.demos for step in steps),
        steps=tuple(steps),
    )
