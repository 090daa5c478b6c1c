"""Reading the JSON files invman wrote into a run folder (evaluations, trainings, meta, fits)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from invman.errors import ConfigError


def read_json(path: Path, shape: type, what: str) -> Any:
    """A JSON file invman wrote, checked for its shape: a damaged or foreign file is named, not a traceback."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path} is not {what} (not JSON: {exc}); write it again with invman") from exc
    if not isinstance(data, shape):
        raise ConfigError(f"{path} is not {what}: a {type(data).__name__} where a {shape.__name__} belongs")
    return data
