"""The per-object critic: a sum of one network's values over the restored objects, so one object's
numbers move only its own term; files with it load back, and files without it are SB3's as before."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from hypothesis import given, settings
from hypothesis import strategies as st

from invman.errors import ConfigError
from invman.residual.critic import PerObjectCritic, ResidualPolicy
from invman.residual.learner import ResidualSAC
from invman.residual.observation import ObservationLayout
from invman.tasks.settings import SacSettings

LITERALS = 5  # literal terms in the observation besides the goals'


class GoalEnv(gym.Env):
    """A residual-shaped goal env without a simulator: k objects laid out as ObservationLayout lays them."""

    def __init__(self, objects: int) -> None:
        self.layout = ObservationLayout(LITERALS, objects)
        self.observation_space = self.layout.space()
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self._rng = np.random.default_rng(0)

    def _obs(self) -> dict[str, np.ndarray]:
        return {key: self._rng.normal(size=box.shape).astype(np.float32) for key, box in self.observation_space.items()}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._obs(), {}

    def step(self, action):
        return self._obs(), float(-np.abs(action).sum()), False, False, {}


def _model(objects: int, critic: str = "per_object") -> ResidualSAC:
    policy = {"net_arch": [16, 16], **({"critic": critic} if critic != "joint" else {})}
    return ResidualSAC(
        ResidualPolicy,
        GoalEnv(objects),
        learning_starts=20,
        batch_size=16,
        buffer_size=200,
        seed=0,
        device="cpu",
        base="none",
        residual_scale=0.25,
        policy_kwargs=policy,
    )


CRITIC = _model(2).critic


def _with_object(obs: dict[str, th.Tensor], donor: dict[str, th.Tensor], i: int, k: int) -> dict[str, th.Tensor]:
    """``obs`` with object ``i``'s own numbers taken from ``donor``."""
    out = {key: value.clone() for key, value in obs.items()}
    width, time_left = ObservationLayout.width_at(k), ObservationLayout.time_left_at(k)
    for key in ("achieved_goal", "desired_goal"):
        out[key][:, 3 * i : 3 * i + 3] = donor[key][:, 3 * i : 3 * i + 3]
    out["observation"][:, 3 * i : 3 * i + 3] = donor["observation"][:, 3 * i : 3 * i + 3]
    start = width + 1 + 2 * i
    out["observation"][:, start : start + 2] = donor["observation"][:, start : start + 2]
    assert start + 2 <= time_left
    return out


def _states(critic, g, batch: int) -> tuple[dict[str, th.Tensor], dict[str, th.Tensor]]:
    space = critic.observation_space
    return tuple(  # type: ignore[return-value]
        {key: th.as_tensor(g.normal(size=(batch, *box.shape)).astype(np.float32)) for key, box in space.items()}
        for _ in range(2)
    )


def _change_from(critic, a, donor, moved: int, actions) -> tuple[np.ndarray, np.ndarray]:
    """The change in each twin's value when object ``moved``'s numbers become the donor's: from ``a``, and
    from ``a`` with the other object's numbers changed as well."""
    b = _with_object(a, donor, 1 - moved, 2)
    with th.no_grad():
        from_a = critic(_with_object(a, donor, moved, 2), actions)[0] - critic(a, actions)[0]
        from_b = critic(_with_object(b, donor, moved, 2), actions)[0] - critic(b, actions)[0]
    return from_a.numpy(), from_b.numpy()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), moved=st.sampled_from([0, 1]))
def test_one_objects_numbers_move_only_its_own_term(seed, moved):
    # additive over the objects: what object `moved`'s numbers change does not depend on the other's
    g = np.random.default_rng(seed)
    a, donor = _states(CRITIC, g, 3)
    actions = th.as_tensor(g.uniform(-1, 1, (3, 4)).astype(np.float32))
    from_a, from_b = _change_from(CRITIC, a, donor, moved, actions)
    np.testing.assert_allclose(from_a, from_b, rtol=1e-4, atol=1e-5)


def test_a_joint_critic_is_not_additive():
    # the property above is the per-object critic's, not any critic's: SB3's joint one fails it
    joint = _model(2, "joint").critic
    assert not isinstance(joint, PerObjectCritic)
    a, donor = _states(joint, np.random.default_rng(1), 8)
    from_a, from_b = _change_from(joint, a, donor, 0, th.zeros(8, 4))
    assert not np.allclose(from_a, from_b, atol=1e-5)


def test_it_trains_saves_and_loads_back_as_a_per_object_critic(tmp_path):
    model = _model(2)
    model.learn(60)
    model.save(tmp_path / "policy.zip")
    loaded = ResidualSAC.load(tmp_path / "policy.zip", device="cpu", custom_objects={"policy_class": ResidualPolicy})
    assert isinstance(loaded.critic, PerObjectCritic)
    for key, value in model.critic.state_dict().items():
        assert th.equal(value, loaded.critic.state_dict()[key]), key
    obs = GoalEnv(2).reset()[0]
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])


def test_a_joint_critic_files_policy_kwargs_stay_sb3s():
    assert "critic" not in SacSettings().sb3_kwargs()["policy_kwargs"]
    assert SacSettings(critic="per_object").sb3_kwargs()["policy_kwargs"]["critic"] == "per_object"
    assert "critic" not in SacSettings(critic="per_object").sb3_kwargs()  # not an argument of SAC itself


def test_an_unknown_critic_is_refused_naming_it():
    with pytest.raises(ConfigError, match=r"critic must be one of \['joint', 'per_object'\], got 'attention'"):
        SacSettings(critic="attention")
    with pytest.raises(ConfigError, match="got 'attention'"):
        _model(2, "attention")
