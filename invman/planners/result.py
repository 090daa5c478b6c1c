"""A planner's answer: how planning ended, the plan, the goals split off, who validated it."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from invman.symbolic.structs import Literal


class PlanStatus(enum.Enum):
    """How planning ended."""

    SOLVED = "solved"  # every reachable goal literal is achieved by the validated plan
    UNSOLVABLE = "unsolvable"  # the reachable goal literals cannot be achieved together


@dataclass(frozen=True)
class PlanResult:
    """A planner's answer: never None; failures that are the user's to fix raise PlannerError."""

    planner: str
    status: PlanStatus
    plan: tuple[str, ...]
    unreachable: tuple[Literal, ...]
    time_s: float
    validated_by: tuple[str, ...] = field(default_factory=tuple)

    def ipc_text(self) -> str:
        """The plan as the IPC writes it (VAL and Fast Downward's sas_plan): one ``(action args)`` a line,
        then its unit cost as a comment; goals split off as unreachable are named too, since the plan
        does not reach them."""
        lines = [*self.plan, f"; cost = {len(self.plan)} (unit cost)"]
        if self.unreachable:
            lines.append(f"; not planned for (unreachable): {', '.join(str(lit) for lit in self.unreachable)}")
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        """The ``invman plan --json`` shape."""
        return {
            "planner": self.planner,
            "status": self.status.value,
            "plan": list(self.plan),
            "unreachable": [str(lit) for lit in self.unreachable],
            "time_s": round(self.time_s, 4),
            "validated_by": list(self.validated_by),
        }
