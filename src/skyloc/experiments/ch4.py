"""Chapter 4 experiments: OMNI's d_min table and its Monte Carlo precision (Table 4.1, Figs. 4.6, 4.7).

Every number reported as "ours" is computed here: d_min by inverting Eq. (4.4), the path by
:func:`~skyloc.planning.omni.plan_omni`, the errors by flying simulated missions
(:func:`~skyloc.mission.omni.simulate_omni`) over random deployments with at most one sensor per
5 m cell (docs/decisions/ch4.md). Every mission of every configuration is one task
(:mod:`skyloc.experiments.missions`), stored as soon as it is flown, so an interrupted
``skyloc reproduce fig4.6`` resumes.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..exceptions import InfeasibleError
from ..mission.campaign import run_campaign
from ..mission.metrics import mean_ci95
from ..mission.omni import simulate_omni
from ..planning.omni import omni_d_min, omni_precision, plan_omni
from ..scenario import Area, Drone, Radio, Scenario
from .missions import campaign_stats, campaign_tasks, plan_of
from .registry import Report, experiment

__all__ = ["TABLE_4_1", "PATH_LENGTHS_KM", "omni_campaign"]

R, EPS_S, AREA = 150.0, 0.10, (500.0, 500.0)

#: Table 4.1 as printed in the thesis: (h, I_w) -> d_min for eps_L = 0.3, 0.6, 0.9 (thesis values,
#: shown beside ours; never used as ours).
TABLE_4_1 = {
    (15, 2): [19.29, 8.22, 5.83],
    (15, 5): [27.96, 11.39, 8.16],
    (15, 10): [43.42, 15.90, 11.22],
    (30, 2): [32.82, 13.86, 9.63],
    (30, 5): [41.44, 17.61, 12.55],
    (30, 10): [55.93, 22.78, 16.32],
}
TABLE_4_1_EPS = [0.3, 0.6, 0.9]
#: OMNI path lengths the thesis reports in Sec. 7.5 (500 x 500, r = 150, h = 15, eps_L = 0.3).
PATH_LENGTHS_KM = {2: 8.2, 10: 11.3}


def _scenario(h: float, area: tuple[float, float] = AREA) -> Scenario:
    return Scenario(Area(*area), Radio(R, EPS_S), Drone(h))


def omni_campaign(
    h: float, precision: float, i_w: float, n: int, missions: int, seed: int, area: tuple[float, float] = AREA
) -> dict:
    """One configuration of Sec. 4.4: ``missions`` deployments of ``n`` nodes; JSON-able summary.

    The thesis's protocol as printed (``recover=False``): this is the reproduction.
    """
    from ..workflows.registry import get_planner
    from ..workflows.run import verified

    sc = _scenario(h, area)
    plan = plan_omni(sc, precision, i_w)
    verified(get_planner("omni"), plan)  # the plan whose guarantee is reported passes OMNI's checker
    res = run_campaign(simulate_omni, plan, sc, n, missions, seed=seed, recover=False)
    worst = [r.worst_error for r in res]
    mean, ci = mean_ci95(worst)
    nodes = sum(len(r.nodes) for r in res)
    return {
        "h": h,
        "precision": precision,
        "i_w": i_w,
        "n": n,
        "missions": missions,
        "d_min": plan.guarantee["d_min"],
        "worst": worst,
        "mean": mean,
        "ci_lo": ci[0],
        "ci_hi": ci[1],
        "localized_fraction": sum(int(r.localized.sum()) for r in res) / nodes,
        "not_localized": nodes - sum(int(r.localized.sum()) for r in res),
        "mean_error": float(np.nanmean(np.concatenate([r.errors[r.localized] for r in res]))),
        "measurements": float(np.mean([r.measurements for r in res])),
    }


def _scen(h: float, area=AREA) -> dict:
    return {"qx": float(area[0]), "qy": float(area[1]), "r": R, "eps_s": EPS_S, "h": float(h)}


def _config_tasks(h, precision, i_w, n, missions, seed):
    """The mission tasks of one configuration of Sec. 4.4, or the reason it is infeasible (Eq. 4.2)."""
    plan = {"precision": float(precision), "i_w": float(i_w)}
    try:
        plan_of("omni-direct", _scen(h), plan, checked=True)  # the guarantee the table reports: checked
    except InfeasibleError as exc:
        return str(exc)
    return campaign_tasks("omni-direct", _scen(h), plan, n, missions, seed, sim={"recover": False}, errors=True)


def _summary(h, precision, i_w, n, missions, seed, results) -> dict:
    """:func:`omni_campaign`'s summary rebuilt from the configuration's mission records."""
    tasks = _config_tasks(h, precision, i_w, n, missions, seed)
    if isinstance(tasks, str):
        return {"h": h, "precision": precision, "i_w": i_w, "n": n, "missions": 0, "infeasible": tasks}
    st = campaign_stats([results[t] for t in tasks])
    d_min = plan_of("omni-direct", _scen(h), tasks[0].params["plan"]).guarantee["d_min"]
    return {"h": h, "precision": precision, "i_w": i_w, "n": n, "missions": missions, "d_min": d_min,
            "worst": st["worst"], "mean": st["mean"], "ci_lo": st["ci"][0], "ci_hi": st["ci"][1],
            "localized_fraction": st["localized_fraction_pooled"], "not_localized": st["not_localized"],
            "mean_error": st["mean_error"], "measurements": st["measurements"]}


@experiment("tab4.1", "The values d_min for OMNI (r = 150 m, eps_s = 0.10 m)",
            decisions="docs/decisions/ch4.md#2-table-41-inverting-eq-44-with-eq-43")
def tab4_1(ctx, results) -> Report:
    rows = []
    r = Report()
    matches = 0
    for (h, iw), printed in TABLE_4_1.items():
        for eps, thesis in zip(TABLE_4_1_EPS, printed):
            ours = omni_d_min(eps, h, iw, EPS_S)
            d_max = float(np.sqrt(R**2 - h**2))
            ok = f"{ours:.2f}" == f"{thesis:.2f}"
            matches += ok
            rows.append(
                {
                    "h": h,
                    "i_w": iw,
                    "eps_L": eps,
                    "d_min_thesis": thesis,
                    "d_min_ours": round(ours, 6),
                    "match_2dp": ok,
                    "eq4_2_feasible": bool(ours < d_max / 2 - iw),
                    "precision_check": omni_precision(ours, h, iw, EPS_S),
                }
            )
            r.add(f"d_min h={h} I_w={iw} eps_L={eps}", thesis, round(ours, 2), "m", holds=ok)
    ctx.write_table("tab4.1", pd.DataFrame(rows))
    r.notes.append(
        f"{matches}/18 cells of Table 4.1 reproduced to two decimals by inverting Eq. (4.4) with Eq. (4.3)."
    )
    # The path lengths of Sec. 7.5 for the same design.
    for iw, km in PATH_LENGTHS_KM.items():
        plan = plan_omni(_scenario(15.0), 0.3, iw)  # the planner's path length itself (no guarantee reported)
        ours = plan.length / 1000
        r.add(
            f"OMNI path length 500x500, h=15, I_w={iw}",
            km,
            round(ours, 3),
            "km",
            holds=round(ours, 1) == km,
        )
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    d = np.linspace(3, 80, 300)
    for k, h in enumerate((15, 30)):
        for iw, c in zip((2, 5, 10), ("C0", "C1", "C2")):
            ax[k].plot(
                d, omni_precision(d, h, iw, EPS_S), color=c, label=f"I_w = {iw} m, Eq. (4.4)"
            )
            ax[k].plot(TABLE_4_1[(h, iw)], TABLE_4_1_EPS, "o", mfc="none", color=c)
        ax[k].set(
            xlabel="d_min (m)",
            ylabel="eps_L (m)",
            ylim=(0.2, 1.2),
            title=f"h = {h} m (circles: Table 4.1)",
        )
        ax[k].legend()
    ctx.save_figure(fig, "tab4.1")
    return r


def _campaigns(ctx, results, configs, missions: int) -> pd.DataFrame:
    return pd.DataFrame([_summary(h, eps, iw, n, missions, ctx.seed, results) for h, eps, iw, n in configs])


def _grid(configs, missions: int, seed: int) -> list:
    out: list = []
    for h, eps, iw, n in configs:
        t = _config_tasks(h, eps, iw, n, missions, seed)
        out += [] if isinstance(t, str) else t
    return out


def _fig46_sizes(quick: bool):
    hs: tuple[int, ...]
    epss: tuple[float, ...]
    iws: tuple[int, ...]
    ns: tuple[int, ...]
    if quick:
        hs, epss, iws, ns, missions = (15, 30), (0.3, 0.6), (2, 10), (50,), 3
    else:
        hs, epss, iws, ns, missions = (15, 30), (0.3, 0.6), (2, 5, 10), (50, 100, 250, 500), 35
    return hs, epss, iws, ns, missions, [(h, e, iw, n) for h in hs for e in epss for iw in iws for n in ns]


def _fig47_sizes(quick: bool):
    hs: tuple[int, ...]
    iws: tuple[int, ...]
    ns: tuple[int, ...]
    if quick:
        hs, iws, ns, missions = (10, 30), (5,), (30,), 2
    else:
        hs, iws, ns, missions = (5, 10, 15, 20, 25, 30, 35, 40, 45, 50), (2, 5, 10), (100,), 35
    epss = (0.6, 0.3)
    return hs, epss, iws, ns, missions, [(h, e, iw, n) for h in hs for e in epss for iw in iws for n in ns]


def _guarantee_lines(r: Report, df: pd.DataFrame) -> None:
    feas = df[df.missions > 0]
    worst = [w for ws in feas.worst for w in ws if not math.isnan(w)]
    over = [
        (row.h, row.precision, row.i_w, row.n, w)
        for row in feas.itertuples()
        for w in row.worst
        if not math.isnan(w) and w > row.precision
    ]
    r.add(
        "eps_L(M) <= eps_L for each individual mission",
        "yes (Sec. 4.4)",
        f"{len(worst) - len(over)}/{len(worst)} missions",
        holds=not over,
        note="" if not over else f"violations: {over[:5]}",
    )
    ratio = max(
        w / row.precision for row in feas.itertuples() for w in row.worst if not math.isnan(w)
    )
    r.add("largest eps_L(M) / eps_L over all missions", "<= 1", round(ratio, 4), holds=ratio <= 1)
    mean_ok = bool((feas["mean"] <= feas["precision"]).all())
    r.add(
        "eps_L_bar <= eps_L in every configuration",
        "yes",
        "yes" if mean_ok else "no",
        holds=mean_ok,
    )
    loc = float(
        (feas.localized_fraction * feas.n * feas.missions).sum() / (feas.n * feas.missions).sum()
    )
    r.add(
        "fraction of nodes localized",
        "all (implicit)",
        round(loc, 5),
        holds=None,
        note="see docs/decisions/ch4.md: rough estimates from near-tangent first measurements",
    )


@experiment("fig4.6", "OMNI: the precision eps_L_bar when r = 150 m (h, eps_L, I_w, n)",
            tasks=lambda ctx: _grid(_fig46_sizes(ctx.quick)[-1], _fig46_sizes(ctx.quick)[-2], ctx.seed),
            decisions="docs/decisions/ch4.md#7-figs-46-and-47")
def fig4_6(ctx, results) -> Report:
    hs, epss, iws, ns, missions, configs = _fig46_sizes(ctx.quick)
    df = _campaigns(ctx, results, configs, missions)
    table = df.drop(columns=["worst"], errors="ignore")
    ctx.write_table("fig4.6", table)
    ctx.write_table(
        "fig4.6_missions",
        pd.DataFrame(
            [
                {
                    "h": row.h,
                    "precision": row.precision,
                    "i_w": row.i_w,
                    "n": row.n,
                    "mission": i,
                    "worst_error": w,
                }
                for row in df.itertuples()
                if row.missions > 0
                for i, w in enumerate(row.worst)
            ]
        ),
    )
    fig, axes = plt.subplots(2, 2, figsize=(12, 9), squeeze=False)
    for a, (h, e) in zip(axes.ravel(), [(h, e) for h in hs for e in epss]):
        sub = df[(df.h == h) & (df.precision == e) & (df.missions > 0)]
        for k, iw in enumerate(iws):
            s = sub[sub.i_w == iw].sort_values("n")
            if len(s):
                x = np.arange(len(s)) + (k - 1) * 0.12
                a.errorbar(
                    x,
                    s["mean"],
                    yerr=[s["mean"] - s.ci_lo, s.ci_hi - s["mean"]],
                    fmt="o-",
                    capsize=3,
                    label=f"I_w = {iw} m (d_min = {s.d_min.iloc[0]:.2f})",
                )
                a.set_xticks(np.arange(len(s)), [str(v) for v in s.n])
        a.axhline(e, color="red", ls="--", label=f"eps_L = {e}")
        a.set(
            title=f"h = {h} m and eps_L = {e} m",
            xlabel="n",
            ylabel="eps_L_bar (m)",
            ylim=(0, e * 1.1),
        )
        a.legend(fontsize=8)
    fig.suptitle(f"Fig. 4.6: mean worst error over {missions} deployments (95 % CI), r = 150 m")
    ctx.save_figure(fig, "fig4.6")
    r = Report()
    _guarantee_lines(r, df)
    # Trend claim: the gap eps_L - eps_L_bar grows with d_min (and I_w).
    feas = df[df.missions > 0]
    trend = []
    for (_h, e, _n), g in feas.groupby(["h", "precision", "n"]):
        g = g.sort_values("d_min")
        trend.append(bool(np.all(np.diff(e - g["mean"].to_numpy()) >= -1e-3)))
    r.add(
        "gap eps_L - eps_L_bar grows with d_min (I_w)",
        "yes",
        f"{sum(trend)}/{len(trend)} groups",
        holds=None,
        note="informative: monotone within 1 mm",
    )
    r.notes.append(
        f"{len(feas)} configurations x {missions} missions; deployments: at most one node per 5 m cell."
    )
    return r


@experiment("fig4.7", "OMNI: the precision eps_L_bar when r = 150 m for different altitudes",
            tasks=lambda ctx: _grid(_fig47_sizes(ctx.quick)[-1], _fig47_sizes(ctx.quick)[-2], ctx.seed),
            decisions="docs/decisions/ch4.md#7-figs-46-and-47")
def fig4_7(ctx, results) -> Report:
    hs, epss, iws, ns, missions, configs = _fig47_sizes(ctx.quick)
    df = _campaigns(ctx, results, configs, missions)
    ctx.write_table("fig4.7", df.drop(columns=["worst"], errors="ignore"))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for a, e in zip(axes, epss):
        for iw in iws:
            s = df[(df.precision == e) & (df.i_w == iw) & (df.missions > 0)].sort_values("h")
            if len(s):
                a.errorbar(
                    s.h,
                    s["mean"],
                    yerr=[s["mean"] - s.ci_lo, s.ci_hi - s["mean"]],
                    fmt="o-",
                    capsize=3,
                    label=f"I_w = {iw} m",
                )
        a.axhline(e, color="red", ls="--", label=f"eps_L = {e}")
        a.set(
            title=f"eps_L = {e} m (n = {ns[0]})",
            xlabel="altitude h (m)",
            ylabel="eps_L_bar (m)",
            ylim=(0, e * 1.1),
        )
        a.legend(fontsize=8)
    fig.suptitle(f"Fig. 4.7: mean worst error over {missions} deployments (95 % CI), r = 150 m")
    ctx.save_figure(fig, "fig4.7")
    r = Report()
    _guarantee_lines(r, df)
    inf = df[df.missions == 0]
    if len(inf):
        r.notes.append(
            f"{len(inf)} (h, eps_L, I_w) combinations violate Eq. (4.2) and are skipped."
        )
    r.notes.append(
        "The thesis does not state I_w and n for Fig. 4.7; we plot I_w in {2, 5, 10} with n = 100 "
        "(docs/decisions/ch4.md)."
    )
    return r
