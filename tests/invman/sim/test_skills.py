"""The one registry of skills and primitives (no simulator)."""

from invman.sim.skills import SKILLS, run_named, skill


def test_invmans_skills_are_registered_and_a_decorator_adds_more():
    assert {"push", "pick", "place"} <= set(SKILLS)

    @skill("test-wave")
    def wave(primitives, obj):
        return ("waved", primitives, obj)

    try:
        assert run_named("test-wave", "P", ("cube",)) == ("waved", "P", "cube")
    finally:
        del SKILLS["test-wave"]
