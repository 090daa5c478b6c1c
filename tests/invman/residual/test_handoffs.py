"""The handoff posture on the simulator (where the residual's arm starts), and pools made over processes."""

from __future__ import annotations

import numpy as np
import pytest

from invman.residual.handoffs import make_pool, perturb, restore, settle_posture


def _tcp_x(world) -> float:
    return float(world.unwrapped.agent.tcp.pose.p[0, 0])


@pytest.mark.sim
def test_a_handoff_beyond_the_upright_reach_is_pitched_so_the_hand_moves_outward(pushcube, handoff_setup):
    world, handoffs, _ = handoff_setup
    restore(world, handoffs[0], pushcube.control_mode)
    # the cube set out at x = 0.16 (StackCube's cubes lie there): upright, the base mode's IK stops short
    perturb(world, "obj", np.array([0.16 - world.position("cube")[0], 0.0]))
    settle_posture(world, pushcube.residual.handoff_height, ["cube"])
    start = _tcp_x(world)
    for _ in range(6):  # 3 cm targets outward: upright, the hand stops within 5 mm of the start
        world.env.step(np.array([0.3, 0.0, 0.0, 1.0], dtype=np.float32))
    assert _tcp_x(world) > start + 0.025


def _same_state(a, b) -> bool:
    import torch

    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same_state(a[k], b[k]) for k in a)
    return torch.equal(a, b) if isinstance(a, torch.Tensor) else a == b


@pytest.mark.sim
def test_a_pool_made_by_two_worker_processes_is_the_pool_made_in_one(pushcube):
    seeds = range(1_000_000, 1_000_003)
    serial = make_pool(pushcube, "handoff", seeds, workers=1, progress=False)
    spread = make_pool(pushcube, "handoff", seeds, workers=2, progress=False)
    assert [s.seed for s in serial] == [s.seed for s in spread] == list(seeds)  # in seed order
    for one, other in zip(serial, spread, strict=True):
        assert _same_state(one.state, other.state)
        assert one.pose_positions == other.pose_positions and one.waived == other.waived


def _pool_workers(pid: int) -> list[int]:
    from pathlib import Path

    children = Path(f"/proc/{pid}/task/{pid}/children")
    found = children.read_text().split() if children.exists() else []
    return [int(c) for c in found if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]


def _running(pid: int) -> bool:
    from pathlib import Path

    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.sim
def test_the_pool_workers_of_a_killed_run_exit_with_it():
    """SIGKILL gives the pool no shutdown: each worker watches its parent and leaves when it is gone."""
    import subprocess
    import sys
    import time

    script = (
        "from invman.tasks.config import load_task\n"
        "from invman.residual.handoffs import make_pool\n"
        "make_pool(load_task('pushcube'), 'handoff', range(1_000_000, 1_000_032), workers=2, progress=False)\n"
    )
    run = subprocess.Popen([sys.executable, "-c", script])
    try:
        deadline = time.monotonic() + 120
        while len(workers := _pool_workers(run.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.5)
        assert len(workers) == 2, "the pool's two workers never started"
    finally:
        run.kill()
        run.wait()
    deadline = time.monotonic() + 30
    while any(_running(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not any(_running(w) for w in workers)


@pytest.mark.sim
def test_a_pool_is_made_once_for_every_run_and_env_of_the_same_settings(pushcube, tmp_path, monkeypatch):
    """The seeds are fixed, so a pool is a function of its key: a second run's is the first's, read."""
    import dataclasses

    from invman.residual import handoffs

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    config = dataclasses.replace(pushcube, residual=dataclasses.replace(pushcube.residual, handoff_pool=2))
    first = handoffs.training_pool(config, "handoff", tmp_path / "one" / "handoffs.pt", progress=False)
    assert handoffs.pool_cache(config, "handoff").is_file()

    def no_pool(*args, **kwargs):
        raise AssertionError("made again")

    monkeypatch.setattr(handoffs, "make_pool", no_pool)
    second = handoffs.training_pool(config, "handoff", tmp_path / "two" / "handoffs.pt", progress=False)
    assert [s.seed for s in second] == [s.seed for s in first]
    assert all(_same_state(a.state, b.state) for a, b in zip(first, second, strict=True))
    assert (tmp_path / "two" / "handoffs.pt").is_file()  # the run keeps its own copy (select --handoffs)
    other = dataclasses.replace(config, residual=dataclasses.replace(config.residual, handoff_pool=3))
    with pytest.raises(AssertionError, match="made again"):  # other settings: another pool, made
        handoffs.training_pool(other, "handoff", tmp_path / "three" / "handoffs.pt", progress=False)
