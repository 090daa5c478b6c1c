import json

from invman.residual.train import _save_checkpoint, curriculum_blend, curriculum_radius


def test_checkpoint_swap_leaves_a_loadable_model(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", gym.make("Pendulum-v1"), learning_starts=10, buffer_size=200, seed=0, device="cpu")
    model.learn(20)
    target = tmp_path / "checkpoint"
    _save_checkpoint(model, target, {"steps": 20})
    _save_checkpoint(model, target, {"steps": 40})  # the second save replaces the first whole
    assert json.loads((target / "state.json").read_text()) == {"steps": 40}
    again = SAC.load(target / "model.zip", device="cpu")
    again.load_replay_buffer(target / "replay_buffer.pkl")
    assert again.replay_buffer.size() == model.replay_buffer.size()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint"]  # no temporary folders left


def test_curricula_ramp_to_the_real_handoff(pushcube):
    assert curriculum_radius(pushcube, 0, 1000) == pushcube.residual.curriculum_start
    assert curriculum_radius(pushcube, 10**6, 1000) == pushcube.residual.perturbation
    assert curriculum_blend(pushcube, 10**6, 1000) == 1.0
