"""The planner use cases behind ``skyloc plan NAME`` and ``skyloc simulate NAME``.

:func:`plan_run`: plan -> independent check (a failing plan is never returned) -> flight time and
battery -> sorties when asked (``battery_m`` / ``drones``) -> mission files (one for the plan, or one
per sortie), returned as a :class:`PlanReport`. :func:`simulate_run`: the plan, the work guard,
the Monte Carlo campaign and the planner's own campaign keys, and the range log of mission 0 when
asked, as a :class:`CampaignReport`. Both take typed requests; nothing here prints.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import CheckFailedError, InfeasibleError
from ..scenario import Scenario
from .registry import PlannerEntry

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame
    from ..mission.result import MissionResult
    from ..planning.contract import CheckResult
    from ..planning.plan import Plan

__all__ = ["checked_plan", "verified", "plan_payload", "PlanRequest", "PlanReport", "plan_run", "resolve_frame",
           "guard_campaign", "campaign_payload", "CampaignRequest", "CampaignReport", "simulate_run",
           "write_mission_log", "worst_mission"]


def checked_plan(entry: PlannerEntry, scenario: Scenario, params: Mapping[str, Any]) -> tuple[Plan, CheckResult]:
    """Plan, then run the independent checker: a plan that fails it is never returned as a success.

    Parameters
    ----------
    entry : PlannerEntry
        The planner.
    scenario : Scenario
        Area, radio and drone.
    params : mapping
        The planner's parameters (CLI units; validated by the entry).

    Returns
    -------
    (Plan, CheckResult)

    Raises
    ------
    CheckFailedError
        The plan fails its independent check (the message names the constraint and an example).
    """
    plan = entry.make_plan(scenario, **params)
    return plan, verified(entry, plan)


def verified(entry: PlannerEntry, plan: Plan) -> CheckResult:
    """Run ``entry``'s independent checker on ``plan``; raise when it fails (never a silent success).

    For a plan built some other way than ``entry.make_plan`` (e.g. ch. 4's experiments call
    :func:`~skyloc.planning.omni.plan_omni` directly), the same verdict :func:`checked_plan` gives.

    Parameters
    ----------
    entry : PlannerEntry
        The planner whose checker judges the plan.
    plan : Plan

    Returns
    -------
    CheckResult
        The passing verdict.

    Raises
    ------
    CheckFailedError
        The plan fails its independent check (the message names the constraint and an example).
    """
    check = entry.check(plan)
    if not check.ok:
        example = f" (e.g. {check.failures[0]})" if check.failures else ""
        raise CheckFailedError(
            f"The {entry.name} plan fails its independent check: {check.constraint}{example}; "
            "nothing was written. Change the parameters (e.g. a smaller --iw) or report this as a bug.")
    return check


def plan_payload(entry: PlannerEntry, plan: Plan, check: CheckResult | None = None) -> dict:
    """What ``plan NAME --json`` prints and ``--out`` writes.

    The plan file (loadable with ``Plan.load``) with the planner's summary keys and the checker's
    verdict (``coverage_ok``).
    """
    out = entry.plan_summary(plan)
    out.update(plan.to_dict())
    out["n_waypoints"] = plan.n_waypoints
    if check is not None:
        out["check"] = check.to_dict()
        out["coverage_ok"] = bool(check.ok)
    return out


def resolve_frame(plan: Plan, origin: str | None, heading: float | None) -> LocalFrame:
    """The frame of an export: ``--origin``/``--heading`` (within 5 km of a planned field), else the plan's own."""
    from ..exceptions import ParameterError
    from ..field.export import frame_from_plan
    from ..field.geodesy import LocalFrame

    own = frame_from_plan(plan)
    if origin is not None:
        frame = LocalFrame.parse(origin, 90.0 if heading is None else heading)
        if own is not None:
            _check_origin_near_planned_field(plan, own, frame)
        return frame
    if own is None:
        raise ParameterError(
            "A geographic export needs the plan's origin: give --origin LAT,LON[,ALT_AMSL] "
            "(the plan file was not planned from a map)."
        )
    if heading is not None and heading != own.heading_deg:
        raise ParameterError(
            f"--heading {heading:g}: the plan was planned with heading {own.heading_deg:g}; drop "
            "--heading, or give --origin as well to place it elsewhere."
        )
    return own


def _check_origin_near_planned_field(plan, own, frame) -> None:
    """An ``--origin`` re-placing a plan that has its own frame: refused farther than 5 km from its field.

    The plan's field is on the map where it was planned (``own``); the new origin re-places its local
    metres, so the 5 km rule (``field.location.check_origin_near``) measures from the field *as planned*
    to the new origin (docs/decisions/field.md sec. 10).
    """
    from shapely.geometry import Polygon

    from ..field.export import field_from_plan
    from ..field.location import check_origin_near

    poly = field_from_plan(plan)
    if poly is None:
        return
    lat, lon = own.to_wgs84(np.asarray(poly.exterior.coords)[:, :2])
    check_origin_near(Polygon(frame.from_wgs84(lat, lon)), frame)


@dataclass(frozen=True)
class PlanRequest:
    """What ``skyloc plan NAME`` asks for, parsed and checked.

    Parameters
    ----------
    scenario : Scenario
        Area, radio and drone (with its flight model).
    params : mapping
        The planner's parameters (validated by the entry; ``field`` already loaded).
    battery_m : float, optional
        Distance one charge flies (m): the plan is split into sorties that each fit.
    drones : int
        Drones flying the sorties at once (> 1 splits too).
    home : (float, float), optional
        Where every sortie takes off and lands (m); None: the path's start.
    require_battery : bool
        Refuse (InfeasibleError, nothing written) a plan one battery does not fly.
    export : Path, optional
        Mission file to write (format by suffix); one file per sortie when split.
    origin, heading : optional
        The export's frame (``--origin``, ``--heading``); None: the plan's own.
    export_format : str, optional
        The export's format (``--format``); None: from the suffix (an unknown one is refused).
    """

    scenario: Scenario
    params: Mapping[str, Any] = field(default_factory=dict)
    battery_m: float | None = None
    drones: int = 1
    home: tuple[float, float] | None = None
    require_battery: bool = False
    export: Path | None = None
    origin: str | None = None
    heading: float | None = None
    export_format: str | None = None

    @property
    def splits(self) -> bool:
        """Whether the plan is split into sorties (a battery distance, or several drones)."""
        return self.battery_m is not None or self.drones > 1


@dataclass
class PlanReport:
    """The outcome of :func:`plan_run`: the checked plan, its JSON payload and what was written.

    ``payload`` is the JSON of ``plan NAME --json`` (plan file, summary, check, flight time and
    battery, ``sorties`` and ``single_charge_ok`` when split, ``export``/``exports``); ``verdict``
    the flight model's one-line battery verdict; ``battery_ok`` whether the mission flies (every
    sortie fits when split); ``written`` the mission files.
    """

    entry: PlannerEntry
    plan: Any
    check: Any
    payload: dict
    verdict: str
    battery_ok: bool
    sorties: Any = None
    written: list[Path] = field(default_factory=list)
    where: Any = None  # field.location.FieldLocation when the plan is on the map (issue 24)


def _flight(plan, drone) -> tuple[dict, str]:
    """Flight time and battery verdict of a plan at the drone's flight model (skyloc.field.flight_time)."""
    from ..field.flight_time import flight_estimate

    est = flight_estimate(plan, drone)
    return ({"flight_time_s": est.flight_time_s, "battery_ok": est.battery_ok, "battery_margin_s": est.margin_s,
             "battery_margin_fraction": est.margin_fraction, "flight": est.to_dict()}, est.summary())


def plan_run(entry: PlannerEntry, req: PlanRequest) -> PlanReport:
    """Plan, check, estimate the flight, split into sorties and export (module docstring).

    Parameters
    ----------
    entry : PlannerEntry
        The planner.
    req : PlanRequest
        The scenario, the planner's parameters and the mission options.

    Returns
    -------
    PlanReport

    Raises
    ------
    CheckFailedError
        The plan (or its split) fails its independent check.
    InfeasibleError
        ``require_battery`` and one battery does not fly the mission (nothing written).
    """
    scenario = req.scenario
    plan, check = checked_plan(entry, scenario, req.params)
    payload = plan_payload(entry, plan, check)
    drone = scenario.drone
    if req.battery_m is not None:  # battery_m is the drone's range (the sorties' modules load only then)
        from ..planning.sorties import _drone_for

        drone = _drone_for(drone, req.battery_m)
    flight, verdict = _flight(plan, drone)
    payload.update(flight)
    battery_ok = bool(flight["battery_ok"])
    where = _locate(plan, req.origin, req.heading)
    if where is not None:  # where the field is and how far the route leaves it (field/location.py)
        payload.update(where.to_dict())
    sorties = None
    if req.splits:
        from .sorties import split_sorties

        sorties = split_sorties(plan, scenario.drone, battery_m=req.battery_m, drones=req.drones, home=req.home)
        payload["sorties"] = sorties.to_dict()
        payload["single_charge_ok"] = battery_ok  # the whole plan within both limits of one charge
        battery_ok = payload["battery_ok"] = sorties.battery_ok  # every sortie within both limits (issue 24)
    if req.require_battery and not battery_ok:
        raise InfeasibleError(f"--require-battery: {verdict}; nothing was written. Split the mission "
                              "(skyloc plan auto), raise --iw or plan a smaller field.", constraint="battery")
    written: list[Path] = []
    if req.export is not None:
        from ..field.export import export_plan, export_plans

        frame = resolve_frame(plan, req.origin, req.heading)
        if sorties is not None and len(sorties) > 1:  # one mission file per sortie
            results = export_plans(sorties.plans, frame, req.export_format, req.export, drone=scenario.drone)
        else:
            results = [export_plan(plan, frame, req.export_format, req.export, drone=scenario.drone)]
        files = [{"path": str(r.path), "format": r.format, "altitude_line": r.altitude_line()} for r in results]
        payload["export"] = files[0]  # the plan's file (the first sortie's when split), as before sorties
        payload["exports"] = files  # every file written, one per sortie
        written += [Path(r.path) for r in results if r.path is not None]
    return PlanReport(entry, plan, check, payload, verdict, battery_ok, sorties, written, where)


def _locate(plan, origin, heading):
    """The plan's :class:`~skyloc.field.location.FieldLocation`, when it is on the map (None otherwise)."""
    if not origin and plan.params.get("frame") is None:  # frame_from_plan's None, without loading pyproj
        return None
    from ..field.export import field_from_plan, frame_from_plan
    from ..field.geodesy import LocalFrame
    from ..field.location import locate

    frame = LocalFrame.parse(origin, 90.0 if heading is None else heading) if origin else frame_from_plan(plan)
    poly = field_from_plan(plan)
    if frame is None or poly is None:
        return None
    return locate(poly, frame, plan.polyline)


# ---------------------------------------------------------------------------------------------
# simulate NAME
# ---------------------------------------------------------------------------------------------

def guard_campaign(plan: Plan, scenario: Scenario, n_nodes: int, missions: int) -> None:
    """Refuse campaigns too large to finish (issue: guard the work), before they start."""
    from ..guards import check_memory, check_pairs, estimate_pairs
    from ..scenario import reach

    check_memory(n_nodes * 400.0, f"A mission of {n_nodes:,} nodes", "use fewer --nodes")
    lo, hi = plan.waypoints.min(axis=0), plan.waypoints.max(axis=0)
    area = float(np.prod(np.maximum(hi - lo, 1.0)))
    check_pairs(estimate_pairs(plan.n_waypoints, n_nodes, reach(scenario), area, missions))


def campaign_payload(entry: PlannerEntry, plan: Plan, results: list[MissionResult], seed: int,
                     options: dict) -> dict:
    """The JSON of ``simulate NAME``.

    :func:`~skyloc.mission.metrics.summarize_missions` (mission_worst_errors, mean_worst_error, ci95,
    localized_fraction, precision, not_localized, ...), the plan's summary under ``plan``, the seed
    and protocol options, and the planner's own campaign keys.
    """
    from ..mission.metrics import summarize_missions

    s = summarize_missions(results, plan.guarantee.precision)
    s["algorithm"] = entry.name
    s["plan"] = entry.plan_summary(plan)
    s["seed"] = seed
    s.update(options)
    if entry.campaign_summary is not None:
        s.update(entry.campaign_summary(plan, results))
    return s


@dataclass(frozen=True)
class CampaignRequest:
    """What ``skyloc simulate NAME`` asks for, parsed and checked.

    Parameters
    ----------
    scenario : Scenario
        The world the missions fly in (drone position errors included).
    params : mapping
        The planner's parameters.
    sim : mapping
        The protocol's options (validated ``sim_params``).
    nodes, missions, seed : int
        Sensors per deployment, missions, master seed (mission i reproducible alone).
    deployment : str
        ``"cells"`` or ``"uniform"``; ``cell`` the cell side (m).
    fixed_nodes : ndarray (n, 2), optional
        One deployment flown by every mission instead of random ones.
    log_out : Path, optional
        Write mission 0's ranges as a range log (and its truth beside it).
    """

    scenario: Scenario
    params: Mapping[str, Any] = field(default_factory=dict)
    sim: Mapping[str, Any] = field(default_factory=dict)
    nodes: int = 100
    missions: int = 35
    seed: int = 0
    deployment: str = "cells"
    cell: float = 5.0
    fixed_nodes: Any = None
    log_out: Path | None = None


@dataclass
class CampaignReport:
    """The outcome of :func:`simulate_run`: the plan, every mission, the JSON payload, files, failure.

    ``failure`` is the planner's own stop rule failing (RF's step limit): the caller writes its
    outputs, then reports it (``simulate NAME`` exits 2 with it).
    """

    entry: PlannerEntry
    plan: Any
    results: list
    payload: dict
    written: list[Path] = field(default_factory=list)
    failure: str | None = None

    @property
    def worst(self) -> int:
        """Index of the mission with the largest worst error (a mission that failed outright first)."""
        return worst_mission(self.results)


def worst_mission(results: Sequence[MissionResult]) -> int:
    """Index of the mission with the largest worst error (NaN, a mission that localized nothing, counts as -1)."""
    return max(range(len(results)), key=lambda i: -1.0 if results[i].worst_error != results[i].worst_error
               else results[i].worst_error)


def simulate_run(entry: PlannerEntry, req: CampaignRequest,
                 progress: Callable[..., Iterable[Any]] | None = None) -> CampaignReport:
    """Plan (checked), guard the work, fly the campaign, summarize, and write mission 0's range log.

    Parameters
    ----------
    entry : PlannerEntry
        A planner with a simulator.
    req : CampaignRequest
        The world, the planner's and protocol's parameters, the campaign.
    progress : callable, optional
        A progress wrapper ``progress(iterable, total=, description=)`` around the missions
        (:func:`~skyloc.mission.campaign.run_campaign`).

    Returns
    -------
    CampaignReport
    """
    from ..mission.campaign import run_campaign

    plan, _ = checked_plan(entry, req.scenario, req.params)
    n_nodes = len(req.fixed_nodes) if req.fixed_nodes is not None else req.nodes
    guard_campaign(plan, req.scenario, n_nodes, req.missions)
    results = run_campaign(entry.simulator(), plan, req.scenario, req.nodes, req.missions, seed=req.seed,
                           deployment=req.deployment, cell=req.cell, progress=progress,
                           fixed_nodes=req.fixed_nodes, **req.sim)
    payload = campaign_payload(entry, plan, results, req.seed, dict(req.sim))
    written = []
    if req.log_out is not None:
        written += write_mission_log(entry, plan, req.scenario, results[0].nodes, req.seed, dict(req.sim),
                                     req.log_out)
    failure = entry.campaign_failure(plan, results) if entry.campaign_failure is not None else None
    return CampaignReport(entry, plan, results, payload, written, failure)


def write_mission_log(entry: PlannerEntry, plan: Plan, world: Scenario, nodes: np.ndarray, seed: int, sim: dict,
                      path: Path) -> list[Path]:
    """Fly mission 0 again with a recording source and write its range log and truth.

    The noise is keyed, so the recording flies the same ranges; the log is in the format of
    :mod:`skyloc.localize.rangelog`, the truth (node,x,y) beside it (``PATH.truth.csv``).
    """
    from .._io import atomic_output
    from ..localize import record_to_log_arrays, write_range_log
    from ..mission.campaign import campaign_noise_key
    from ..mission.source import SimulatedSource

    key = campaign_noise_key(seed, 0)
    src = SimulatedSource(plan, nodes, world, key, record=True)
    entry.simulator()(plan, nodes, world, key, source=src, **sim)
    arrays = record_to_log_arrays(plan, src.record(), speed=world.drone.cruise_speed)
    arrays.pop("dropped")
    write_range_log(path, **arrays)
    truth = Path(path).with_suffix(".truth.csv")
    with atomic_output(truth) as fh:
        fh.write("node,x,y\n")
        for i, (x, y) in enumerate(nodes):
            fh.write(f"n{i},{float(x)!r},{float(y)!r}\n")
    return [Path(path), truth]
