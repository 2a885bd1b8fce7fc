"""Sweeps beyond the thesis: any planner parameter (and the scenario's altitude, range, eps_s) over a grid.

``skyloc sweep omni --param altitude=15:60:5 --param iw=2,5,10 --nodes 250 --missions 35`` is the
cartesian product of the values; each point is a campaign of ``missions`` missions on the
deployments of :mod:`skyloc.mission.campaign` (the same for every point: common random
numbers), and every mission is one task of :mod:`skyloc.experiments.missions` -- the same tasks,
store, executors and resume as ``skyloc reproduce``. The result is one row per point (a table in
CSV and Parquet) and a plot.

A value spec is ``FIRST:LAST:STEP`` (FIRST, FIRST+STEP, ... up to LAST included), ``v1,v2,...`` or one value. Each
value is checked against the parameter's declared constraint (:class:`~skyloc.planning.contract.Param`)
before any work starts; a point the planner finds infeasible (e.g. Eq. 4.2) is a row with its
reason, not an error.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..exceptions import InfeasibleError, ParameterError
from .missions import campaign_stats, campaign_tasks, plan_of

if TYPE_CHECKING:
    from collections.abc import Mapping

    from ..workflows.registry import PlannerEntry
    from .tasks import Task

__all__ = ["SweepAxis", "parse_param", "sweep_axes", "sweep_points", "sweep_tasks", "sweep_rows",
           "plot_sweep", "SCENARIO_AXES", "MAX_POINTS"]

#: Scenario parameters a sweep may vary: CLI spellings -> (key of the mission scenario, Param).
def _scenario_params():
    from ..planning.params import ALTITUDE, EPS_S, RANGE

    return {"altitude": ("h", ALTITUDE), "h": ("h", ALTITUDE), "range": ("r", RANGE), "r": ("r", RANGE),
            "eps_s": ("eps_s", EPS_S), "eps-s": ("eps_s", EPS_S)}


SCENARIO_AXES = ("altitude", "range", "eps_s")
#: Points beyond this refuse (a typo in a step should not queue a million campaigns).
MAX_POINTS = 10_000


@dataclass(frozen=True)
class SweepAxis:
    """One swept parameter: its name as typed, where it goes (``scenario`` or ``plan``), its key, values."""

    typed: str
    target: str
    key: str
    values: tuple


def _number(text: str, typed: str) -> Decimal:
    try:
        d = Decimal(text.strip())
    except InvalidOperation:
        raise ParameterError(f"--param {typed}: {text.strip()!r} is not a number; write FIRST:LAST:STEP, v1,v2,... "
                             "or one value.") from None
    if not d.is_finite():
        raise ParameterError(f"--param {typed}: {text.strip()!r} is not a finite number.")
    return d


def _values(spec: str, typed: str, numeric: bool) -> list:
    spec = spec.strip()
    if not spec:
        raise ParameterError(f"--param {typed}=: no value; write {typed}=FIRST:LAST:STEP, {typed}=v1,v2,... or {typed}=v.")
    if not numeric:
        if ":" in spec:
            raise ParameterError(f"--param {typed}: a range FIRST:LAST:STEP needs a numeric parameter; list the values "
                                 "with commas.")
        return [v.strip() for v in spec.split(",")]
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ParameterError(f"--param {typed}={spec}: a range is FIRST:LAST:STEP (three numbers), e.g. {typed}=15:60:5.")
        a, b, step = (_number(p, typed) for p in parts)
        if step <= 0:
            raise ParameterError(f"--param {typed}={spec}: STEP must be > 0.")
        if b < a:
            raise ParameterError(f"--param {typed}={spec}: LAST must be >= FIRST.")
        count = int((b - a) / step) + 1
        if count > MAX_POINTS:
            raise ParameterError(f"--param {typed}={spec}: {count} values; use a larger STEP (at most {MAX_POINTS}).")
        # decimal arithmetic: 0.1:0.3:0.1 gives 0.1, 0.2, 0.3 exactly as typed, not 0.30000000000000004
        return [float(a + i * step) for i in range(count)]
    return [float(_number(v, typed)) for v in spec.split(",")]


def parse_param(text: str, entry: PlannerEntry) -> SweepAxis:
    """Parse ``NAME=SPEC`` for planner ``entry``: the name is a planner parameter (its keyword, its
    option without dashes, or an alias) or a scenario parameter (altitude, range, eps_s)."""
    name, eq, spec = text.partition("=")
    name = name.strip()
    if not eq or not name:
        raise ParameterError(f"--param {text!r}: write NAME=SPEC, e.g. --param altitude=15:60:5 or --param iw=2,5,10.")
    scen = _scenario_params()
    key = name.lower().lstrip("-")
    if key in scen:
        skey, p = scen[key]
        vals = [p.check(v) for v in _values(spec, name, True)]
        return SweepAxis(name, "scenario", skey, tuple(vals))
    for p in entry.params:
        spellings = {p.name, p.option.lstrip("-"), *(a.lstrip("-") for a in p.aliases)}
        if key in {s.lower() for s in spellings}:
            if p.kind not in (int, float) and not p.choices:
                raise ParameterError(f"--param {name}: {p.option} is not a number or a choice; it cannot be swept.")
            numeric = p.kind in (int, float) and not p.choices
            vals = []
            for v in _values(spec, name, numeric):
                try:
                    vals.append(p.check(v))
                except ParameterError as exc:
                    raise ParameterError(f"--param {name}: {exc}") from None
            return SweepAxis(name, "plan", p.name, tuple(vals))
    known = sorted({p.option.lstrip("-") for p in entry.params if p.kind in (int, float) or p.choices}
                   | set(SCENARIO_AXES))
    raise ParameterError(f"--param {name}: {entry.name} has no parameter {name!r}; sweepable: {', '.join(known)}.")


def sweep_axes(entry: PlannerEntry, params: Sequence[str]) -> list[SweepAxis]:
    """Every ``--param`` parsed; a parameter given twice or a grid above :data:`MAX_POINTS` refuses."""
    if not params:
        raise ParameterError("Give at least one --param NAME=SPEC, e.g. --param altitude=15:60:5.")
    axes = [parse_param(t, entry) for t in params]
    seen = set()
    for a in axes:
        if (a.target, a.key) in seen:
            raise ParameterError(f"--param {a.typed} is given twice; give each parameter once.")
        seen.add((a.target, a.key))
    total = math.prod(len(a.values) for a in axes)
    if total > MAX_POINTS:
        raise ParameterError(f"--param: {total} points in the grid (at most {MAX_POINTS}); sweep fewer values.")
    return axes


def sweep_points(axes: Sequence[SweepAxis], scenario: dict, plan: dict) -> list[tuple[dict, dict, dict]]:
    """``(labels, scenario, plan)`` of every grid point, in the order of the axes (last varies fastest)."""
    out = []
    for combo in itertools.product(*(a.values for a in axes)):
        sc, pl, labels = dict(scenario), dict(plan), {}
        for a, v in zip(axes, combo):
            (sc if a.target == "scenario" else pl)[a.key] = v
            labels[a.typed] = v
        out.append((labels, sc, pl))
    return out


def _feasible(planner: str, sc: dict, pl: dict) -> str | None:
    try:
        plan_of(planner, sc, pl)
    except InfeasibleError as exc:
        return str(exc)
    return None


def sweep_tasks(planner: str, points: Sequence[tuple[dict, dict, dict]], n: int, missions: int, seed: int,
                sim: dict | None = None) -> list[Task]:
    """The mission tasks of every feasible point."""
    out = []
    for _, sc, pl in points:
        if _feasible(planner, sc, pl) is None:
            out += campaign_tasks(planner, sc, pl, n, missions, seed, sim=sim)
    return out


def sweep_rows(planner: str, points: Sequence[tuple[dict, dict, dict]], n: int, missions: int, seed: int,
               results: Mapping[Task, dict], sim: dict | None = None) -> list[dict]:
    """One row per point: the labels, then the campaign's statistics (Sec. 7.5) or why it is infeasible."""
    rows = []
    for labels, sc, pl in points:
        why = _feasible(planner, sc, pl)
        row: dict[str, Any] = {**labels}
        if why is not None:
            rows.append({**row, "feasible": False, "infeasible": why})
            continue
        plan = plan_of(planner, sc, pl)
        st = campaign_stats([results[t] for t in campaign_tasks(planner, sc, pl, n, missions, seed, sim=sim)])
        g = plan.guarantee
        finite = [w for w in st["worst"] if math.isfinite(w)]
        row.update({
            "feasible": True, "infeasible": "", "n": n, "missions": missions,
            "precision": g.precision, "d_min": g.d_min,
            "path_length_m": st.get("path_length_m", plan.length),
            "eps_L_bar": st["mean"], "ci95_lo": st["ci"][0], "ci95_hi": st["ci"][1],
            "max_eps_L_M": max(finite) if finite else float("nan"),
            "localized_fraction": st["localized_fraction_pooled"],
            "measurements_per_node": st["measurements_per_node"],
            "trilaterations_per_node": st["trilaterations_per_node"],
            "within_precision": (bool(st["not_localized"] == 0 and all(w <= g.precision for w in finite))
                                 if g.precision is not None else None),
        })
        rows.append(row)
    return rows


def plot_sweep(rows: list[dict], axes: Sequence[SweepAxis], planner: str, path: Path) -> Path:
    """eps_L_bar (95 % CI) and path length against the first swept parameter, one line per
    combination of the others; the promised precision dashed."""
    from matplotlib.figure import Figure

    from .._io import save_figure

    x_name = axes[0].typed
    others = [a.typed for a in axes[1:]]
    fig = Figure(figsize=(11, 4.2))
    ax1, ax2 = fig.subplots(1, 2)
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        if r.get("feasible"):
            groups.setdefault(tuple(r[o] for o in others), []).append(r)
    for key, g in groups.items():
        g = sorted(g, key=lambda r: r[x_name])
        x = [r[x_name] for r in g]
        y = np.array([r["eps_L_bar"] for r in g], float)
        lo = np.array([r["ci95_lo"] for r in g], float)
        hi = np.array([r["ci95_hi"] for r in g], float)
        label = ", ".join(f"{o} = {v:g}" if isinstance(v, float) else f"{o} = {v}" for o, v in zip(others, key)) \
            or planner
        line = ax1.errorbar(x, y, yerr=[y - lo, hi - y], marker="o", capsize=3, label=label)
        if g[0]["precision"] is not None:
            ax1.plot(x, [r["precision"] for r in g], ls="--", lw=0.8, color=line[0].get_color())
        ax2.plot(x, [r["path_length_m"] / 1000 for r in g], marker="o", label=label)
    ax1.set(xlabel=x_name, ylabel="eps_L_bar (m), 95 % CI; dashed: promised eps_L",
            title=f"{planner}: mean worst error per mission")
    ax2.set(xlabel=x_name, ylabel="path length (km)", title=f"{planner}: path length")
    for a in (ax1, ax2):
        a.grid(True, alpha=0.3)
        if groups:
            a.legend(fontsize=7)
    if not groups:
        ax1.text(0.5, 0.5, "no feasible point", ha="center", transform=ax1.transAxes)
    fig.tight_layout()
    return save_figure(fig, path)
