import pytest

from invman.errors import ExecutionError, PddlError
from invman.pddl.emit import load_bindings
from invman.sim.executor import resolve


def test_resolve_goes_through_the_sidecar(pushcube):
    bindings = load_bindings(pushcube.directory / "generated" / "bindings.json")
    assert resolve("(pick cube goal_)", bindings) == ("pick", ("cube", "goal"))


def test_bindings_missing_an_object(tmp_path):
    with pytest.raises(ExecutionError, match="lacks; it has"):
        resolve("(place cube src)", {"objects": {"cube": {"scene": "cube"}}})
    with pytest.raises(PddlError, match="does not exist"):
        load_bindings(tmp_path / "none.json")
    (tmp_path / "b.json").write_text("[]")
    with pytest.raises(PddlError, match="no 'objects' map"):
        load_bindings(tmp_path / "b.json")
