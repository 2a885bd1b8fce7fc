"""What a localization protocol returns, and what a simulated mission adds to it.

:class:`Localization` holds no ground truth; :class:`MissionResult` adds the true positions and the
errors.

A protocol (OMNI, DIR, least squares) reads ranges from a :class:`~skyloc.mission.source.RangeSource`
and returns a :class:`Localization`: per node its estimate, a :class:`~skyloc.reasons.Reason`, the
waypoints of its final trilateration and a bound. The same protocol code runs on a simulated
source (truth hidden inside it) and on a replayed range log; only a simulator knows the truth and
wraps the localization into a :class:`MissionResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..reasons import Reason

__all__ = ["Localization", "MissionResult", "NOT_LOCALIZED_REASONS"]

#: Labels of the :class:`~skyloc.reasons.Reason` codes (kept for callers of the old dict).
NOT_LOCALIZED_REASONS = {int(r): r.label for r in Reason}


@dataclass
class Localization:
    """Per-node outcome of a protocol, free of ground truth.

    Attributes
    ----------
    estimates : (n, 2) float
        Final estimates, the least squares of Eq. (3.8) on the protocol's ranging waypoints (NaN
        where not localized).
    reason : (n,) int
        Codes of :class:`~skyloc.reasons.Reason` (``LOCALIZED`` or why not).
    waypoints_used : (n, 3) int
        Indices into ``plan.waypoints`` of the final trilateration (-1 if none).
    trilaterations : (n,) int
        How many trilaterations each node performed.
    measurements : int
        Ranging exchanges (beacon answered and distance delivered) in the mission.
    extra : dict
        Per-node or scalar arrays specific to the protocol (e.g. OMNI's rough estimates).

    Examples
    --------
    >>> import numpy as np
    >>> from skyloc import Localization
    >>> loc = Localization(estimates=np.array([[1.0, 2.0], [np.nan, np.nan]]), reason=np.array([0, 4]),
    ...                    waypoints_used=np.array([[0, 1, 2], [-1, -1, -1]]),
    ...                    trilaterations=np.array([1, 0]), measurements=3)
    >>> loc.localized, loc.n_nodes
    (array([ True, False]), 2)
    """

    estimates: np.ndarray
    reason: np.ndarray
    waypoints_used: np.ndarray
    trilaterations: np.ndarray
    measurements: int
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def localized(self) -> np.ndarray:
        """(n,) bool: the node has a position."""
        return self.reason == Reason.LOCALIZED

    @property
    def n_nodes(self) -> int:
        """Number of nodes the protocol reported on (localized or not)."""
        return int(len(self.reason))


@dataclass
class MissionResult:
    """A simulated mission: the protocol's :class:`Localization` and the true node positions.

    The experimental precision of a node is eps_L(P) = |P - P'| and that of the mission
    eps_L(M) = max over the localized nodes of eps_L(P) (:attr:`worst_error`, Secs. 4.4, 7.5).

    Attributes
    ----------
    nodes : (n, 2) float
        True positions.
    localization : Localization
        What the protocol produced (its fields are also attributes of this object:
        ``estimates``, ``reason``, ``localized``, ``waypoints_used``, ``trilaterations``,
        ``measurements``).
    extra : dict
        The protocol's extra entries plus truth-side diagnostics of the simulator (e.g. OMNI's
        rough-estimate error).

    Examples
    --------
    >>> import numpy as np
    >>> from skyloc import Localization, MissionResult
    >>> loc = Localization(estimates=np.array([[3.0, 4.0], [np.nan, np.nan]]), reason=np.array([0, 4]),
    ...                    waypoints_used=np.array([[0, 1, 2], [-1, -1, -1]]),
    ...                    trilaterations=np.array([1, 0]), measurements=3)
    >>> res = MissionResult.of(loc, np.array([[0.0, 0.0], [9.0, 9.0]]))
    >>> res.errors, res.worst_error, res.localized_fraction
    (array([ 5., nan]), 5.0, 0.5)
    """

    nodes: np.ndarray
    localization: Localization
    extra: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, localization: Localization, nodes: np.ndarray, **truth_extra: Any) -> MissionResult:
        """Wrap ``localization`` with the true ``nodes`` and any truth-side diagnostics."""
        return cls(np.asarray(nodes, float), localization, {**localization.extra, **truth_extra})

    @property
    def estimates(self) -> np.ndarray:
        """(n, 2) float: the protocol's final estimates (:attr:`Localization.estimates`), NaN where not localized."""
        return self.localization.estimates

    @property
    def reason(self) -> np.ndarray:
        """(n,) int: the :class:`~skyloc.reasons.Reason` code of each node."""
        return self.localization.reason

    @property
    def localized(self) -> np.ndarray:
        """(n,) bool: the node has a position."""
        return self.localization.localized

    @property
    def waypoints_used(self) -> np.ndarray:
        """(n, 3) int: indices into ``plan.waypoints`` of each node's final trilateration (-1 if none)."""
        return self.localization.waypoints_used

    @property
    def trilaterations(self) -> np.ndarray:
        """(n,) int: how many trilaterations each node performed."""
        return self.localization.trilaterations

    @property
    def measurements(self) -> int:
        """Ranging exchanges (beacon answered and distance delivered) in the mission."""
        return self.localization.measurements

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
        """Fraction of the nodes localized (1.0 for a mission without nodes)."""
        n = len(self.nodes)
        return float(self.localized.sum() / n) if n else 1.0
