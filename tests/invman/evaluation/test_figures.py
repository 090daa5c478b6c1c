import numpy as np
import pytest

from invman.evaluation.figures import _seed_band, distance_histogram_png, distance_shares, learning_curve_png, method_of


def test_runs_group_by_method():
    assert method_of("ours-seed2") == "ours"
    assert method_of("rl_only_clone-seed10") == "rl_only_clone"
    assert method_of("ours") == "ours"
    assert method_of("ours-seedx") == "ours-seedx"  # not a seed suffix: the name stays


def test_seed_band_on_the_steps_every_run_reached():
    short = [{"steps": 10, "success": 0.5}, {"steps": 20, "success": 1.0}]
    long = [*short[:1], {"steps": 20, "success": 0.0}, {"steps": 30, "success": 1.0}]
    steps, mean, low, high = _seed_band([short, long], "success")
    assert steps == [10, 20]  # step 30 only one run reached
    np.testing.assert_allclose(mean, [50.0, 50.0])
    np.testing.assert_allclose(low, [50.0, 0.0])
    np.testing.assert_allclose(high, [50.0, 100.0])


def test_learning_curves_of_several_seeds(tmp_path):
    curve = [{"steps": s, "success": 0.1 * k, "train_success": 0.05 * k} for k, s in enumerate((10, 20, 30))]
    path = learning_curve_png({"ours-seed0": curve, "ours-seed1": curve[:2], "prefix": curve}, tmp_path / "c.png")
    assert path.stat().st_size > 1000


def test_distance_shares_keep_every_episode():
    bins = np.logspace(-1, 3, 41)
    shares = distance_shares([0.01, 0.5, 4600.0, 2.0], bins)  # a cube knocked 4.6 m away still counts
    assert shares.sum() == 100.0
    assert shares[0] == 25.0 and shares[-1] == 25.0


def test_distance_histogram_png(tmp_path):
    path = distance_histogram_png({"ours": [0.5, 0.7], "prefix": [15.0], "empty": []}, tmp_path / "d.png")
    assert path.stat().st_size > 1000


def test_distance_histogram_needs_a_distance(tmp_path):
    with pytest.raises(ValueError, match="every method's list is empty"):
        distance_histogram_png({"ours": []}, tmp_path / "d.png")


def test_seed_curves_draw_each_restored_object_where_there_are_several(tmp_path, monkeypatch):
    from invman.evaluation import figures

    points = [
        {
            "steps": s,
            "success": 0.1,
            "distance_mm": 20.0 - s / 1000,
            "by_object": {
                "cubeA": {"distance_mm": 5.0, "restored": 0.5},
                "cubeC": {"distance_mm": 20.0 - s / 1000, "restored": 0.1},
            },
        }
        for s in (0, 2500, 5000)
    ]
    older = [{key: value for key, value in points[0].items() if key != "by_object"}, *points[1:]]  # a resumed run's
    drawn: list[list[str]] = []
    measured = figures._objects
    monkeypatch.setattr(figures, "_objects", lambda curve: drawn.append(measured(curve)) or drawn[-1])
    path = figures.seed_curves_png({"seed0": points, "seed1": older}, tmp_path / "s.png", {"seed0": 5000})
    assert path.stat().st_size > 1000
    assert drawn and all(objects == ["cubeA", "cubeC"] for objects in drawn)
    assert measured([{"steps": 0, "success": 0.0, "distance_mm": 1.0}]) == []  # one object: one line
