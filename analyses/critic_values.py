"""Do a training run's Q values stay inside what its rewards allow? The paper's "values diverge", measured.

For each training run folder (``invman train --out DIR``; it needs ``DIR/checkpoint/``, the last
checkpoint with its replay buffer), samples transitions from the replay buffer and prints the critic's
Q(s, a) against the returns the stored rewards allow: with per-step rewards in [r_min, r_max] and the
entropy term at most alpha x max log pi, every discounted return lies in [r_min - alpha max log pi,
r_max] / (1 - gamma). The share of samples outside it is the divergence.

    python analyses/critic_values.py results/train/ours-seed0 results/train/unbounded-seed0 ...

With ``--write`` each run's figures also go to ``DIR/critic_values.json``, which the report reads:
the checkpoint is not committed, the values are.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def critic_values(run: Path, samples: int, seed: int) -> dict[str, float]:
    """Q of the stored actions on ``samples`` replay transitions, and the range the rewards allow."""
    import gymnasium as gym
    import torch as th
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    from stable_baselines3.sac.policies import MultiInputPolicy

    from invman.residual.buffer_file import read_buffer
    from invman.residual.learner import ResidualSAC
    from invman.residual.policy import stored_data, unpickled_free

    checkpoint = run / "checkpoint"
    if not (checkpoint / "model.zip").is_file() or not (checkpoint / "replay_buffer.npz").is_file():
        raise SystemExit(f"error: {run} has no checkpoint/model.zip and replay_buffer.npz; give a training run folder")
    arrays, meta = read_buffer(checkpoint / "replay_buffer.npz")
    keys = sorted(name.split("/", 1)[1] for name in arrays if name.startswith("observations/"))
    space = gym.spaces.Dict(
        {k: gym.spaces.Box(-np.inf, np.inf, arrays[f"observations/{k}"].shape[2:], np.float32) for k in keys}
    )
    # nothing of the file is unpickled: its spaces are the buffer's, its policy class SAC's own
    known = {
        "policy_class": MultiInputPolicy,
        "observation_space": space,
        "action_space": gym.spaces.Box(-1.0, 1.0, (4,), np.float32),
        "train_freq": TrainFreq(1, TrainFrequencyUnit.STEP),  # read, not trained: any frequency
        "replay_buffer_class": None,
        "replay_buffer_kwargs": {},
        "buffer_size": 1,
    }
    path = checkpoint / "model.zip"
    model = ResidualSAC.load(path, device="cpu", custom_objects=unpickled_free(stored_data(path), known))
    stored = len(arrays["rewards"]) if meta["full"] else meta["pos"]
    index = np.random.default_rng(seed).integers(0, stored, samples)
    observations = {k: th.as_tensor(arrays[f"observations/{k}"][index, 0]) for k in keys}
    actions = th.as_tensor(arrays["actions"][index, 0])
    with th.no_grad():
        q = model.min_q(observations, actions).numpy()
        _, log_prob = model.actor.action_log_prob(observations)
    rewards = arrays["rewards"][:stored, 0]
    alpha = float(model.ent_coef_now())
    low = (rewards.min() - alpha * max(0.0, float(log_prob.max()))) / (1 - model.gamma)
    high = rewards.max() / (1 - model.gamma)
    return {
        "steps": int(model.num_timesteps),
        "samples": samples,
        "reward_min": float(rewards.min()),
        "reward_max": float(rewards.max()),
        "alpha": alpha,
        "bound_low": float(low),
        "bound_high": float(high),
        "q_min": float(q.min()),
        "q_p1": float(np.percentile(q, 1)),
        "q_median": float(np.median(q)),
        "q_p99": float(np.percentile(q, 99)),
        "q_max": float(q.max()),
        "outside": float(np.mean((q < low) | (q > high))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--samples", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--write", action="store_true", help="also write DIR/critic_values.json for the report")
    args = parser.parse_args()
    print(
        "| run | reward per step | alpha | returns allowed | Q(s, a): min / 1 % / median / 99 % / max | outside |",
        "|---|---|---|---|---|---|",
        sep="\n",
    )
    for run in args.runs:
        v = critic_values(run, args.samples, args.seed)
        if args.write:
            from invman.runtime.atomic import write_json

            write_json(run / "critic_values.json", v)
        print(
            f"| {run.name} | {v['reward_min']:.2f} .. {v['reward_max']:.2f} | {v['alpha']:.3g} | "
            f"{v['bound_low']:.0f} .. {v['bound_high']:.0f} | {v['q_min']:.0f} / {v['q_p1']:.0f} / "
            f"{v['q_median']:.0f} / {v['q_p99']:.0f} / {v['q_max']:.0f} | {100 * v['outside']:.1f} % |",
            flush=True,
        )


if __name__ == "__main__":
    main()
