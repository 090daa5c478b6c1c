"""invman fit without the simulator: labels from schemas and changes, thresholds, loud failures, and
the shipped tasks fitted from their committed demos giving the hand-set operators."""

from __future__ import annotations

import shutil

import pytest

from grounding import ObjectState, RobotState, SceneGraph
from grounding.repertoire import BOUNDS
from invman.api import extract, fit, load_task
from invman.errors import ConfigError
from invman.pipeline import target_for
from invman.symbolic.fitting import FitError, change_labels, examples_of, fit_predicates, schema_labels
from invman.symbolic.structs import Atom, Operator
from invman.tasks.config import load_task as load_config
from invman.tasks.demos import Demo
from invman.tasks.overrides import read_overlay

CUBE = (0.04, 0.04, 0.04)


def scene(cube=(0.0, 0.0, 0.02), tcp=(0.0, 0.0, 0.2), width=0.08, other=None) -> SceneGraph:
    objects = [ObjectState("cube", "block", cube, size=CUBE), ObjectState("src", "pose", (0.0, 0.0, 0.02))]
    if other is not None:
        objects.append(ObjectState("base", "block", other, size=CUBE))
    return SceneGraph(tuple(objects), RobotState(tcp, gripper_width=width))


PICK = Operator(
    "pick",
    (("?o", "block"), ("?p", "pose")),
    pre=frozenset({Atom("gripper_open")}),
    add=frozenset({Atom("holding", ("?o",)), Atom("tcp_near", ("?o",))}),
    delete=frozenset({Atom("gripper_open")}),
)
PLACE = Operator(
    "place",
    (("?o", "block"), ("?p", "pose")),
    pre=frozenset({Atom("holding", ("?o",))}),
    add=frozenset({Atom("gripper_open"), Atom("tcp_near", ("?o",))}),
    delete=frozenset({Atom("holding", ("?o",))}),
)
BINDING = {"o": "cube", "p": "src"}


def pick_place(seed: int, closed: float = 0.037) -> list[Demo]:
    start = scene(cube=(0.01 * seed, 0.0, 0.02), tcp=(0.01 * seed, 0.0, 0.2))
    held = scene(cube=(0.01 * seed, 0.0, 0.08), tcp=(0.01 * seed, 0.0, 0.085), width=closed)
    placed = scene(cube=(0.01 * seed, 0.0, 0.02), tcp=(0.01 * seed, 0.0, 0.12))
    return [Demo("pick", BINDING, start, held, seed, True), Demo("place", BINDING, held, placed, seed, True)]


def test_schemas_label_their_own_demos_and_a_failed_primitive_labels_nothing():
    demos = pick_place(0)
    labels = schema_labels(demos, {"pick": PICK, "place": PLACE})
    assert labels[(0, "start", "gripper_open()")][0] is True
    assert labels[(0, "end", "gripper_open()")][0] is False
    assert labels[(0, "end", "holding(cube)")][0] is True
    assert labels[(1, "end", "holding(cube)")][0] is False
    failed = [Demo("pick", BINDING, demos[0].start, demos[0].end, 0, False)]
    assert schema_labels(failed, {"pick": PICK}) == {}


def test_gripper_open_splits_open_from_closed_halfway_or_the_slack_past_open():
    demos = [d for seed in range(3) for d in pick_place(seed)]
    fits = fit_predicates(["gripper_open"], demos, (), {"pick": PICK, "place": PLACE}, {})
    (w_min,) = [p for p in fits["gripper_open"].parameters if p.parameter == "w_min"]
    assert w_min.rule == "separated (slack)"  # halfway (5.85 cm) lies further from open than the slack
    assert w_min.value == pytest.approx(0.08 - 0.02)
    assert fits["gripper_open"].positives == 6 and fits["gripper_open"].negatives == 3
    near = [d for seed in range(3) for d in pick_place(seed, closed=0.07)]  # a gap narrower than the slack
    (w_min,) = [
        p
        for p in fit_predicates(["gripper_open"], near, (), {"pick": PICK, "place": PLACE}, {})[
            "gripper_open"
        ].parameters
        if p.parameter == "w_min"
    ]
    assert w_min.rule == "separated" and w_min.value == pytest.approx((0.08 + 0.07) / 2)


def test_holding_bounds_one_sided_where_no_negative_lies_beyond():
    demos = [d for seed in range(3) for d in pick_place(seed)]
    fit_ = fit_predicates(["holding"], demos, (), {"pick": PICK, "place": PLACE}, {})["holding"]
    values = {p.parameter: p for p in fit_.parameters}
    assert values["w_lo"].rule == "one-sided" and values["w_lo"].value == pytest.approx(0.037 - 0.02)
    assert values["w_hi"].value > 0.037 and values["radius"].value > 0.005
    assert fit_.table()["temperature"] > 0


def test_a_reach_predicate_takes_in_every_distance_seen():
    demos = [d for seed in range(3) for d in pick_place(seed)]
    tcp_near = fit_predicates(["tcp_near"], demos, (), {"pick": PICK, "place": PLACE}, {})["tcp_near"]
    (delta,) = [p for p in tcp_near.parameters if p.parameter == "delta"]
    assert delta.rule == "one-sided (reach)"
    assert delta.value > 0.18  # the starts, 18 cm from the hand, are near too


def test_too_few_positives_are_refused_with_the_counts():
    demos = pick_place(0)
    with pytest.raises(FitError, match=r"gripper_open: 2 example\(s\) where it holds and 1 .* at least 3"):
        fit_predicates(["gripper_open"], demos, (), {"pick": PICK, "place": PLACE}, {})


def test_overlapping_positives_and_negatives_are_refused():
    demos = [d for seed in range(3) for d in pick_place(seed, closed=0.08)]  # the fingers never closed
    with pytest.raises(FitError, match=r"gripper_open: .* overlap: 3 negative\(s\)"):
        fit_predicates(["gripper_open"], demos, (), {"pick": PICK, "place": PLACE}, {})


def stack_demos() -> list[Demo]:
    demos = []
    for seed in range(3):
        base = (0.1 * seed, 0.1, 0.02)
        start = scene(cube=(0.1 * seed + 0.2, -0.1, 0.02), other=base)
        stacked = scene(cube=(0.1 * seed + 0.001, 0.1, 0.06), other=base)
        demos.append(Demo("stack", {"o": "cube", "base": "base"}, start, stacked, seed, True))
    return demos


def test_a_stacking_change_labels_on_and_a_noise_change_labels_nothing():
    demos = stack_demos()
    examples = examples_of("on", demos, ("block", "block"), BOUNDS["on"])
    labels = change_labels(examples, demos, BOUNDS["on"], ["stack"], slack=0.02)
    assert labels[(0, "end", "on(cube,base)")][0] is True
    assert labels[(0, "start", "on(cube,base)")][0] is False
    assert labels[(0, "end", "on(base,cube)")][0] is False  # under it: its bounds disagree, it holds in neither
    still = [Demo("stack", d.binding, d.start, d.start, d.seed, True) for d in demos]
    examples = examples_of("on", still, ("block", "block"), BOUNDS["on"])
    assert change_labels(examples, still, BOUNDS["on"], ["stack"], slack=0.02) == {}
    on = fit_predicates(["on"], demos, ["stack"], {}, {})["on"].table()
    assert on["tau_z"] < 0.04  # side by side (0.04 apart in z) is not on


def test_a_requirement_is_kept_and_asked_for():
    demos = [d for seed in range(3) for d in pick_place(seed)]
    at_pose = fit_predicates(["at_pose"], demos, (), {}, {"at_pose": {"tau": 0.01}})["at_pose"]
    assert "tau" not in at_pose.table() and at_pose.table()["scale"] == pytest.approx(0.02)
    with pytest.raises(FitError, match="requirement"):
        fit_predicates(["at_pose"], demos, (), {}, {})


@pytest.mark.parametrize("name", ["pushcube", "pullcube", "pickcube", "stackcube", "stackpyramid"])
def test_a_shipped_task_fitted_from_its_committed_demos_extracts_the_hand_set_operator(name):
    hand_set = load_task(name)
    report = fit(hand_set)  # committed generated/demos.json and primitive_demos.json: no simulator
    fitted = load_task(name, overlay=read_overlay_text(report.overlay()))
    for predicate, table in fitted.predicate_config.items():
        assert set(table) - {"tau", "types"} <= set(report.fits[predicate].table())  # no hand-set number left
    a, b = extract(hand_set), extract(fitted)
    assert (a.operator.pre, a.operator.add, a.operator.delete) == (b.operator.pre, b.operator.add, b.operator.delete)
    assert [str(t.literal) for t in target_for(hand_set, a).literals] == [
        str(t.literal) for t in target_for(fitted, b).literals
    ]
    committed = (hand_set.directory / "fitted.toml").read_text()
    assert [line for line in committed.splitlines() if not line.startswith("#")] == [
        line for line in report.overlay().splitlines() if not line.startswith("#")
    ]


def read_overlay_text(text: str):
    import tomllib

    return tomllib.loads(text)


def test_a_task_without_predicate_numbers_loads_and_asks_for_a_fit(tmp_path, pushcube):
    folder = tmp_path / "bare"
    shutil.copytree(pushcube.directory, folder, ignore=shutil.ignore_patterns("policy*.zip", "fitted.toml"))
    toml = folder / "task.toml"
    text = toml.read_text().replace('name = "pushcube"', 'name = "bare"')
    head, _, rest = text.partition("[predicates.at_pose]")
    rest = rest[rest.index("[extraction]") :]
    toml.write_text(head + "[predicates.at_pose]\ntau = 0.01\n\n" + rest)
    config = load_config(folder)
    with pytest.raises(ConfigError, match="invman fit --task bare"):
        _ = config.predicates
    overlay = tmp_path / "fitted.toml"
    overlay.write_text(fit(config).overlay())
    fitted = load_config(folder, overlay=read_overlay(overlay))
    assert set(fitted.predicates) == {"at_pose", "gripper_open", "tcp_near", "holding"}
    assert extract(fitted).operator.add == frozenset({Atom("at_pose", ("?o", "?to"))})
