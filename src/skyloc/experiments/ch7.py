"""Chapter 7 experiments: DIR (directional antennas) and its comparison with OMNI (Sec. 7.5).

* ``tab7.2`` — d_min of DIR from Eq. (7.2), beside the printed table.
* ``fig7.12`` — eps_L_bar of DIR (a) over eps_L (hence d_min) and I_w, (b) over the altitude at eps_L = 0.6.
* ``fig7.13`` — OMNI vs DIR at eps_L = 0.3.
* ``fig7.14`` — OMNI when its first estimate is perturbed by P^_err in {0, I_w, 2 I_w, 3 I_w}; DIR has none.
* ``fig7.15`` — static path lengths of OMNI and DIR.

Campaigns follow Sec. 7.5: n in {50, 100, 250, 500} sensors on 500 x 500 m (at most one per
5 m cell), r = 150 m, eps_s = 0.10 m uniform, 35 deployments; eps_L(M) is the worst error of a
mission, eps_L_bar their mean with a 95 % confidence interval. For a given n every
configuration and both planners see the same deployments and noise seeds (common random
numbers). Every mission is one task (:mod:`skyloc.experiments.missions`), stored as soon as it
is flown, so a long run resumes.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..exceptions import InfeasibleError
from ..mission.metrics import mean_ci95
from ..planning.dir import dir_d_min
from ..scenario import Area, Drone, Radio, Scenario
from ..workflows.registry import get_planner
from .missions import campaign_stats, campaign_tasks, plan_of
from .registry import Report, experiment

AREA = (500.0, 500.0)
R = 150.0
EPS_S = 0.10
#: Tab. 7.2 as printed (r = 150 m): {(h, I_w): [d_min at eps_L = 0.3, 0.6, 0.9]}.
THESIS_TAB7_2 = {
    (15, 2): [16.75, 7.35, 5.33], (15, 5): [22.43, 10.62, 8.31], (15, 10): [33.25, 16.41, 13.43],
    (30, 2): [30.06, 12.61, 8.72], (30, 5): [35.28, 15.77, 11.64], (30, 10): [44.86, 21.25, 16.62],
}
THESIS_EPS = [0.3, 0.6, 0.9]
#: Sec. 7.5 path lengths (km), h = 15 m, eps_L = 0.3: {(algorithm, I_w): km}.
THESIS_PATHS_KM = {("omni", 2): 8.2, ("omni", 10): 11.3, ("dir", 2): 6.0, ("dir", 10): 7.7}


def _scenario(h: float = 15.0) -> Scenario:
    return Scenario(Area(*AREA), Radio(R, EPS_S), Drone(h))


def _sizes(ctx) -> tuple[list[int], int]:
    return ([50], 2) if ctx.quick else ([50, 100, 250, 500], 35)


def _campaign_seed(ctx, n: int) -> int:
    """Master seed of the campaigns with n nodes: the same for every configuration and planner."""
    return int(ctx.rng(7, n).integers(0, 2 ** 31 - 1))


def _campaign_tasks(ctx, algo: str, h: float, precision: float, i_w: float, n: int, missions: int,
                    p_hat_err: float = 0.0, final_below_d_min: bool = False) -> list | None:
    """The mission tasks of one configuration; None when the design is infeasible.

    ``final_below_d_min`` (OMNI only): the final trilateration uses every distance measured at the
    chosen ranging waypoints, as the thesis's drone does (Fig. 7.14 setting).
    """
    scen = {"qx": AREA[0], "qy": AREA[1], "r": R, "eps_s": EPS_S, "h": float(h)}
    plan = {"precision": float(precision), "i_w": float(i_w)}
    try:
        plan_of(algo, scen, plan, checked=True)  # the configuration's guarantee is reported: checked
    except InfeasibleError:
        return None
    # OMNI as printed in the thesis (no recovery): this is the reproduction
    sim = ({"p_hat_err": float(p_hat_err), "final_below_d_min": bool(final_below_d_min), "recover": False}
           if algo == "omni" else {})
    return campaign_tasks(algo, scen, plan, n, missions, _campaign_seed(ctx, n), sim=sim)


def _campaign(ctx, results, algo: str, h: float, precision: float, i_w: float, n: int, missions: int,
              p_hat_err: float = 0.0, final_below_d_min: bool = False) -> dict | None:
    """Summary of one configuration's campaign from its mission records; None when infeasible."""
    tasks = _campaign_tasks(ctx, algo, h, precision, i_w, n, missions, p_hat_err, final_below_d_min)
    if tasks is None:
        return None
    plan = plan_of(algo, tasks[0].params["scenario"], tasks[0].params["plan"])
    st = campaign_stats([results[t] for t in tasks])
    out = {
        "worst": [None if not math.isfinite(w) else w for w in st["worst"]],
        "localized_fraction": st["localized_fraction_mean"],
        "trilaterations_per_node": st["trilaterations_per_node"],
        "measurements_per_node": st["measurements_per_node"],
        "path_length_m": plan.length,
        "d_min": float(plan.guarantee.get("d_min", float("nan"))),
    }
    if algo == "dir":
        out["max_trilaterations"] = st["max_trilaterations"]
        out["collinear_fraction"] = st["collinear_fraction"]
    if algo == "omni" and "max_bound" in st:
        for k in ("max_bound", "bound_over_precision", "min_beta_deg"):
            out[k] = st[k]
        if "same_diamond" in st:
            out["same_diamond"] = st["same_diamond"]
    return out


def _stats(c: dict) -> tuple[float, float, float, float]:
    w = [x for x in c["worst"] if x is not None]
    m, (lo, hi) = mean_ci95(w)
    return m, lo, hi, (max(w) if w else float("nan"))


def _row(c: dict, **labels) -> dict:
    m, lo, hi, mx = _stats(c)
    return {**labels, "d_min": c["d_min"], "eps_L_bar": m, "ci95_lo": lo, "ci95_hi": hi, "max_eps_L_M": mx,
            "localized_fraction": c["localized_fraction"], "trilaterations_per_node": c["trilaterations_per_node"],
            "measurements_per_node": c["measurements_per_node"], "path_length_m": c["path_length_m"],
            **{k: c[k] for k in ("max_bound", "bound_over_precision", "min_beta_deg", "same_diamond",
                                 "collinear_fraction") if k in c}}


@experiment("tab7.2", "d_min of DIR from Eq. (7.2) for eps_L, h, I_w (r = 150 m)",
            decisions="docs/decisions/ch7.md#4-table-72-is-eq-72-inverted-exactly-rounded-half-to-even-at-the-second-decimal")
def tab7_2(ctx, results) -> Report:
    """``tab7.2``: d_min of DIR from Eq. (7.2) for eps_L, h, I_w (r = 150 m).

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    rep = Report()
    rows = []
    exact = 0
    for (h, iw), printed in THESIS_TAB7_2.items():
        for e, t in zip(THESIS_EPS, printed):
            ours = dir_d_min(e, h, iw, EPS_S)
            ok = f"{ours:.2f}" == f"{t:.2f}"
            exact += ok
            rows.append({"h": h, "i_w": iw, "eps_L": e, "d_min_thesis": t, "d_min_ours": ours,
                         "d_min_ours_2dp": round(ours, 2), "match": ok})
            rep.add(f"d_min (h={h}, I_w={iw}, eps_L={e})", t, round(ours, 2), "m", holds=ok, note=f"{ours:.6f}")
    ctx.write_table("tab7.2", pd.DataFrame(rows))
    fig, ax = plt.subplots(figsize=(6, 4))
    eps = np.linspace(0.25, 1.0, 60)
    for (h, iw), printed in THESIS_TAB7_2.items():
        line, = ax.plot(eps, [dir_d_min(e, h, iw, EPS_S) for e in eps], label=f"h={h}, I_w={iw}")
        ax.plot(THESIS_EPS, printed, "o", color=line.get_color(), mfc="none")
    ax.set_xlabel("eps_L (m)")
    ax.set_ylabel("d_min (m)")
    ax.set_title("Eq. (7.2) inverted (lines) and Tab. 7.2 (circles)")
    ax.legend(fontsize=7)
    ctx.save_figure(fig, "tab7.2")
    rep.notes.append(f"{exact} of {len(rows)} cells reproduced to two decimals by inverting Eq. (7.2) exactly "
                     "(brentq; Eq. (7.2) is strictly decreasing in d_min).")
    return rep


def _fig712_configs(ctx):
    ns, missions = _sizes(ctx)
    eps_list = [0.3, 0.9] if ctx.quick else [0.3, 0.6, 0.9]
    iws = [10] if ctx.quick else [2, 5, 10]
    hs = [15, 60] if ctx.quick else [15, 30, 45, 60]
    configs_a = [(15.0, e, iw, n) for e in eps_list for iw in iws for n in ns]
    configs_b = [(float(h), 0.6, iw, n) for h in hs for iw in iws for n in ns]
    return eps_list, iws, missions, configs_a, configs_b


def _fig712_tasks(ctx):
    *_, missions, a, b = _fig712_configs(ctx)
    return [t for h, e, iw, n in a + b for t in (_campaign_tasks(ctx, "dir", h, e, iw, n, missions) or [])]


@experiment("fig7.12", "Error bound eps_L_bar of DIR over d_min, I_w and altitude", tasks=_fig712_tasks,
            decisions="docs/decisions/ch7.md#11-fig-712-findings-full-run-skyloc-reproduce-fig712")
def fig7_12(ctx, results) -> Report:
    """``fig7.12``: Error bound eps_L_bar of DIR over d_min, I_w and altitude.

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    rep = Report()
    eps_list, iws, missions, configs_a, configs_b = _fig712_configs(ctx)
    rows_a, rows_b = [], []
    for h, e, iw, n in configs_a:
        c = _campaign(ctx, results, "dir", h, e, iw, n, missions)
        if c is not None:
            rows_a.append(_row(c, panel="a", h=15.0, eps_L=e, i_w=iw, n=n))
    for h, e, iw, n in configs_b:
        c = _campaign(ctx, results, "dir", h, e, iw, n, missions)
        if c is not None:
            rows_b.append(_row(c, panel="b", h=h, eps_L=0.6, i_w=iw, n=n))
    da, db = pd.DataFrame(rows_a), pd.DataFrame(rows_b)
    ctx.write_table("fig7.12", pd.concat([da, db], ignore_index=True))

    fig, axes = plt.subplots(1, len(eps_list) + 1, figsize=(4.2 * (len(eps_list) + 1), 3.8))
    for ax, e in zip(axes, eps_list):
        sub = da[da.eps_L == e]
        for iw in iws:
            s = sub[sub.i_w == iw]
            if len(s):
                ax.errorbar(s.n, s.eps_L_bar, yerr=[s.eps_L_bar - s.ci95_lo, s.ci95_hi - s.eps_L_bar], marker="o",
                            capsize=3, label=f"I_w={iw:g}, d_min={s.d_min.iloc[0]:.2f}")
        ax.axhline(e, color="k", ls="--", lw=0.8)
        ax.set_title(f"(a) eps_L = {e:g} m, h = 15 m")
        ax.set_xlabel("n")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("eps_L_bar (m)")
    ax = axes[-1]
    for iw in iws:
        s = db[db.i_w == iw].groupby("h", as_index=False).eps_L_bar.mean()
        ax.plot(s.h, s.eps_L_bar, marker="o", label=f"I_w={iw:g}")
    ax.axhline(0.6, color="k", ls="--", lw=0.8)
    ax.set_title("(b) eps_L = 0.6 m, r = 150 m (mean over n)")
    ax.set_xlabel("altitude h (m)")
    ax.legend(fontsize=7)
    ctx.save_figure(fig, "fig7.12")

    both = pd.concat([da, db], ignore_index=True)
    ok_all = bool((both.max_eps_L_M <= both.eps_L).all())
    rep.add("every mission: eps_L(M) <= eps_L", "yes", "yes" if ok_all else "no", holds=ok_all,
            note=f"{len(both)} configurations x {missions} missions")
    loc = bool((both.localized_fraction == 1.0).all() & (both.trilaterations_per_node == 1.0).all())
    rep.add("every node localized with one trilateration", "yes", "yes" if loc else "no", holds=loc)
    for e in eps_list:
        for iw in iws:
            s = da[(da.eps_L == e) & (da.i_w == iw)]
            if len(s):
                rep.add(f"(a) eps_L_bar, eps_L={e:g}, I_w={iw:g} (d_min={s.d_min.iloc[0]:.2f}), mean over n",
                        f"<= {e:g}", round(float(s.eps_L_bar.mean()), 4), "m", holds=bool(s.max_eps_L_M.max() <= e))
    if len(db):
        by_h = db.groupby("h").eps_L_bar.mean()
        inc = bool(np.all(np.diff(by_h.to_numpy()) > 0))
        rep.add("(b) eps_L_bar grows with the altitude", "yes", "yes" if inc else "no", holds=inc,
                note=", ".join(f"h={h:g}: {v:.3f}" for h, v in by_h.items()))
    if len(da) and len(iws) > 1:
        g = da.groupby("i_w").eps_L_bar.mean()
        rep.add("(a) eps_L_bar grows with I_w (at fixed eps_L)", "in general",
                "yes" if np.all(np.diff(g) > 0) else "no",
                note=", ".join(f"I_w={k:g}: {v:.3f}" for k, v in g.items()))
    return rep


def _fig713_configs(ctx):
    ns, missions = _sizes(ctx)
    iws = [10] if ctx.quick else [2, 5, 10]
    return iws, missions, [(algo, iw, n) for iw in iws for n in ns for algo in ("omni", "dir")]


def _fig713_tasks(ctx):
    _, missions, configs = _fig713_configs(ctx)
    return [t for algo, iw, n in configs for t in (_campaign_tasks(ctx, algo, 15.0, 0.3, iw, n, missions) or [])]


@experiment("fig7.13", "OMNI vs DIR: error bound eps_L_bar at eps_L = 0.3", tasks=_fig713_tasks,
            decisions="docs/decisions/ch7.md#1-trilaterate-once-three-orientation-types-are-in-the-register-not-three-orientations")
def fig7_13(ctx, results) -> Report:
    """``fig7.13``: OMNI vs DIR: error bound eps_L_bar at eps_L = 0.3.

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    rep = Report()
    iws, missions, configs = _fig713_configs(ctx)
    rows = []
    for algo, iw, n in configs:
        c = _campaign(ctx, results, algo, 15.0, 0.3, iw, n, missions)
        if c is not None:
            rows.append(_row(c, algorithm=algo, h=15.0, eps_L=0.3, i_w=iw, n=n))
    df = pd.DataFrame(rows)
    ctx.write_table("fig7.13", df)
    fig, axes = plt.subplots(1, len(iws), figsize=(4.5 * len(iws), 3.8), squeeze=False)
    for ax, iw in zip(axes[0], iws):
        for algo, mk in (("omni", "s"), ("dir", "o")):
            s = df[(df.i_w == iw) & (df.algorithm == algo)]
            ax.errorbar(s.n, s.eps_L_bar, yerr=[s.eps_L_bar - s.ci95_lo, s.ci95_hi - s.eps_L_bar], marker=mk,
                        capsize=3, label=algo.upper())
        ax.axhline(0.3, color="k", ls="--", lw=0.8)
        ax.set_title(f"eps_L = 0.3 m, I_w = {iw:g} m")
        ax.set_xlabel("n")
        ax.legend()
    axes[0][0].set_ylabel("eps_L_bar (m)")
    ctx.save_figure(fig, "fig7.13")
    for algo in ("omni", "dir"):
        s = df[df.algorithm == algo]
        ok = bool((s.max_eps_L_M <= 0.3).all())
        rep.add(f"{algo.upper()}: every mission eps_L(M) <= 0.3", "yes", "yes" if ok else "no", holds=ok,
                note=f"eps_L_bar mean {s.eps_L_bar.mean():.4f} m")
    piv = df.pivot_table(index=["i_w", "n"], columns="algorithm", values="eps_L_bar")
    if {"omni", "dir"} <= set(piv.columns):
        frac = float((piv.omni < piv.dir).mean())
        rep.add("OMNI slightly more precise than DIR", "yes", f"in {100 * frac:.0f} % of configurations",
                holds=bool(frac >= 0.5), note=f"mean eps_L_bar OMNI {piv.omni.mean():.4f}, DIR {piv.dir.mean():.4f} m")
        tri = df.groupby("algorithm").trilaterations_per_node.mean()
        rep.add("trilaterations per node (OMNI / DIR)", "2 / 1", f"{tri.get('omni', float('nan')):.2f} / "
                f"{tri.get('dir', float('nan')):.2f}", holds=bool(tri.get("dir") == 1.0))
    return rep


def _fig714_configs(ctx):
    ns, missions = _sizes(ctx)
    iws = [10] if ctx.quick else [2, 5, 10]
    mults = [0, 1, 2, 3]
    return iws, mults, missions, [(iw, n, k) for iw in iws for n in ns for k in mults]


def _fig714_tasks(ctx):
    _, _, missions, configs = _fig714_configs(ctx)
    out = []
    for iw, n, k in configs:
        out += _campaign_tasks(ctx, "omni", 15.0, 0.3, iw, n, missions, p_hat_err=k * iw,
                               final_below_d_min=True) or []
        if k == 0:
            out += _campaign_tasks(ctx, "dir", 15.0, 0.3, iw, n, missions) or []
    return out


@experiment("fig7.14", "OMNI with a perturbed first estimate (P^_err = 0..3 I_w) vs DIR", tasks=_fig714_tasks,
            decisions="docs/decisions/ch7.md#10-fig-714-omni-with-a-perturbed-first-estimate-the-blow-up-is-not-reproduced")
def fig7_14(ctx, results) -> Report:
    """``fig7.14``: OMNI with a perturbed first estimate (P^_err = 0..3 I_w) vs DIR.

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    rep = Report()
    iws, mults, missions, configs = _fig714_configs(ctx)
    rows = []
    for iw, n, k in configs:
        c = _campaign(ctx, results, "omni", 15.0, 0.3, iw, n, missions, p_hat_err=k * iw, final_below_d_min=True)
        if c is not None:
            rows.append(_row(c, algorithm="omni", i_w=iw, n=n, p_hat_mult=k, p_hat_err=k * iw))
        if k == 0:
            d = _campaign(ctx, results, "dir", 15.0, 0.3, iw, n, missions)
            if d is not None:
                for kk in mults:  # DIR has no first estimate: the same missions for every P^_err
                    rows.append(_row(d, algorithm="dir", i_w=iw, n=n, p_hat_mult=kk, p_hat_err=kk * iw))
    df = pd.DataFrame(rows)
    ctx.write_table("fig7.14", df)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for iw in iws:
        s = df[(df.i_w == iw)].groupby(["algorithm", "p_hat_mult"], as_index=False).agg(
            eps_L_bar=("eps_L_bar", "mean"), loc=("localized_fraction", "mean"))
        for algo, ls in (("omni", "-"), ("dir", ":")):
            t = s[s.algorithm == algo]
            axes[0].plot(t.p_hat_mult, t.eps_L_bar, ls, marker="o", label=f"{algo.upper()} I_w={iw:g}")
            axes[1].plot(t.p_hat_mult, t["loc"], ls, marker="o", label=f"{algo.upper()} I_w={iw:g}")
    axes[0].axhline(0.3, color="k", ls="--", lw=0.8)
    axes[0].set_xlabel("P^_err / I_w")
    axes[0].set_ylabel("eps_L_bar (m)")
    axes[1].set_xlabel("P^_err / I_w")
    axes[1].set_ylabel("localized fraction")
    axes[0].legend(fontsize=7)
    ctx.save_figure(fig, "fig7.14")

    om = df[df.algorithm == "omni"]
    has_bound = "bound_over_precision" in om
    blow_all, lost_all = True, True
    for iw in iws:
        g = om[om.i_w == iw].groupby("p_hat_mult").agg(
            eps=("eps_L_bar", "mean"), mx=("max_eps_L_M", "max"), loc=("localized_fraction", "mean"),
            **({"over": ("bound_over_precision", "mean"), "beta": ("min_beta_deg", "min")} if has_bound else {}))
        if not {0, 3} <= set(g.index):
            continue
        seq = " / ".join(f"{v:.4f}" for v in g.eps)
        rep.add(f"OMNI eps_L_bar, I_w={iw:g}, P^_err = 0/1/2/3 I_w", "blows up at 3 I_w", seq, "m",
                holds=bool(g.eps.loc[3] > 0.3),
                note=f"max eps_L(M) {' / '.join(f'{v:.3f}' for v in g.mx)} m")
        blow_all &= bool(g.eps.loc[3] > 0.3)
        rep.add(f"OMNI nodes localized, I_w={iw:g}, P^_err = 0/1/2/3 I_w", "",
                " / ".join(f"{100 * v:.1f}" for v in g["loc"]), "%")
        if has_bound:
            lost = bool(g.over.loc[3] > g.over.loc[0])
            lost_all &= lost
            rep.add(f"OMNI nodes whose triple's Eq. (3.9) bound > eps_L, I_w={iw:g}, P^_err = 0/1/2/3 I_w",
                    "guarantee lost", " / ".join(f"{100 * v:.1f}" for v in g.over), "%", holds=lost,
                    note=f"smallest beta_min {' / '.join(f'{v:.2f}' for v in g.beta)} deg")
    rep.add("OMNI realized error blows up at 3 I_w (eps_L_bar > eps_L)", "yes", "yes" if blow_all else "no",
            holds=blow_all)
    if has_bound:
        rep.add("OMNI a-priori guarantee lost as P^_err grows (more nodes with bound > eps_L at 3 I_w)", "yes",
                "yes" if lost_all else "no", holds=lost_all)
    ds = df[(df.algorithm == "dir") & (df.p_hat_mult == 0)]
    ok = bool((ds.max_eps_L_M <= 0.3).all() and (ds.localized_fraction == 1).all())
    rep.add("DIR unaffected (no first estimate): every mission <= 0.3, all localized", "yes",
            f"eps_L_bar {ds.eps_L_bar.mean():.4f} m", holds=ok)
    rep.notes.append(
        "As the thesis's drone, OMNI here trilaterates with every distance it measured at the three ranging "
        "waypoints of the (possibly wrong) diamond, even below d_min (simulate_omni(final_below_d_min=True)); "
        "nodes a wrong triple cannot reach at all are reported not localized. See docs/decisions/ch7.md.")
    return rep


@experiment("fig7.15", "Static path length of OMNI and DIR",
            decisions="docs/decisions/ch7.md#9-the-gain-in-path-length-of-dir-versus-omni-is-above-30--sec-75")
def fig7_15(ctx, results) -> Report:
    """``fig7.15``: Static path length of OMNI and DIR.

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    rep = Report()
    rows = []
    for h in (15.0, 30.0):
        for e in THESIS_EPS:
            for iw in (2, 5, 10):
                for algo in ("omni", "dir"):
                    try:  # measures the planners' static paths (length, waypoints), reports no guarantee
                        plan = get_planner(algo).make_plan(_scenario(h), precision=e, i_w=iw)
                    except InfeasibleError:
                        continue
                    rows.append({"algorithm": algo, "h": h, "eps_L": e, "i_w": iw,
                                 "d_min": plan.guarantee.get("d_min"), "path_length_m": plan.length,
                                 "waypoints": plan.n_waypoints})
    df = pd.DataFrame(rows)
    ctx.write_table("fig7.15", df)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, h in zip(axes, (15.0, 30.0)):
        s = df[df.h == h]
        labels = [f"{e:g}/{iw}" for e in THESIS_EPS for iw in (2, 5, 10)]
        x = np.arange(len(labels))
        for j, algo in enumerate(("omni", "dir")):
            vals = [s[(s.algorithm == algo) & (s.eps_L == e) & (s.i_w == iw)].path_length_m.mean()
                    for e in THESIS_EPS for iw in (2, 5, 10)]
            ax.bar(x + (j - 0.5) * 0.4, vals, 0.4, label=algo.upper())
        ax.set_xticks(x, labels, rotation=45, fontsize=7)
        ax.set_xlabel("eps_L / I_w")
        ax.set_title(f"h = {h:g} m, r = 150 m, 500 x 500")
        ax.legend()
    axes[0].set_ylabel("path length (m)")
    ctx.save_figure(fig, "fig7.15")
    for (algo, iw), km in THESIS_PATHS_KM.items():
        s = df[(df.algorithm == algo) & (df.h == 15.0) & (df.eps_L == 0.3) & (df.i_w == iw)]
        ours = float(s.path_length_m.iloc[0]) / 1000
        rep.add(f"{algo.upper()} path, I_w={iw}, d_min={s.d_min.iloc[0]:.2f}", km, round(ours, 3), "km",
                holds=abs(ours - km) / km <= 0.01,
                note="printed value = ours truncated to 0.1 km" if math.floor(ours * 10) / 10 == km else "")
    piv = df.pivot_table(index=["h", "eps_L", "i_w"], columns="algorithm", values="path_length_m").dropna()
    gain = 1 - piv.dir / piv.omni
    excess = piv.omni / piv.dir - 1
    rep.add("DIR path gain vs OMNI (1 - DIR/OMNI), all configurations, min .. max", "above 30 %",
            f"{100 * gain.min():.1f} .. {100 * gain.max():.1f} %", holds=bool(gain.min() >= 0.30),
            note=f"as OMNI/DIR - 1: {100 * excess.min():.1f} .. {100 * excess.max():.1f} %")
    for iw in (2, 10):
        g_iw = float(gain.loc[(15.0, 0.3, iw)])
        x_iw = float(excess.loc[(15.0, 0.3, iw)])
        rep.add(f"DIR path gain, h=15, eps_L=0.3, I_w={iw} (1 - DIR/OMNI; OMNI/DIR - 1)", "above 30 %",
                f"{100 * g_iw:.1f} %; {100 * x_iw:.1f} %", holds=bool(max(g_iw, x_iw) >= 0.30),
                note="holds as OMNI/DIR - 1" if g_iw < 0.30 <= x_iw else "")
    t = THESIS_PATHS_KM
    rep.notes.append(f"The thesis's own numbers give 1 - 6.0/8.2 = {100 * (1 - t['dir', 2] / t['omni', 2]):.1f} % "
                     f"and 1 - 7.7/11.3 = {100 * (1 - t['dir', 10] / t['omni', 10]):.1f} %; 'above 30 %' holds "
                     "for both only as OMNI/DIR - 1 (36.7 % and 46.8 %).")
    return rep
