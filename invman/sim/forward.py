"""Scripted skills run as forward demonstrations (and the symbolic plan's primitives)."""

from __future__ import annotations

from tqdm import tqdm

from invman.errors import ConfigError
from invman.sim.primitives import PrimitiveResult, Primitives
from invman.sim.skills import run_named
from invman.sim.world import World
from invman.tasks.config import TaskConfig
from invman.tasks.demos import Demo


def run_skill(primitives: Primitives, config: TaskConfig, skill: str) -> PrimitiveResult:
    """Run ``skill`` on the objects its task.toml binding names."""
    args = tuple(p.bound_to for p in config.skill(skill))
    primitives.world.narrate(f"forward skill: {skill}({', '.join(args)})")
    return run_named(primitives.world.skills, skill, primitives, args)  # type: ignore[no-any-return]


def run_forward(primitives: Primitives, config: TaskConfig) -> PrimitiveResult:
    """Run the task's forward execution: its skill, or each skill of its sequence in order (stopping at
    the first that fails)."""
    results = []
    for skill in config.forward_skills:
        results.append(run_skill(primitives, config, skill))
        if not results[-1].success:
            break
    if len(results) == 1 and len(config.forward_skills) == 1:
        return results[0]
    last = results[-1]
    reason = last.reason if last.success else f"{last.name} failed: {last.reason}"
    args = tuple(a for r in results for a in r.args)
    ok = last.success and len(results) == len(config.forward_skills)
    return PrimitiveResult(config.forward_skill, args, ok, sum(r.steps for r in results), reason)


def record_demos(
    config: TaskConfig,
    n: int,
    seed: int,
    skill: str | None = None,
    progress: bool = True,
    chain: tuple[str, ...] | None = None,
) -> list[Demo]:
    """Run the forward execution (or ``skill`` alone, or the skills of ``chain`` one after the other)
    from ``n`` resets (seeds seed .. seed+n-1) and record each skill's demo: a sequence gives one demo
    per step and seed, each starting where the step before ended.

    A chain's demos are the primitives' own (``invman fit``): each is judged by whether the primitive
    itself succeeded, not by the env's task success, which a pick followed by a place never reaches."""
    if n < 1:
        raise ConfigError(f"-n must be >= 1, got {n}")
    skills = chain if chain else (skill,) if skill else config.forward_skills
    for name in skills:
        config.skill(name)
    world = World(config)
    demos = []
    try:
        for episode_seed in tqdm(range(seed, seed + n), desc=f"demos {'+'.join(skills)}", disable=not progress):
            start = world.reset(episode_seed)
            primitives = Primitives(world)
            for index, name in enumerate(skills):
                primitives.unjudged = False
                result = run_skill(primitives, config, name)
                end = world.scene()
                last = index == len(skills) - 1
                demos.append(
                    Demo(
                        skill=name,
                        binding={p.name: p.bound_to for p in config.skill(name)},
                        start=start,
                        end=end,
                        seed=episode_seed,
                        # the env's own success flag judges the whole execution, so only its last step
                        success=None
                        if primitives.unjudged  # no thresholds yet (invman fit records these)
                        else result.success and (world.success() if last and not chain else True),
                    )
                )
                start = end
    finally:
        world.close()
    return demos
