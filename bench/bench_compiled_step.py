"""One SAC gradient step, eager against torch.compile (inductor), on one thread: does compiling cut
the per-op overhead that makes a small network's step slower than its arithmetic?

    python bench/bench_compiled_step.py --net 128 --batch 128
    python bench/bench_compiled_step.py --net 256 --batch 256

The step is SAC's (twin critics and their targets, a tanh-Gaussian actor, a tuned entropy
coefficient, Polyak averaging) on random batches of the SAC-alone env's sizes (30 observation
numbers, 4 action entries); it measures time, not learning. Prints the median of ``--rounds``
rounds of ``--steps`` steps, per mode.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
from torch import nn

OBS, ACT = 30, 4


def _mlp(inputs: int, outputs: int, width: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(inputs, width), nn.ReLU(), nn.Linear(width, width), nn.ReLU(), nn.Linear(width, outputs)
    )


def make_step(width: int, batch: int, compiled: bool):  # noqa: ANN201
    actor, q1, q2 = _mlp(OBS, 2 * ACT, width), _mlp(OBS + ACT, 1, width), _mlp(OBS + ACT, 1, width)
    t1, t2 = _mlp(OBS + ACT, 1, width), _mlp(OBS + ACT, 1, width)
    t1.load_state_dict(q1.state_dict())
    t2.load_state_dict(q2.state_dict())
    log_alpha = torch.zeros(1, requires_grad=True)
    critics = [*q1.parameters(), *q2.parameters()]
    targets = [*t1.parameters(), *t2.parameters()]
    actor_opt = torch.optim.Adam(actor.parameters(), 3e-4, foreach=True)
    critic_opt = torch.optim.Adam(critics, 3e-4, foreach=True)
    alpha_opt = torch.optim.Adam([log_alpha], 3e-4)

    def sample(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = actor(obs)
        mu, log_std = out[:, :ACT], out[:, ACT:].clamp(-20, 2)
        std = log_std.exp()
        u = mu + std * torch.randn_like(mu)
        a = torch.tanh(u)
        logp = (-0.5 * ((u - mu) / std) ** 2 - log_std - 0.9189385).sum(1) - torch.log(1 - a * a + 1e-6).sum(1)
        return a, logp

    def critic_grad(o, a, r, o2):  # noqa: ANN001, ANN202
        with torch.no_grad():
            a2, logp2 = sample(o2)
            x2 = torch.cat([o2, a2], 1)
            y = r + 0.98 * (torch.min(t1(x2), t2(x2)).squeeze(1) - log_alpha.exp() * logp2)
        x = torch.cat([o, a], 1)
        loss = 0.5 * ((q1(x).squeeze(1) - y) ** 2).mean() + 0.5 * ((q2(x).squeeze(1) - y) ** 2).mean()
        loss.backward()

    def actor_grad(o):  # noqa: ANN001, ANN202
        a, logp = sample(o)
        x = torch.cat([o, a], 1)
        ((log_alpha.exp().detach() * logp - torch.min(q1(x), q2(x)).squeeze(1)).mean()).backward()
        return logp

    if compiled:
        critic_grad, actor_grad = torch.compile(critic_grad), torch.compile(actor_grad)

    def step() -> None:
        o, o2 = torch.randn(batch, OBS), torch.randn(batch, OBS)
        a, r = torch.rand(batch, ACT) * 2 - 1, torch.randn(batch)
        critic_opt.zero_grad(set_to_none=True)
        critic_grad(o, a, r, o2)
        critic_opt.step()
        for p in critics:
            p.requires_grad_(False)
        actor_opt.zero_grad(set_to_none=True)
        logp = actor_grad(o)
        actor_opt.step()
        for p in critics:
            p.requires_grad_(True)
        alpha_opt.zero_grad()
        (-(log_alpha * (logp.detach() - ACT)).mean()).backward()
        alpha_opt.step()
        with torch.no_grad():
            torch._foreach_lerp_(targets, critics, 0.005)

    return step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--net", type=int, default=128, help="hidden width of both layers")
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    for mode in ("eager", "compiled"):
        step = make_step(args.net, args.batch, mode == "compiled")
        started = time.perf_counter()
        for _ in range(30):  # compiles on the first calls
            step()
        warm = time.perf_counter() - started
        rounds = []
        for _ in range(args.rounds):
            started = time.perf_counter()
            for _ in range(args.steps):
                step()
            rounds.append((time.perf_counter() - started) / args.steps * 1000)
        print(
            f"[{args.net},{args.net}] batch {args.batch} {mode:8s}: {statistics.median(rounds):.2f} ms a step "
            f"(rounds {min(rounds):.2f}-{max(rounds):.2f}; first 30 steps {warm:.1f} s)"
        )


if __name__ == "__main__":
    main()
