"""Errors that reach the user; ``cli.py`` turns each into one line and exit code 2."""

from grounding.errors import GroundingError


class InvmanError(Exception):
    """Base class: the message names the bad value and what would be valid."""


class ConfigError(InvmanError):
    """A task name, task.toml or command-line value is bad."""


class DemoError(InvmanError):
    """A demonstration file is unreadable or misses fields."""


class OperatorError(InvmanError):
    """Extraction or inverse-target construction failed (e.g. a contradiction)."""


class PddlError(InvmanError):
    """A PDDL file is malformed or uses what the tool does not support."""


class PlannerError(InvmanError):
    """Unknown or unavailable planner, a timeout, no plan, or a plan that fails validation."""


class ExecutionError(InvmanError):
    """A plan step cannot be executed (bad bindings, unknown primitive)."""


class OutputError(InvmanError):
    """An output path would overwrite what the same call reads, or lies in a task folder."""


class PolicyError(InvmanError):
    """A policy or checkpoint file is missing or does not match the environment."""


USER_ERRORS: tuple[type[Exception], ...] = (InvmanError, GroundingError)
