import json

from invman.residual.checkpoint import save_checkpoint


def test_checkpoint_swap_leaves_a_loadable_model(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", gym.make("Pendulum-v1"), learning_starts=10, buffer_size=200, seed=0, device="cpu")
    model.learn(20)
    target = tmp_path / "checkpoint"
    save_checkpoint(model, target, {"steps": 20})
    save_checkpoint(model, target, {"steps": 40})  # the second save replaces the first whole
    assert json.loads((target / "state.json").read_text()) == {"steps": 40}
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    from stable_baselines3.sac.policies import MlpPolicy

    from invman.residual.checkpoint import load_checkpoint_model

    env = gym.make("Pendulum-v1")
    known = {"policy_class": MlpPolicy, "observation_space": env.observation_space, "action_space": env.action_space}
    known["train_freq"] = TrainFreq(1, TrainFrequencyUnit.STEP)
    again = load_checkpoint_model(SAC, target, env, known)
    assert again.replay_buffer.size() == model.replay_buffer.size()
    # the previous checkpoint is kept beside the newest one; no temporary folder is left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint", "checkpoint.prev"]
    assert json.loads((tmp_path / "checkpoint.prev" / "state.json").read_text()) == {"steps": 20}
