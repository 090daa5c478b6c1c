"""ResidualSAC: its warm-up step is SAC's critic step alone; it starts at a zero residual, acts with its
policy from the first step, and its file says which base it acts over."""

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import SAC

from invman.residual.learner import OPEN_FINGERS, ResidualSAC
from invman.residual.policy import acting


def _model(**kwargs) -> ResidualSAC:
    return ResidualSAC(
        "MlpPolicy",
        gym.make("Pendulum-v1"),
        learning_starts=50,
        batch_size=32,
        buffer_size=500,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [32, 32]},
        **kwargs,
    )


def _trained(critic_only: bool) -> ResidualSAC:
    model = _model(critic_warmup=10**6)
    if not critic_only:  # SAC's own step; its actor step then runs at a zero rate, its alpha held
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


def test_warm_up_step_is_sacs_critic_step_with_a_frozen_actor():
    ours, sacs = _trained(critic_only=True), _trained(critic_only=False)
    for name in ("critic", "critic_target", "actor"):
        a, b = getattr(ours, name).state_dict(), getattr(sacs, name).state_dict()
        for key in a:
            np.testing.assert_allclose(a[key].numpy(), b[key].numpy(), rtol=1e-5, atol=1e-6, err_msg=f"{name}.{key}")
    assert float(ours.log_ent_coef) == float(sacs.log_ent_coef) == 0.0  # alpha held at its start (1)
    assert ours._n_updates == sacs._n_updates == 100


def test_the_actor_moves_only_after_the_warm_up():
    model = _model(critic_warmup=60)
    start = {k: v.clone() for k, v in model.actor.state_dict().items()}
    model.learn(100)  # 50 updates, all in the warm-up
    assert all(th.equal(start[k], v) for k, v in model.actor.state_dict().items())
    model.learn(50, reset_num_timesteps=False)  # updates 51-100: the actor trains from the 61st
    assert any(not th.equal(start[k], v) for k, v in model.actor.state_dict().items())


def test_it_starts_at_a_zero_residual_with_a_small_spread_and_acts_from_the_first_step():
    model = _model(initial_std=0.05)
    obs = np.random.default_rng(0).uniform(-1, 1, (64, 3)).astype(np.float32)
    assert np.all(model.predict(obs, deterministic=True)[0] == 0.0)
    model.learn(40)  # before learning_starts SAC would act uniformly in [-1, 1]
    actions = model.replay_buffer.actions[:40].reshape(-1)
    assert np.abs(actions).max() < 0.3 and 0.02 < actions.std() < 0.1


class _FourEntries(gym.Env):
    """An env with invman's action layout (dx, dy, dz, gripper), for the learner's first mean."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)

    def reset(self, *, seed=None, options=None):
        return np.zeros(3, np.float32), {}

    def step(self, action):
        return np.zeros(3, np.float32), 0.0, False, False, {}


def test_with_no_base_the_first_mean_holds_the_arm_and_the_fingers_open():
    obs = np.random.default_rng(0).uniform(-1, 1, (8, 3)).astype(np.float32)
    for gripper, fingers in (("target", OPEN_FINGERS), ("delta", 0.0)):  # a move's 0 leaves them open
        model = ResidualSAC("MlpPolicy", _FourEntries(), seed=0, device="cpu", base="none", gripper=gripper)
        np.testing.assert_allclose(model.predict(obs, deterministic=True)[0], [[0.0, 0.0, 0.0, fingers]] * 8, atol=1e-6)


def test_a_saved_policy_knows_its_base_scale_and_gripper(tmp_path):
    model = _model(base="none", residual_scale=0.5, gripper="delta")
    model.save(tmp_path / "policy.zip")
    loaded = SAC.load(tmp_path / "policy.zip", device="cpu")
    assert (loaded.base, loaded.residual_scale, loaded.gripper) == ("none", 0.5, "delta")
    # a file from before the gripper was recorded moved its fingers to the entry's target
    older = _model(base="none", residual_scale=0.5)
    del older.gripper
    older.save(tmp_path / "older.zip")
    older_loaded = SAC.load(tmp_path / "older.zip", device="cpu")
    assert not hasattr(older_loaded, "gripper")
    with th.no_grad():
        older_loaded.actor.mu.bias.fill_(float(np.arctanh(0.25)))
    np.testing.assert_allclose(acting(older_loaded)(np.zeros(3, dtype=np.float32)), [0.25], atol=1e-4)
    loaded = SAC.load(tmp_path / "policy.zip", device="cpu")
    with th.no_grad():
        loaded.actor.mu.bias.fill_(float(np.arctanh(0.5)))  # a residual of 1.0 in Pendulum's [-2, 2] box
    np.testing.assert_allclose(acting(loaded)(np.zeros(3, dtype=np.float32)), [0.5], atol=1e-4)


def test_after_the_warm_up_without_a_penalty_the_step_is_sacs():
    ours = _model(critic_warmup=0, residual_penalty=0.0)  # each made just before it learns: making one reseeds torch
    ours.learn(120)
    sacs = _model(critic_warmup=0, residual_penalty=0.0)
    sacs.train = lambda gradient_steps, batch_size=64: SAC.train(sacs, gradient_steps, batch_size)  # type: ignore[method-assign]
    sacs.learn(120)
    for name in ("critic", "critic_target", "actor"):
        a, b = getattr(ours, name).state_dict(), getattr(sacs, name).state_dict()
        for key in a:
            np.testing.assert_allclose(a[key].numpy(), b[key].numpy(), rtol=1e-5, atol=1e-6, err_msg=f"{name}.{key}")
    assert float(ours.log_ent_coef) == float(sacs.log_ent_coef) != 0.0  # alpha tuned as SAC tunes it


def test_the_penalty_keeps_the_residual_smaller():
    free = _model(critic_warmup=0, residual_penalty=0.0)
    free.learn(300)
    held = _model(critic_warmup=0, residual_penalty=100.0)
    held.learn(300)
    obs = np.random.default_rng(0).uniform(-1, 1, (256, 3)).astype(np.float32)
    size = [np.abs(m.predict(obs, deterministic=True)[0]).mean() for m in (free, held)]
    assert size[1] < 0.5 * size[0]


def test_the_installed_sb3_is_the_release_line_the_hooks_were_checked_against():
    import stable_baselines3

    from invman.residual.learner import TESTED_SB3

    # the learner changes SAC through its optimizers, buffers and train(): a new SB3 release may move
    # them, so a release outside the tested line must be checked (test_learner.py) before it is allowed
    assert stable_baselines3.__version__.split(".")[:2] == TESTED_SB3.split("."), stable_baselines3.__version__


def test_the_learner_copies_no_training_loop():
    import inspect

    from invman.residual import learner

    source = inspect.getsource(learner.ResidualSAC.train)
    assert "super().train(" in source and "replay_buffer.sample" not in source
