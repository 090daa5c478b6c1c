"""Demonstration files: start and end scene graphs of a skill, with its argument binding."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grounding import GroundingError, SceneGraph
from invman.errors import DemoError
from invman.runtime.atomic import write_json


@dataclass(frozen=True)
class Demo:
    """One execution of a skill: where it started, where it ended, which objects it was called on."""

    skill: str
    binding: dict[str, str]  # PDDL parameter name (no '?') -> scene object
    start: SceneGraph
    end: SceneGraph
    seed: int | None = None
    success: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict."""
        return {
            "skill": self.skill,
            "binding": dict(self.binding),
            "seed": self.seed,
            "success": self.success,
            "start": self.start.to_dict(),
            "end": self.end.to_dict(),
        }


def save_demos(path: str | Path, task: str, demos: list[Demo]) -> Path:
    """Write demos to one JSON file atomically."""
    return write_json(path, {"task": task, "demos": [d.to_dict() for d in demos]})


def load_demos(path: str | Path) -> tuple[str, list[Demo]]:
    """Read a demo file; a missing file, bad JSON or a missing field raises DemoError."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DemoError(f"demo file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise DemoError(f"demo file {str(path)!r} is a folder; give the JSON file invman demos wrote") from None
    except UnicodeDecodeError as exc:
        raise DemoError(f"demo file {str(path)!r} is not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except OSError as exc:
        raise DemoError(f"demo file {str(path)!r} cannot be read: {exc.strerror or exc}") from exc
    except json.JSONDecodeError as exc:
        raise DemoError(f"demo file {str(path)!r} is not valid JSON: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("demos"), list) or not data["demos"]:
        raise DemoError(f"demo file {str(path)!r} needs a non-empty 'demos' list and a 'task'")
    demos = []
    for index, item in enumerate(data["demos"]):
        try:
            demos.append(
                Demo(
                    skill=str(item["skill"]),
                    binding={str(k): str(v) for k, v in item["binding"].items()},
                    start=SceneGraph.from_dict(item["start"]),
                    end=SceneGraph.from_dict(item["end"]),
                    seed=item.get("seed"),
                    success=item.get("success"),
                )
            )
        except (KeyError, TypeError, AttributeError, GroundingError) as exc:
            raise DemoError(f"demo file {str(path)!r}: demos[{index}] misses or mistypes field {exc}") from exc
    return str(data.get("task", "")), demos
