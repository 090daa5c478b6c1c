"""Predicate parameters fitted from demonstrations (``invman fit``): thresholds, temperatures, scales
and handoff tolerances, each with the evidence that placed it.

Where the labels come from. A threshold separates states where a predicate holds from states where it
does not, so fitting needs examples of both, and the demos carry no truth values of their own. Two
sources give them without a number from the user:

- **the primitives' schemas** (``primitives.pddl``, the user's symbolic knowledge of the primitives):
  in a primitive's demo its preconditions hold at the start, its add effects hold at the end and its
  delete effects do not;
- **the forward skill's changes**, for contact relations: where every bound of a ground atom either
  separates the demos' starts from their ends (no overlap) or stays at contact (within the slack of 0)
  in both, and the separating bounds agree on which side holds, that side's states hold the atom and
  the others do not. Where a bound is unclear (an opening width that stayed put, a distance that is
  not at contact), the atom gets no label: a conjunction cannot be read from one bound.

at_pose's tau is the success tolerance, a requirement the user states; only its temperature, scale and
tolerance are fitted.

How a threshold is placed. Bound by bound, greedily: of the bounds some remaining negative lies
beyond, the one with the widest gap between the positives' edge and the next state beyond it (any
state, labelled or not: ``_first_gap``) is set at that gap's middle, but no further than ``slack``
beyond the positives (the demos say nothing of where in a wide gap the predicate stops holding; the
middle of a gap many objects wide calls a cube "on" another beside it), and the negatives it excludes
are explained; a bound no remaining negative lies beyond is one-sided and set ``slack`` (half the
smallest object) beyond the positives, and a reach bound (tcp_near, ``repertoire.Bound``) as far again
beyond every distance the demos show as those distances spread: three demos sample the workspace, not
its edge. A negative no bound excludes is an overlap, and the fit stops there.

The common parameters follow from ``g``, the smallest |margin| of a labelled example once the
thresholds are set (how close the demos come to the boundary): the temperature scores the closest
example of each side at CONFIDENCE, the reward scale c_p is 2g (Eq. 3 saturates past the demos' own
separation) and the handoff tolerance eps_p is g (a miss smaller than the closest example's distance
to the boundary is within the demos' own spread).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from grounding.atoms import atom_str, typed_arguments
from grounding.predicates import SceneArrays
from grounding.repertoire import BOUNDS, COMMON_PARAMS, FITTED_AS, REPERTOIRE, REQUIREMENTS, Bound, build_repertoire
from grounding.scene import POSE_TYPE
from invman.errors import InvmanError
from invman.symbolic.structs import Operator
from invman.tasks.demos import Demo

FIT_MIN_EXAMPLES = 3  # examples on the holding side of each predicate, at least: one demo per seed of 3
CONFIDENCE = 0.99  # the soft score of the closest labelled example of each side
RESOLUTION = 0.1  # of the scene's length scale (slack_of): the smallest change a forward skill's demos show


class FitError(InvmanError):
    """The demos cannot fit a predicate: too few examples, or positives and negatives overlap."""


@dataclass(frozen=True)
class Example:
    """One ground atom at one demo state: its bounds' quantities and, where known, whether it holds."""

    atom: str
    demo: int
    phase: str  # "start" or "end"
    features: Mapping[str, float]
    label: bool | None = None
    source: str = ""  # which demo and rule gave the label

    def where(self) -> str:
        return f"{self.atom} at the {self.phase} of demo {self.demo}"


@dataclass(frozen=True)
class ParameterFit:
    """One fitted number and what placed it."""

    parameter: str
    value: float
    rule: str  # "separated", "separated (slack)", "one-sided", "one-sided (reach)", "requirement", "from margins", "as on"
    positive_edge: float | None = None
    negative_edge: float | None = None

    def evidence(self) -> str:
        """The line ``invman fit`` prints for it."""
        if self.rule == "separated":
            return (
                f"past {self.positive_edge:.4f} (positives' edge), halfway to the next state "
                f"(nearest negative {self.negative_edge:.4f})"
            )
        if self.rule == "separated (slack)":
            return (
                f"past {self.positive_edge:.4f} (positives' edge) by the slack (half the smallest object): the next "
                f"state is farther (nearest negative {self.negative_edge:.4f})"
            )
        if self.rule == "one-sided (reach)":
            return f"no negative: the farthest seen ({self.positive_edge:.4f}) plus the spread of those seen"
        if self.rule == "one-sided":
            return f"no negative beyond {self.positive_edge:.4f}: set the slack (half the smallest object) beyond it"
        return self.rule


@dataclass(frozen=True)
class PredicateFit:
    """A predicate's fitted table, its evidence, and how many examples of each side it saw."""

    name: str
    parameters: tuple[ParameterFit, ...]
    positives: int
    negatives: int
    closest_margin: float
    sources: Mapping[str, int] = field(default_factory=dict)

    def table(self) -> dict[str, float]:
        """The ``[predicates.NAME]`` table it writes (requirements left to the task)."""
        return {p.parameter: p.value for p in self.parameters if p.rule != "requirement"}


def slack_of(demos: Sequence[Demo]) -> float:
    """The scene's own length scale: half the smallest extent of any physical object."""
    extents = [min(o.size) / 2 for demo in demos for o in demo.start.objects if o.type != POSE_TYPE and min(o.size) > 0]
    if not extents:
        raise FitError("the demos' scenes have no object with a size; a fit needs the objects' extents")
    return min(extents)


def schema_labels(
    demos: Sequence[Demo], schemas: Mapping[str, Operator]
) -> dict[tuple[int, str, str], tuple[bool, str]]:
    """Truth values the primitives' schemas give their own demos: (demo, phase, atom) -> (holds, why).

    A primitive that did not succeed labels nothing, and at_pose is left out: its threshold is the
    user's, and a primitive recorded from a reset need not start where its schema's poses say.
    """
    labels: dict[tuple[int, str, str], tuple[bool, str]] = {}
    for index, demo in enumerate(demos):
        schema = schemas.get(demo.skill)
        if schema is None or demo.success is False:
            continue
        binding = {f"?{name}": obj for name, obj in demo.binding.items()}
        why = f"{demo.skill}'s schema"
        for atoms, phase, holds in (
            (schema.pre, "start", True),
            (schema.pre_negative, "start", False),
            (schema.add, "end", True),
            (schema.delete, "end", False),
        ):
            for atom in atoms:
                if atom.predicate in REQUIREMENTS:
                    continue
                ground = atom.substitute(binding)
                labels[(index, phase, atom_str(ground.predicate, ground.args))] = (holds, why)
    return labels


def change_labels(
    examples: Sequence[Example],
    demos: Sequence[Demo],
    bounds: Mapping[str, Bound],
    forward: Iterable[str],
    slack: float,
) -> dict[tuple[int, str, str], tuple[bool, str]]:
    """Truth values the forward skills' changes give a contact predicate's atoms (module docstring)."""
    forward = set(forward)
    if any(b.reach or not b.contact for b in bounds.values()):
        return {}  # an opening width's change says nothing on its own (a band of two bounds may hold on neither side)
    by_atom: dict[tuple[str, str], dict[str, list[Example]]] = defaultdict(lambda: {"start": [], "end": []})
    for example in examples:
        skill = demos[example.demo].skill
        if skill in forward:
            by_atom[(skill, example.atom)][example.phase].append(example)
    labels: dict[tuple[int, str, str], tuple[bool, str]] = {}
    for (skill, atom), phases in by_atom.items():
        starts, ends = phases["start"], phases["end"]
        if not starts or not ends:
            continue
        sides = set()
        unclear = False
        for name, bound in bounds.items():
            s = np.array([e.features[name] for e in starts])
            e = np.array([x.features[name] for x in ends])
            if max(s.max(), e.max()) <= slack:
                continue  # at contact before and after: passes in both
            resolution = slack * RESOLUTION  # a smaller change is no change: simulation noise, not an effect
            if e.max() + resolution < s.min():
                lower, higher = "end", "start"
            elif s.max() + resolution < e.min():
                lower, higher = "start", "end"
            else:
                unclear = True
                break
            sides.add(lower if bound.holds_below else higher)
        if unclear or not sides:
            continue
        holding = sides.pop() if len(sides) == 1 else None  # separating bounds that disagree: it holds in neither
        why = f"{skill}'s change"
        for phase, group in (("start", starts), ("end", ends)):
            for example in group:
                labels[(example.demo, phase, atom)] = (phase == holding, why)
    return labels


def examples_of(name: str, demos: Sequence[Demo], types: tuple[str, ...], bounds: Mapping[str, Bound]) -> list[Example]:
    """Every ground atom of ``name`` at every demo's start and end, with its bounds' quantities."""
    examples = []
    for index, demo in enumerate(demos):
        for phase, scene in (("start", demo.start), ("end", demo.end)):
            arrays = SceneArrays.from_scene(scene)
            for args in typed_arguments(types, scene):
                features = {p: float(b.feature(arrays, args)) for p, b in bounds.items()}
                examples.append(Example(atom_str(name, args), index, phase, features))
    return examples


def fit_bounds(
    name: str, examples: Sequence[Example], bounds: Mapping[str, Bound], slack: float, min_examples: int
) -> list[ParameterFit]:
    """Place each bound of one predicate from its labelled examples (module docstring)."""
    positives = [e for e in examples if e.label is True]
    negatives = [e for e in examples if e.label is False]
    if len(positives) < min_examples:
        raise FitError(
            f"predicate {name}: {len(positives)} example(s) where it holds and {len(negatives)} where it does not; "
            f"a fit needs at least {min_examples} where it holds: record demos of a primitive whose schema makes "
            f"it true (a [skills.<primitive>] table in task.toml), or more forward demos (invman demos -n 5), "
            f"or give its thresholds in [predicates.{name}]"
        )
    remaining = list(negatives)
    fitted: list[ParameterFit] = []
    todo = dict(bounds)
    while todo:
        best = None
        for parameter, bound in todo.items():
            edge = _edge(positives, parameter, bound)
            beyond = [e.features[parameter] for e in remaining if _beyond(e.features[parameter], edge, bound)]
            if beyond:
                nearest = min(beyond) if bound.holds_below else max(beyond)
                resolution = min(slack * RESOLUTION, abs(nearest - edge) / 2)
                low, high = _first_gap(edge, [e.features[parameter] for e in examples], bound, resolution)
                middle = (low + high) / 2
                capped = edge + slack if bound.holds_below else edge - slack
                rule, value = (
                    ("separated (slack)", capped) if abs(capped - edge) < abs(middle - edge) else ("separated", middle)
                )
                if best is None or high - low > best[0]:
                    best = (high - low, parameter, edge, nearest, value, rule)
        if best is None:
            break
        _, parameter, edge, nearest, value, rule = best
        bound = todo.pop(parameter)
        fitted.append(ParameterFit(parameter, value, rule, edge, nearest))
        remaining = [e for e in remaining if not _beyond(e.features[parameter], value, bound)]
    for parameter, bound in todo.items():
        if bound.reach:
            # three demos sample the workspace, not its edge: as far again beyond the farthest distance
            # seen as the demos' own spread of distances
            values = [e.features[parameter] for e in examples]
            edge = _edge(examples, parameter, bound)
            value = (
                edge + (max(values) - min(values))
                if bound.holds_below
                else max(edge - (max(values) - min(values)), 0.0)
            )
            fitted.append(ParameterFit(parameter, value, "one-sided (reach)", edge))
            continue
        edge = _edge(positives, parameter, bound)
        value = edge + slack if bound.holds_below else max(edge - slack, 0.0)
        fitted.append(ParameterFit(parameter, value, "one-sided", edge))
    if remaining:
        edges = {p: _edge(positives, p, b) for p, b in bounds.items()}
        # how deep inside: a negative is as far in as its least-inside bound
        depth = max(min(abs(edges[p] - e.features[p]) for p in bounds) for e in remaining)
        raise FitError(
            f"predicate {name}: {len(positives)} example(s) where it holds and {len(negatives)} where it does not "
            f"overlap: {len(remaining)} negative(s) lie inside the positives' range on every bound, up to "
            f"{depth:.4g} inside ({'; '.join(_describe(e) for e in remaining[:3])}); the demos cannot separate "
            f"them: record demos in which the primitive ends where the predicate clearly holds or clearly does "
            f"not (check that its demos succeeded), or give its thresholds in [predicates.{name}]"
        )
    return fitted


def _first_gap(edge: float, values: Sequence[float], bound: Bound, resolution: float) -> tuple[float, float]:
    """From the positives' edge to the nearest state beyond it, labelled or not: the predicate holds as
    far as the demos show it holding, and no further than the first state they show past that (a
    threshold through a cluster of unlabelled states would score them at 0.5). A state within
    ``resolution`` of the edge is at the edge (simulation noise); the nearest negative is beyond it."""
    shifted = edge + resolution if bound.holds_below else edge - resolution
    beyond = [v for v in values if _beyond(v, shifted, bound)]
    nearest = min(beyond) if bound.holds_below else max(beyond)
    return (edge, nearest) if bound.holds_below else (nearest, edge)


def _edge(examples: Sequence[Example], parameter: str, bound: Bound) -> float:
    values = [e.features[parameter] for e in examples]
    return max(values) if bound.holds_below else min(values)


def _beyond(value: float, threshold: float, bound: Bound) -> bool:
    return value > threshold if bound.holds_below else value < threshold


def _describe(example: Example) -> str:
    values = ", ".join(f"{k}={v:.4f}" for k, v in example.features.items())
    return f"{example.where()} ({values}, labelled by {example.source})"


def common_parameters(closest: float) -> list[ParameterFit]:
    """Temperature, scale and tolerance from the closest labelled example's |margin| (module docstring)."""
    return [
        ParameterFit("temperature", closest / math.log(CONFIDENCE / (1 - CONFIDENCE)), "from margins"),
        ParameterFit("scale", 2 * closest, "from margins"),
        ParameterFit("tolerance", closest, "from margins"),
    ]


def fit_predicates(
    names: Sequence[str],
    demos: Sequence[Demo],
    forward: Iterable[str],
    schemas: Mapping[str, Operator],
    given: Mapping[str, Mapping[str, object]],
    min_examples: int = FIT_MIN_EXAMPLES,
) -> dict[str, PredicateFit]:
    """Fit every predicate in ``names`` from ``demos`` (forward and primitive demos together).

    ``given``: the task's own ``[predicates.*]`` tables; their requirements (at_pose's tau) and argument
    types are kept, nothing else in them is read. ``forward``: the skills whose changes label atoms.
    """
    if min_examples < 1:
        raise FitError(f"the minimum number of examples must be >= 1, got {min_examples}")
    if not demos:
        raise FitError("no demos to fit from")
    slack = slack_of(demos)
    labels = schema_labels(demos, schemas)
    forward = tuple(forward)
    fits: dict[str, PredicateFit] = {}
    order = sorted(names, key=lambda n: n in FITTED_AS)  # clear after on
    for name in order:
        if name not in REPERTOIRE:
            raise FitError(f"unknown predicate {name!r}; the repertoire has {sorted(REPERTOIRE)}")
        table = dict(given.get(name, {}))
        types = tuple(str(t) for t in table.get("types", REPERTOIRE[name][0]))  # type: ignore[attr-defined]
        source = FITTED_AS.get(name, name)
        if name in REQUIREMENTS:
            fits[name] = _fit_requirement(name, table, demos, types)
            continue
        bounds = BOUNDS[source]
        source_types = types if source == name else REPERTOIRE[source][0]
        examples = examples_of(source, demos, source_types, bounds)
        if source != name and source in fits:
            own = [p for p in fits[source].parameters if p.parameter in bounds]
            parameters = [ParameterFit(p.parameter, p.value, f"as {source}") for p in own]
            fits[name] = PredicateFit(
                name,
                (*parameters, *(p for p in fits[source].parameters if p.parameter in COMMON_PARAMS)),
                fits[source].positives,
                fits[source].negatives,
                fits[source].closest_margin,
                fits[source].sources,
            )
            continue
        found = {**change_labels(examples, demos, bounds, forward, slack), **labels}
        labelled = []
        for e in examples:
            label = found.get((e.demo, e.phase, e.atom))
            labelled.append(Example(e.atom, e.demo, e.phase, e.features, *(label or (None, ""))))
        parameters = fit_bounds(source, labelled, bounds, slack, min_examples)
        # a reach bound is placed by every example, so every example says how close the demos come to it
        closest = _closest_margin(labelled, parameters, bounds, everything=any(b.reach for b in bounds.values()))
        sources: dict[str, int] = defaultdict(int)
        for e in labelled:
            if e.label is not None:
                sources[e.source] += 1
        fits[name] = PredicateFit(
            name,
            (*parameters, *common_parameters(closest)),
            sum(e.label is True for e in labelled),
            sum(e.label is False for e in labelled),
            closest,
            dict(sources),
        )
    return {name: fits[name] for name in names}


def _closest_margin(
    examples: Sequence[Example], parameters: Sequence[ParameterFit], bounds: Mapping[str, Bound], everything: bool
) -> float:
    values = {p.parameter: p.value for p in parameters}
    margins = []
    for e in examples:
        if e.label is None and not everything:
            continue
        margin = min(
            (values[p] - e.features[p]) if b.holds_below else (e.features[p] - values[p]) for p, b in bounds.items()
        )
        margins.append(abs(margin))
    closest = min(margins)
    if not closest > 0:
        raise FitError("a labelled example lies on a fitted threshold; its predicate cannot be scored")
    return closest


def _fit_requirement(
    name: str, table: Mapping[str, object], demos: Sequence[Demo], types: tuple[str, ...]
) -> PredicateFit:
    """A predicate whose threshold the user states: only its temperature, scale and tolerance are fitted,
    from the margins every ground atom has in the demos with that threshold."""
    required = REQUIREMENTS[name]
    missing = [p for p in required if p not in table]
    if missing:
        raise FitError(
            f"predicate {name}: {missing} is the user's requirement (the success tolerance), not fitted; "
            f"give it in [predicates.{name}], e.g. tau = 0.01"
        )
    stated = {p: table[p] for p in required}
    probe = build_repertoire(
        {name: {**stated, "temperature": 1.0, "scale": 1.0, "tolerance": 1.0, "types": list(types)}}
    )[name]
    margins = []
    for demo in demos:
        for scene in (demo.start, demo.end):
            arrays = SceneArrays.from_scene(scene)
            for args in typed_arguments(types, scene):
                margins.append(float(probe.margin(arrays, args)))
    if len(margins) < FIT_MIN_EXAMPLES:
        raise FitError(f"predicate {name}: {len(margins)} ground atom(s) in the demos; a fit needs {FIT_MIN_EXAMPLES}")
    # its positives are the objects at their own reference poses (a pose taken from an object's start),
    # which sit the whole requirement inside it; states near the boundary are what the residual fixes
    closest = max(margins)
    if not closest > 0:
        raise FitError(
            f"predicate {name}: no object is at any pose in the demos (the largest margin is {closest:.4g} m), "
            f"so nothing shows how its score should fall off; a pose taken from an object's reset position "
            f"(from_object in [poses.*]) gives one"
        )
    parameters = [ParameterFit(p, float(stated[p]), "requirement") for p in required]  # type: ignore[arg-type]
    return PredicateFit(name, (*parameters, *common_parameters(closest)), 0, 0, closest, {})


@dataclass(frozen=True)
class PredicateFits:
    """A task's fit: each predicate's, the task's own (hand-set) tables beside them, and the demos used."""

    task: str
    fits: Mapping[str, PredicateFit]
    hand_set: Mapping[str, Mapping[str, object]]
    forward_demos: int
    primitive_demos: int

    def rows(self) -> list[list[str]]:
        """predicate, parameter, fitted, hand-set, evidence: what ``invman fit`` prints."""
        rows = []
        for name, fit in self.fits.items():
            for p in fit.parameters:
                before = self.hand_set.get(name, {}).get(p.parameter)
                rows.append(
                    [name, p.parameter, f"{p.value:.4g}", "-" if before is None else f"{before:.4g}", p.evidence()]
                )  # type: ignore[str-format]
        return rows

    def overlay(self) -> str:
        """The TOML overlay ``--config-overlay`` takes: one ``[predicates.NAME]`` table per fit, each number
        with its evidence (and the task's hand-set value, where it had one) as a comment."""
        lines = [
            f"# invman fit --task {self.task}: predicate parameters fitted from {self.forward_demos} forward and "
            f"{self.primitive_demos} primitive demo(s)",
            "# (invman/symbolic/fitting.py says where each number comes from); requirements such as at_pose's tau stay task.toml's",
        ]
        for name, fit in self.fits.items():
            lines += ["", f"[predicates.{name}]"]
            if any(p.rule == "requirement" for p in fit.parameters):
                lines.append(
                    f"# its threshold is the task's requirement; the rest follows from it (|margin| {fit.closest_margin:.4g} at the pose)"
                )
            else:
                lines.append(
                    f"# {fit.positives} example(s) where it holds, {fit.negatives} where it does not; "
                    f"closest |margin| {fit.closest_margin:.4g}"
                )
            for p in fit.parameters:
                if p.rule == "requirement":
                    continue
                before = self.hand_set.get(name, {}).get(p.parameter)
                note = p.evidence() + (f"; hand-set {before}" if before is not None else "")
                lines.append(f"{p.parameter} = {p.value:.6g}".ljust(28) + f"# {note}")
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, object]:
        """The ``invman fit --json`` shape."""
        return {
            "task": self.task,
            "forward_demos": self.forward_demos,
            "primitive_demos": self.primitive_demos,
            "predicates": {
                name: {
                    "positives": fit.positives,
                    "negatives": fit.negatives,
                    "closest_margin": fit.closest_margin,
                    "labels": dict(fit.sources),
                    "parameters": [
                        {
                            "parameter": p.parameter,
                            "value": p.value,
                            "hand_set": self.hand_set.get(name, {}).get(p.parameter),
                            "rule": p.rule,
                            "positive_edge": p.positive_edge,
                            "negative_edge": p.negative_edge,
                        }
                        for p in fit.parameters
                    ],
                }
                for name, fit in self.fits.items()
            },
        }
