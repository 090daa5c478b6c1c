"""Evaluations on Ray: the same results as serial, on a two-node cluster too; bad workers and addresses."""

from __future__ import annotations

import time

import pytest

from invman.cli import main
from invman.errors import ConfigError
from invman.evaluation.distributed import evaluate_distributed
from invman.evaluation.methods import evaluate
from invman.runtime.options import parse_workers

ray = pytest.importorskip("ray")


def _episodes(results):
    return [{k: v for k, v in r.__dict__.items() if k != "wall_s"} for r in results]


@pytest.fixture(scope="module")
def serial(pushcube):
    return _episodes(evaluate(pushcube, "prefix", range(3, 6), progress=False))


# enough episodes that both workers are still busy seconds after they start: with only three, a
# fast machine finishes them before the kill lands
KILLED_RUN_SEEDS = range(3, 11)


@pytest.mark.sim
def test_two_local_workers_give_the_serial_results(pushcube, serial):
    import os

    from invman.evaluation.distributed import start_ray

    try:
        results = evaluate_distributed(str(pushcube.directory), "prefix", range(3, 6), None, "bfs", 2, progress=False)
        # the local workers run at the driver's priority, not Ray's default nice 15
        niceness = start_ray(2, None).get(ray.remote(lambda: os.nice(0)).remote())
    finally:
        ray.shutdown()
    assert _episodes(results) == serial  # in seed order, wall times aside
    assert niceness == os.nice(0)


@pytest.mark.sim
def test_a_two_node_cluster_gives_the_serial_results(pushcube, serial):
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    cluster.add_node(num_cpus=1)
    try:
        results = evaluate_distributed(
            str(pushcube.directory), "prefix", range(3, 6), None, "bfs", None, address=cluster.address, progress=False
        )
        assert len({n["NodeID"] for n in ray.nodes() if n["Alive"]}) == 2
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert _episodes(results) == serial


def test_bad_workers_and_addresses(capsys):
    for bad in ["0", "-1", "x", "²"]:
        with pytest.raises(ConfigError, match="--workers"):
            parse_workers(bad)
    assert parse_workers("auto") is None and parse_workers("3") == 3
    argv = ["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "0:2"]
    assert main([*argv, "--workers", "0"]) == 2
    started = time.monotonic()
    assert main([*argv, "--address", "127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "127.0.0.1:1" in err and "no Ray cluster answers" in err and time.monotonic() - started < 10


def test_sweep_specs_are_checked_before_anything_runs(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    cases = {
        'tasks = ["nosuch"]\n[trained.ours]\n': "unknown task 'nosuch'",
        'untrained = ["ours"]\n': "untrained method(s) ['ours']",
        '[trained.ours]\nset = ["nosuch=1"]\n': "unknown setting",
        '[trained.ours]\nreward = "nope"\n': "reward 'nope'",
        "frobnicate = 1\n": "unknown key(s) ['frobnicate']",
    }
    for text, message in cases.items():
        spec.write_text(text)
        assert main(["sweep", str(spec)]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err


@pytest.mark.sim
def test_a_sweep_runs_once_and_resumes_by_skipping(tmp_path, capsys):
    small = '["handoff_pool=2", "critic_warmup=20", "eval_episodes=1", "eval_every=100", "choice_episodes=0"]'
    spec = tmp_path / "spec.toml"
    spec.write_text(
        f'run = "{tmp_path / "run"}"\nsteps = 150\ntrain_seeds = "0:1"\neval_seeds = "0:1"\nuntrained = ["prefix"]\n'
        f"screenshots = false\n[trained.ours]\nset = {small}\n"
    )
    assert main(["sweep", str(spec)]) == 0
    run = tmp_path / "run"
    assert (run / "train" / "ours-seed0" / "policy.zip").is_file() and (run / "eval" / "prefix.json").is_file()
    assert "critic_warmup=20" in (run / "meta.json").read_text() and (run / "REPORT.md").is_file()
    before = (run / "eval" / "ours-seed0.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["sweep", str(spec)]) == 0
    assert "0 of 1 trainings and 0 of 2 evaluations to run" in capsys.readouterr().out
    assert (run / "eval" / "ours-seed0.json").stat().st_mtime_ns == before


@pytest.mark.sim
def test_a_worker_killed_mid_episode_is_replaced_and_its_episode_retried(pushcube):
    import os
    import signal
    import subprocess
    import threading

    outcome: dict = {}

    def run():
        try:
            outcome["results"] = evaluate_distributed(
                str(pushcube.directory), "prefix", KILLED_RUN_SEEDS, None, "bfs", 2, progress=False
            )
        except Exception as exc:  # reported to the test below
            outcome["error"] = exc

    thread = threading.Thread(target=run)
    thread.start()
    try:
        victim = None
        deadline = time.monotonic() + 120
        while victim is None and time.monotonic() < deadline and thread.is_alive():
            time.sleep(0.5)
            # Ray titles an actor's process ray::EpisodeWorker while it runs
            found = subprocess.run(["pgrep", "-f", "ray::EpisodeWorker"], capture_output=True, text=True)
            pids = [int(pid) for pid in found.stdout.split()]
            victim = pids[0] if len(pids) >= 2 else None
        assert victim, "no worker came up"
        time.sleep(4)  # inside its first episode (a simulator takes seconds to start)
        os.kill(victim, signal.SIGKILL)
        thread.join(timeout=240)
    finally:
        thread.join(timeout=240)
        ray.shutdown()
    assert "error" not in outcome, outcome.get("error")
    assert _episodes(outcome["results"]) == _episodes(evaluate(pushcube, "prefix", KILLED_RUN_SEEDS, progress=False))
