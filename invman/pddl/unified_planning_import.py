"""Import unified-planning without its 1 s import of ConfigSpace, which no call of invman's uses.

unified-planning's engine base class imports ``ConfigurationSpace`` from ConfigSpace (which imports
scipy.stats) for ``get_configuration_space``, an algorithm-configuration hook; importing it is ~80 %
of the cost of ``unified_planning.shortcuts``, and so of a short ``invman plan`` call (results/NOTES.md).
``defer_configspace`` puts a stand-in module in its place until something asks for more than that
name: ``ConfigurationSpace(...)`` builds the real one, and any other attribute imports the real
ConfigSpace, which then replaces the stand-in. Every function that imports unified-planning calls it
first; where ConfigSpace is already imported it does nothing.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import Any

_NAME = "ConfigSpace"


def _real() -> types.ModuleType:
    if isinstance(sys.modules.get(_NAME), _DeferredConfigSpace):
        del sys.modules[_NAME]
    return importlib.import_module(_NAME)


class _DeferredConfigurationSpace:
    """Stands for ``ConfigSpace.ConfigurationSpace``: calling it builds the real one."""

    def __new__(cls, *args: Any, **kwargs: Any) -> Any:
        return _real().ConfigurationSpace(*args, **kwargs)


class _DeferredConfigSpace(types.ModuleType):
    def __getattr__(self, name: str) -> Any:
        if name == "ConfigurationSpace":
            return _DeferredConfigurationSpace
        if name.startswith("__"):  # what introspection of sys.modules asks (__file__): not a use
            raise AttributeError(name)
        return getattr(_real(), name)


def defer_configspace() -> None:
    """Stand in for ConfigSpace until it is used (nothing, where it is imported already or not installed)."""
    if _NAME in sys.modules:
        return
    spec = importlib.util.find_spec(_NAME)
    if spec is None or spec.submodule_search_locations is None:
        return
    stand_in = _DeferredConfigSpace(_NAME)
    stand_in.__path__ = list(spec.submodule_search_locations)  # its submodules import as they would
    sys.modules[_NAME] = stand_in
