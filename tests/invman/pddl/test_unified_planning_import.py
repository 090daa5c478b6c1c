"""unified-planning imports without ConfigSpace until something uses it, and then gets the real one."""

from __future__ import annotations

import subprocess
import sys

CODE = """
import sys
from invman.pddl.unified_planning_import import defer_configspace
defer_configspace()
import unified_planning.shortcuts
from unified_planning.engines.plan_validator import SequentialPlanValidator
print("scipy.stats" in sys.modules)
space = SequentialPlanValidator.get_configuration_space()
import ConfigSpace
print(type(space).__module__.startswith("ConfigSpace"), ConfigSpace.Float is not None, "scipy.stats" in sys.modules)
"""


def test_configspace_waits_until_used_and_is_then_the_real_one():
    done = subprocess.run([sys.executable, "-c", CODE], check=True, capture_output=True, text=True)
    assert done.stdout.split() == ["False", "True", "True", "True"], done.stdout + done.stderr
