"""TurnCube's forward skill: carry the cube to the goal and turn it about z on the way.

The turn is drawn per episode (from its seed, so a demo and its replay agree): between ``min_turn`` and
``max_turn`` degrees of ``[forward.turn_to]``, either way. Below 10 degrees the grasp of the inverse
plan squares a cube up by itself, and a quarter turn shows nothing on a cube: 20 to 40 is a turn only
an action that turns can undo.
"""

import numpy as np

from invman.sim.primitives import PrimitiveResult
from invman.sim.skills import skill


@skill("turn_to")
def turn_to(primitives, obj, source, goal):
    settings = primitives.world.config.forward["turn_to"]
    rng = np.random.default_rng([int(primitives.world.seed or 0), 20])
    degrees = rng.uniform(float(settings["min_turn"]), float(settings["max_turn"])) * rng.choice([-1.0, 1.0])
    start = primitives.arm.steps
    picked = primitives.pick(obj, source)
    if not picked.success:
        return PrimitiveResult("turn_to", (obj, source, goal), False, primitives.arm.steps - start, picked.reason)
    primitives.world.narrate(f"turn the cube by {degrees:+.1f} degrees on the way")
    primitives.arm.yaw += float(np.radians(degrees))  # the wrist servoes to it while it carries
    placed = primitives.place(obj, goal)
    return PrimitiveResult("turn_to", (obj, source, goal), placed.success, primitives.arm.steps - start, placed.reason)
