"""Paper Fig. 3: the scene at the start, after the forward skill, after the symbolic prefix, after the residual."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from invman.evaluation.methods import episode_offset
from invman.pipeline import forward_operator, run_prefix, target_for
from invman.planners.builtin import BfsPlanner
from invman.residual.env import episode_from_here
from invman.residual.policy import acting, load_policy, rollout
from invman.runtime.atomic import write_bytes_via
from invman.sim.world import World
from invman.tasks.config import TaskConfig

MOMENTS = ("a_start", "b_after_forward", "c_after_prefix", "d_after_residual")


def _frame(world: World) -> np.ndarray:
    image = world.env.render()
    array = image.detach().cpu().numpy() if hasattr(image, "detach") else np.asarray(image)
    return np.asarray(array.reshape(-1, *array.shape[-3:])[0], dtype=np.uint8)


def screenshots(config: TaskConfig, seed: int, out: str | Path, policy: str | Path | None = None) -> dict[str, Path]:
    """Render the four moments of one episode (software Vulkan) and write them as PNGs plus a strip."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    frames: dict[str, np.ndarray] = {}
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    model: Any = load_policy(policy, config, target) if policy is not None else None
    world = World(config, render=True)
    try:
        prefix = run_prefix(
            config,
            world,
            seed,
            BfsPlanner(),
            extraction,
            target,
            on_start=lambda w: frames.__setitem__("a_start", _frame(w)),
            on_forward=lambda w: frames.__setitem__("b_after_forward", _frame(w)),
        )
        env, obs, _ = episode_from_here(
            config, world, prefix.target, episode_offset(seed, config.residual.perturbation, target)
        )
        _frame(world)  # the first frame after a teleport still shows the old pose
        frames["c_after_prefix"] = _frame(world)
        if model is not None:
            rollout(env, obs, acting(model))
        frames["d_after_residual"] = _frame(world)
    finally:
        world.close()
    written = {}
    for name in MOMENTS:
        written[name] = write_bytes_via(
            out / f"fig3_{name}.png", lambda tmp, n=name: plt.imsave(tmp, frames[n], format="png")
        )
    fig, axes = plt.subplots(1, 4, figsize=(12, 3.3), dpi=110)
    titles = [
        "(a) start",
        f"(b) after forward {config.forward_skill}",
        "(c) after symbolic prefix (+ perturbation)",
        "(d) after residual policy",
    ]
    for ax, name, title in zip(axes, MOMENTS, titles, strict=True):
        ax.imshow(frames[name])
        ax.set_title(title, fontsize=8)
        ax.axis("off")
    fig.tight_layout()
    written["strip"] = write_bytes_via(out / "fig3_run.png", lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return written
