"""CLI of DIR (ch. 7): ``skyloc plan dir``, ``skyloc simulate dir`` and ``skyloc compare omni dir``.

The options and JSON keys are those of OMNI (``skyloc plan omni``, ``skyloc simulate omni``), plus
``theta_deg`` (the half beamwidth of Eq. (7.1)). ``compare`` runs both planners on the same
deployments and noise seeds (:mod:`skyloc.mission.campaign`) and prints them side by side.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from ..exceptions import ParameterError
from .common import (
    AltitudeOpt,
    AreaOpt,
    CellOpt,
    DeploymentOpt,
    EpsSOpt,
    GammaDOpt,
    GammaHOpt,
    IwOpt,
    JsonOpt,
    MissionsOpt,
    NodesFileOpt,
    NodesOpt,
    OutOpt,
    PlotOpt,
    PrecisionOpt,
    RangeOpt,
    SeedOpt,
    build_scenario,
)
from .output import emit_json, print_table, progress, to_jsonable

__all__ = ["compare_summary", "plan_summary", "register", "simulate_summary"]

PHatOpt = Annotated[float, typer.Option("--p-hat-err", help="OMNI only: extra error (m) on the first estimate (Fig. 7.14).")]


def plan_summary(plan) -> dict:
    """The JSON keys of ``skyloc plan dir``: those of ``plan omni`` (d_min, d_max, inter_scan, scans,
    waypoints, path_length_m, ...) plus ``theta_deg``, the half beamwidth of Eq. (7.1)."""
    import numpy as np

    g, p = plan.guarantee, plan.params
    qx, qy = p["area"]
    scans_x = sorted({float(x) for x in np.round(np.asarray(plan.waypoints)[:, 0], 9)})
    return {
        "precision": g["precision"], "h": plan.altitude, "r": p["r"], "eps_s": p["eps_s"], "i_w": p["i_w"],
        "qx": qx, "qy": qy, "d_min": g["d_min"], "d_max": g["d_max"],
        "beta_min": g["beta_min"], "beta_min_deg": math.degrees(g["beta_min"]),
        "theta": g["theta"], "theta_deg": math.degrees(g["theta"]),
        "inter_scan": p["inter_scan"], "stripe_max": p["stripe_max"], "f_x": p["f_x"], "scan_length": qy,
        "scans": int(p["n_scans"]), "scans_x": scans_x,
        "waypoints_per_scan": int(plan.n_waypoints // max(int(p["n_scans"]), 1)),
        "wp_spacing": p["wp_spacing"], "waypoints": plan.n_waypoints,
        "start": [float(v) for v in plan.polyline[0]], "path_length_m": plan.length,
        "gamma_d": p.get("gamma_d", 0.0), "gamma_h": p.get("gamma_h", 0.0), "algorithm": "dir",
    }


def _nodes_or_none(nodes_file: Path | None):
    if nodes_file is None:
        return None
    from ..scenario import load_deployment_csv

    return load_deployment_csv(nodes_file)


def _run(simulate, plan, scenario, nodes, missions, seed, deployment, cell, show, fixed_nodes=None, **opts):
    from ..mission.campaign import run_campaign

    return run_campaign(simulate, plan, scenario, nodes, missions, seed=seed, deployment=deployment, cell=cell,
                        progress=progress(show), fixed_nodes=fixed_nodes, **opts)


def simulate_summary(plan, results, plan_json: dict | None = None) -> dict:
    """The JSON keys of ``skyloc simulate dir``, as ``simulate omni``: :func:`summarize_missions`
    (mission_worst_errors, mean_worst_error, ci95, localized_fraction, precision, ...), ``plan``,
    ``nodes_per_mission``, ``not_localized``; plus ``theta_deg`` and per-node protocol counts."""
    import numpy as np

    from ..mission.metrics import summarize_missions

    out = summarize_missions(results, plan.guarantee.get("precision"))
    out["plan"] = plan_json if plan_json is not None else plan_summary(plan)
    if "theta" in plan.guarantee:
        out["theta_deg"] = math.degrees(plan.guarantee["theta"])
    if results and "path_distance" in results[0].extra:
        pd_ = np.concatenate([r.extra["path_distance"] for r in results])
        out["mean_path_distance_at_localization_m"] = float(np.nanmean(pd_)) if np.isfinite(pd_).any() else None
        out["collinear_fraction"] = float(np.mean(np.concatenate([r.extra["collinear_waypoints"] for r in results])))
        out["beacons_heard_per_node"] = float(np.mean(np.concatenate([r.extra["beacons_heard"] for r in results])))
    return out


def compare_summary(plans: dict, results: dict) -> dict:
    """Side by side (``skyloc compare``): per planner its simulate summary with the plan's d_min,
    path_length_m, scans and waypoints lifted to the top, plus DIR's path gain over OMNI."""
    out = {}
    for name, plan in plans.items():
        if name == "omni":
            from .omni import plan_summary as omni_plan_summary

            pj = omni_plan_summary(plan)
        else:
            pj = plan_summary(plan)
        s = simulate_summary(plan, results[name], pj)
        for k in ("d_min", "path_length_m", "scans", "waypoints"):
            s[k] = pj.get(k)
        out[name] = s
    if "omni" in out and "dir" in out:
        lo, ld = out["omni"]["path_length_m"], out["dir"]["path_length_m"]
        out["dir_path_gain"] = 1.0 - ld / lo
        out["omni_path_excess"] = lo / ld - 1.0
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
            summary["out"] = str(out)
        if plot is not None:
            _plot(plan, plot)
            summary["plot"] = str(plot)
        if json_:
            emit_json(summary)
            return
        rows = [("precision eps_L", f"{summary['precision']:g} m"), ("d_min (Eq. 7.2)", f"{summary['d_min']:.2f} m"),
                ("d_max (Eq. 4.1)", f"{summary['d_max']:.2f} m"),
                ("theta (Eq. 7.1)", f"{summary['theta_deg']:.2f} deg"),
                ("beta_min (Theorem 7)", f"{summary['beta_min_deg']:.2f} deg"),
                ("inter-scan H", f"{summary['inter_scan']:.2f} m"), ("F_x", f"{summary['f_x']:.2f} m"),
                ("scans", summary["scans"]), ("waypoints", summary["waypoints"]),
                ("path length", f"{summary['path_length_m'] / 1000:.2f} km")]
        print_table("DIR static path (Sec. 7.3.1)", ["quantity", "value"], rows)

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
            typer.echo(f"DIR path is {100 * summary['dir_path_gain']:.1f} % shorter than OMNI's "
                       f"(OMNI's is {100 * summary['omni_path_excess']:.1f} % longer).")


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


def _write(out: Path | None, summary: dict) -> None:
    if out is not None:
        import json

        Path(out).write_text(json.dumps(to_jsonable(summary), indent=2))
        summary["out"] = str(out)


def _print_sim(title: str, s: dict) -> None:
    p = s["plan"]
    rows = [("precision eps_L", f"{p['precision']:g} m"), ("d_min (Eq. 7.2)", f"{p['d_min']:.2f} m"),
            ("theta (Eq. 7.1)", f"{p['theta_deg']:.2f} deg"), ("inter-scan H", f"{p['inter_scan']:.2f} m"),
            ("scans", p["scans"]), ("waypoints", p["waypoints"]),
            ("path length", f"{p['path_length_m'] / 1000:.2f} km")]
    ci = s["ci95"]
    rows += [("missions", s["missions"]), ("nodes per mission", s["nodes_per_mission"]),
             ("mean worst error eps_L_bar", f"{s['mean_worst_error']:.4f} m"),
             ("95 % CI", f"[{ci[0]:.4f}, {ci[1]:.4f}] m"),
             ("max over missions", f"{max(s['mission_worst_errors']):.4f} m"),
             ("every mission within eps_L", "yes" if s.get("all_within_precision") else "NO"),
             ("localized fraction", f"{s['localized_fraction']:.4f}"),
             ("measurements per node", f"{s['measurements_per_node']:.2f}"),
             ("trilaterations per node", f"{s['trilaterations_per_node']:.2f}")]
    print_table(f"{title} missions (Sec. 7.5)", ["quantity", "value"], rows)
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
