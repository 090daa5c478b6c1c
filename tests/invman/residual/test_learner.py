"""DemoSAC's critic step is SAC's step with the actor's rate at zero and alpha held, minus the
wasted actor pass; its combined actor step (cloning + normalised -Q) does not depend on the reward's scale."""

import copy

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import SAC

from invman.residual.learner import DemoSAC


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
        policy_kwargs={"net_arch": [32, 32]},
    )
    if critic_only:  # SAC draws the actor loss's actions first: the same draw, unused, keeps the streams aligned

        def train(gradient_steps: int, batch_size: int = 64) -> None:
            th.randn(batch_size, 1)
            DemoSAC.train(model, gradient_steps, batch_size)

        model.train = train  # type: ignore[method-assign]
    else:  # SAC's own step; its actor step then runs at a zero rate, its alpha held
        model.train = lambda gradient_steps, batch_size=64: SAC.train(model, gradient_steps, batch_size)  # type: ignore[method-assign]

        def frozen_actor(optimizers: list) -> None:
            SAC._update_learning_rate(model, optimizers)
            for group in model.actor.optimizer.param_groups:
                group["lr"] = 0.0

        model._update_learning_rate = frozen_actor  # type: ignore[method-assign]
        model.ent_coef_optimizer = None
        model.ent_coef_tensor = th.exp(model.log_ent_coef.detach())
    model.learn(150)
    return model


def test_critic_only_step_matches_sac_with_a_frozen_actor():
    ours, sacs = _trained(critic_only=True), _trained(critic_only=False)
    for name in ("critic", "critic_target", "actor"):
        a, b = getattr(ours, name).state_dict(), getattr(sacs, name).state_dict()
        for key in a:
            np.testing.assert_allclose(a[key].numpy(), b[key].numpy(), rtol=1e-5, atol=1e-6, err_msg=f"{name}.{key}")
    assert float(ours.log_ent_coef) == float(sacs.log_ent_coef) == 0.0  # alpha held at its start (1)
    assert ours._n_updates == sacs._n_updates == 100


class _DictObservation(gym.ObservationWrapper):
    """Pendulum with its observation under one key, as the residual env's dict observation."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.observation_space = gym.spaces.Dict({"obs": env.observation_space})

    def observation(self, observation: np.ndarray) -> dict:
        return {"obs": observation}


def _actor_after_one_step(model: DemoSAC, q_scale: float, q_weight: float) -> dict:
    model = copy.deepcopy(model)
    model.q_weight = q_weight
    with th.no_grad():  # every Q value times q_scale: the critics' last layers scaled
        for q_net in model.critic.q_networks:
            q_net[-1].weight.mul_(q_scale)
            q_net[-1].bias.mul_(q_scale)
    observations = {"obs": th.as_tensor(np.random.default_rng(1).uniform(-1, 1, (32, 3)), dtype=th.float32)}
    np.random.seed(2)  # the cloning batch
    th.manual_seed(3)  # the policy's sampled actions
    model._actor_step(observations, batch_size=16)
    return {k: v.clone() for k, v in model.actor.state_dict().items()}


def test_combined_actor_step_is_invariant_to_the_reward_scale():
    env = _DictObservation(gym.make("Pendulum-v1"))
    model = DemoSAC("MultiInputPolicy", env, seed=0, device="cpu", bc_weight=1.0)
    rng = np.random.default_rng(0)
    model.set_demonstrations({"obs": rng.uniform(-1, 1, (64, 3))}, rng.uniform(-1, 1, (64, 1)))
    before = {k: v.clone() for k, v in model.actor.state_dict().items()}
    one, ten = _actor_after_one_step(model, 1.0, 0.5), _actor_after_one_step(model, 10.0, 0.5)
    clone_only = _actor_after_one_step(model, 1.0, 0.0)
    for key in before:
        np.testing.assert_allclose(one[key].numpy(), ten[key].numpy(), rtol=1e-4, atol=1e-6, err_msg=key)
    moved = [key for key in before if not th.allclose(one[key], before[key])]
    assert moved  # the step changed the actor ...
    assert any(not th.allclose(one[key], clone_only[key]) for key in before)  # ... and the critic steered it
