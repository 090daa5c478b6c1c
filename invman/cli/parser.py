"""The argparse tree of every subcommand, its choices from the registries, its values checked on parsing."""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from invman.cli import commands
from invman.errors import ConfigError
from invman.runtime.options import MAX_EPISODES, parse_count, parse_number, parse_seed

EXIT_CODES = "exit codes: 0 success, 1 unsolvable (plan), 2 bad input, 130 interrupted"


class _Parser(argparse.ArgumentParser):
    """argparse with the house's error shape: one line on stderr, exit 2."""

    def error(self, message: str) -> NoReturn:
        # "argument --steps: --steps must lie in ..." -> "--steps must lie in ..."
        message = re.sub(r"^argument (\S+): \1 ", r"\1 ", message)
        self.exit(2, f"{self.prog}: error: {message}\n")

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        if args is not None:
            args = _attach_dash_values(self, list(args))
        return super().parse_known_args(args, namespace)


def _attach_dash_values(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``--seeds -1:5`` as ``--seeds=-1:5``: argparse takes a value that starts with ``-`` and is no
    plain negative number for an option, and would answer "expected one argument" instead of the
    option's own check."""
    valued: set[str] = set()
    options: set[str] = set()
    parsers = [parser]
    while parsers:
        current = parsers.pop()
        for action in current._actions:
            options.update(action.option_strings)
            if action.option_strings and action.nargs is None and not isinstance(action, _FLAG_ACTIONS):
                valued.update(action.option_strings)
            if isinstance(action, argparse._SubParsersAction):
                parsers.extend(action.choices.values())
    joined: list[str] = []
    index = 0
    while index < len(argv):
        token = argv[index]
        following = argv[index + 1] if index + 1 < len(argv) else None
        if token in valued and following is not None and following.startswith("-") and following not in options:
            joined.append(f"{token}={following}")
            index += 2
            continue
        joined.append(token)
        index += 1
    return joined


_FLAG_ACTIONS = (argparse._StoreConstAction, argparse._CountAction, argparse._HelpAction, argparse._VersionAction)


def _checked(parse: Any, *bounds: Any) -> Any:
    """An argparse ``type`` from an ``invman.runtime.options`` parser (its ConfigError becomes argparse's error)."""

    def convert(text: str) -> Any:
        try:
            return parse(text, *bounds)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return convert


SEED = _checked(parse_seed)
TIMEOUT = _checked(parse_number, "--timeout", 0.0, 86_400.0, False)
PERTURBATION = _checked(parse_number, "--perturbation", 0.0, 0.2)


def _count(what: str, highest: int = MAX_EPISODES) -> Any:
    return _checked(parse_count, what, 1, highest)


def _reward(value: str) -> str:
    """A reward variant's name, checked where given: the parser of every command loads no numpy."""
    from invman.api import reward_names, reward_variant

    variant = reward_variant(value)
    if variant not in reward_names():
        raise argparse.ArgumentTypeError(f"unknown reward {value!r}; valid are {', '.join(reward_names())}")
    return variant


def _output(p: argparse.ArgumentParser, *flags: str, folder: bool = False, **options: Any) -> None:
    """An option (or positional) naming where the command writes: marked, so that the test of the
    output rule (tests/bad_input/test_outputs.py) finds every one the parser declares."""
    action = p.add_argument(*flags, **options)
    action.invman_output = "folder" if folder else "file"  # type: ignore[attr-defined]


def _method(value: str) -> str:
    """An evaluation method's name (an old one read with a notice), checked where given."""
    from invman.api import METHOD_NAMES, method_name

    method = method_name(value)
    if method not in METHOD_NAMES:
        raise argparse.ArgumentTypeError(f"unknown method {value!r}; valid are {', '.join(METHOD_NAMES)}")
    return method


def _add_task_options(p: argparse.ArgumentParser, required: bool = True) -> None:
    p.add_argument("--task", required=required, help="a task name (see invman tasks) or a task folder")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a task.toml setting (repeatable)")
    p.add_argument("--config-overlay", metavar="FILE", help="a TOML file laid over the task's task.toml")


def _add_ray_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers", default="1", help="Ray workers, each with a simulator: N >= 1 or auto (default 1: no Ray)"
    )
    p.add_argument("--address", help="a Ray cluster to run on (HOST:PORT of ray start --head)")


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argparse tree: of every subcommand, or, where ``argv`` names one, of that one alone: its
    options are all a call of it can give, and argparse formats each option of every subcommand as it
    is added, which a short ``invman plan`` would pay for (results/NOTES.md, issue 51)."""
    parser = _Parser(prog="invman", description="Learn to undo robot skills.", epilog=EXIT_CODES)
    parser.add_argument(
        "--domains", action="append", metavar="DIR", help="a folder of task folders, searched before the shipped ones"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    named = _command_named(argv)
    for name, add in SUBCOMMANDS.items():
        if named in (None, name):
            add(sub)
    return parser


def _command_named(argv: Sequence[str] | None) -> str | None:
    """The subcommand ``argv`` calls (None: none, --help before it, or one unknown: every one is built)."""
    tokens = iter(argv if argv is not None else ())
    for token in tokens:
        if token == "--domains":
            next(tokens, None)
        elif not token.startswith("-"):
            return token if token in SUBCOMMANDS else None
        elif not token.startswith("--domains="):
            return None
    return None


def _ground(sub: Any) -> None:
    p = sub.add_parser("ground", help="every ground atom with score and margin")
    _add_task_options(p)
    p.add_argument("--seed", type=SEED, required=True)
    p.add_argument("--after", help="run this skill of the task first (e.g. push)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_ground)


def _demos(sub: Any) -> None:
    p = sub.add_parser("demos", help="record forward-skill demonstrations")
    _add_task_options(p)
    p.add_argument("-n", type=_count("-n", 10_000), required=True)
    p.add_argument("--seed", type=SEED, required=True)
    p.add_argument("--skill", help="default: the task's forward skill")
    _output(p, "--out", required=True)
    p.set_defaults(func=commands.cmd_demos)


def _extract(sub: Any) -> None:
    p = sub.add_parser("extract", help="STRIPS operator + evidence from demos")
    p.add_argument("demos")
    p.add_argument("--skill", help="default: the skill the demos record")
    _add_task_options(p, required=False)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_extract)


def _fit(sub: Any) -> None:
    p = sub.add_parser("fit", help="predicate thresholds, temperatures, scales, tolerances fitted from demos")
    _add_task_options(p)
    p.add_argument("--demos", help="forward demos (default: the task's committed or recorded ones)")
    p.add_argument("--primitive-demos", help="the primitives' demos (default: recorded once, like the forward demos)")
    p.add_argument(
        "--min-examples",
        type=_count("--min-examples", 10_000),
        help="examples where a predicate holds, at least (default 3)",
    )
    _output(p, "--out", help="write the overlay here (for --config-overlay); default: print it")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_fit)


def _emit(sub: Any) -> None:
    p = sub.add_parser("emit", help="write domain.pddl, problem.pddl and bindings.json")
    _add_task_options(p)
    p.add_argument("--demos", help="default: the task's generated/demos.json")
    _output(p, "--out", folder=True, required=True)
    p.add_argument("--negations", default="compile", choices=["compile", "keep"])
    p.set_defaults(func=commands.cmd_emit)


def _planners(sub: Any) -> None:
    p = sub.add_parser("planners", help="every planner name, available or why not")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_planners)


def _plan(sub: Any) -> None:
    from invman.api import PLANNER_NAME_FORMS as NAME_FORMS

    p = sub.add_parser("plan", help="validated plan for PDDL files", epilog=EXIT_CODES)
    p.add_argument("domain")
    p.add_argument("problem")
    p.add_argument("--planner", default="bfs", help=f"one of {', '.join(NAME_FORMS)}")
    p.add_argument("--timeout", type=TIMEOUT, default=60.0, help="seconds, > 0")
    p.add_argument("--json", action="store_true")
    _output(
        p,
        "--plan-file",
        metavar="PATH",
        help="also write the plan there as the IPC's plan format (one action a line, '; cost = N (unit cost)'; "
        "what VAL and Fast Downward's sas_plan use); nothing is written when there is no plan",
    )
    p.set_defaults(func=commands.cmd_plan)


def _run(sub: Any) -> None:
    from invman.api import PLANNER_NAME_FORMS as NAME_FORMS

    p = sub.add_parser("run", help="one plan-then-refine episode")
    _add_task_options(p)
    p.add_argument("--seed", type=SEED, required=True)
    p.add_argument("--planner", default="bfs", help=f"one of {', '.join(NAME_FORMS)}")
    _output(p, "--out", folder=True, help="keep the emitted PDDL files here")
    p.add_argument("--policy", help="residual policy (.zip) to run after the plan")
    p.add_argument("--perturbation", type=PERTURBATION, help="handoff perturbation radius in m, [0, 0.2]")
    _output(p, "--video", metavar="FILE.mp4", help="record every step, captioned with its phase (software render)")
    _output(p, "--strip", metavar="FILE.png", help="with --video: the last frame of each phase in one row")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_run)


def _train(sub: Any) -> None:
    p = sub.add_parser(
        "train",
        help="train the residual policy",
        description="Train the residual policy. Its gradient steps use every core this process may run on, "
        "or OMP_NUM_THREADS where set (OMP_NUM_THREADS=1 for trainings run side by side).",
    )
    _add_task_options(p)
    p.add_argument("--steps", type=_count("--steps", 10**8), required=True)
    p.add_argument("--seed", type=SEED, required=True)
    _output(p, "--out", folder=True, required=True)
    p.add_argument(
        "--reward",
        default="one_sided",
        type=_reward,
        help="a variant of REWARDS in invman/residual/reward.py: one_sided (Eq. 4, default), two_sided, unbounded, or one added there",
    )
    p.add_argument("--resume", action="store_true")
    p.add_argument(
        "--rl-only", action="store_true", help="RL only: no plan, start where the forward skill leaves the scene"
    )
    p.add_argument("--no-prefix", action="store_true", help=argparse.SUPPRESS)  # --rl-only's old spelling
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_train)


def _eval(sub: Any) -> None:
    from invman.api import METHOD_NAMES
    from invman.api import PLANNER_NAME_FORMS as NAME_FORMS

    p = sub.add_parser("eval", help="evaluate a method on held-out seeds")
    _add_task_options(p)
    p.add_argument("--method", required=True, type=_method, metavar="{" + ",".join(METHOD_NAMES) + "}")
    p.add_argument("--seeds", required=True, help="A:B means A, A+1, ..., B-1")
    p.add_argument("--policy")
    p.add_argument("--planner", default="bfs", help=f"one of {', '.join(NAME_FORMS)}")
    _output(p, "--out", help="also write per-episode results as JSON here")
    _output(p, "--videos", folder=True, metavar="DIR", help="record the first episodes here, METHOD-seedS.mp4 each")
    p.add_argument("--video-episodes", type=_count("--video-episodes", 1000), default=1, metavar="N")
    _add_ray_options(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_eval)


def _sweep(sub: Any) -> None:
    p = sub.add_parser("sweep", help="trainings and evaluations of a spec (TOML), resumable, then the report")
    p.add_argument("spec", help="a sweep spec, e.g. sweeps/pushcube.toml")
    _add_ray_options(p)
    p.set_defaults(func=commands.cmd_sweep)


def _select(sub: Any) -> None:
    p = sub.add_parser("select", help="rank trained policies on validation episodes from the training handoffs")
    _add_task_options(p)
    p.add_argument("--policies", nargs="+", required=True)
    p.add_argument("--episodes", type=_count("--episodes", 100_000), default=100)
    p.add_argument("--handoffs", help="a training run's handoffs.pt (skips making them)")
    _output(p, "--copy-to", help="copy the best policy here (e.g. runs/pushcube/policy.zip)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_select)


def _report(sub: Any) -> None:
    p = sub.add_parser("report", help="RUN_DIR/REPORT.md + PNG figures from a run folder")
    _output(p, "run_dir", folder=True)
    p.set_defaults(func=commands.cmd_report)


def _tasks(sub: Any) -> None:
    p = sub.add_parser("tasks", help="the task folders found (shipped and the user's)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_tasks)


# the subcommands in the order ``invman --help`` lists them: from the scene to the PDDL files (ground,
# demos, extract, fit, emit), the planners, episodes in the simulator (run, train, eval, sweep, select),
# the report and the task folders
SUBCOMMANDS: dict[str, Callable[[Any], None]] = {
    "ground": _ground,
    "demos": _demos,
    "extract": _extract,
    "fit": _fit,
    "emit": _emit,
    "planners": _planners,
    "plan": _plan,
    "run": _run,
    "train": _train,
    "eval": _eval,
    "sweep": _sweep,
    "select": _select,
    "report": _report,
    "tasks": _tasks,
}
