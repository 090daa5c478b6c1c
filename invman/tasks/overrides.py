"""Variants of a task without editing it: ``--set KEY=VALUE`` and ``--config-overlay FILE`` as nested
overlays, laid over task.toml table by table."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

from invman.errors import ConfigError
from invman.tasks.settings import ResidualSettings, SacSettings

TABLES = (
    "task",
    "objects",
    "poses",
    "skills",
    "predicates",
    "extraction",
    "handoff",
    "primitives",
    "forward",
    "residual",
)


def read_toml(path: Path) -> dict[str, Any]:
    """A TOML file as a table; undecodable, malformed or unreadable ones named."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from exc


def merge_overlay(base: Mapping[str, Any], overlay: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``overlay`` laid over it, table by table."""
    merged = dict(base)
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge_overlay(merged[key], value)
        else:
            merged[key] = value
    return merged


def setting_overlay(assignments: Sequence[str]) -> dict[str, Any]:
    """``["residual.critic_warmup=0", "gamma=0.99"]`` -> a nested overlay.

    The value is read as a TOML value (``0``, ``0.5``, ``true``, ``"x"``, ``[1, 2]``); a bare word is a
    string. A key without a dot names a ``[residual]`` setting, or a ``[residual.sac]`` one.
    """
    overlay: dict[str, Any] = {}
    for assignment in assignments:
        key, sep, text = assignment.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set {assignment!r}: expected KEY=VALUE, e.g. residual.critic_warmup=0")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        path = key.split(".") if "." in key else _bare_setting(key)
        node = overlay
        for part in path[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {assignment!r}: {part} is both a value and a table")
        node[path[-1]] = value
    return overlay


def _bare_setting(key: str) -> list[str]:
    if key in TABLES:
        raise ConfigError(f"--set {key}: [{key}] is a table; set one of its keys, e.g. residual.critic_warmup=0")
    residual = {f.name for f in fields(ResidualSettings)} - {"sac"}
    sac = {f.name for f in fields(SacSettings)}
    if key in residual:
        return ["residual", key]
    if key in sac:
        return ["residual", "sac", key]
    raise ConfigError(
        f"--set {key}: unknown setting; [residual] has {sorted(residual)}, [residual.sac] has {sorted(sac)}; "
        "other tables take a dotted key such as predicates.at_pose.tau"
    )


def read_overlay(path: str | Path) -> dict[str, Any]:
    """A ``--config-overlay`` TOML file: tables laid over the task's task.toml."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"--config-overlay {str(path)!r} is not a file; give a TOML file of settings")
    return read_toml(path)


def as_overlay(overrides: Sequence[str] | Mapping[str, Any]) -> dict[str, Any]:
    """``--set`` assignments (``["base=none"]``) or an already nested mapping, as a nested overlay."""
    return dict(overrides) if isinstance(overrides, Mapping) else setting_overlay(list(overrides))
