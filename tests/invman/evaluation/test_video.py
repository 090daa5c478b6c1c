"""Episode videos: real software rendering, each frame captioned with what the world was told runs."""

from __future__ import annotations

import numpy as np
import pytest

from invman.evaluation.video import EpisodeVideo


@pytest.mark.sim
def test_the_steps_of_a_world_become_captioned_frames(tmp_path, pushcube):
    import imageio.v3 as iio

    from invman.sim.world import World

    world = World(pushcube, render=True)
    try:
        world.reset(0)
        path, strip = tmp_path / "episode.mp4", tmp_path / "strip.png"
        with EpisodeVideo(world, path, strip) as video:
            world.narrate("phase one")
            for _ in range(3):
                world.step(np.array([0.0, 0.0, 0.0, 1.0], dtype=np.float32))
            world.narrate("phase two")
            world.step(np.array([0.0, 0.0, 0.5, 1.0], dtype=np.float32))
        assert video.frames == 4 and path.is_file() and not video.partial.exists()
        frames = list(iio.imiter(path))
        assert len(frames) == 4 and frames[0].shape[-1] == 3
        band = frames[0][:10].astype(float)  # the caption's dark band over the scene
        assert band.mean() < 60 and frames[0][200:300].astype(float).mean() > 60
        tiles = iio.imread(strip)  # one tile a phase: the last frame of each, a third of the size
        assert tiles.shape[0] == len(range(0, frames[0].shape[0], 3))
        assert tiles.shape[1] == 2 * (len(range(0, frames[0].shape[1], 3)) + 4)
    finally:
        world.close()


def test_a_video_that_cannot_be_written_is_refused_before_the_simulator_starts(capsys, tmp_path):
    from invman.cli import main

    def refused_cli(argv, says):
        assert main([str(a) for a in argv]) == 2
        err = capsys.readouterr().err
        assert says in err and err.count(chr(10)) == 1, err

    (tmp_path / "file").write_text("x")
    refused_cli(["run", "--task", "pushcube", "--seed", "0", "--video", tmp_path / "file" / "v.mp4"], "is a file")
    refused_cli(["run", "--task", "pushcube", "--seed", "0", "--video", tmp_path / "v.avi"], "ending in .mp4")
    run = ["run", "--task", "pushcube", "--seed", "0"]
    refused_cli([*run, "--strip", tmp_path / "s.png"], "give --video FILE.mp4 too")
    refused_cli([*run, "--video", tmp_path / "v.mp4", "--strip", tmp_path / "s.jpg"], "ending in .png")


@pytest.mark.sim
def test_eval_records_its_first_episodes_and_the_video_changes_no_number(tmp_path, pushcube):
    from invman.evaluation.methods import evaluate

    plain = evaluate(pushcube, "prefix", range(3, 5), progress=False)
    filmed = evaluate(pushcube, "prefix", range(3, 5), progress=False, videos=tmp_path, video_episodes=1)
    assert [r.distance_mm for r in plain] == [r.distance_mm for r in filmed]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["prefix-seed3.mp4"]
