"""DemoSAC's critic-only step is SAC's step with the actor's rate at zero, minus the wasted actor pass."""

import gymnasium as gym
import numpy as np
from stable_baselines3 import SAC

from invman.residual.demo_sac import DemoSAC


def _trained(critic_only: bool) -> DemoSAC:
    model = DemoSAC(
        "MlpPolicy",
        gym.make("Pendulum-v1"),
        learning_starts=50,
        batch_size=32,
        buffer_size=500,
        seed=0,
        device="cpu",
        bc_weight=0.0,
        rl_actor_scale=0.0,
        policy_kwargs={"net_arch": [32, 32]},
    )
    if not critic_only:  # SAC's own step; its actor step then runs at a zero rate
        model.train = lambda gradient_steps, batch_size=64: SAC.train(model, gradient_steps, batch_size)  # type: ignore[method-assign]
    model.learn(150)
    return model


def test_critic_only_step_matches_sac_with_a_frozen_actor():
    ours, sacs = _trained(critic_only=True), _trained(critic_only=False)
    for name in ("critic", "critic_target", "actor"):
        a, b = getattr(ours, name).state_dict(), getattr(sacs, name).state_dict()
        for key in a:
            np.testing.assert_allclose(a[key].numpy(), b[key].numpy(), rtol=1e-5, atol=1e-6, err_msg=f"{name}.{key}")
    assert float(ours.log_ent_coef) == float(sacs.log_ent_coef) != 0.0  # the entropy coefficient was tuned alike
    assert ours._n_updates == sacs._n_updates == 100
