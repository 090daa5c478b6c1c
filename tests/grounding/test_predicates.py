import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from grounding import GroundingError, build_repertoire, ground_atoms
from grounding.predicates import SceneArrays
from grounding.repertoire import REPERTOIRE, SYMMETRIC
from tests.conftest import make_scene

CONFIG = {
    "at_pose": {"tau": 0.01, "temperature": 0.002, "scale": 0.02, "tolerance": 0.03},
    "gripper_open": {"w_min": 0.06, "temperature": 0.003, "scale": 0.02, "tolerance": 0.01},
    "tcp_near": {"delta": 0.3, "temperature": 0.02, "scale": 0.1, "tolerance": 0.05},
    "holding": {"radius": 0.03, "w_lo": 0.03, "w_hi": 0.046, "temperature": 0.002, "scale": 0.01, "tolerance": 0.01},
    "on": {"tau_xy": 0.01, "tau_z": 0.005, "temperature": 0.002, "scale": 0.01, "tolerance": 0.01},
}


@pytest.fixture
def preds():
    return build_repertoire(CONFIG)


def test_at_pose_by_hand(preds):
    scene = make_scene(cube=(0.003, 0.004, 0.02))  # 5 mm from src
    assert preds["at_pose"].margin(scene, ("cube", "src")) == pytest.approx(0.005)
    assert preds["at_pose"].score(scene, ("cube", "src")) == pytest.approx(1 / (1 + math.exp(-0.005 / 0.002)))
    # the goal pose has a 0.1 m radius of its own (size 0.2): 0.197 m away -> margin -0.097
    assert preds["at_pose"].margin(scene, ("cube", "goal")) == pytest.approx(
        0.1 - math.dist((0.003, 0.004, 0.02), (0.2, 0, 0.02))
    )


def test_gripper_open_and_tcp_near_by_hand(preds):
    scene = make_scene(tcp=(0.0, 0.0, 0.42), width=0.05)
    assert preds["gripper_open"].margin(scene, ()) == pytest.approx(-0.01)
    assert preds["tcp_near"].margin(scene, ("cube",)) == pytest.approx(0.3 - 0.40)
    assert preds["gripper_open"].score(scene, ()) < 0.05


def test_holding_needs_closed_fingers_near_object(preds):
    held = make_scene(tcp=(0.0, 0.0, 0.025), width=0.04)
    assert preds["holding"].margin(held, ("cube",)) == pytest.approx(min(0.03 - 0.005, 0.006, 0.01))
    open_hand = make_scene(tcp=(0.0, 0.0, 0.025), width=0.08)
    assert preds["holding"].margin(open_hand, ("cube",)) == pytest.approx(0.046 - 0.08)


def test_normalised_margin_sign(preds):
    p = preds["at_pose"]
    assert p.normalised_margin(0.02, 1) == pytest.approx(math.tanh(1.0))
    assert p.normalised_margin(0.02, -1) == pytest.approx(-math.tanh(1.0))
    with pytest.raises(GroundingError):
        p.normalised_margin(0.02, 0)


def test_batched_numpy_and_torch_agree(preds):
    scenes = [make_scene(cube=(x, 0.0, 0.02)) for x in (0.0, 0.005, 0.02)]
    batch = SceneArrays.stack(scenes)
    numpy_margins = preds["at_pose"].margin(batch, ("cube", "src"))
    assert numpy_margins.shape == (3,)
    np.testing.assert_allclose(numpy_margins, [0.01, 0.005, -0.01], atol=1e-12)
    torch_batch = SceneArrays(
        positions={k: torch.as_tensor(v) for k, v in batch.positions.items()},
        sizes={k: torch.as_tensor(v) for k, v in batch.sizes.items()},
        tcp_position=torch.as_tensor(batch.tcp_position),
        gripper_width=torch.as_tensor(batch.gripper_width),
    )
    torch_scores = preds["at_pose"].score(torch_batch, ("cube", "src"))
    np.testing.assert_allclose(torch_scores.numpy(), preds["at_pose"].score(batch, ("cube", "src")), atol=1e-9)


def test_unknown_predicate_wrong_arity_missing_threshold(preds):
    with pytest.raises(GroundingError, match="unknown predicate 'near'.*at_pose"):
        build_repertoire({"near": {}})
    with pytest.raises(GroundingError, match="misses threshold"):
        build_repertoire({"at_pose": {"temperature": 1, "scale": 1, "tolerance": 1}})
    with pytest.raises(GroundingError, match="takes 2 argument"):
        preds["at_pose"].margin(make_scene(), ("cube",))
    with pytest.raises(GroundingError, match="temperature must be > 0"):
        build_repertoire({"gripper_open": {"w_min": 0.06, "temperature": 0, "scale": 1, "tolerance": 1}})


def test_ground_atoms_cover_typed_objects(preds):
    atoms = {a.atom for a in ground_atoms(make_scene(), preds)}
    assert atoms == {
        "at_pose(cube,src)",
        "at_pose(cube,goal)",
        "gripper_open()",
        "tcp_near(cube)",
        "holding(cube)",
    }  # on(a,b) needs two distinct blocks


def _blocks(**positions):
    """Arrays of 4 cm blocks at ``positions`` plus one reference pose (size without height)."""
    names = dict(positions, src=(0.5, 0.5, 0.02))
    sizes = {n: np.array([0.04, 0.04, 0.04]) for n in positions} | {"src": np.array([0.0, 0.0, 0.0])}
    return SceneArrays(
        {n: np.asarray(p, dtype=np.float64) for n, p in names.items()}, sizes, np.zeros(3), np.float64(0.08)
    )


def test_next_to_and_clear_by_hand():
    preds = build_repertoire(
        {
            "next_to": {"d_max": 0.06, "tau_z": 0.005, "temperature": 0.002, "scale": 0.02, "tolerance": 0.01},
            "clear": {"tau_xy": 0.035, "tau_z": 0.005, "temperature": 0.002, "scale": 0.02, "tolerance": 0.01},
        }
    )
    # a beside b (5 cm apart), c on top of both (centred between them, resting on their tops)
    pyramid = _blocks(a=(0.0, 0.0, 0.02), b=(0.05, 0.0, 0.02), c=(0.025, 0.0, 0.06))
    assert preds["next_to"].margin(pyramid, ("a", "b")) == pytest.approx(0.005)  # min(0.06 - 0.05, tau_z - 0)
    assert preds["next_to"].margin(pyramid, ("a", "c")) == pytest.approx(0.005 - 0.04)  # not at the same height
    # a and b carry c: clear misses by on(c, a)'s margin, min(0.035 - 0.025, tau_z - 0)
    assert preds["clear"].margin(pyramid, ("a",)) == pytest.approx(-0.005)
    assert preds["clear"].margin(pyramid, ("c",)) > 0.0
    # the pose "src" has no height: it never rests on anything, alone a block is clear by tau_xy
    assert preds["clear"].margin(_blocks(a=(0.5, 0.5, 0.0)), ("a",)) == pytest.approx(0.035)
    # a pose named after the fact (the replanner's "here") has a position and no size: not an object either
    lone = _blocks(a=(0.5, 0.5, 0.0))
    with_here = SceneArrays({**lone.positions, "here": np.zeros(3)}, lone.sizes, lone.tcp_position, lone.gripper_width)
    assert preds["clear"].margin(with_here, ("a",)) == pytest.approx(0.035)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-0.3, 0.3, allow_nan=False), min_size=6, max_size=6),
    st.floats(0.001, 0.2),
    st.floats(0.001, 0.05),
)
def test_a_symmetric_predicate_does_not_care_which_argument_is_first(coords, d_max, tau_z):
    """What SYMMETRIC names is counted once in I(o) (inverse.restatements): its margin must not change
    with the arguments swapped, bit for bit, wherever the two objects stand."""
    thresholds = {"d_max": d_max, "tau_z": tau_z, "tau_xy": d_max}
    common = {"temperature": 0.002, "scale": 0.02, "tolerance": 0.01}
    assert SYMMETRIC, "no predicate is declared symmetric"
    for name in SYMMETRIC:
        _, _, params = REPERTOIRE[name]
        predicate = build_repertoire({name: {**{p: thresholds[p] for p in params}, **common}})[name]
        scene = _blocks(a=tuple(coords[:3]), b=tuple(coords[3:]))
        assert float(predicate.margin(scene, ("a", "b"))) == float(predicate.margin(scene, ("b", "a")))
