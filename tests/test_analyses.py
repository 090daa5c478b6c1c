"""The analyses read finished runs as invman writes them now (a checkpoint without pickle)."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "analyses"))


@pytest.mark.sim
def test_critic_values_reads_a_checkpoint_of_this_code(pushcube, tmp_path):
    from critic_values import critic_values

    from invman.residual.train import train

    small = dataclasses.replace(
        pushcube.residual, handoff_pool=2, critic_warmup=50, eval_episodes=1, checkpoint_every=200, choice_episodes=0
    )
    train(dataclasses.replace(pushcube, residual=small), 300, 0, tmp_path / "run", progress=False)
    values = critic_values(tmp_path / "run", samples=200, seed=0)
    assert values["bound_low"] <= values["bound_high"] and 0.0 <= values["outside"] <= 1.0
