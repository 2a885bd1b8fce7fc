"""Sorties flown as missions: every sortie of a split plan over the same deployment, then the merge.

A sortie is simulated with the parent plan's protocol on a source in which only the sortie's
waypoints are flown, so each sortie sees the parent's geometry (scans, ranging-waypoint rules);
the merged result keeps, per node, the estimate of the first sortie that localized it. Moved here
from :mod:`skyloc.planning.sorties` (which splits and checks) because it flies missions (issue 22).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..mission.result import Localization, MissionResult
from ..planning.sorties import Sorties, split_plan
from ..reasons import Reason
from .registry import get_planner

if TYPE_CHECKING:
    from ..planning.plan import Plan
    from ..scenario import Drone, Scenario

__all__ = ["split_sorties", "simulate_sorties", "SortieMission", "sortie_noise_key"]


def split_sorties(plan: Plan, drone: Drone, **options: Any) -> Sorties:
    """:func:`~skyloc.planning.sorties.split_plan` with the registered planner's own checker on pooled waypoints.

    Parameters
    ----------
    plan : Plan
        The plan to split; its ``algorithm`` names the registry entry whose ``check`` re-checks the
        pooled waypoints of a waypoint plan (a plan of no registered planner gets the split's own checks).
    drone : Drone
        The flight model.
    **options
        ``battery_m``, ``drones``, ``home``, ``seed``, ``check``, ... of ``split_plan``.

    Returns
    -------
    Sorties
    """
    try:
        entry = get_planner(plan.algorithm)
    except ParameterError:
        entry = None
    return split_plan(plan, drone, pooled_check=None if entry is None else entry.check, **options)


# ---------------------------------------------------------------------------------------------
# simulation: every sortie over the same deployment, then the merge
# ---------------------------------------------------------------------------------------------

def sortie_noise_key(key: int, sortie: int) -> int:
    """Noise key of sortie ``sortie`` of a mission keyed ``key`` (different flights, independent noise)."""
    return int(np.random.SeedSequence([int(key) & (2**63 - 1), int(sortie)]).generate_state(1, np.uint64)[0] >> 1)


class _SortieSource:
    """The ranges of one sortie.

    A simulated source of the parent plan in which only the sortie's waypoints are flown (the others
    are never in range), so the protocol runs on the parent's geometry.
    """

    def __init__(self, inner, flown: np.ndarray):
        self._inner = inner
        self._flown = flown
        self.n_nodes = inner.n_nodes

    def pairs(self, answer_until, layout=None, chunk_pairs=1_000_000, pad=0.0):
        for wi, ni in self._inner.pairs(answer_until, layout, chunk_pairs, pad):
            keep = self._flown[wi]
            if keep.any():
                yield wi[keep], ni[keep]

    def near(self, wp):
        return self._inner.near(wp) if self._flown[wp] else np.zeros(0, np.int64)

    def measure(self, wp_idx, node_idx):
        from ..mission.source import (
            RangeBatch,  # scipy.spatial: not on `skyloc plan`'s path (issue 27)
        )

        b = self._inner.measure(wp_idx, node_idx)
        fl = np.broadcast_to(self._flown[np.asarray(wp_idx, np.int64)], np.shape(b.in_range))
        z = np.zeros(np.shape(b.in_range))
        return RangeBatch(in_range=b.in_range & fl, slant=np.where(fl, b.slant, z), ground=np.where(fl, b.ground, z),
                          below=b.below & fl)

    def sectors(self, wp_idx, node_idx, theta):
        s = self._inner.sectors(wp_idx, node_idx, theta)
        return np.where(self._flown[np.asarray(wp_idx, np.int64)], s, -1)


@dataclass
class SortieMission:
    """A mission flown as sorties: the merged result and what each sortie did.

    merged : :class:`~skyloc.mission.result.MissionResult` (node estimate: the first sortie that
        localized it; ``extra["sortie"]`` which one, -1 if none; ``extra["times_localized"]``).
    per_sortie : the MissionResult of each sortie alone.
    worst_any : the largest error of any estimate of any sortie (not only the kept ones).
    """

    merged: Any
    per_sortie: list
    worst_any: float

    @property
    def all_localized(self) -> bool:
        """Whether the merge localized every node."""
        return bool(self.merged.localized.all())


def simulate_sorties(sorties: Sorties, nodes: ArrayLike, scenario: Scenario, key: int, **options: Any) -> SortieMission:
    """Fly every sortie over ``nodes`` (the parent's protocol, only the sortie's waypoints) and merge.

    Scan plans only (their protocols are in the registry); ``options`` go to the protocol.
    """
    from ..mission.source import SimulatedSource

    parent = sorties.parent
    entry = get_planner(parent.algorithm)
    if entry.localize is None:
        raise ParameterError(f"The {parent.algorithm} planner has no mission protocol to simulate sorties with.")
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    n = len(nodes)
    per = []
    for i, s in enumerate(sorties):
        flown = np.zeros(parent.n_waypoints, bool)
        flown[s.waypoints] = True
        src = _SortieSource(SimulatedSource(parent, nodes, scenario, sortie_noise_key(key, i)), flown)
        per.append(MissionResult.of(entry.localize(parent, src, **options), nodes))
    est = np.full((n, 2), np.nan)
    reason = np.full(n, int(Reason.TOO_FEW), np.int64)
    used = np.full((n, 3), -1, np.int64)
    which = np.full(n, -1, np.int64)
    times = np.zeros(n, np.int64)
    for i, r in enumerate(per):
        hit = r.localized
        times += hit
        new = hit & (which < 0)
        est[new], used[new], which[new] = r.estimates[new], r.waypoints_used[new], i
        reason[new] = int(Reason.LOCALIZED)
    if per:  # a node no sortie localized: why not, in the first sortie that heard it at all
        pending = which < 0
        reasons = np.stack([r.reason for r in per])
        heard = reasons != int(Reason.OUT_OF_RANGE)
        first = np.where(heard.any(0), heard.argmax(0), 0)
        reason[pending] = reasons[first, np.arange(n)][pending]
    loc = Localization(estimates=est, reason=reason, waypoints_used=used,
                       trilaterations=np.sum([r.trilaterations for r in per], axis=0),
                       measurements=int(sum(r.measurements for r in per)),
                       extra={"sortie": which, "times_localized": times})
    errs = [r.errors[r.localized] for r in per]
    allerr = np.concatenate(errs) if errs else np.zeros(0)
    return SortieMission(MissionResult.of(loc, nodes), per, float(allerr.max()) if allerr.size else float("nan"))
