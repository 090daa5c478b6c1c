"""Run a validated plan on the primitives, resolving PDDL objects through the bindings sidecar alone."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from invman.errors import ExecutionError
from invman.sim.primitives import PrimitiveResult, Primitives


@dataclass(frozen=True)
class ExecutedStep:
    """One plan step as written and what its primitive did."""

    step: str
    result: PrimitiveResult

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict."""
        return {"step": self.step, **self.result.to_dict()}


def resolve(step: str, bindings: dict[str, Any]) -> tuple[str, tuple[str, ...]]:
    """``(pick cube goal_)`` -> ("pick", ("cube", "goal")) through the sidecar's object map."""
    name, *args = step.strip().strip("()").split()
    objects = bindings["objects"]
    scene_args = []
    for arg in args:
        if arg not in objects:
            raise ExecutionError(f"plan step {step} names {arg!r}, which bindings.json lacks; it has {sorted(objects)}")
        scene_args.append(str(objects[arg]["scene"]))
    return name, tuple(scene_args)


def execute_plan(plan: list[str], bindings: dict[str, Any], primitives: Primitives) -> list[ExecutedStep]:
    """Execute each step in order; pose coordinates come from the sidecar. Stops after a failed step."""
    for entry in bindings["objects"].values():
        if entry.get("type") == "pose":
            primitives.world.pose_positions[str(entry["scene"])] = tuple(entry["position"])  # type: ignore[assignment]
    registry = primitives.registry()
    executed = []
    for index, step in enumerate(plan):
        primitives.world.narrate(f"plan step {index + 1}/{len(plan)}: {step}")
        name, args = resolve(step, bindings)
        if name not in registry:
            raise ExecutionError(
                f"plan step {step} uses action {name!r}, which has no primitive; primitives are {sorted(registry)}"
            )
        result = registry[name](*args)
        executed.append(ExecutedStep(step, result))
        if not result.success:
            break
    return executed
