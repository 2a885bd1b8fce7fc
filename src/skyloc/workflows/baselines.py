"""Registry entries of the baseline paths of Sec. 2.2.1 and of RF (Sec. 7.5).

SCAN, DOUBLESCAN, HILBERT, S-CURVES, LMAT, random waypoint and RF; :mod:`skyloc.planning.baselines`
builds their paths.

The range-based ones are flown by the generic least-squares mission
(:func:`skyloc.mission.least_squares.simulate_least_squares`), RF by its chord protocol.
"""

from __future__ import annotations

from ..planning.baselines import (
    BEACON_INTERVAL,
    LEGS,
    LS_PARAMS,
    MAX_LEGS,
    MIN_ANGLE,
    MIN_CHORD,
    RESOLUTION,
    RF_BEACON,
    SIDE,
    SPACING,
    baseline_summary,
    plan_double_scan,
    plan_hilbert,
    plan_lmat,
    plan_random_waypoint,
    plan_rf,
    plan_s_curves,
    plan_scan,
)
from ..planning.params import SEED
from .registry import PlannerEntry, lazy, register_planner

__all__ = ["BASELINES"]

_TAGS = frozenset({"baseline"})
_EXAMPLE = (dict(area=(200.0, 150.0), h=15.0, r=150.0), dict(beacon_interval=5.0))
_LS_SIMULATE = lazy("skyloc.mission.least_squares", "simulate_least_squares")


def _entry(name, title, section, params, plan, example=_EXAMPLE, **kw) -> PlannerEntry:
    return register_planner(PlannerEntry(
        name=name, title=title, section=section, params=params, plan=plan, summary=baseline_summary,
        tags=kw.pop("tags", _TAGS), iw_param=kw.pop("iw_param", "beacon_interval"), example=lambda: example, **kw))


BASELINES = {
    "scan": _entry("scan", "SCAN: vertical sweeps (Koutsonikolas et al.)", "Sec. 2.2.1, Fig. 2.4a",
                   (SPACING, BEACON_INTERVAL), plan_scan, simulate=_LS_SIMULATE, sim_params=LS_PARAMS),
    "double-scan": _entry("double-scan", "DOUBLESCAN: sweeps along y then x", "Sec. 2.2.1, Fig. 2.4b",
                          (SPACING, BEACON_INTERVAL), plan_double_scan, simulate=_LS_SIMULATE,
                          sim_params=LS_PARAMS),
    "hilbert": _entry("hilbert", "HILBERT: level-n Hilbert curve over the cells", "Sec. 2.2.1, Fig. 2.4c",
                      (RESOLUTION, BEACON_INTERVAL), plan_hilbert, simulate=_LS_SIMULATE,
                      sim_params=LS_PARAMS),
    "s-curves": _entry("s-curves", "S-CURVES: SCAN with semicircle chains (Huang and Zaruba)",
                       "Sec. 2.2.1, Fig. 2.4d", (SPACING, BEACON_INTERVAL), plan_s_curves,
                       simulate=_LS_SIMULATE, sim_params=LS_PARAMS),
    "lmat": _entry("lmat", "LMAT: equilateral-triangle lattice (Han et al.)", "Sec. 2.2.1, Fig. 2.4f",
                   (SIDE, BEACON_INTERVAL), plan_lmat, simulate=_LS_SIMULATE, sim_params=LS_PARAMS),
    "random-waypoint": _entry("random-waypoint", "Random waypoint path, seeded", "Sec. 2.2.1 [27]",
                              (LEGS, BEACON_INTERVAL, SEED), plan_random_waypoint,
                              simulate=_LS_SIMULATE, sim_params=LS_PARAMS, random_path=True),
    "rf": _entry("rf", "RF: range-free chords on a random path (Ssu et al.)", "Sec. 7.5, Fig. 7.16",
                 (RF_BEACON, MAX_LEGS, MIN_CHORD, MIN_ANGLE, SEED), plan_rf,
                 simulate=lazy("skyloc.mission.rf", "simulate_rf"),
                 example=(dict(area=(200.0, 150.0), h=15.0, r=100.0), dict(max_legs=40, beacon_interval=2.0)),
                 campaign_summary=lazy("skyloc.mission.rf", "rf_campaign_summary"),
                 campaign_failure=lazy("skyloc.mission.rf", "rf_give_up"),
                 flown=lazy("skyloc.mission.rf", "flown_plan"), random_path=True,
                 iw_param=None,  # range-free: its beacons are chords' ends, not ranging density
                 tags=_TAGS | {"range-free", "adaptive"}),
}
