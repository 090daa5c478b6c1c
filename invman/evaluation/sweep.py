"""A sweep: trainings (task x method x seed x settings overlay) and their evaluations, then the report.

The spec is a TOML file (``sweeps/pushcube.toml`` is the report's)::

    run = "results"              # the run folder: train/, eval/, REPORT.md
    tasks = ["pushcube"]         # one task: RUN/train, RUN/eval; several: RUN/<task>/...
    steps = 50000
    train_seeds = "0:3"
    eval_seeds = "0:100"
    untrained = ["prefix", "random", "rewind", "replan", "scripted"]
    [trained.ours]               # a label: reward, start and overlay
    reward = "one_sided"
    [trained.reward_alone]
    set = ["base=none", "residual_scale=1"]  # --set assignments, recorded in train.json
    steps = 200000               # this method's budget (default: the sweep's)
    [trained.rl_only]
    rl_only = true               # start after the forward skill, no plan: evaluated as rl_only

Every job writes its own files atomically and is skipped when they exist (a training's policy.zip
and train.json, an evaluation's JSON); a training with a checkpoint resumes from it. With more than
one worker or an ``--address`` the jobs run as Ray tasks, one CPU each, the simulator inside them;
one progress bar counts the jobs.
"""

from __future__ import annotations

import json
import re
import sys
import time
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from invman.errors import ConfigError, InvmanError
from invman.evaluation.methods import METHODS, check_seeds
from invman.residual.base_controller import base_controller
from invman.residual.reward import REWARDS, reward_variant
from invman.runtime import interrupt
from invman.runtime.atomic import check_folder, write_json
from invman.runtime.options import parse_count, parse_seeds
from invman.tasks.config import load_task
from invman.tasks.outputs import Output, check_outputs
from invman.tasks.overrides import setting_overlay


@dataclass(frozen=True)
class Trained:
    """A trained method of the sweep: its label, reward, start, settings overlay and budget (None: the sweep's)."""

    label: str
    reward: str = "one_sided"
    prefix: bool = True
    assignments: tuple[str, ...] = ()
    steps: int | None = None

    @property
    def method(self) -> str:
        """The evaluation method of its policies."""
        return "policy" if self.prefix else "rl_only"


@dataclass(frozen=True)
class Spec:
    """A checked sweep spec."""

    run: Path
    tasks: tuple[str, ...]
    steps: int
    train_seeds: range
    eval_seeds: range
    eval_seeds_text: str
    train_seeds_text: str
    trained: tuple[Trained, ...]
    untrained: tuple[str, ...]
    screenshots: bool = True
    domains: tuple[str, ...] = field(default_factory=tuple)

    def folder(self, task: str) -> Path:
        """Where a task's train/ and eval/ go."""
        return self.run if len(self.tasks) == 1 else self.run / task


LABEL = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}")  # a label names files: a name, never a path


def _strings(where: str, value: Any, default: list[str], empty: bool = True) -> tuple[str, ...]:
    """A TOML list of strings (a bare string is refused: iterated, it would be one name a character)."""
    value = default if value is None else value
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{where} must be a list of strings, e.g. {default or ['...']}, got {value!r}")
    if not value and not empty:
        raise ConfigError(f"{where} is empty; give at least one, e.g. {default}")
    twice = sorted({v for v in value if value.count(v) > 1})
    if twice:
        raise ConfigError(f"{where} names {twice} more than once: each would run again into the same files")
    return tuple(value)


def _flag(where: str, value: Any, default: bool) -> bool:
    """A TOML boolean (``"no"`` is a string, and a string is true)."""
    if value is None:
        return default
    if not isinstance(value, bool):
        raise ConfigError(f"{where} must be true or false, got {value!r}")
    return value


def _count(where: str, value: Any, default: int) -> int:
    value = default if value is None else value
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where} must be a whole number, got {value!r}")
    return parse_count(value, where, 1, 10**8)


def _seeds(where: str, value: Any, default: str) -> tuple[range, str]:
    value = default if value is None else value
    if not isinstance(value, str):
        raise ConfigError(f'{where} must be a string "A:B", got {value!r}')
    return parse_seeds(value, where), value


def _trained(path: Path, raw: Any) -> tuple[Trained, ...]:
    if not isinstance(raw, dict):
        raise ConfigError(f"sweep spec {path}: [trained] must be a table of [trained.LABEL] tables, got {raw!r}")
    trained = []
    for label, table in raw.items():
        where = f"sweep spec {path}: [trained.{label}]"
        if not LABEL.fullmatch(label) or ".." in label:
            raise ConfigError(f"{where}: a label names files, so letters, digits, _ . - only (no path), got {label!r}")
        if not isinstance(table, dict):
            raise ConfigError(f"{where} must be a table (reward, rl_only, set, steps), got {table!r}")
        extra = sorted(set(table) - {"reward", "rl_only", "prefix", "set", "steps"})
        if extra:
            raise ConfigError(f"{where} has unknown key(s) {extra}; valid are reward, rl_only, set, steps")
        if "prefix" in table:  # the old spelling, accepted for one release
            if "rl_only" in table:
                raise ConfigError(f"{where} gives both rl_only and prefix (its old spelling); keep rl_only")
            print(f"invman sweep: {where}: prefix = false is now spelled rl_only = true", file=sys.stderr)
            table = {**table, "rl_only": not _flag(f"{where} prefix", table["prefix"], True)}
        reward = reward_variant(table.get("reward", "one_sided"))
        if reward not in REWARDS:
            raise ConfigError(f"{where} reward {reward!r}; valid are {sorted(REWARDS)}")
        steps = _count(f"{where} steps", table["steps"], 1) if "steps" in table else None
        assignments = _strings(f"{where} set", table.get("set"), [])
        rl_only = _flag(f"{where} rl_only", table.get("rl_only"), False)
        trained.append(Trained(label, reward, not rl_only, assignments, steps))
    return tuple(trained)


def read_spec(path: str | Path, domains: Sequence[str] = ()) -> Spec:
    """Read and check a sweep spec whole, before anything runs: types, ranges, seeds, every task, method,
    reward and setting, labels (names, never paths), duplicates, and that the run folder can be written."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"sweep spec {str(path)!r} is not a file; give a TOML file (see sweeps/pushcube.toml)")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"sweep spec {path}: malformed TOML: {exc}") from exc
    known = {"run", "tasks", "steps", "train_seeds", "eval_seeds", "untrained", "trained", "screenshots"}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ConfigError(f"sweep spec {path}: unknown key(s) {unknown}; valid are {sorted(known)}")
    tasks = _strings(f"sweep spec {path}: tasks", raw.get("tasks"), ["pushcube"], empty=False)
    untrained = _strings(f"sweep spec {path}: untrained", raw.get("untrained"), [])
    bad = [m for m in untrained if m not in METHODS or METHODS[m].needs_policy]
    if bad:
        valid = [m for m, spec in METHODS.items() if not spec.needs_policy]
        raise ConfigError(
            f"sweep spec {path}: untrained method(s) {bad}; valid are {valid} (trained ones go in [trained])"
        )
    run = raw.get("run", "runs/sweep")
    if not isinstance(run, str) or not run.strip():
        raise ConfigError(f'sweep spec {path}: run must name a folder, e.g. "runs/sweep", got {run!r}')
    # what the sweep writes in its run folder: per task (a folder each where there are several) its
    # train/ and eval/, then the report
    writes = ("train", "eval", "fit", "figures", "REPORT.md", "meta.json", *(tasks if len(tasks) > 1 else ()))
    check_outputs(
        [Output(f"sweep spec {path}: run", run, folder=True, writes=writes)],
        [("the sweep spec", path)],
        domains=domains,
    )
    train_seeds, train_text = _seeds(f"sweep spec {path}: train_seeds", raw.get("train_seeds"), "0:3")
    eval_seeds, eval_text = _seeds(f"sweep spec {path}: eval_seeds", raw.get("eval_seeds"), "0:100")
    try:
        check_seeds(eval_seeds)
    except ConfigError as exc:
        raise ConfigError(f"sweep spec {path}: eval_seeds {eval_text}: {exc}") from None
    spec = Spec(
        run=check_folder(run),
        tasks=tasks,
        steps=_count(f"sweep spec {path}: steps", raw.get("steps"), 50_000),
        train_seeds=train_seeds,
        eval_seeds=eval_seeds,
        eval_seeds_text=eval_text,
        train_seeds_text=train_text,
        trained=_trained(path, raw.get("trained", {})),
        untrained=untrained,
        screenshots=_flag(f"sweep spec {path}: screenshots", raw.get("screenshots"), True),
        domains=tuple(domains),
    )
    for task in tasks:  # unknown tasks and settings fail here, before any job
        load_task(task, domains=domains)
        for method in spec.trained:
            config = load_task(task, domains=domains, overlay=setting_overlay(list(method.assignments)))
            base_controller(config.residual.base)
            _can_learn(path, task, method, method.steps or spec.steps, config)
    _one_folder_a_job(path, spec)
    return spec


def _can_learn(path: Path, task: str, method: Trained, steps: int, config: Any) -> None:
    """Refuse an entry that cannot learn on ``task``: a budget that ends before the first periodic
    evaluation, or a perturbation that displaces no object past at_pose's tolerance (then, as the
    training's own check finds after making its pool, no literal is left to the residual)."""
    settings = config.residual
    where = f"sweep spec {path}: [trained.{method.label}] on {task}"
    if steps < settings.eval_every:
        raise ConfigError(
            f"{where} trains {steps} steps, fewer than its first periodic evaluation at eval_every "
            f"{settings.eval_every}; give steps >= {settings.eval_every} or a smaller residual.eval_every"
        )
    tau = config.predicate_config.get("at_pose", {}).get("tau")
    # the corner of the perturbation's square is the farthest an object is moved: radius * sqrt(2)
    if method.prefix and tau is not None and settings.perturbation * 2**0.5 <= tau:
        raise ConfigError(
            f"{where}: perturbation {settings.perturbation} moves no object beyond at_pose's tau {tau}, so no "
            "literal is left to the residual; widen residual.perturbation"
        )


def _one_folder_a_job(path: Path, spec: Spec) -> None:
    """Refuse labels that would put two jobs' files in one place (on a file system that ignores case too)."""
    trainings, evaluations = jobs(spec)
    seen: dict[str, Job] = {}
    for job in [*trainings, *evaluations]:
        for output in job.outputs:
            key = str(output).casefold()
            other = seen.setdefault(key, job)
            if other is not job:
                raise ConfigError(
                    f"sweep spec {path}: {job.kind} {job.label!r} and {other.kind} {other.label!r} would both write "
                    f"{output}; give them labels that differ beyond letter case"
                )


@dataclass(frozen=True)
class Job:
    """One unit of a sweep: a training or an evaluation, with the files that say it is done."""

    kind: str  # "train" or "eval"
    task: str
    label: str
    seed: int | None
    outputs: tuple[Path, ...]
    command: str

    def done(self) -> bool:
        """Every output exists."""
        return all(p.is_file() for p in self.outputs)


def jobs(spec: Spec) -> tuple[list[Job], list[Job]]:
    """The trainings, and the evaluations (which need the trainings' policies)."""
    trainings, evaluations = [], []
    for task in spec.tasks:
        folder = spec.folder(task)
        for method in spec.trained:
            settings = "".join(f" --set {a}" for a in method.assignments)
            flags = settings + ("" if method.prefix else " --rl-only")
            for seed in spec.train_seeds:
                out = folder / "train" / f"{method.label}-seed{seed}"
                trainings.append(
                    Job(
                        "train",
                        task,
                        method.label,
                        seed,
                        (out / "policy.zip", out / "train.json"),
                        f"invman train --task {task} --steps {method.steps or spec.steps} --seed {seed} --out {out} "
                        f"--reward {method.reward}{flags}",
                    )
                )
                evaluations.append(
                    _evaluation(spec, task, method.label, seed, method.method, out / "policy.zip", settings)
                )
        evaluations += [_evaluation(spec, task, name, None, name, None) for name in spec.untrained]
    return trainings, evaluations


def _evaluation(
    spec: Spec, task: str, label: str, seed: int | None, method: str, policy: Path | None, flags: str = ""
) -> Job:
    """The evaluation job of ``label`` (``label-seedK`` for a trained method's seed K), under the
    trained method's settings (``flags``: its ``--set``s; its episode length, for one)."""
    path = spec.folder(task) / "eval" / (f"{label}-seed{seed}.json" if seed is not None else f"{label}.json")
    policy_flag = f" --policy {policy}" if policy else ""
    command = (
        f"invman eval --task {task} --method {method} --seeds {spec.eval_seeds_text}{policy_flag}{flags} --out {path}"
    )
    return Job("eval", task, label, seed, (path,), command)


def run_job(spec: Spec, job: Job) -> str:
    """Run one job in this process; a line saying what it gave."""
    import torch

    from invman.evaluation.figures import learning_curve_png
    from invman.evaluation.methods import evaluate, write_evaluation
    from invman.residual.checkpoint import has_checkpoint
    from invman.residual.train import train

    torch.set_num_threads(1)
    trained = {m.label: m for m in spec.trained}
    if job.kind == "train":
        method = trained[job.label]
        overlay = setting_overlay(list(method.assignments))
        config = load_task(job.task, domains=spec.domains, overlay=overlay)
        out = job.outputs[0].parent
        resume = has_checkpoint(out / "checkpoint")
        assert job.seed is not None
        steps = method.steps or spec.steps
        summary = train(config, steps, job.seed, out, method.reward, resume, False, method.prefix, overlay, threads=1)
        learning_curve_png({job.label: summary["curve"]}, out / "learning_curve.png")
        final = summary["final_eval"] or {}
        return (
            f"{job.label}-seed{job.seed}: {summary['steps']} steps, {summary['wall_s']} s, final {final.get('success')}"
        )
    if job.label in trained:  # evaluated under its own settings, as it was trained
        config = load_task(
            job.task, domains=spec.domains, overlay=setting_overlay(list(trained[job.label].assignments))
        )
        method_name = trained[job.label].method
        policy = spec.folder(job.task) / "train" / f"{job.label}-seed{job.seed}" / "policy.zip"
    else:
        config = load_task(job.task, domains=spec.domains)
        method_name, policy = job.label, None
    results = evaluate(config, method_name, spec.eval_seeds, policy=policy, progress=False)
    summary = write_evaluation(job.outputs[0], method_name, results)
    return f"{job.outputs[0].stem}: {summary['distance_mm_mean']:.2f} mm, {100 * summary['success_at_1cm']:.0f} %"


def run_sweep(
    spec: Spec, workers: int | None = 1, address: str | None = None, log: Callable[[str], None] = print
) -> Path:
    """Run every job not yet done (trainings first), then write the report; the report's path."""
    from tqdm import tqdm

    from invman.evaluation.report import write_report

    started = time.monotonic()
    trainings, evaluations = jobs(spec)
    todo_train = [j for j in trainings if not j.done()]
    todo_eval = [j for j in evaluations if not j.done()]
    log(
        f"sweep {spec.run}: {len(todo_train)} of {len(trainings)} trainings and {len(todo_eval)} of "
        f"{len(evaluations)} evaluations to run"
    )
    bar = tqdm(total=len(todo_train) + len(todo_eval), desc="sweep jobs")
    try:
        if workers == 1 and not address:
            for job in [*todo_train, *todo_eval]:
                interrupt.check()  # between jobs too: an interrupted sweep never starts the next one
                log(run_job(spec, job))
                bar.update(1)
        else:
            _run_on_ray(spec, todo_train, todo_eval, workers, address, bar, log)
    finally:
        bar.close()
    for task in spec.tasks:
        folder = spec.folder(task)
        config = load_task(task, domains=spec.domains)
        if spec.screenshots:
            from invman.evaluation.screenshots import screenshots

            shipped = config.directory / "policy.zip"
            screenshots(config, spec.eval_seeds[0], folder / "figures", policy=shipped if shipped.is_file() else None)
        commands = [j.command for j in [*trainings, *evaluations] if j.task == task]
        write_json(folder / "meta.json", _merged_meta(folder / "meta.json", config.env_id, spec, commands, started))
        report = write_report(folder)
    return report


def _merged_meta(path: Path, env_id: str, spec: Spec, commands: list[str], started: float) -> dict[str, Any]:
    """The run folder's meta.json with this sweep's commands added: what is there already (a
    machine's description, earlier commands) is kept, so a sweep over part of the rows loses nothing."""
    meta: dict[str, Any] = {}
    if path.is_file():
        try:
            meta = json.loads(path.read_text(encoding="utf-8"))
        except (ValueError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{path}: not a JSON object ({exc}); move it away or fix it") from exc
    meta.setdefault("machine", "CPU only; ManiSkill3 CPU sim, software Vulkan")
    meta.setdefault("task", env_id)
    meta.setdefault("eval_seeds", spec.eval_seeds_text)
    meta.setdefault("train_seeds", spec.train_seeds_text)
    meta.setdefault("steps", spec.steps)
    meta["commands"] = list(dict.fromkeys([*meta.get("commands", []), *commands]))
    meta["last_sweep_wall_s"] = round(time.monotonic() - started, 1)
    return meta


STOP_WAIT_S = 60.0  # how long interrupted jobs get to save their checkpoints


def _run_on_ray(
    spec: Spec,
    trainings: list[Job],
    evaluations: list[Job],
    workers: int | None,
    address: str | None,
    bar: Any,
    log: Callable[[str], None],
) -> None:
    """The jobs as Ray tasks of one CPU each; an evaluation waits for its training."""
    from invman.evaluation.distributed import start_ray

    ray = start_ray(workers, address)
    remote = ray.remote(num_cpus=1, max_retries=1)(run_job)
    by_training = {(j.task, j.label, j.seed): remote.remote(spec, j) for j in trainings}
    waiting = {ref: job for ref, job in ((r, j) for j, r in zip(trainings, by_training.values(), strict=True))}
    try:
        _drain(ray, remote, spec, waiting, by_training, list(evaluations), bar, log)
    except KeyboardInterrupt:
        _stop(ray, waiting, log)
        raise


def _stop(ray: Any, waiting: dict[Any, Job], log: Callable[[str], None]) -> None:
    """Ctrl-C or SIGTERM: the running jobs get a KeyboardInterrupt of their own (a training saves its
    checkpoint there, as in one process), are waited for, and Ray is shut down."""
    for ref in waiting:
        ray.cancel(ref, force=False)
    done, left = ray.wait(list(waiting), num_returns=len(waiting), timeout=STOP_WAIT_S) if waiting else ([], [])
    log(f"sweep interrupted: {len(done)} running job(s) stopped{f', {len(left)} did not stop in time' if left else ''}")
    ray.shutdown()


def _drain(
    ray: Any,
    remote: Any,
    spec: Spec,
    waiting: dict[Any, Job],
    by_training: dict[Any, Any],
    queued: list[Job],
    bar: Any,
    log: Callable[[str], None],
) -> None:
    """Submit each evaluation once its training is done; log each job as it ends."""
    from invman.evaluation.distributed import DistributedError

    while waiting or queued:
        ready_evals = [
            j for j in queued if (j.task, j.label, j.seed) not in by_training or _finished(ray, by_training, j)
        ]
        for job in ready_evals:
            queued.remove(job)
            waiting[remote.remote(spec, job)] = job
        if not waiting:
            continue
        ready, _ = ray.wait(list(waiting), num_returns=1, timeout=1.0)  # a second at a time: a safe point
        interrupt.check()
        if not ready:
            continue
        (ref,) = ready
        job = waiting.pop(ref)
        try:
            log(ray.get(ref))
        except ray.exceptions.RayError as exc:
            cause = getattr(exc, "cause", None)
            detail = str(cause) if isinstance(cause, InvmanError) else str(exc).splitlines()[0][:200]
            raise DistributedError(f"sweep job failed, twice: {job.command}: {detail}") from None
        bar.update(1)
        if job.kind == "train":
            by_training.pop((job.task, job.label, job.seed), None)


def _finished(ray: Any, by_training: dict[Any, Any], job: Job) -> bool:
    ref = by_training.get((job.task, job.label, job.seed))
    return ref is None or bool(ray.wait([ref], timeout=0)[0])
