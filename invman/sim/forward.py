"""Scripted skills run as forward demonstrations (and the symbolic plan's primitives)."""

from __future__ import annotations

from tqdm import tqdm

from invman.config import TaskConfig
from invman.demos import Demo
from invman.errors import ConfigError
from invman.sim.primitives import PrimitiveResult, Primitives
from invman.sim.skills import run_named
from invman.sim.world import World


def run_skill(primitives: Primitives, config: TaskConfig, skill: str) -> PrimitiveResult:
    """Run ``skill`` on the objects its task.toml binding names."""
    args = tuple(p.bound_to for p in config.skill(skill))
    return run_named(skill, primitives, args)  # type: ignore[no-any-return]


def record_demos(config: TaskConfig, n: int, seed: int, skill: str | None = None, progress: bool = True) -> list[Demo]:
    """Run the forward skill from ``n`` resets (seeds seed .. seed+n-1) and record each demo."""
    if n < 1:
        raise ConfigError(f"-n must be >= 1, got {n}")
    skill = skill or config.forward_skill
    parameters = config.skill(skill)
    world = World(config)
    demos = []
    try:
        for episode_seed in tqdm(range(seed, seed + n), desc=f"demos {skill}", disable=not progress):
            start = world.reset(episode_seed)
            result = run_skill(Primitives(world), config, skill)
            demos.append(
                Demo(
                    skill=skill,
                    binding={p.name: p.bound_to for p in parameters},
                    start=start,
                    end=world.scene(),
                    seed=episode_seed,
                    success=result.success and world.success(),
                )
            )
    finally:
        world.close()
    return demos
