"""The report's fitted-predicates section: parameters beside the hand-set ones, episodes paired by seed."""

from __future__ import annotations

import json

import pytest

from invman.errors import ConfigError
from invman.evaluation.fit_report import fitted_section


def _evaluation(distances, successes):
    episodes = [
        {"seed": s, "distance_mm": d, "success": ok} for s, (d, ok) in enumerate(zip(distances, successes, strict=True))
    ]
    return {"method": "prefix", "n": len(episodes), "episodes": episodes}


def test_the_section_pairs_episodes_by_seed(tmp_path):
    folder = tmp_path / "fit"
    folder.mkdir()
    fit = {
        "task": "pushcube",
        "forward_demos": 3,
        "primitive_demos": 6,
        "predicates": {
            "gripper_open": {
                "parameters": [{"parameter": "w_min", "value": 0.0583, "hand_set": 0.06, "rule": "separated"}]
            },
            "at_pose": {"parameters": [{"parameter": "tau", "value": 0.01, "hand_set": 0.01, "rule": "requirement"}]},
        },
    }
    (folder / "fit.json").write_text(json.dumps(fit))
    (folder / "prefix-hand_set.json").write_text(json.dumps(_evaluation([1.0, 2.0, 3.0], [True, True, False])))
    (folder / "prefix-fitted.json").write_text(json.dumps(_evaluation([1.5, 2.0, 3.0], [True, False, False])))
    text = "\n".join(fitted_section(tmp_path))
    assert "| gripper_open | w_min | 0.0583 | 0.06 | separated |" in text
    assert "| at_pose | tau" not in text  # the user's requirement is not a fitted number
    assert "| prefix (3 seeds) | 2.00 ± 0.82, 67 % | 2.17 ± 0.62, 33 % | +0.17 ± 0.24 | 1 (seeds 1) |" in text


def test_no_fit_folder_no_section_and_a_bad_file_is_named(tmp_path):
    assert fitted_section(tmp_path) == []
    (tmp_path / "fit").mkdir()
    (tmp_path / "fit" / "fit.json").write_text("[1, 2]")
    with pytest.raises(ConfigError, match="fit.json is not invman fit --json output"):
        fitted_section(tmp_path)
