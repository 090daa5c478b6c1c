"""``repertoire.BOUNDS`` describes the margins it sits beside: each margin is the least of its bounds'
terms, so ``invman fit`` places thresholds on the quantities the margins really compare."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grounding import ObjectState, RobotState, SceneGraph
from grounding.predicates import SceneArrays
from grounding.repertoire import BOUNDS, REPERTOIRE, REQUIREMENTS

coordinate = st.floats(-0.3, 0.3, allow_nan=False)
position = st.tuples(coordinate, coordinate, st.floats(0.0, 0.3, allow_nan=False))
threshold = st.floats(0.0, 0.2, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    a=position, b=position, tcp=position, width=st.floats(0.0, 0.08), values=st.lists(threshold, min_size=3, max_size=3)
)
@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_a_margin_is_the_least_of_its_bounds(name, a, b, tcp, width, values):
    scene = SceneGraph(
        objects=(
            ObjectState("a", "block", a, size=(0.04, 0.04, 0.04)),
            ObjectState("b", "block", b, size=(0.04, 0.04, 0.04)),
        ),
        robot=RobotState(tcp, gripper_width=width),
    )
    arrays = SceneArrays.from_scene(scene)
    types, margin_fn, own = REPERTOIRE[name]
    args = ("a", "b")[: len(types)]
    params = dict(zip(own, values, strict=False))
    terms = [
        params[p] - float(bound.feature(arrays, args))
        if bound.holds_below
        else float(bound.feature(arrays, args)) - params[p]
        for p, bound in BOUNDS[name].items()
    ]
    assert float(margin_fn(arrays, args, params)) == pytest.approx(min(terms), abs=1e-12)


def test_every_threshold_but_the_requirements_has_a_bound():
    for name, (_, _, own) in REPERTOIRE.items():
        if name == "clear":  # fitted as on's
            continue
        assert set(BOUNDS.get(name, {})) | set(REQUIREMENTS.get(name, ())) == set(own), name


def test_bound_features_take_batches():
    scenes = [
        SceneGraph(
            (ObjectState("a", "block", (0.0, 0.0, z), size=(0.04, 0.04, 0.04)),),
            RobotState((0.0, 0.0, 0.1), gripper_width=0.05),
        )
        for z in (0.02, 0.06)
    ]
    arrays = SceneArrays.stack(scenes)
    distances = BOUNDS["tcp_near"]["delta"].feature(arrays, ("a",))
    assert np.allclose(distances, [0.08, 0.04])
