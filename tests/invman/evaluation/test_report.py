import json
import shutil

import pytest

from invman.cli import main
from invman.errors import ConfigError
from invman.evaluation.report import write_report


def _eval(method, success, distances, failing=None):
    episodes = [{"distance_mm": d, "failing": failing[i] if failing else []} for i, d in enumerate(distances)]
    return {
        "method": method,
        "n": len(distances),
        "distance_mm_mean": sum(distances) / len(distances),
        "distance_mm_std": 1.0,
        "success_at_1cm": success,
        "fence_violations": 0.0,
        "wall_s": 1.0,
        "episodes": episodes,
    }


def test_report_from_a_run_folder(tmp_path):
    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "prefix.json").write_text(json.dumps(_eval("prefix", 0.2, [15.0, 12.0])))
    for seed, success in ((0, 1.0), (1, 0.5)):
        (tmp_path / "eval" / f"ours-seed{seed}.json").write_text(json.dumps(_eval("ours", success, [1.0, 2.0])))
    train = tmp_path / "train" / "ours-seed0"
    train.mkdir(parents=True)
    (train / "train.json").write_text(
        json.dumps({"steps": 100, "wall_s": 5, "final_eval": {"success": 1.0, "distance_mm": 1.0}})
    )
    (train / "curve.json").write_text(json.dumps([{"steps": 50, "success": 0.5}, {"steps": 100, "success": 1.0}]))
    report = write_report(tmp_path).read_text()
    assert "| Symbolic prefix (no RL) | 13.50 ± 1.00 | 20.0 % |" in report
    assert "75.0 ± 25.0 %" in report  # two training seeds: mean ± std of their success rates
    assert "16.6 ± 6.6" in report  # the paper's number beside ours
    assert "| ours-seed0 | 100 | 5 | 100 | 100 |" in report  # first 90 % and 98 %: the curve's step 100
    for png in ("reward_shape.png", "learning_curves.png", "distances.png"):
        assert (tmp_path / "figures" / png).stat().st_size > 1000


def test_report_needs_an_eval_folder(tmp_path):
    with pytest.raises(ConfigError, match="no eval/"):
        write_report(tmp_path)
    assert main(["report", str(tmp_path)]) == 2


def test_eval_and_train_bad_input(capsys, tmp_path):
    cases = [
        ["eval", "--task", "pushcube", "--method", "policy", "--seeds", "0:10"],  # no policy
        ["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "1000000:1000010"],  # training seeds
        ["eval", "--task", "pushcube", "--method", "prefix", "--seeds", "5:5"],
        ["eval", "--task", "pushcube", "--method", "policy", "--seeds", "0:2", "--policy", str(tmp_path / "none.zip")],
        ["train", "--task", "pushcube", "--steps", "0", "--seed", "0", "--out", str(tmp_path / "t")],
        ["train", "--task", "pushcube", "--steps", "10000", "--seed", "0", "--out", str(tmp_path / "t"), "--resume"],
        [
            "train",
            "--task",
            "pushcube",
            "--steps",
            "100",
            "--seed",
            "0",
            "--out",
            str(tmp_path / "t"),
            "--set",
            "base=x",
        ],
    ]
    errors = []
    for argv in cases:
        assert main(argv) == 2, argv
        errors.append(capsys.readouterr().err)
        assert "error:" in errors[-1]
    assert "no checkpoint" in errors[-2]
    assert "unknown base controller 'x'; valid are ['none', 'restore', 'restore_hold']" in errors[-1]


def test_a_task_without_residual_section_gets_the_shipped_settings(tmp_path, pushcube):
    from invman.tasks.config import load_task
    from invman.tasks.settings import ResidualSettings

    text = (pushcube.directory / "task.toml").read_text()
    (tmp_path / "task.toml").write_text(text[: text.index("[residual]")])
    (tmp_path / "primitives.pddl").write_text((pushcube.directory / "primitives.pddl").read_text())
    assert load_task(tmp_path / "task.toml").residual == ResidualSettings() == pushcube.residual


def test_table2(tmp_path):
    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "ours-seed0.json").write_text(json.dumps(_eval("ours", 1.0, [1.0, 1.0])))
    (tmp_path / "eval" / "two_sided-seed0.json").write_text(
        json.dumps(_eval("ours", 0.9, [1.0, 3.0], failing=[[], ["at_pose(cube,src)", "holding(cube)"]]))
    )
    report = write_report(tmp_path).read_text()
    table2 = report[report.index("## Table 2") : report.index("## Figures")]
    assert "| Fences with tanh (two-sided) | 2.00 ± 1.00 | 90.0 % |" in table2
    assert "| 10 % | at_pose(cube,src) 1, holding(cube) 1 |" in table2  # what failed, counted over episodes
    assert "| Unbounded margin (no tanh) | not trained with this configuration" in table2
    assert "| **Symbolic + SAC residual over the restore base (shipped)** | 1.00 ± 1.00 | 100.0 % |" in table2


def test_learned_vs_base_pairs_episodes_by_seed(tmp_path):
    def evaluation(distances):
        data = _eval("ours", 1.0, distances)
        for seed, episode in enumerate(data["episodes"]):
            episode["seed"] = seed
        return json.dumps(data)

    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "scripted.json").write_text(evaluation([1.0, 2.0, 3.0, 4.0]))
    (tmp_path / "eval" / "ours-seed0.json").write_text(evaluation([0.5, 2.5, 1.0, 4.0]))
    (tmp_path / "eval" / "ours-seed1.json").write_text(evaluation([1.0, 1.0, 1.0, 1.0]))
    report = write_report(tmp_path).read_text()
    paired = report[report.index("## Learned vs base") :]
    assert "| base controller alone (scripted) | 2.50 |" in paired
    # seed 0: closer on episodes 0 and 2, farther on 1, equal on 3; mean difference (-0.5 + 0.5 - 2) / 4
    assert "| ours-seed0 | 2.00 | 3.77 | 50 % | 2 / 1 | -0.500 |" in paired
    # the signed-rank test drops the tie: three differences, all negative, two-sided p = 2 / 2**3
    assert "| ours-seed1 | 1.00 | 1.00 | 100 % | 3 / 0 | -1.500 | 0.25 |" in paired
    # over both seeds: averaged (0.75, 1.75, 1.0, 2.5) against (1, 2, 3, 4), all four closer; the p95
    # is the median of the seeds' (3.77 and 1.00), within 2 mm 6 of the 8 episodes
    assert "| **ours, over 2 seeds** | 1.50 | 2.39 | 75 % | 4 / 0 | -1.000 | 0.12 |" in paired
    assert (tmp_path / "figures" / "learned_vs_base.png").stat().st_size > 1000


def test_training_runs_show_what_tensorboard_logged(tmp_path):
    from torch.utils.tensorboard import SummaryWriter

    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "ours-seed0.json").write_text(json.dumps(_eval("ours", 1.0, [1.0, 1.0])))
    train = tmp_path / "train" / "unbounded-seed0"
    train.mkdir(parents=True)
    (train / "train.json").write_text(json.dumps({"steps": 100, "wall_s": 5, "final_eval": {}}))
    writer = SummaryWriter(str(train / "tb" / "sac_1"))
    for step, (loss, alpha) in enumerate([(2.0, 0.05), (900.0, 0.05), (40.0, 0.05)]):
        writer.add_scalar("train/critic_loss", loss, step)
        writer.add_scalar("train/ent_coef", alpha, step)
    writer.close()
    assert "| 40 (900) | 0.05 |" in write_report(tmp_path).read_text()  # last (largest) critic loss
    shutil.rmtree(train / "tb")  # not committed: the cached figures stand in
    assert "| 40 (900) | 0.05 |" in write_report(tmp_path).read_text()
    (train / "diagnostics.json").unlink()
    assert "| the last (trained before runs chose) | not logged | not logged |" in write_report(tmp_path).read_text()
    chosen = {"steps": 75, "success": 0.95, "distance_mm": 2.25, "fence_violation_rate": 0.0}
    (train / "train.json").write_text(json.dumps({"steps": 100, "wall_s": 5, "final_eval": {}, "chosen_eval": chosen}))
    assert "| 75: 95 %, 2.2 mm | not logged |" in write_report(tmp_path).read_text()  # the policy the run yields
    ranked = [{"policy": "policy_last.zip", "success": 0.99, "distance_mm": 1.5, "fence_violation_rate": 0.0}]
    choice = {"episodes": 100, "policy": "policy_last.zip", "ranked": ranked}
    summary = {"steps": 100, "wall_s": 5, "final_eval": {}, "chosen_eval": chosen, "choice": choice}
    (train / "train.json").write_text(json.dumps(summary))
    assert (
        "| 75: 95 %, 2.2 mm (the last: 99 %, 1.5 mm on 100 validation episodes) |" in write_report(tmp_path).read_text()
    )


def test_the_report_has_a_table_for_every_task_folder_under_the_run(tmp_path):
    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "prefix.json").write_text(json.dumps(_eval("prefix", 0.2, [15.0, 12.0])))
    other = tmp_path / "stackcube"
    (other / "eval").mkdir(parents=True)
    (other / "meta.json").write_text(json.dumps({"task": "StackCube-v1"}))
    (other / "eval" / "prefix.json").write_text(json.dumps(_eval("prefix", 0.9, [3.0, 1.0])))
    report = write_report(tmp_path).read_text()
    assert "### StackCube-v1 ([report](stackcube/REPORT.md))" in report
    assert "| Symbolic prefix (no RL) | 2.00 ± 1.00 | 90.0 % |" in report
    assert "Not evaluated: ours, replan, scripted" in report


def test_sac_alone_gets_its_curves_per_seed_and_success_by_perturbation(tmp_path):
    from invman.evaluation.report import perturbation_mm

    (tmp_path / "eval").mkdir()
    seeds = range(20)
    moved = [perturbation_mm(seed, 0.02, 1) for seed in seeds]
    for label in ("prefix", "reward_alone-seed0", "ours-seed0"):
        result = _eval(label, 0.5, [5.0] * len(seeds))
        for seed, episode in zip(seeds, result["episodes"], strict=True):
            episode.update(seed=seed, success=label != "prefix" or moved[seed] < 10)
        (tmp_path / "eval" / f"{label}.json").write_text(json.dumps(result))
    run = tmp_path / "train" / "reward_alone-seed0"
    run.mkdir(parents=True)
    (run / "train.json").write_text(json.dumps({"steps": 100, "wall_s": 5, "final_eval": None}))
    curve = [
        {"steps": s, "success": v, "distance_mm": 15 - 10 * v, "radius": 0.01 + 0.01 * v}
        for s, v in ((0, 0.15), (50, 0.5), (100, 0.9))
    ]
    (run / "curve.json").write_text(json.dumps(curve))
    report = write_report(tmp_path).read_text()
    assert "SAC alone (the paper's method" in report and "## SAC alone: the learning" in report
    for png in ("reward_alone_curves.png", "success_by_perturbation.png"):
        assert (tmp_path / "figures" / png).stat().st_size > 1000
    assert all(0 <= m <= 20 * 2**0.5 for m in moved) and max(moved) > 10  # mm, within the square's corner


@pytest.mark.parametrize(
    ("name", "content", "says"),
    [
        ("eval/prefix.json", "garbage", "not JSON"),
        ("eval/prefix.json", "[1, 2]", "a list where a dict belongs"),
        ("eval/prefix.json", '{"n": "many"}', "n is 'many'"),
        ("train/ours-seed0/train.json", "[]", "a list where a dict belongs"),
        ("train/ours-seed0/curve.json", '{"steps": 1}', "a dict where a list belongs"),
    ],
)
def test_a_damaged_file_of_invmans_own_is_named_not_a_traceback(tmp_path, name, content, says):
    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "prefix.json").write_text(json.dumps(_eval("prefix", 0.2, [15.0, 12.0])))
    run = tmp_path / "train" / "ours-seed0"
    run.mkdir(parents=True)
    (run / "train.json").write_text(json.dumps({"steps": 100, "wall_s": 5, "final_eval": None}))
    (tmp_path / name).write_text(content)
    with pytest.raises(ConfigError, match=says):
        write_report(tmp_path)
    assert main(["report", str(tmp_path)]) == 2


def test_table2_with_sac_alone_beside_the_papers_rows(tmp_path):
    (tmp_path / "eval").mkdir()
    budgets = (("reward_alone", 1.0), ("reward_alone_100k", 0.95), ("two_sided_alone", 0.2), ("unbounded_alone", 0.0))
    for label, success in budgets:
        evaluation = _eval("ours", success, [3.0, 20.0], failing=[[], ["at_pose(cube,src)"]])
        for seed, episode in enumerate(evaluation["episodes"]):
            episode |= {"seed": seed, "success": episode["distance_mm"] < 10}
        (tmp_path / "eval" / f"{label}-seed0.json").write_text(json.dumps(evaluation))
    text = write_report(tmp_path).read_text()
    section = text[text.index("## Table 2 with SAC alone") :]
    assert "| Fences with tanh (two-sided), SAC alone | 11.50 ± 1.00 | 20.0 % |" in section
    assert "| 10 % | at_pose(cube,src) 1 |" in section  # the paper's two_sided, and what failed
    assert "| Unbounded margin (no tanh), SAC alone |" in section and "| 0 % |" in section
    # ours at the variants' budget, not the longer run of Table 1
    assert "at the variants' budget** | 11.50 ± 1.00 | 95.0 % |" in section and "| 100.0 % |" not in section
    assert section.splitlines()[4].endswith("| no curves |")  # on the way: no training runs in this folder
    curves = {
        "two_sided_alone-seed0": [(0, 0.0, 0.0), (50, 0.2, 0.9), (100, 0.6, 0.5)],
        "reward_alone-seed0": [
            (0, 0.0, 0.0),
            (50, 1.0, 0.0),
            (100, 1.0, 0.0),
            (150, 0.0, 1.0),
            (200, 0.0, 1.0),
        ],
    }
    for name, points in curves.items():
        (tmp_path / "train" / name).mkdir(parents=True)
        (tmp_path / "train" / name / "train.json").write_text(json.dumps({"steps": points[-1][0], "wall_s": 5}))
        curve = [{"steps": n, "success": s, "distance_mm": 5.0, "fence_violation_rate": f} for n, s, f in points]
        (tmp_path / "train" / name / "curve.json").write_text(json.dumps(curve))
    section = write_report(tmp_path).read_text()
    section = section[section.index("## Table 2 with SAC alone") :]
    assert "| at_pose(cube,src) 1 | 0.40 / 2 |" in section  # the second half of the variants' budget, 100 steps
    assert "| 1.00 / 0 |" in section  # ours at that budget, not after it, from the runs its row stands for
    own = tmp_path / "train" / "reward_alone_100k-seed0"
    own.mkdir()
    (own / "train.json").write_text(json.dumps({"steps": 100, "wall_s": 5}))
    (own / "curve.json").write_text(
        json.dumps([{"steps": n, "success": 0.5, "distance_mm": 5.0} for n in (0, 50, 100)])
    )
    section = write_report(tmp_path).read_text()
    section = section[section.index("## Table 2 with SAC alone") :]
    assert "| 0.50 / 0 |" in section  # a row with runs of its own reads them


def test_the_critics_values_stand_beside_the_runs_held_out_success(tmp_path):
    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "two_sided_alone-seed1.json").write_text(json.dumps(_eval("ours", 0.97, [3.0, 20.0])))
    values = {"steps": 100000, "samples": 5000, "reward_min": -1.5, "reward_max": 3.2, "alpha": 0.01}
    values |= {"bound_low": -80.0, "bound_high": 160.0, "q_min": -3.0, "q_p1": 0.0, "q_median": 40.0}
    values |= {"q_p99": 170.0, "q_max": 200.0, "outside": 0.087}
    for name in ("two_sided_alone-seed1", "unbounded_alone-seed1"):
        (tmp_path / "train" / name).mkdir(parents=True)
        (tmp_path / "train" / name / "critic_values.json").write_text(json.dumps(values))
    text = write_report(tmp_path).read_text()
    section = text[text.index("## The critics' values") :]
    assert "| two_sided_alone-seed1 | 100000 | 97 % | -1.50 .. 3.20 | -80 .. 160 | 40 / 170 / 200 | 8.7 % |" in section
    assert "| unbounded_alone-seed1 | 100000 | not evaluated |" in section


def test_a_damaged_critic_values_file_is_named(tmp_path):
    (tmp_path / "eval").mkdir()
    (tmp_path / "train" / "ours-seed0").mkdir(parents=True)
    (tmp_path / "train" / "ours-seed0" / "critic_values.json").write_text('{"steps": "late"}')
    with pytest.raises(ConfigError, match=r"critic_values.json is not a run's critic values .*: steps is 'late'"):
        write_report(tmp_path)
