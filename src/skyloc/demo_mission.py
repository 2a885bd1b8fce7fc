"""Mission part of the demo: OMNI and DIR planned for the same requirement, flown on the same deployment."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib.pyplot as plt
import numpy as np

from ._io import save_figure
from .mission.campaign import campaign_deployment, campaign_noise_key
from .plotting import plot_mission
from .scenario import Area, Drone, Radio, Scenario
from .workflows.registry import get_planner

if TYPE_CHECKING:
    from .demo import DemoDefaults
    from .mission.result import MissionResult
    from .planning.plan import Plan

__all__ = ["mission_demo"]


def mission_demo(out: Path, c: DemoDefaults) -> tuple[list, dict, list[str]]:
    """Plan OMNI and DIR for ``c['precision']`` and fly both over one deployment of ``c['nodes']`` sensors."""
    scenario = Scenario(Area.parse(c["area"]), Radio(r=c["r"], eps_s=c["eps_s"]), Drone(h=c["h"]))
    nodes = campaign_deployment(scenario, c["nodes"], c["seed"], 0)
    key = campaign_noise_key(c["seed"], 0)
    js: dict[str, Any] = {}
    labels = [("d_min (m)", "d_min"), ("path length (km)", "path_km"), ("waypoints", "waypoints"),
              ("measurements", "measurements"), ("trilaterations per node", "trilaterations_per_node"),
              ("localized fraction", "localized_fraction"), ("mean error (m)", "mean_error"),
              ("worst error (m)", "worst_error"), ("worst <= precision", "within_precision")]
    fig, axes = plt.subplots(1, 2, figsize=(14, 6.5))
    pages: dict[str, tuple[Plan, MissionResult]] = {}
    for ax, name in zip(axes, ("omni", "dir")):
        entry = get_planner(name)
        plan = entry.make_plan(scenario, precision=c["precision"], i_w=c["i_w"])
        res = entry.simulator()(plan, nodes, scenario, key)
        worst = res.worst_error
        errs = res.errors[res.localized]
        row = {"d_min": float(plan.guarantee["d_min"]), "path_length_m": plan.length,
                 "waypoints": plan.n_waypoints, "measurements": int(res.measurements),
                 "trilaterations_per_node": float(np.mean(res.trilaterations)),
                 "localized_fraction": res.localized_fraction, "worst_error": worst,
                 "mean_error": float(errs.mean()) if errs.size else float("nan"),
                 "within_precision": bool(worst <= c["precision"])}
        js[name] = row
        entry_view = dict(row, path_km=plan.length / 1000)
        js[name] = row
        js.setdefault("_view", {})[name] = entry_view
        plot_mission(plan, res, ax=ax, title=f"{name.upper()}: {plan.length / 1000:.2f} km, worst error {worst:.3f} m")
        pages[name] = (plan, res)
    png = out / "missions.png"
    save_figure(fig, png, dpi=110)
    plt.close(fig)
    from .viewer import write_result_html

    html = write_result_html(out / "mission.html", *pages["omni"], title="skyloc demo: the OMNI mission")
    write_result_html(out / "mission_dir.html", *pages["dir"], title="skyloc demo: the DIR mission")
    title = (f"OMNI vs DIR on {c['area']} m, h = {c['h']:g} m, r = {c['r']:g} m, required precision "
             f"{c['precision']} m, I_w = {c['i_w']:g} m, {c['nodes']} sensors (seed {c['seed']})")
    view = js.pop("_view")
    rows = [(label, *(("yes" if view[a][k] else "NO") if isinstance(view[a][k], bool) else view[a][k]
                      for a in ("omni", "dir"))) for label, k in labels]
    table = (title, ["", "OMNI", "DIR"], rows)
    js["mission"] = {"precision": c["precision"], "i_w": c["i_w"], "nodes": c["nodes"], "seed": c["seed"]}
    return [table], js, [f"mission plot: {png}", f"mission viewer (open in a browser): {html}"]
