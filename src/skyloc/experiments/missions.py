"""One simulated mission as a task, and campaign statistics rebuilt from mission records.

The campaigns of Secs. 4.4 and 7.5 (and ``skyloc sweep``) are grids of missions: mission ``i``
of a campaign with master seed ``s`` flies over the deployment of
:func:`~skyloc.mission.campaign.campaign_deployment` ``(s, i)`` with the noise key
:func:`~skyloc.mission.campaign.campaign_noise_key` ``(s, i)``, exactly as
:func:`~skyloc.mission.campaign.run_campaign` does, so each mission is an independent task
(:func:`mission_task`) and any one of them can be recomputed alone.

A task returns a compact, exact record of its :class:`~skyloc.mission.result.MissionResult`
(:func:`mission_record`): integer counts as sums, float statistics as the values themselves (and
the errors of the localized nodes when asked), so that :func:`campaign_stats` reproduces, bit for
bit, what the former whole-campaign code computed from the list of results (same values, same
order of summation). ``tests/test_experiments_missions.py`` checks that equality against
``run_campaign`` directly.

This module holds no reduce code, so editing an experiment's tables or plots keeps its stored
missions valid (their code fingerprint is this module's and its dependencies').
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..mission.metrics import mean_ci95
from ..scenario import Area, Drone, Radio, Scenario
from .tasks import Task, canonical, task

if TYPE_CHECKING:
    from ..mission.result import MissionResult
    from ..planning.plan import Plan

__all__ = ["scenario_of", "plan_of", "mission_task", "fly_mission", "mission_record", "campaign_stats",
           "campaign_tasks"]


def scenario_of(qx: float = 500.0, qy: float = 500.0, r: float = 150.0, eps_s: float = 0.10, h: float = 15.0,
                gamma_d: float = 0.0, gamma_h: float = 0.0) -> Scenario:
    """The scenario of a mission task (SI units)."""
    return Scenario(Area(qx, qy), Radio(r, eps_s), Drone(h, gamma_d=gamma_d, gamma_h=gamma_h))


@lru_cache(maxsize=64)
def _plan_cached(planner: str, scenario_json: str, plan_json: str):
    import json

    from ..workflows.registry import get_planner

    sc = scenario_of(**json.loads(scenario_json))
    params = json.loads(plan_json)
    if planner == "omni-direct":  # ch. 4's experiments call plan_omni directly (same numbers as before)
        from ..planning.omni import plan_omni

        return plan_omni(sc, params["precision"], params["i_w"])
    return get_planner(planner).make_plan(sc, **params)


def plan_of(planner: str, scenario: dict, plan: dict) -> Plan:
    """The plan of a mission task (cached per process: every mission of a configuration shares it)."""
    return _plan_cached(planner, canonical(scenario), canonical(plan))


def _simulator(planner: str):
    if planner == "omni-direct":
        from ..mission.omni import simulate_omni

        return simulate_omni
    from ..workflows.registry import get_planner

    return get_planner(planner).simulate


def mission_record(res: MissionResult, precision: float | None = None, errors: bool = False) -> dict:
    """Exact summary of one :class:`~skyloc.mission.result.MissionResult` (JSON-able).

    Integer-valued statistics are kept as sums and counts (their means are then exact in any
    grouping); per-mission floats are kept as values; ``errors=True`` keeps the errors of the
    localized nodes (a campaign's mean error is their mean over the concatenation).
    """
    n = int(len(res.nodes))
    loc = np.asarray(res.localized, bool)
    tri = np.asarray(res.trilaterations)
    worst = float(res.worst_error)
    rec: dict[str, Any] = {
        "worst": worst if math.isfinite(worst) else None,
        "nodes": n,
        "localized": int(loc.sum()),
        "localized_fraction": float(res.localized_fraction),
        "measurements": int(res.measurements),
        "measurements_per_node": float(res.measurements / max(n, 1)),
        "tri_sum": int(tri.sum()),
        "tri_max": int(tri.max()) if tri.size else 0,
    }
    if errors:
        rec["errors"] = [float(e) for e in np.asarray(res.errors)[loc]]
    ex = res.extra
    if "collinear_waypoints" in ex:
        c = np.asarray(ex["collinear_waypoints"])
        rec["collinear_sum"] = float(c.sum())
    if "bound" in ex:
        b = np.asarray(ex["bound"], float)
        bm = np.asarray(ex["beta_min"], float)
        rec["bound_max"] = float(np.nanmax(b)) if np.isfinite(b).any() else None
        rec["bound_over"] = (int(np.sum(np.nan_to_num(b, nan=0.0) > precision)) if precision is not None
                             else None)
        rec["beta_min"] = float(np.nanmin(bm)) if np.isfinite(bm).any() else None
    if "same_diamond" in ex:
        rec["same_diamond_sum"] = int(np.asarray(ex["same_diamond"]).sum())
    return rec


def fly_mission(planner: str, scenario: dict, plan: dict, n: int, seed: int, mission: int, sim: dict | None = None,
                errors: bool = False, deployment: str = "cells") -> dict:
    """Task: mission ``mission`` of the campaign (planner, scenario, plan, n nodes, master ``seed``).

    Returns :func:`mission_record` of the result. ``planner`` is a registered planner name
    (``"omni-direct"``: :func:`~skyloc.planning.omni.plan_omni` and
    :func:`~skyloc.mission.omni.simulate_omni` called directly, as ch. 4 does).
    """
    from ..mission.campaign import campaign_deployment, campaign_noise_key

    sc = scenario_of(**scenario)
    entry = _entry(planner)
    if entry is not None and entry.random_path:  # a fresh random path per mission, seeded as compare_planners does
        from ..workflows.compare import path_seed

        plan = {**plan, "seed": path_seed(seed, mission)}
    p = plan_of(planner, scenario, plan)
    nodes = campaign_deployment(sc, n, seed, mission, deployment)
    res = _simulator(planner)(p, nodes, sc, campaign_noise_key(seed, mission), **(sim or {}))
    rec = mission_record(res, plan.get("precision", p.guarantee.precision), errors)
    if entry is not None and entry.flown is not None:  # RF stops once every node is localized: the length flown
        rec["path_length_m"] = float(entry.flown(p, res).length)
    else:
        rec["path_length_m"] = float(p.length)
    return rec


def _entry(planner: str):
    """The registry entry of ``planner`` (None for ``"omni-direct"``, which has none)."""
    if planner == "omni-direct":
        return None
    from ..workflows.registry import get_planner

    return get_planner(planner)


def mission_task(planner: str, scenario: dict, plan: dict, n: int, seed: int, mission: int,
                 sim: dict | None = None, errors: bool = False, deployment: str = "cells") -> Task:
    """The :class:`Task` of :func:`fly_mission` (cost ~ nodes, to schedule the big campaigns first)."""
    return task(fly_mission, cost=float(n), label=f"{planner} n={n} mission {mission}", planner=planner,
                scenario=dict(scenario), plan=dict(plan), n=int(n), seed=int(seed), mission=int(mission),
                sim=dict(sim or {}), errors=bool(errors), deployment=deployment)


def campaign_tasks(planner: str, scenario: dict, plan: dict, n: int, missions: int, seed: int,
                   sim: dict | None = None, errors: bool = False) -> list[Task]:
    """The ``missions`` mission tasks of one campaign configuration."""
    return [mission_task(planner, scenario, plan, n, seed, i, sim, errors) for i in range(missions)]


def _nan(v):
    return float("nan") if v is None else v


def campaign_stats(records: Sequence[dict]) -> dict:
    """Statistics of a campaign from its mission records, in mission order (JSON-able).

    ``worst`` (per mission; NaN when nothing was localized), ``mean`` and ``ci`` (Student-t 95 %
    of the worst errors, Sec. 7.5), ``localized_fraction_pooled`` (localized / deployed nodes),
    ``localized_fraction_mean`` (mean over missions of each mission's fraction),
    ``not_localized``, ``mean_error`` (mean over every localized node, when the records kept
    errors), ``measurements`` (mean per mission), ``measurements_per_node`` (mean over missions),
    ``trilaterations_per_node`` (pooled), ``max_trilaterations``, and the OMNI/DIR extras.
    """
    worst = [_nan(r["worst"]) for r in records]
    mean, ci = mean_ci95(worst)
    nodes = sum(r["nodes"] for r in records)
    loc = sum(r["localized"] for r in records)
    out: dict[str, Any] = {
        "worst": worst, "mean": mean, "ci": list(ci),
        "localized_fraction_pooled": loc / nodes,
        "localized_fraction_mean": float(np.mean([r["localized_fraction"] for r in records])),
        "not_localized": nodes - loc,
        "measurements": float(np.mean([r["measurements"] for r in records])),
        "measurements_per_node": float(np.mean([r["measurements_per_node"] for r in records])),
        "trilaterations_per_node": sum(r["tri_sum"] for r in records) / nodes,
        "max_trilaterations": max(r["tri_max"] for r in records),
    }
    if all("path_length_m" in r for r in records):
        out["path_length_m"] = float(np.mean([r["path_length_m"] for r in records]))
    if all("errors" in r for r in records):
        out["mean_error"] = float(np.nanmean(np.concatenate([np.asarray(r["errors"], float) for r in records])))
    if all("collinear_sum" in r for r in records):
        out["collinear_fraction"] = sum(r["collinear_sum"] for r in records) / nodes
    if records and all("bound_max" in r for r in records):
        bmax = [r["bound_max"] for r in records if r["bound_max"] is not None]
        out["max_bound"] = max(bmax) if bmax else None
        if all(r.get("bound_over") is not None for r in records):
            out["bound_over_precision"] = sum(r["bound_over"] for r in records) / nodes
        bm = [r["beta_min"] for r in records if r["beta_min"] is not None]
        out["min_beta_deg"] = float(np.degrees(min(bm))) if bm else None
    if records and all("same_diamond_sum" in r for r in records):
        out["same_diamond"] = sum(r["same_diamond_sum"] for r in records) / nodes
    return out
