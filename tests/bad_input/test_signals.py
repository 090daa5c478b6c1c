"""Class 2 of the second sweep, signals: SIGTERM or Ctrl-C at a random moment ends eval and train within
5 s with exit 130 and "interrupted", never swallowed by a finaliser; a training's checkpoint resumes."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

INVMAN = str(Path(sys.executable).with_name("invman"))


def _interrupt(argv: list[str], after_s: float, signum: int) -> tuple[int, str, float]:
    """Start invman, send ``signum`` after ``after_s``; its exit code, stderr and seconds from signal to exit."""
    process = subprocess.Popen([INVMAN, *argv], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(after_s)
    sent = time.monotonic()
    os.kill(process.pid, signum)
    _, err = process.communicate(timeout=60)
    return process.returncode, err, time.monotonic() - sent


def _check(code: int, err: str, took: float) -> None:
    assert code == 130 and "interrupted" in err, (code, err[-800:])
    assert "Exception ignored" not in err and "Traceback" not in err, err[-800:]
    assert took <= 5.0, f"{took:.1f} s from the signal to the exit"


@pytest.mark.sim
@pytest.mark.parametrize("draw", range(4))
def test_eval_stops_on_a_signal_at_a_random_moment(draw):
    rng = random.Random(draw)
    signum = (signal.SIGTERM, signal.SIGINT)[draw % 2]
    argv = ["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "0:40"]
    _check(*_interrupt(argv, rng.uniform(3.0, 9.0), signum))


@pytest.mark.sim
def test_train_stops_on_a_signal_saves_its_checkpoint_and_resumes(tmp_path):
    out = tmp_path / "run"
    small = [
        "--set",
        "handoff_pool=2",
        "--set",
        "critic_warmup=50",
        "--set",
        "eval_episodes=1",
        "--set",
        "choice_episodes=0",
    ]
    argv = ["train", "--task", "pushcube", "--steps", "5000", "--seed", "0", "--out", str(out), *small]
    process = subprocess.Popen([INVMAN, *argv], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / "curve.json").is_file() and time.monotonic() < deadline:  # training has begun
        time.sleep(0.2)
    time.sleep(random.Random(7).uniform(0.5, 4.0))
    sent = time.monotonic()
    os.kill(process.pid, signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    _check(process.returncode, err, time.monotonic() - sent)
    stopped = json.loads((out / "checkpoint" / "state.json").read_text())["steps"]
    assert 0 < stopped < 5000
    done = subprocess.run([INVMAN, *argv[:4], str(stopped + 50), *argv[5:], "--resume"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-800:]
    assert json.loads((out / "train.json").read_text())["steps"] == stopped + 50


@pytest.mark.sim
def test_a_sweep_over_ray_workers_stops_on_sigterm_and_its_trainings_save_checkpoints(tmp_path):
    """ray.init makes SIGTERM a sys.exit in the driver (rc 1 or 134, Ray's C++ dump, no checkpoint);
    invman's handler is put back and the running jobs get a KeyboardInterrupt of their own."""
    run = tmp_path / "run"
    spec = tmp_path / "spec.toml"
    spec.write_text(
        f'run = "{run}"\ntasks = ["pushcube"]\nsteps = 20000\ntrain_seeds = "0:1"\neval_seeds = "0:2"\nuntrained = []\n'
        '[trained.ours]\nset = ["handoff_pool=2", "critic_warmup=50", "eval_episodes=1", "choice_episodes=0"]\n'
    )
    process = subprocess.Popen(
        [INVMAN, "sweep", str(spec), "--workers", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 240
    while not (run / "train" / "ours-seed0" / "curve.json").is_file() and time.monotonic() < deadline:
        time.sleep(0.5)  # the training has begun in its Ray worker
    time.sleep(3.0)
    sent = time.monotonic()
    os.kill(process.pid, signal.SIGTERM)
    _, err = process.communicate(timeout=120)
    assert "invman sweep: interrupted" in err and "*** SIG" not in err, err[-800:]
    _check(process.returncode, err, time.monotonic() - sent)
    stopped = json.loads((run / "train" / "ours-seed0" / "checkpoint" / "state.json").read_text())["steps"]
    assert 0 < stopped < 20000
