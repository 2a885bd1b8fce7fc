"""What a simulated mission returns, per node, shared by every algorithm (OMNI, DIR, ...)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["MissionResult", "NOT_LOCALIZED_REASONS"]

#: Codes in :attr:`MissionResult.reason` (0 = localized).
NOT_LOCALIZED_REASONS = {
    0: "localized",
    1: "too few measurements",        # fewer valid ranges than the protocol needs
    2: "degenerate geometry",         # collinear ranging waypoints (alias, Fig. 3.8a)
    3: "ranging waypoints not flown",  # the chosen waypoints lie outside the plan
    4: "out of range",                # no waypoint within slant range r
    5: "other",
}


@dataclass
class MissionResult:
    """Per-node outcome of one mission.

    Attributes
    ----------
    nodes : (n, 2) true positions.
    estimates : (n, 2) final estimates (NaN where not localized).
    localized : (n,) bool.
    reason : (n,) int codes of :data:`NOT_LOCALIZED_REASONS`.
    waypoints_used : (n, 3) int indices into ``plan.waypoints`` of the final trilateration (-1 if none).
    trilaterations : (n,) int, how many trilaterations each node performed.
    measurements : int, ranging exchanges (beacon answered and distance delivered) in the mission.
    extra : dict of per-node or scalar arrays specific to the algorithm (e.g. rough estimate error).
    """

    nodes: np.ndarray
    estimates: np.ndarray
    localized: np.ndarray
    reason: np.ndarray
    waypoints_used: np.ndarray
    trilaterations: np.ndarray
    measurements: int
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def errors(self) -> np.ndarray:
        """Position error |P - P'| per node (NaN where not localized)."""
        return np.hypot(*(self.estimates - self.nodes).T)

    @property
    def worst_error(self) -> float:
        """epsilon_L(M) = max over localized nodes of the position error (Sec. 7.5)."""
        e = self.errors[self.localized]
        return float(e.max()) if e.size else float("nan")

    @property
    def localized_fraction(self) -> float:
        n = len(self.nodes)
        return float(self.localized.sum() / n) if n else 1.0
