"""The residual reward (paper Eq. 3-4) and its ablation variants, vectorised over literals and states.

``one_sided``: R = sum_A sigma tanh(m / c) + sum_F min(0, sigma tanh(m / c))    (Eq. 4: a kept fence pays nothing)
``two_sided``: R = sum_A sigma tanh(m / c) + sum_F sigma tanh(m / c)      (fences saturate: do-nothing pays)
``unbounded``: R = sum_A sigma m / c      + sum_F min(0, sigma m / c)     (no tanh: unbounded active term)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from invman.errors import ConfigError
from invman.runtime.options import current_name


def _one_sided(active: np.ndarray, fence: np.ndarray) -> np.ndarray:
    return np.tanh(active).sum(-1) + np.minimum(0.0, np.tanh(fence)).sum(-1)


def _two_sided(active: np.ndarray, fence: np.ndarray) -> np.ndarray:
    return np.tanh(active).sum(-1) + np.tanh(fence).sum(-1)


def _unbounded(active: np.ndarray, fence: np.ndarray) -> np.ndarray:
    return active.sum(-1) + np.minimum(0.0, fence).sum(-1)


REWARDS: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "one_sided": _one_sided,
    "two_sided": _two_sided,
    "unbounded": _unbounded,
}


# the names the variants had, read for one release with a notice: "ours" also named a method, a sweep
# label and a report row
RENAMED = {"ours": "one_sided"}
_SAID: set[str] = set()


def reward_variant(name: str) -> str:
    """The variant's name as it is now (an old name read with a notice)."""
    return current_name("reward", name, RENAMED, _SAID)


@dataclass(frozen=True)
class ResidualReward:
    """R(s) for one fence/active split: signs and scales per literal, a variant by name."""

    variant: str
    signs: np.ndarray  # (n,) +1 / -1
    scales: np.ndarray  # (n,) c_p
    active_mask: np.ndarray  # (..., n) True where the literal is in A
    # (..., n) False where the episode waives the literal or it restates another (a symmetric one's swap); None: all count
    counted_mask: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "variant", reward_variant(self.variant))
        if self.variant not in REWARDS:
            raise ConfigError(f"unknown reward {self.variant!r}; valid are {sorted(REWARDS)}")

    def __call__(self, margins: np.ndarray) -> np.ndarray:
        """Reward for raw margins m_p of shape (..., n)."""
        signed = self.signs * np.asarray(margins, dtype=np.float64) / self.scales
        zero = np.zeros_like(signed)
        if self.counted_mask is not None:
            signed = np.where(self.counted_mask, signed, zero)  # a waived literal is neither in A nor in F
        active = np.where(self.active_mask, signed, zero)
        fence = np.where(self.active_mask, zero, signed)
        # masked entries contribute tanh(0) = 0 and min(0, 0) = 0 in every variant
        return REWARDS[self.variant](active, fence)
