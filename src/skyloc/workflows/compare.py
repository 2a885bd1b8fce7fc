"""One comparison for every planner with a mission simulator, on the same deployments and noise.

:func:`compare_planners` plans each named planner on one scenario and flies it over the
deployments of a campaign (:mod:`skyloc.mission.campaign`: mission ``i`` uses the deployment of
``task_generator(seed, i, 0)`` and the noise key of ``task_generator(seed, i, 1)`` for every
planner). Planners whose path is random (``random_path`` in their entry: ``random-waypoint``, ``rf``) get a
fresh path per mission, seeded by ``task_generator(seed, i, 2)``; the others are planned once.
RF's path is adaptive (the drone stops when every node is localized), so its length is the mean
of the flown lengths. The result is JSON-able: an object keyed by planner name (the keys of
:data:`PLANNER_KEYS`), plus ``dir_path_gain`` / ``omni_path_excess`` when both OMNI and DIR are
compared (Fig. 7.15), ``same_deployments`` and ``seed``. :func:`plot_comparison` draws it.

The errors follow Sec. 7.5: eps_L(M) is the worst error of a mission, ``worst_error`` (=
``mean_worst_error``, the thesis's eps_L_bar) their mean with the Student-t 95 % interval
``ci95``; ``mean_error`` is the mean over missions of the mean node error.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import ParameterError
from ..mission.campaign import campaign_deployment, campaign_noise_key
from ..mission.metrics import mean_ci95, summarize_missions
from ..mission.result import MissionResult
from ..planning.plan import Plan
from ..scenario import DEFAULT_CELL, Scenario
from ..seeding import task_generator
from .registry import PlannerEntry, get_planner, planner_names

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["PLANNER_KEYS", "compare_planners", "guard_comparison", "path_seed", "plot_comparison",
           "save_comparison_plot", "comparison_rows"]

#: Keys every planner entry of :func:`compare_planners` carries.
PLANNER_KEYS = ("path_length_m", "flight_time_s", "localized_fraction", "mean_error", "worst_error",
                "ci95", "measurements", "trilaterations", "guarantee", "mean_worst_error", "max_worst_error",
                "measurements_per_node", "trilaterations_per_node", "n_waypoints", "d_min", "scans",
                "all_within_precision")


def path_seed(seed: int, mission: int) -> int:
    """Seed of the random path of mission ``mission`` (planners with ``random_path``)."""
    return int(task_generator(seed, mission, 2).integers(0, 2 ** 31 - 1))


def _split(options: Mapping[str, Any] | None, names: Sequence[str]) -> tuple[dict, dict]:
    """Common options (plain values) and per-planner ones (a mapping under the planner's name)."""
    common, per = {}, {}
    for k, v in dict(options or {}).items():
        if isinstance(v, Mapping):
            if k not in names:
                raise ParameterError(f"Options given for planner {k!r}, which is not compared ({', '.join(names)}).")
            per[k] = dict(v)
        else:
            common[k] = v
    return common, per


def _planner_kwargs(entry: PlannerEntry, common: dict, own: dict) -> dict:
    """The parameters ``entry`` takes: common ones it knows, then its own (which must all be known).

    A planner with an ``iw_param`` (the range-based baselines' beacon interval) not given explicitly
    takes ``i_w``, as OMNI and DIR range (same ranging density along the path).
    """
    known = {p.name for p in entry.params}
    kw = {k: v for k, v in common.items() if k in known}
    spacing = entry.iw_param
    if spacing is not None and spacing in known and spacing not in common and "i_w" in common:
        kw[spacing] = common["i_w"]
    kw.update(own)
    return kw


def _sim_kwargs(entry: PlannerEntry, common: dict, own: dict) -> dict:
    """Validated simulator options of ``entry`` (SI units)."""
    known = {p.name: p for p in entry.sim_params}
    unknown = sorted(set(own) - set(known))
    if unknown:
        raise ParameterError(f"{entry.name}'s mission takes no option {', '.join(map(repr, unknown))}; "
                             f"valid: {', '.join(known) or 'none'}.")
    raw = {**{k: v for k, v in common.items() if k in known}, **own}
    out = {}
    for k, v in raw.items():
        v = known[k].check(v)
        to_si = known[k].to_si
        if v is not None:
            out[k] = to_si(v) if to_si is not None else v
    return out


def _check_names(names: Iterable[str]) -> list[str]:
    out = []
    for raw in names:
        name = str(raw).lower()
        entry = get_planner(name)  # ParameterError listing the known names
        if entry.simulate is None:
            can = [n for n in planner_names() if get_planner(n).simulate is not None]
            raise ParameterError(f"Planner {name!r} has no mission simulator to compare; choose from "
                                 f"{', '.join(can)}.")
        if name in out:
            raise ParameterError(f"Planner {name!r} is named twice; name each planner once.")
        out.append(name)
    if not out:
        raise ParameterError("Name at least one planner to compare, e.g. `skyloc compare omni dir`.")
    return out


def _flight_time(plan: Plan, scenario: Scenario) -> float:
    """Flight time (s) of ``plan`` from the flight model of :mod:`skyloc.field.flight_time`."""
    from ..field.flight_time import flight_estimate

    return float(flight_estimate(plan, scenario.drone).flight_time_s)


def _flown(entry: PlannerEntry, plan: Plan, result: MissionResult) -> Plan:
    """The path actually flown: RF stops early (its adaptive prefix), the others fly the whole plan."""
    return plan if entry.flown is None else entry.flown(plan, result)


def _summarize(entry: PlannerEntry, plans: list[Plan], results: list[MissionResult], scenario: Scenario,
               kwargs: dict, sim: dict) -> dict:
    plan0 = plans[0]
    g = plan0.guarantee
    out = summarize_missions(results, g.precision)
    flown = [_flown(entry, p, r) for p, r in zip(plans, results)]
    lengths = [f.length for f in flown]
    length, length_ci = mean_ci95(lengths, lower=0.0)
    means = [float(np.nanmean(r.errors)) if r.localized.any() else float("nan") for r in results]
    mean_err, mean_ci = mean_ci95(means, lower=0.0)
    times = [_flight_time(f, scenario) for f in flown]
    summary = entry.plan_summary(plan0)
    counts = [f.n_waypoints for f in flown]
    n_wp = counts[0] if len(set(counts)) == 1 else float(np.mean(counts))
    worst = out["mission_worst_errors"]
    finite = [w for w in worst if math.isfinite(w)]
    out.update({
        "algorithm": entry.name,
        "path_length_m": length,
        "path_length_ci95": list(length_ci),
        "path_lengths_m": lengths if len(set(lengths)) > 1 else None,
        "flight_time_s": (float(np.mean(times)) if all(t is not None for t in times) else None),
        "mean_error": mean_err,
        "mean_error_ci95": list(mean_ci),
        "worst_error": out["mean_worst_error"],
        "max_worst_error": max(finite) if finite else float("nan"),
        "trilaterations": float(np.mean([int(r.trilaterations.sum()) for r in results])) if results else 0.0,
        "guarantee": g.precision,
        "n_waypoints": n_wp,
        "waypoints": n_wp,
        "d_min": g.d_min if g.d_min is not None else sim.get("d_min"),
        "scans": summary.get("scans", summary.get("lines")),
        "params": {k: v for k, v in kwargs.items() if not isinstance(v, np.ndarray)},
        "sim_options": sim,
        "tags": sorted(entry.tags),
        "plan": summary,
    })
    if g.precision is None:
        out["all_within_precision"] = None
    if entry.campaign_summary is not None:   # the planner's own keys, as in `simulate NAME --json`
        out.update(entry.campaign_summary(plan0, results))
    return out


def compare_planners(names: Sequence[str], scenario: Scenario, params: Mapping[str, Any] | None = None,
                     n_nodes: int = 100, missions: int = 35, seed: int = 0, *,
                     sim_options: Mapping[str, Any] | None = None, deployment: str = "cells",
                     cell: float = DEFAULT_CELL, fixed_nodes: np.ndarray | None = None,
                     world: Scenario | None = None,
                     progress: Callable[..., Iterable] | None = None, terrain: Any = None) -> dict[str, Any]:
    """Plan and fly every planner of ``names`` on the same deployments and noise keys.

    Parameters
    ----------
    names : registered planner names with a simulator, e.g. ``["omni", "dir", "rf", "scan"]``.
    scenario : area, radio and drone the planners plan for.
    params : planner parameters in the CLI's units (degrees where an option is in degrees): plain
        values go to every planner that takes them (``{"precision": 0.3, "i_w": 2.0}``), a mapping
        under a planner's name to that planner only (``{"scan": {"spacing": 100}}``). A range-based
        baseline without a beacon interval ranges every ``i_w`` metres.
    n_nodes, missions, seed : the campaign (Sec. 7.5: 100 nodes, 35 missions).
    sim_options : mission options, split the same way (``{"scan": {"d_min": 16.75}}``, ``{"p_hat_err": 2}``).
    deployment, cell, fixed_nodes : as :func:`~skyloc.mission.campaign.run_campaign`.
    world : the scenario the missions fly in (drone position errors), default ``scenario``.
    progress : optional ``progress(iterable, total=, description=)`` wrapper (e.g. a progress bar).
    terrain : a :class:`~skyloc.workflows.terrain.TerrainRequest` (``--dem``): each planner (those with a
        terrain design: OMNI, DIR) is planned over the DEM (:func:`~skyloc.workflows.terrain.checked_plan_on_dem`)
        and flown over it (nodes on the DEM, :func:`~skyloc.workflows.terrain.terrain_source`); its entry
        then has ``terrain`` (the design) and the flight time over the relief.

    Returns
    -------
    dict
        ``{name: {...}}`` with at least :data:`PLANNER_KEYS` per planner (and the keys of
        :func:`~skyloc.mission.metrics.summarize_missions`), then ``planners``, ``seed``,
        ``same_deployments``, ``n_nodes``, ``missions`` and, with both OMNI and DIR,
        ``dir_path_gain`` = 1 - L_DIR / L_OMNI and ``omni_path_excess`` = L_OMNI / L_DIR - 1; ``terrain``: the
        DEM's statement, or "assumes flat ground at the take-off altitude".

    Raises
    ------
    ParameterError
        unknown planner, planner without simulator, unknown option, bad counts.
    """
    from .._validate import check_int

    names = _check_names(names)
    n_nodes = check_int("nodes", n_nodes, "compare", 1)
    missions = check_int("missions", missions, "compare", 1)
    world = scenario if world is None else world
    common, per = _split(params, names)
    sim_common, sim_per = _split(sim_options, names)
    nodes = [(np.asarray(fixed_nodes, float).reshape(-1, 2) if fixed_nodes is not None
              else campaign_deployment(scenario, n_nodes, seed, i, deployment, cell)) for i in range(missions)]
    keys = [campaign_noise_key(seed, i) for i in range(missions)]
    ground = _terrain_ground(terrain, names, scenario)
    out: dict[str, Any] = {}
    for name in names:
        entry = get_planner(name)
        kwargs = _planner_kwargs(entry, common, per.get(name, {}))
        sim = _sim_kwargs(entry, sim_common, sim_per.get(name, {}))
        random_path = entry.random_path
        plans: list[Plan] = []
        results: list[MissionResult] = []
        it: Iterable[int] = range(missions)
        if progress is not None:
            it = progress(it, total=missions, description=f"{name} missions")
        tp = None
        if ground is not None:  # the terrain design, checked (skyloc.workflows.terrain)
            from .terrain import checked_plan_on_dem, terrain_source

            tp, _ = checked_plan_on_dem(name, scenario, kwargs["precision"], kwargs["i_w"], ground, terrain.mode)
        fixed = None if random_path else (tp.plan if tp is not None else entry.make_plan(scenario, **kwargs))
        simulate = entry.simulator()  # _check_names kept planners with a simulator only
        for i in it:
            plan = entry.make_plan(scenario, **{**kwargs, "seed": path_seed(seed, i)}) if fixed is None else fixed
            plans.append(plan)
            src = {} if tp is None else {"source": terrain_source(tp, nodes[i], world, keys[i], ground)}
            results.append(simulate(plan, nodes[i], world, keys[i], **sim, **src))
        out[name] = _summarize(entry, plans, results, scenario, kwargs, sim)
        if tp is not None:
            from ..planning.relief import terrain_flight_time

            out[name].update(flight_time_s=float(terrain_flight_time(tp, scenario.drone)["flight_time_s"]),
                             terrain=tp.to_dict())
    if "omni" in out and "dir" in out:
        lo, ld = out["omni"]["path_length_m"], out["dir"]["path_length_m"]
        out["dir_path_gain"] = 1.0 - ld / lo
        out["omni_path_excess"] = lo / ld - 1.0
    out.update({"planners": names, "seed": int(seed), "same_deployments": True, "n_nodes": int(len(nodes[0])),
                "missions": missions, "terrain": ground.statement if ground is not None else _flat_statement()})
    return out


def _flat_statement() -> str:
    from ..field.terrain import FLAT_STATEMENT

    return FLAT_STATEMENT


def _terrain_ground(terrain, names: Sequence[str], scenario: Scenario):
    """The DEM of ``compare --dem`` (None without), refusing planners that have no terrain design."""
    if terrain is None:
        return None
    from .terrain import TERRAIN_PLANNERS

    other = [n for n in names if n not in TERRAIN_PLANNERS]
    if other:
        raise ParameterError(f"compare --dem: {', '.join(other)} ha{'s' if len(other) == 1 else 've'} no terrain "
                             f"design; compare {' and '.join(TERRAIN_PLANNERS)} over the DEM, or drop --dem.")
    return terrain.ground(scenario.area.qx, scenario.area.qy, scenario.radio.r)


def guard_comparison(names: Sequence[str], scenario: Scenario, params: Mapping[str, Any], n_nodes: int,
                     missions: int) -> None:
    """Refuse a comparison too large to finish before any mission flies (the scan planners' plans are cheap).

    Raises CheckFailedError when a scan plan fails its checker, and the work guards' errors.
    """
    from .run import checked_plan, guard_campaign

    for e in (get_planner(n.lower()) for n in names):  # a cheap look at the work before any mission flies
        if e.has("scan"):
            guard_campaign(checked_plan(e, scenario, params)[0], scenario, n_nodes, missions)


def comparison_rows(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One flat row per planner (for tables and CSV): the main numbers of :func:`compare_planners`."""
    rows = []
    for name in summary["planners"]:
        s = summary[name]
        rows.append({"planner": name, "path_length_m": s["path_length_m"], "flight_time_s": s["flight_time_s"],
                     "localized_fraction": s["localized_fraction"], "mean_error": s["mean_error"],
                     "worst_error": s["worst_error"], "ci95_lo": s["ci95"][0], "ci95_hi": s["ci95"][1],
                     "max_worst_error": s["max_worst_error"], "measurements_per_node": s["measurements_per_node"],
                     "trilaterations_per_node": s["trilaterations_per_node"], "guarantee": s["guarantee"],
                     "n_waypoints": s["n_waypoints"]})
    return rows


def plot_comparison(summary: Mapping[str, Any], title: str | None = None) -> Figure:
    """Bars per planner: path length (km), worst error eps_L_bar, measurements per node.

    The worst error has its 95 % CI (log scale, the promised eps_L marked). Returns a matplotlib Figure.
    """
    from matplotlib.figure import Figure

    rows = comparison_rows(summary)
    names = [r["planner"] for r in rows]
    x = np.arange(len(names))
    fig = Figure(figsize=(max(7.0, 1.1 * len(names) + 3), 8.5))
    axes = fig.subplots(3, 1, sharex=True)
    lengths = [r["path_length_m"] / 1000 for r in rows]
    axes[0].bar(x, lengths, color=["tab:green" if r["guarantee"] is not None else "tab:gray" for r in rows])
    for xi, v in zip(x, lengths):
        axes[0].text(xi, v, f"{v:.1f}", ha="center", va="bottom", fontsize=7)
    axes[0].set_ylabel("path length (km)")
    axes[0].set_yscale("log")
    w = np.array([r["worst_error"] for r in rows], float)
    lo = np.array([r["ci95_lo"] for r in rows], float)
    hi = np.array([r["ci95_hi"] for r in rows], float)
    err = np.vstack([np.nan_to_num(w - lo), np.nan_to_num(hi - w)])
    axes[1].bar(x, w, yerr=err, capsize=3, color="tab:blue")
    for xi, r in zip(x, rows):
        if r["guarantee"] is not None:
            axes[1].plot([xi - 0.4, xi + 0.4], [r["guarantee"]] * 2, "k--", lw=1)
    axes[1].set_yscale("log")
    axes[1].set_ylabel("worst error eps_L_bar (m)")
    axes[2].bar(x, [r["measurements_per_node"] for r in rows], color="tab:orange")
    axes[2].set_ylabel("measurements / node")
    axes[2].set_xticks(x, names, rotation=30)
    n, m = summary.get("n_nodes"), summary.get("missions")
    fig.suptitle(title or f"{m} missions of {n} nodes, seed {summary.get('seed')} (same deployments); "
                 "green: precision guaranteed, dashed: promised eps_L", fontsize=9)
    return fig


def save_comparison_plot(summary: Mapping[str, Any], path: str | Path, title: str | None = None) -> Path:
    """Write :func:`plot_comparison` to a PNG file, atomically; returns its path."""
    from .._io import atomic_output

    fig = plot_comparison(summary, title)
    with atomic_output(path, "wb", encoding=None) as fh:
        fig.savefig(fh, format="png", dpi=130, bbox_inches="tight")
    return Path(path)
