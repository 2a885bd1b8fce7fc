"""Plots of plans and missions, for any planner (OMNI, DIR, bees, baselines).

Everything here reads only a :class:`~skyloc.planning.plan.Plan` (area from
``plan.params["area"]`` when present, polyline, waypoints) and optionally nodes and their
estimates, so a plan of any algorithm plots the same way. Figures are returned (the caller
saves them) or written with :func:`save_plan_plot`. The backend is the caller's choice (the
``skyloc`` command runs headless, with Agg); importing this module does not switch it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ._io import save_figure
from .planning.plan import Plan

__all__ = ["plot_plan", "save_plan_plot", "plot_mission"]


def _area(plan: Plan, area: Any = None) -> tuple[float, float] | None:
    if area is not None:
        return (
            (float(area.qx), float(area.qy))
            if hasattr(area, "qx")
            else (float(area[0]), float(area[1]))
        )
    a = plan.params.get("area") if isinstance(plan.params, Mapping) else None
    if a is not None and len(a) == 2:
        return float(a[0]), float(a[1])
    return None


def plot_plan(
    plan: Plan,
    nodes: np.ndarray | None = None,
    estimates: np.ndarray | None = None,
    area: Any = None,
    ax: Any = None,
    title: str | None = None,
    max_waypoints: int = 20000,
) -> Figure:
    """Draw the area Q, the flown path (start marked), the waypoints and optionally the nodes.

    Parameters
    ----------
    plan : any :class:`Plan`.
    nodes : (n, 2) true sensor positions (optional).
    estimates : (n, 2) their estimates, NaN where not localized (optional, needs ``nodes``):
        localized nodes are coloured by their position error, the others drawn as red crosses.
    area : an :class:`~skyloc.scenario.Area` or (qx, qy); default ``plan.params["area"]``.
    ax : a matplotlib Axes to draw on (default: a new figure).
    max_waypoints : draw at most this many waypoints (evenly thinned) to keep files small.

    Returns
    -------
    matplotlib Figure.
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 7))
    else:
        fig = ax.figure
    q = _area(plan, area)
    if q is not None:
        ax.add_patch(
            Rectangle(
                (0, 0),
                q[0],
                q[1],
                fill=True,
                facecolor="#eef5ea",
                edgecolor="green",
                lw=1.5,
                label=f"area Q {q[0]:g} x {q[1]:g} m",
                zorder=0,
            )
        )
    poly = np.asarray(plan.polyline, float).reshape(-1, 2)
    if len(poly):
        ax.plot(
            poly[:, 0],
            poly[:, 1],
            "--",
            color="0.35",
            lw=0.8,
            label=f"path D ({plan.length / 1000:.2f} km)",
            zorder=1,
        )
        ax.plot(*poly[0], marker="*", color="black", ms=12, ls="none", label="start", zorder=4)
    w = np.asarray(plan.waypoints, float).reshape(-1, 2)
    if len(w):
        step = max(1, int(np.ceil(len(w) / max_waypoints)))
        ax.plot(
            w[::step, 0],
            w[::step, 1],
            ".",
            color="tab:blue",
            ms=2,
            label=f"{len(w)} waypoints" + (f" (every {step}th drawn)" if step > 1 else ""),
            zorder=2,
        )
    if nodes is not None and len(nodes):
        p = np.asarray(nodes, float).reshape(-1, 2)
        if estimates is None:
            ax.plot(
                p[:, 0], p[:, 1], "o", color="tab:orange", ms=3, label=f"{len(p)} nodes", zorder=3
            )
        else:
            e = np.asarray(estimates, float).reshape(-1, 2)
            err = np.hypot(*(e - p).T)
            ok = np.isfinite(err)
            if ok.any():
                sc = ax.scatter(
                    p[ok, 0],
                    p[ok, 1],
                    c=err[ok],
                    s=10,
                    cmap="viridis",
                    zorder=3,
                    label=f"{ok.sum()} localized (max error {err[ok].max():.3f} m)",
                )
                fig.colorbar(sc, ax=ax, shrink=0.8, label="position error (m)")
            if (~ok).any():
                ax.plot(
                    p[~ok, 0],
                    p[~ok, 1],
                    "x",
                    color="red",
                    ms=6,
                    label=f"{(~ok).sum()} not localized",
                    zorder=3,
                )
    g: Any = plan.guarantee or {}
    ttl = title or (
        f"{plan.algorithm.upper()} plan, h = {plan.altitude:g} m"
        + (f", eps_L = {g['precision']:g} m" if "precision" in g else "")
        + (f", d_min = {g['d_min']:.2f} m" if "d_min" in g else "")
    )
    ax.set(xlabel="x (m)", ylabel="y (m)", title=ttl)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    return fig


def plot_mission(
    plan: Plan, result: Any, area: Any = None, ax: Any = None, title: str | None = None
) -> Figure:
    """:func:`plot_plan` with the nodes and estimates of a :class:`~skyloc.mission.result.MissionResult`."""
    return plot_plan(
        plan, nodes=result.nodes, estimates=result.estimates, area=area, ax=ax, title=title
    )


def save_plan_plot(
    plan: Plan,
    path: str | Path,
    nodes: np.ndarray | None = None,
    estimates: np.ndarray | None = None,
    area: Any = None,
    title: str | None = None,
) -> Path:
    """Write :func:`plot_plan` to a PNG file and return its path."""
    path = Path(path)
    fig = plot_plan(plan, nodes=nodes, estimates=estimates, area=area, title=title)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path)
    plt.close(fig)
    return path
