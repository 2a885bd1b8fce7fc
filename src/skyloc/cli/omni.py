"""CLI of OMNI (ch. 4): ``skyloc plan omni``, ``skyloc simulate omni`` and the generic ``skyloc plot``.

Errors a user can cause (infeasible precision, bad values, missing files) are raised as
:class:`~skyloc.exceptions.SkylocError` and become one line on stderr with exit code 2 (cli/main.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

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
from .output import emit_json, err_console, print_table, progress

__all__ = ["register", "plan_summary"]

AliasRetryOpt = Annotated[
    bool,
    typer.Option(
        "--alias-retry/--no-alias-retry",
        help="If a node's ranging waypoints fail, retry once with those of the mirror of its rough "
        "estimate (not in the thesis; docs/decisions/ch4.md).",
    ),
]
PHatErrOpt = Annotated[
    float,
    typer.Option(
        "--p-hat-err",
        help="Extra error (m) injected in each rough estimate, uniform per coordinate (Fig. 7.14).",
    ),
]


def plan_summary(plan) -> dict:
    """The JSON summary of an OMNI plan (keys d_min, d_max, inter_scan, scans, waypoints, path_length_m, ...)."""
    from ..planning.omni import design_from_plan

    d = design_from_plan(plan).to_dict()
    d["waypoints"] = plan.n_waypoints
    d["path_length_m"] = plan.length
    d["algorithm"] = "omni"
    return d


def _plan(area, altitude, range_, precision, iw, eps_s, gamma_d=0.0, gamma_h=0.0):
    from ..planning.omni import plan_omni

    sc = build_scenario(area, altitude, range_, eps_s, gamma_d, gamma_h)
    return sc, plan_omni(sc, precision, iw)


def _print_plan(s: dict) -> None:
    rows = [
        ("precision eps_L", f"{s['precision']:g} m"),
        ("d_min (Eq. 4.4)", f"{s['d_min']:.2f} m"),
        ("d_max (Eq. 4.1)", f"{s['d_max']:.2f} m"),
        ("beta_min (Eq. 4.3)", f"{s['beta_min_deg']:.2f} deg"),
        ("inter-scan H", f"{s['inter_scan']:.2f} m"),
        ("F_x", f"{s['f_x']:.2f} m"),
        ("F_y", f"{s['f_y']:.2f} m"),
        ("scan length L", f"{s['scan_length']:g} m"),
        ("scans", s["scans"]),
        ("waypoints", s["waypoints"]),
        ("path length", f"{s['path_length_m'] / 1000:.2f} km"),
    ]
    print_table("OMNI static path (Sec. 4.3.1)", ["quantity", "value"], rows)


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``plan omni``, ``simulate omni`` and ``plot``."""

    @groups["plan"].command("omni")
    def plan_omni_cmd(
        area: AreaOpt = "500x500",
        altitude: AltitudeOpt = 15.0,
        range_: RangeOpt = 150.0,
        precision: PrecisionOpt = 0.3,
        iw: IwOpt = 2.0,
        eps_s: EpsSOpt = 0.10,
        json_: JsonOpt = False,
        out: OutOpt = None,
        plot: PlotOpt = None,
    ) -> None:
        """OMNI's static path guaranteeing --precision (ch. 4): d_min, H, F_x, F_y, L, scans, path length."""
        _, plan = _plan(area, altitude, range_, precision, iw, eps_s)
        s = plan_summary(plan)
        if out is not None:
            plan.save(out)
            s["out"] = str(out)
        if plot is not None:
            from ..plotting import save_plan_plot

            s["plot"] = str(save_plan_plot(plan, plot))
        if json_:
            emit_json(s)
            return
        _print_plan(s)
        for k in ("out", "plot"):
            if k in s:
                typer.echo(f"{k}: {s[k]}")

    @groups["simulate"].command("omni")
    def simulate_omni_cmd(
        area: AreaOpt = "500x500",
        altitude: AltitudeOpt = 15.0,
        range_: RangeOpt = 150.0,
        precision: PrecisionOpt = 0.3,
        iw: IwOpt = 2.0,
        eps_s: EpsSOpt = 0.10,
        gamma_d: GammaDOpt = 0.0,
        gamma_h: GammaHOpt = 0.0,
        nodes: NodesOpt = 100,
        missions: MissionsOpt = 35,
        seed: SeedOpt = 0,
        deployment: DeploymentOpt = "cells",
        cell: CellOpt = 5.0,
        nodes_file: NodesFileOpt = None,
        p_hat_err: PHatErrOpt = 0.0,
        alias_retry: AliasRetryOpt = False,
        json_: JsonOpt = False,
        out: OutOpt = None,
        plot: PlotOpt = None,
    ) -> None:
        """Fly OMNI missions on random deployments (Sec. 4.4): per-mission worst error, mean, 95 % CI."""
        from .._validate import check_int, check_nonnegative
        from ..mission.campaign import run_campaign
        from ..mission.metrics import summarize_missions
        from ..mission.omni import simulate_omni
        from ..scenario import load_deployment_csv

        check_int("missions", missions, "simulate omni", 1)
        check_nonnegative("p_hat_err", p_hat_err, "simulate omni")
        sc, plan = _plan(area, altitude, range_, precision, iw, eps_s, gamma_d, gamma_h)
        # the plan is designed for the instrumental error only (ch. 4), unless gammas are given
        fixed = load_deployment_csv(nodes_file) if nodes_file is not None else None
        if fixed is None:
            check_int("nodes", nodes, "simulate omni", 1)
        results = run_campaign(
            simulate_omni,
            plan,
            sc,
            nodes,
            missions,
            seed=seed,
            deployment=deployment,
            cell=cell,
            progress=progress(not json_),
            fixed_nodes=fixed,
            p_hat_err=p_hat_err,
            alias_retry=alias_retry,
        )
        s = summarize_missions(results, precision)
        s["plan"] = plan_summary(plan)
        s["seed"] = seed
        s["p_hat_err"] = p_hat_err
        s["alias_retry"] = alias_retry
        if out is not None:
            import json

            from .output import to_jsonable

            Path(out).write_text(json.dumps(to_jsonable(s), indent=2))
            s["out"] = str(out)
        if plot is not None:
            from ..plotting import save_plan_plot

            worst = max(
                range(len(results)),
                key=lambda i: (
                    -1.0
                    if results[i].worst_error != results[i].worst_error
                    else results[i].worst_error
                ),
            )
            r = results[worst]
            s["plot"] = str(
                save_plan_plot(
                    plan,
                    plot,
                    nodes=r.nodes,
                    estimates=r.estimates,
                    title=f"OMNI mission {worst} (worst of {len(results)}): "
                    f"eps_L(M) = {r.worst_error:.3f} m <= {precision:g} m?",
                )
            )
        if json_:
            emit_json(s)
            return
        _print_plan(s["plan"])
        ci = s["ci95"]
        rows = [
            ("missions", s["missions"]),
            ("nodes per mission", s["nodes_per_mission"]),
            ("mean worst error eps_L_bar", f"{s['mean_worst_error']:.4f} m"),
            ("95 % CI", f"[{ci[0]:.4f}, {ci[1]:.4f}] m"),
            ("max over missions", f"{max(s['mission_worst_errors']):.4f} m"),
            ("guarantee eps_L", f"{precision:g} m"),
            ("every mission within eps_L", "yes" if s["all_within_precision"] else "NO"),
            ("localized fraction", f"{s['localized_fraction']:.4f}"),
            ("measurements per mission", f"{s['measurements']:.0f}"),
        ]
        print_table("OMNI missions (Sec. 4.4)", ["quantity", "value"], rows)
        reasons = s["not_localized"]
        if reasons:
            typer.echo("not localized: " + ", ".join(f"{k}: {v}" for k, v in reasons.items()))
        for k in ("out", "plot"):
            if k in s:
                typer.echo(f"{k}: {s[k]}")

    @app.command("plot")
    def plot_cmd(
        plan_file: Path = typer.Argument(
            ..., help="A plan JSON written by `skyloc plan ... --out`."
        ),
        nodes_file: NodesFileOpt = None,
        out: Optional[Path] = typer.Option(
            None, "--out", help="PNG to write (default: beside the plan)."
        ),
        json_: JsonOpt = False,
    ) -> None:
        """PNG of a plan (any algorithm): area, path, waypoints, and the nodes of --nodes-file."""
        from ..planning.plan import Plan
        from ..plotting import save_plan_plot
        from ..scenario import load_deployment_csv

        plan = Plan.load(plan_file)
        pts = load_deployment_csv(nodes_file) if nodes_file is not None else None
        target = out if out is not None else plan_file.with_suffix(".png")
        path = save_plan_plot(plan, target, nodes=pts)
        if json_:
            emit_json(
                {
                    "plot": str(path),
                    "algorithm": plan.algorithm,
                    "waypoints": plan.n_waypoints,
                    "path_length_m": plan.length,
                }
            )
        else:
            err_console.print(f"wrote {path}")
