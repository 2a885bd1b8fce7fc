"""CLI of DIR (ch. 7): ``skyloc plan dir``, ``skyloc simulate dir`` and ``skyloc compare omni dir``.

The options and JSON keys are those of OMNI (``skyloc plan omni``, ``skyloc simulate omni``), plus
``theta_deg`` (the half beamwidth of Eq. (7.1)). ``compare`` runs both planners on the same
deployments and noise seeds (:mod:`skyloc.mission.campaign`) and prints them side by side.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..exceptions import ParameterError
from .common import (AltitudeOpt, AreaOpt, CellOpt, DeploymentOpt, EpsSOpt, GammaDOpt, GammaHOpt, IwOpt,
                     JsonOpt, MissionsOpt, NodesFileOpt, NodesOpt, OutOpt, PlotOpt, PrecisionOpt, RangeOpt,
                     SeedOpt, build_scenario)
from .output import emit_json, print_table, progress, to_jsonable

__all__ = ["register", "plan_summary", "simulate_summary", "compare_summary"]

PHatOpt = Annotated[float, typer.Option("--p-hat-err", help="OMNI only: extra error (m) on the first estimate (Fig. 7.14).")]


def plan_summary(plan) -> dict:
    """The JSON keys of ``skyloc plan dir`` (shared with ``plan omni``, plus ``theta_deg``)."""
    g, p = plan.guarantee, plan.params
    out = {
        "algorithm": plan.algorithm,
        "precision": g.get("precision"),
        "d_min": g.get("d_min"),
        "d_max": g.get("d_max"),
        "inter_scan": p.get("inter_scan"),
        "scans": int(len(set(map(int, plan.scan)))) if len(plan.scan) else 0,
        "waypoints": plan.n_waypoints,
        "path_length_m": plan.length,
        "i_w": p.get("i_w"),
        "altitude": plan.altitude,
    }
    if "theta" in g:
        out["theta_deg"] = math.degrees(g["theta"])
        out["beta_min_deg"] = math.degrees(g["beta_min"])
    return out


def _nodes_or_none(nodes_file: Optional[Path]):
    if nodes_file is None:
        return None
    from ..scenario import load_deployment_csv

    return load_deployment_csv(nodes_file)


def _run(simulate, plan, scenario, nodes, missions, seed, deployment, cell, show, fixed_nodes=None, **opts):
    from ..mission.campaign import campaign_noise_key, run_campaign

    if fixed_nodes is not None:
        return [simulate(plan, fixed_nodes, scenario, campaign_noise_key(seed, i), **opts) for i in range(missions)]
    return run_campaign(simulate, plan, scenario, nodes, missions, seed=seed, deployment=deployment, cell=cell,
                        progress=progress(show), **opts)


def simulate_summary(plan, results) -> dict:
    """The JSON keys of ``skyloc simulate dir``: :func:`summarize_missions` plus the plan's keys."""
    import numpy as np

    from ..mission.metrics import summarize_missions

    out = plan_summary(plan)
    out.update(summarize_missions(results, plan.guarantee.get("precision")))
    n_nodes = sum(len(r.nodes) for r in results)
    out["nodes"] = int(len(results[0].nodes)) if results else 0
    out["measurements_per_node"] = (float(sum(r.measurements for r in results) / n_nodes) if n_nodes else 0.0)
    if results and "path_distance" in results[0].extra:
        pd_ = np.concatenate([r.extra["path_distance"] for r in results])
        out["mean_path_distance_at_localization_m"] = float(np.nanmean(pd_)) if np.isfinite(pd_).any() else None
        out["collinear_fraction"] = float(np.mean(np.concatenate([r.extra["collinear_waypoints"] for r in results])))
    from ..mission.result import NOT_LOCALIZED_REASONS

    reasons = np.concatenate([r.reason for r in results]) if results else np.zeros(0, int)
    out["not_localized"] = {NOT_LOCALIZED_REASONS.get(int(c), str(c)): int((reasons == c).sum())
                            for c in np.unique(reasons) if c != 0}
    return out


def compare_summary(plans: dict, results: dict) -> dict:
    """Side-by-side dict of ``skyloc compare``: per algorithm its simulate summary, plus the path gain."""
    out = {name: simulate_summary(plans[name], results[name]) for name in plans}
    if "omni" in out and "dir" in out:
        lo, ld = out["omni"]["path_length_m"], out["dir"]["path_length_m"]
        out["dir_path_gain"] = 1.0 - ld / lo
    return out


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """``plan dir``, ``simulate dir`` (shared groups) and ``compare`` (top level)."""

    @groups["plan"].command("dir")
    def plan_dir_cmd(
        area: AreaOpt = "500x500", altitude: AltitudeOpt = 15.0, range_: RangeOpt = 150.0,
        precision: PrecisionOpt = 0.3, iw: IwOpt = 2.0, eps_s: EpsSOpt = 0.10,
        json_: JsonOpt = False, out: OutOpt = None, plot: PlotOpt = None,
    ) -> None:
        """Plan the DIR static path (Sec. 7.3.1) for a precision eps_L: d_min from Eq. (7.2), theta from Eq. (7.1)."""
        from ..planning.dir import plan_dir

        scenario = build_scenario(area, altitude, range_, eps_s)
        plan = plan_dir(scenario, precision, iw)
        summary = plan_summary(plan)
        if out is not None:
            plan.save(out)
            summary["plan_file"] = str(out)
        if plot is not None:
            _plot(plan, plot)
            summary["plot"] = str(plot)
        if json_:
            emit_json(summary)
            return
        print_table(f"DIR plan, {area}, h = {altitude:g} m, r = {range_:g} m", ["quantity", "value"],
                    [(k, v) for k, v in summary.items()])

    @groups["simulate"].command("dir")
    def simulate_dir_cmd(
        area: AreaOpt = "500x500", altitude: AltitudeOpt = 15.0, range_: RangeOpt = 150.0,
        precision: PrecisionOpt = 0.3, iw: IwOpt = 2.0, eps_s: EpsSOpt = 0.10,
        gamma_d: GammaDOpt = 0.0, gamma_h: GammaHOpt = 0.0,
        nodes: NodesOpt = 100, missions: MissionsOpt = 35, seed: SeedOpt = 0,
        deployment: DeploymentOpt = "cells", cell: CellOpt = 5.0, nodes_file: NodesFileOpt = None,
        json_: JsonOpt = False, out: OutOpt = None, plot: PlotOpt = None,
    ) -> None:
        """Simulate DIR missions (Algorithms 2-3) on random deployments; eps_L(M) per mission and its mean."""
        from ..mission.dir import simulate_dir
        from ..planning.dir import plan_dir

        _check_counts(nodes, missions)
        plan = plan_dir(build_scenario(area, altitude, range_, eps_s), precision, iw)
        world = build_scenario(area, altitude, range_, eps_s, gamma_d, gamma_h)
        fixed = _nodes_or_none(nodes_file)
        results = _run(simulate_dir, plan, world, nodes, missions, seed, deployment, cell, not json_, fixed)
        summary = simulate_summary(plan, results)
        summary["seed"] = seed
        _write(out, summary)
        if plot is not None:
            _plot(plan, plot, results[0])
            summary["plot"] = str(plot)
        if json_:
            emit_json(summary)
            return
        _print_sim("DIR", summary)

    @app.command("compare")
    def compare_cmd(
        first: str = typer.Argument("omni", help="First planner (omni or dir)."),
        second: str = typer.Argument("dir", help="Second planner (omni or dir)."),
        area: AreaOpt = "500x500", altitude: AltitudeOpt = 15.0, range_: RangeOpt = 150.0,
        precision: PrecisionOpt = 0.3, iw: IwOpt = 2.0, eps_s: EpsSOpt = 0.10,
        nodes: NodesOpt = 100, missions: MissionsOpt = 35, seed: SeedOpt = 0,
        deployment: DeploymentOpt = "cells", cell: CellOpt = 5.0, nodes_file: NodesFileOpt = None,
        p_hat_err: PHatOpt = 0.0, json_: JsonOpt = False, out: OutOpt = None,
    ) -> None:
        """Compare OMNI and DIR on the same deployments and seeds: precision, path, measurements, trilaterations."""
        names = [first.lower(), second.lower()]
        if sorted(names) != ["dir", "omni"]:
            raise ParameterError(f"compare needs the two planners 'omni' and 'dir'; got {first!r} {second!r}.")
        _check_counts(nodes, missions)
        scenario = build_scenario(area, altitude, range_, eps_s)
        fixed = _nodes_or_none(nodes_file)
        plans, results = {}, {}
        for name in names:
            simulate, plan = _planner(name, scenario, precision, iw)
            opts = {"p_hat_err": p_hat_err} if name == "omni" and p_hat_err else {}
            plans[name] = plan
            results[name] = _run(simulate, plan, scenario, nodes, missions, seed, deployment, cell, not json_,
                                 fixed, **opts)
        summary = compare_summary(plans, results)
        summary["seed"] = seed
        summary["same_deployments"] = True
        _write(out, summary)
        if json_:
            emit_json(summary)
            return
        keys = ["precision", "d_min", "path_length_m", "scans", "waypoints", "measurements_per_node",
                "trilaterations_per_node", "mean_worst_error", "ci95", "localized_fraction",
                "all_within_precision"]
        print_table(f"{names[0].upper()} vs {names[1].upper()}: {missions} missions of {nodes} nodes, seed {seed}",
                    ["quantity", *names], [(k, *[_fmt(summary[nm].get(k)) for nm in names]) for k in keys])
        if "dir_path_gain" in summary:
            typer.echo(f"DIR path is {100 * summary['dir_path_gain']:.1f} % shorter than OMNI's.")


def _planner(name: str, scenario, precision: float, iw: float):
    if name == "dir":
        from ..mission.dir import simulate_dir
        from ..planning.dir import plan_dir

        return simulate_dir, plan_dir(scenario, precision, iw)
    from ..mission.omni import simulate_omni
    from ..planning.omni import plan_omni

    return simulate_omni, plan_omni(scenario, precision, iw)


def _check_counts(nodes: int, missions: int) -> None:
    from .._validate import check_int

    check_int("nodes", nodes, "simulate", 1)
    check_int("missions", missions, "simulate", 1)


def _fmt(v):
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def _write(out: Optional[Path], summary: dict) -> None:
    if out is not None:
        import json

        Path(out).write_text(json.dumps(to_jsonable(summary), indent=2))
        summary["out"] = str(out)


def _print_sim(title: str, s: dict) -> None:
    keys = ["precision", "d_min", "theta_deg", "path_length_m", "missions", "nodes", "mean_worst_error", "ci95",
            "localized_fraction", "all_within_precision", "measurements_per_node", "trilaterations_per_node"]
    print_table(f"{title} missions", ["quantity", "value"], [(k, _fmt(s.get(k))) for k in keys if k in s])
    if s.get("not_localized"):
        typer.echo("not localized: " + ", ".join(f"{k}: {v}" for k, v in s["not_localized"].items()))


def _plot(plan, path: Path, result=None) -> None:
    try:
        from ..plotting import save_plan_plot
    except ImportError:  # pragma: no cover - the shared plotting module is optional
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 7))
        ax.plot(*plan.polyline.T, "--", lw=0.8)
        ax.plot(*plan.waypoints.T, ".", ms=1)
        if result is not None:
            ax.plot(*result.nodes.T, "k.", ms=2)
        ax.set_aspect("equal")
        fig.savefig(path, dpi=130, bbox_inches="tight")
        plt.close(fig)
        return
    if result is None:
        save_plan_plot(plan, path, title="DIR static path")
    else:
        save_plan_plot(plan, path, nodes=result.nodes, estimates=result.estimates, title="DIR mission")
