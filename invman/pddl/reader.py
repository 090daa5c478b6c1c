"""PDDL text -> PlanningTask: invman's own reader of the typed STRIPS fragment, and a scan of every feature.

invman reads what it plans on itself: unified-planning's reader is slow to import and
refuses some valid files (``either`` types, an object named like its type). This reader takes typed
STRIPS with negative preconditions, equality, constants, ``either`` types and empty preconditions;
for anything else (conditional or universal effects, quantified or disjunctive conditions, costs,
numbers, durative actions, derived predicates) it names the features, so the planner layer can hand
the files unchanged to a planner that supports them, or say which ones do. Names are case-insensitive;
every name the files use must be declared (``invman.pddl.names``).
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from invman.errors import PddlError
from invman.pddl.features import FRAGMENT
from invman.pddl.names import check_domain, check_problem, check_requirements
from invman.pddl.task import EQUALITY, PlanningTask, either_type
from invman.symbolic.structs import Atom, Literal, Operator

SExpr = Any  # a str token or a list of SExpr


class UnsupportedFeatures(PddlError):
    """The files use PDDL features outside invman's STRIPS fragment (``features`` names them)."""

    def __init__(self, features: frozenset[str], where: str) -> None:
        self.features = features
        super().__init__(f"{where} uses {', '.join(sorted(features))}, outside invman's typed STRIPS fragment")


@dataclass
class _Features:
    found: set[str] = field(default_factory=set)

    def outside(self) -> frozenset[str]:
        return frozenset(self.found - FRAGMENT)


def _tokens(text: str, where: str) -> list[str]:
    # a '?' starts a variable even without a space before it, as Fast Downward reads (aircraft?a)
    text = re.sub(r";[^\n]*", " ", text.lower()).replace("?", " ?")
    return re.findall(r"\(|\)|[^\s()]+", text)


# the deepest nesting read: the readers of formulas recurse, and Python's stack (as unified-planning's
# reader's) ends near 1 000 frames; IPC domains nest fewer than 20
MAX_NESTING = 200


def parse_sexpr(text: str, where: str) -> SExpr:
    """The one top-level s-expression of ``text``."""
    tokens = _tokens(text, where)
    stack: list[list[SExpr]] = [[]]
    for token in tokens:
        if token == "(":
            stack.append([])
            if len(stack) > MAX_NESTING:
                raise PddlError(
                    f"cannot parse {where}: parentheses nested deeper than {MAX_NESTING}; PDDL formulas that deep "
                    "are no domain's (flatten the (and ...) of (and ...))"
                )
        elif token == ")":
            if len(stack) == 1:
                raise PddlError(f"cannot parse {where}: an unmatched ')'")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(token)
    if len(stack) != 1:
        raise PddlError(f"cannot parse {where}: {len(stack) - 1} unclosed '('")
    if len(stack[0]) != 1 or not isinstance(stack[0][0], list):
        raise PddlError(f"cannot parse {where}: expected one (define ...) form")
    return stack[0][0]


def _typed_list(items: list[SExpr], where: str, features: _Features) -> list[tuple[str, str]]:
    """``a b - t c - (either x y) d`` -> [(a, t), (b, t), (c, (either x y)), (d, object)]."""
    result: list[tuple[str, str]] = []
    pending: list[str] = []
    index = 0
    while index < len(items):
        item = items[index]
        if item == "-":
            if index + 1 >= len(items) or not pending:
                raise PddlError(f"cannot parse {where}: '-' without a name before or a type after it")
            kind = items[index + 1]
            if isinstance(kind, list):
                if not kind or kind[0] != "either" or not all(isinstance(k, str) for k in kind[1:]):
                    raise PddlError(f"cannot parse {where}: a type must be a name or (either ...), got {kind}")
                features.found.add("either-types")
                type_name = either_type(kind[1:])
            else:
                type_name = kind
            features.found.add("typing")
            result += [(name, type_name) for name in pending]
            pending = []
            index += 2
            continue
        if not isinstance(item, str):
            raise PddlError(f"cannot parse {where}: expected a name, got {item}")
        pending.append(item)
        index += 1
    return result + [(name, "object") for name in pending]


def _section(form: list[SExpr], key: str) -> list[SExpr] | None:
    for item in form[2:]:
        if isinstance(item, list) and item and item[0] == key:
            return item
    return None


def _header(form: SExpr, kind: str, where: str) -> str:
    if not (isinstance(form, list) and len(form) >= 2 and form[0] == "define"):
        raise PddlError(f"cannot parse {where}: expected (define ({kind} NAME) ...)")
    head = form[1]
    if not (isinstance(head, list) and len(head) == 2 and head[0] == kind and isinstance(head[1], str)):
        raise PddlError(f"cannot parse {where}: expected ({kind} NAME) after define, got {head}")
    return str(head[1])


def _condition(node: SExpr, where: str, features: _Features) -> list[Literal]:
    """A precondition or goal as a conjunction of literals; other connectives are features, named."""
    if not isinstance(node, list):
        raise PddlError(f"cannot parse {where}: expected a condition, got {node!r}")
    if not node or node[0] == "and":
        return [lit for part in node[1:] for lit in _condition(part, where, features)]
    head = node[0]
    if head == "not":
        if len(node) != 2:
            raise PddlError(f"cannot parse {where}: (not ...) takes one condition")
        inner = _condition(node[1], where, features)
        if len(inner) == 1:
            if inner[0].atom.predicate != EQUALITY:
                features.found.add("negative-preconditions")
            return [Literal(inner[0].atom, not inner[0].positive)]
        features.found.add("disjunctive-preconditions")  # not of a conjunction
        return []
    if head in ("or", "imply"):
        features.found.add("disjunctive-preconditions")
        return []
    if head == "exists":
        features.found.add("existential-preconditions")
        return []
    if head == "forall":
        features.found.add("universal-preconditions")
        return []
    if head in ("<", ">", "<=", ">=") or (head == "=" and any(isinstance(a, list) for a in node[1:])):
        features.found.add("numeric-fluents")
        return []
    if not all(isinstance(a, str) for a in node):
        raise PddlError(f"cannot parse {where}: expected a predicate with names, got {node}")
    if head == "=":
        features.found.add("equality")
        return [Literal(Atom(EQUALITY, tuple(node[1:])))]
    return [Literal(Atom(head, tuple(node[1:])))]


def _effect(node: SExpr, where: str, features: _Features) -> tuple[set[Atom], set[Atom]]:
    if not isinstance(node, list):
        raise PddlError(f"cannot parse {where}: expected an effect, got {node!r}")
    add: set[Atom] = set()
    delete: set[Atom] = set()
    if not node or node[0] == "and":
        for part in node[1:]:
            more_add, more_delete = _effect(part, where, features)
            add |= more_add
            delete |= more_delete
        return add, delete
    head = node[0]
    if head == "forall":
        features.found.add("universal-effects")
        if len(node) == 3:
            _effect(node[2], where, features)  # for the features inside it
    elif head == "when":
        features.found.add("conditional-effects")
        if len(node) == 3:
            _condition(node[1], where, features)
            _effect(node[2], where, features)
    elif head in ("increase", "decrease", "assign", "scale-up", "scale-down"):
        cost = len(node) == 3 and node[1] in (["total-cost"], "total-cost")
        features.found.add("action-costs" if cost else "numeric-fluents")
    elif head == "not":
        if len(node) != 2 or not isinstance(node[1], list) or not all(isinstance(a, str) for a in node[1]):
            raise PddlError(f"cannot parse {where}: (not ...) in an effect takes one atom")
        delete.add(Atom(node[1][0], tuple(node[1][1:])))
    elif all(isinstance(a, str) for a in node):
        add.add(Atom(head, tuple(node[1:])))
    else:
        raise PddlError(f"cannot parse {where}: unsupported effect {node}")
    return add, delete


def _action(form: list[SExpr], where: str, features: _Features) -> Operator:
    if len(form) < 2 or not isinstance(form[1], str):
        raise PddlError(f"cannot parse {where}: (:action NAME ...) needs a name")
    name = form[1]
    where = f"{where}, action {name}"
    keys: dict[str, SExpr] = {}
    index = 2
    while index < len(form):
        key = form[index]
        if not isinstance(key, str) or not key.startswith(":") or index + 1 >= len(form):
            raise PddlError(f"cannot parse {where}: expected :parameters, :precondition or :effect, got {key}")
        keys[key] = form[index + 1]
        index += 2
    unknown = sorted(set(keys) - {":parameters", ":precondition", ":effect"})
    if unknown:
        raise PddlError(f"cannot parse {where}: unknown part(s) {unknown}")
    parameters = _typed_list(keys.get(":parameters", []), where, features)
    bad = [p for p, _ in parameters if not p.startswith("?")]
    if bad:
        raise PddlError(f"cannot parse {where}: parameters must start with '?', got {bad}")
    literals = _condition(keys.get(":precondition", []), where, features)
    add, delete = _effect(keys.get(":effect", []), where, features)
    return Operator(
        name=name,
        parameters=tuple(parameters),
        pre=frozenset(lit.atom for lit in literals if lit.positive),
        add=frozenset(add),
        delete=frozenset(delete),
        pre_negative=frozenset(lit.atom for lit in literals if not lit.positive),
    )


@dataclass(frozen=True)
class Domain:
    """A parsed domain: what a problem needs from it, and the features it uses."""

    name: str
    types: tuple[tuple[str, str | None], ...]
    constants: tuple[tuple[str, str], ...]
    predicates: tuple[tuple[str, tuple[str, ...]], ...]
    operators: tuple[Operator, ...]
    features: frozenset[str]


def parse_domain(text: str, where: str = "domain") -> Domain:
    """Parse a domain's text."""
    form = parse_sexpr(text, where)
    name = _header(form, "domain", where)
    features = _Features({"strips"})
    for item in form[2:]:
        if not isinstance(item, list) or not item or not isinstance(item[0], str) or not item[0].startswith(":"):
            raise PddlError(f"cannot parse {where}: expected a (:section ...), got {item}")
        section = item[0]
        if section == ":durative-action":
            features.found.add("durative-actions")
        elif section == ":derived":
            features.found.add("derived-predicates")
        elif section == ":functions":
            functions = [f for f in item[1:] if isinstance(f, list)]
            names = {f[0] for f in functions if f}
            features.found.add("action-costs" if names <= {"total-cost"} else "numeric-fluents")
        elif section not in (":requirements", ":types", ":constants", ":predicates", ":action"):
            raise PddlError(f"cannot parse {where}: unknown section {section}")
    types_section = _section(form, ":types") or [":types"]
    types: list[tuple[str, str | None]] = []
    for type_name, parent in _typed_list(types_section[1:], where, features):
        if type_name != "object":  # object is every type's root, not a declared type
            types.append((type_name, None if parent == "object" else parent))
    constants = tuple(_typed_list((_section(form, ":constants") or [":constants"])[1:], where, features))
    if constants:
        features.found.add("constants")
    predicates = []
    for item in (_section(form, ":predicates") or [":predicates"])[1:]:
        if not isinstance(item, list) or not item or not isinstance(item[0], str):
            raise PddlError(f"cannot parse {where}: a predicate must be (name ?arg - type ...), got {item}")
        predicates.append((item[0], tuple(t for _, t in _typed_list(item[1:], where, features))))
    operators = tuple(
        _action(item, where, features) for item in form[2:] if isinstance(item, list) and item[0] == ":action"
    )
    _requirements(form, where)
    check_domain(tuple(types), constants, tuple(predicates), operators, where)
    return Domain(name, tuple(types), constants, tuple(predicates), operators, frozenset(features.found))


def parse_problem(text: str, domain: Domain, where: str = "problem") -> tuple[PlanningTask, frozenset[str]]:
    """Parse a problem's text against ``domain``; the task (STRIPS part) and every feature of both files."""
    form = parse_sexpr(text, where)
    name = _header(form, "problem", where)
    features = _Features(set(domain.features))
    domain_ref = _section(form, ":domain")
    if domain_ref is not None and (len(domain_ref) != 2 or domain_ref[1] != domain.name):
        raise PddlError(f"cannot parse {where}: it is for domain {domain_ref[1:]}, the domain file is {domain.name!r}")
    objects = list(domain.constants) + _typed_list((_section(form, ":objects") or [":objects"])[1:], where, features)
    init: set[Atom] = set()
    for item in (_section(form, ":init") or [":init"])[1:]:
        if isinstance(item, list) and item and item[0] == "=":
            costs = len(item) == 3 and item[1] == ["total-cost"]
            features.found.add("action-costs" if costs else "numeric-fluents")
            continue
        if not isinstance(item, list) or not item or not all(isinstance(a, str) for a in item):
            raise PddlError(f"cannot parse {where}: the initial state holds atoms (name obj ...), got {item}")
        init.add(Atom(item[0], tuple(item[1:])))
    goal_section = _section(form, ":goal")
    if goal_section is None or len(goal_section) != 2:
        raise PddlError(f"cannot parse {where}: expected one (:goal CONDITION)")
    goal = _condition(goal_section[1], f"{where} goal", features)
    if _section(form, ":metric") is not None:
        features.found.add("action-costs")
    _requirements(form, where)
    check_problem(domain.types, domain.predicates, objects, init, [lit.atom for lit in goal], where)
    task = PlanningTask(
        domain_name=domain.name,
        problem_name=name,
        types=domain.types,
        predicates=domain.predicates,
        operators=domain.operators,
        objects=tuple(objects),
        init=frozenset(init),
        goal=tuple(goal),
        constants=domain.constants,
    )
    return task, frozenset(features.found)


def _requirements(form: list[SExpr], where: str) -> None:
    section = _section(form, ":requirements")
    if section is not None:
        bad = [flag for flag in section[1:] if not isinstance(flag, str)]
        if bad:
            raise PddlError(f"cannot parse {where}: (:requirements ...) holds flags like :strips, got {bad[0]}")
        check_requirements(section[1:], where)


def _read(path: str | Path, what: str) -> str:
    path = Path(path)
    if not path.is_file():
        state = "is a folder" if path.is_dir() else "does not exist"
        raise PddlError(f"PDDL {what} file {str(path)!r} {state}; give a .pddl file")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise PddlError(f"PDDL file {str(path)!r} is not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except OSError as exc:
        raise PddlError(f"PDDL file {str(path)!r} cannot be read: {exc.strerror or exc}") from exc


def read_files(domain: str | Path, problem: str | Path) -> tuple[PlanningTask, frozenset[str]]:
    """Read a domain and a problem file: the STRIPS task and the features the files use."""
    parsed = parse_domain(_read(domain, "domain"), str(domain))
    return parse_problem(_read(problem, "problem"), parsed, str(problem))


def read_task(domain: str | Path, problem: str | Path) -> PlanningTask:
    """Read a domain and a problem in invman's fragment; files outside it raise UnsupportedFeatures."""
    task, features = read_files(domain, problem)
    outside = features - FRAGMENT
    if outside:
        raise UnsupportedFeatures(outside, f"{domain} + {problem}")
    return task


@functools.lru_cache(maxsize=32)
def _cached_domain(path: str, mtime_ns: int, size: int) -> Domain:
    return parse_domain(_read(path, "domain"), path)


def read_operators(domain: str | Path) -> Domain:
    """Read a domain file (e.g. a task's primitives.pddl), once per process while the file is unchanged."""
    path = Path(domain)
    if not path.is_file():
        _read(path, "domain")  # raises, naming the problem
    stat = path.stat()
    parsed = _cached_domain(str(path), stat.st_mtime_ns, stat.st_size)
    outside = parsed.features - FRAGMENT
    if outside:
        raise UnsupportedFeatures(outside, str(path))
    return parsed
