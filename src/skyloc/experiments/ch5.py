"""Chapter 5 experiments: TSP backends (Fig. 5.3), the LocalizerBee path (Fig. 5.5) and the three
bees versus the number of nodes (Fig. 5.7).

Tasks: one per TSP deployment (Fig. 5.3), per prior-position set (Fig. 5.7 and its sensitivity)
and per attack campaign (a plan under one threat model, Figs. 5.5 and 5.7). CPU times are
measured inside the tasks: they are measurements of the machine, not reproducible numbers.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from functools import lru_cache
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np

from ..planning.bees import (
    DEFAULT_BETA_MIN_DEG,
    localizer_grid,
    plan_localizer_bee,
    plan_precise_verifier_bee,
    plan_verifier_bee,
)
from ..planning.plan import Plan
from ..planning.tsp import EXACT_MAX_POINTS, available_tsp_methods, solve_tsp
from ..scenario import Area, deploy_uniform
from ..secure.verification import check_localizer_coverage, check_verification_path
from .._json import to_jsonable
from ..seeding import task_generator
from .registry import Report, experiment
from .tasks import task

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIG57_PARAMS", "FIG57_SENSITIVITY", "plot_secure_plan"]

#: The thesis does not print r, h, eps_P for Fig. 5.7; these are ours (docs/decisions/ch5.md).
class Fig57Params(TypedDict):
    """The setting of Fig. 5.7: the area's sides (m), r, h, eps_P, eps_s (m), eps_L / eps_s, beta_min (deg)."""

    area: tuple[float, float]
    r: float
    h: float
    eps_p: float
    eps_s: float
    eps_l_factor: float
    beta_min_deg: float


FIG57_PARAMS = Fig57Params(area=(1000.0, 1000.0), r=150.0, h=30.0, eps_p=1.0, eps_s=0.10,
                           eps_l_factor=5.0, beta_min_deg=DEFAULT_BETA_MIN_DEG)


def plot_secure_plan(plan: Plan, ax: Any = None, triangles: bool = True) -> Figure:
    """Draw a bee plan: path, waypoints, verifiable triangles, prior positions and tolerance circles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6))
    else:
        fig = ax.figure
    wps = np.asarray(plan.waypoints)
    tris = np.asarray(plan.params.get("triangles", []), int).reshape(-1, 3)
    if triangles and len(tris):
        for t in tris:
            ax.add_patch(Polygon(wps[t], closed=True, fill=False, lw=0.4, ec="0.7"))
    poly = np.asarray(plan.polyline)
    ax.plot(poly[:, 0], poly[:, 1], "-", lw=1.0, color="tab:blue", label=f"path {plan.length / 1000:.2f} km")
    ax.plot(wps[:, 0], wps[:, 1], "o", ms=3, color="tab:red", label=f"{len(wps)} waypoints")
    ax.plot(poly[0, 0], poly[0, 1], "s", ms=7, color="k", label="home")
    pri = np.asarray(plan.params.get("priors", []), float).reshape(-1, 2)
    if len(pri):
        ax.plot(pri[:, 0], pri[:, 1], "x", ms=4, color="tab:green", label="prior positions")
        rt = float(plan.guarantee.get("r_tol", 0.0))
        for q in pri:
            ax.add_patch(Circle(q, rt, fill=False, lw=0.5, ec="tab:green"))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(plan.algorithm)
    ax.legend(loc="upper right", fontsize=7)
    return fig


# --------------------------------------------------------------------------------------------
# Fig. 5.3
# --------------------------------------------------------------------------------------------

#: OR-Tools' guided local search is anytime (it never reaches its 50 m solution limit at these
#: sizes, so without a limit every tour waits for the 2 s cap): Fig. 5.3 gives it this budget and
#: reports its anytime curve at FIG53_ORTOOLS_CHECKPOINTS (docs/decisions/perf.md).
FIG53_ORTOOLS_SECONDS = 0.5
FIG53_ORTOOLS_CHECKPOINTS = (0.05, 0.1, 0.2, 0.5)


def _fig5_3_solve(pts, method, seed):
    """One tour for Fig. 5.3: [length, CPU s] and, for OR-Tools, its anytime curve."""
    if method == "ortools":
        t = solve_tsp(pts, home=0, method=method, seed=seed, time_limit=FIG53_ORTOOLS_SECONDS)
        return [t.length, t.seconds, [list(h) for h in t.history]]
    t = solve_tsp(pts, home=0, method=method, seed=seed)
    return [t.length, t.seconds, []]


FIG53_AREA = (500.0, 500.0)


def _fig53_sizes(quick: bool):
    sizes = (8, 20) if quick else (100, 200, 300)
    return sizes, (2 if quick else 35), EXACT_MAX_POINTS, (3 if quick else 35)


def _fig53_methods() -> list[str]:
    return [m for m in available_tsp_methods() if m != "exact"]


def fig5_3_tours(seed: int, n: int, j: int, methods: list) -> dict:
    """Task: every backend's tour on deployment ``j`` of ``n`` waypoints: ``{method: [length, CPU s, curve]}``."""
    pts = deploy_uniform(Area(*FIG53_AREA), n, task_generator(seed, n, j))
    s = int(task_generator(seed, n, j, 1).integers(2**31))
    return {m: _fig5_3_solve(pts, m, s) for m in methods + (["exact"] if n <= EXACT_MAX_POINTS else [])}


def fig5_3_gaps(seed: int, n: int, j: int, methods: list) -> dict:
    """Task: each backend's gap to the Held-Karp optimum on small set ``j``."""
    pts = deploy_uniform(Area(*FIG53_AREA), n, task_generator(seed, n, 1000 + j))
    opt = solve_tsp(pts, method="exact").length
    return {m: solve_tsp(pts, method=m, seed=j).length / opt - 1.0 for m in methods}


def _fig53_tasks(ctx):
    sizes, deployments, small_n, small_sets = _fig53_sizes(ctx.quick)
    methods = _fig53_methods()
    tours = [task(fig5_3_tours, cost=float(n) * 10, seed=ctx.seed, n=n, j=j, methods=methods)
             for n in sizes for j in range(deployments)]
    gaps = [task(fig5_3_gaps, seed=ctx.seed, n=small_n, j=j, methods=methods) for j in range(small_sets)]
    return tours, gaps


@experiment("fig5.3", "TSP backends: tour length and CPU time on random waypoints",
            tasks=lambda ctx: [t for ts in _fig53_tasks(ctx) for t in ts],
            decisions="docs/decisions/perf.md#5-or-tools-in-fig-53")
def fig5_3(ctx, results):
    import pandas as pd

    sizes, deployments, small_n, small_sets = _fig53_sizes(ctx.quick)
    methods = _fig53_methods()
    tours, gap_tasks = _fig53_tasks(ctx)
    rows, curve = [], []
    for t in tours:
        n, j = t.params["n"], t.params["j"]
        for m, (length, sec, hist) in results[t].items():
            rows.append({"n": n, "deployment": j, "method": m, "length_m": length, "cpu_s": sec})
            curve += [{"n": n, "deployment": j, "seconds": tt, "length_m": v} for tt, v in hist]
    df = pd.DataFrame(rows)
    ctx.write_table("fig5_3_tours", df)
    cdf = pd.DataFrame(curve, columns=["n", "deployment", "seconds", "length_m"])
    if len(cdf):
        ctx.write_table("fig5_3_ortools_anytime", cdf)
    # optimality gap against Held-Karp on instances small enough to solve exactly
    gaps = []
    for t in gap_tasks:
        j = t.params["j"]
        for m, v in results[t].items():
            gaps.append({"set": j, "method": m, "gap": v})
    gdf = pd.DataFrame(gaps)
    ctx.write_table("fig5_3_gap_vs_exact", gdf)

    summ = df.groupby(["n", "method"]).agg(length_m=("length_m", "mean"), cpu_s=("cpu_s", "mean")).reset_index()
    ctx.write_table("fig5_3_summary", summ)
    _length_time_figure(ctx, summ, "method", "waypoints", "mean tour length (km)", "mean CPU time (s)",
                        "fig5_3", log_time=True)

    rep = Report()
    best = df.groupby(["n", "deployment"])["length_m"].transform("min")
    df["excess"] = df["length_m"] / best - 1.0
    for m in methods:
        worst_gap = float(gdf[gdf.method == m]["gap"].max())
        rep.add(f"{m}: worst gap to Held-Karp optimum ({small_n} points, {small_sets} sets)", "-",
                round(100 * worst_gap, 3), unit="%", holds=(worst_gap <= 0.01) if m != "christofides" else None,
                note="3/2-approximation: not expected within 1 %" if m == "christofides" else "target <= 1 %")
    if "lkh" in methods:
        exc = float(df[df.method == "lkh"]["excess"].max())
        rep.add("LKH (chained Lin-Kernighan) excess over the best tour found, worst case", "0 (matches Concorde)",
                round(100 * exc, 3), unit="%", holds=exc <= 1e-9,
                note="no Concorde here: compared with the best of all backends (fast-tsp included)")
    else:
        rep.notes.append("elkai (LKH-3) is not installed: pip install elkai to add the Lin-Kernighan backend.")
    fastest = summ.loc[summ.groupby("n")["cpu_s"].idxmin()]
    rep.add("fastest backend per size", "Christofides 2", ", ".join(f"{int(r.n)}: {r.method}" for r in fastest.itertuples()),
            holds=bool((fastest.method == "christofides").all()))
    exc = df.groupby(["n", "method"])["excess"].mean()
    for r in summ.itertuples():
        rep.add(f"mean length n={r.n} {r.method}", None, round(r.length_m, 1), unit="m",
                note=f"{100 * exc[(r.n, r.method)]:.2f} % above the best tour found; CPU {r.cpu_s:.3f} s")
    if len(cdf):
        ref = df.groupby(["n", "deployment"])["length_m"].min()
        for n in sizes:
            cells = []
            for t in FIG53_ORTOOLS_CHECKPOINTS:
                sub = cdf[(cdf.n == n) & (cdf.seconds <= t)].groupby("deployment")["length_m"].min()
                if len(sub) == deployments:
                    cells.append(f"{t:g} s: {100 * float((sub / ref[n].loc[sub.index] - 1).mean()):.2f} %")
                else:
                    cells.append(f"{t:g} s: no tour yet on {deployments - len(sub)} deployment(s)")
            rep.add(f"OR-Tools anytime, n={n}: mean excess over the best tour found", None, "; ".join(cells))
    rep.notes.append("Integer backends see scaled distances (OR-Tools, LKH: millimetres; fast-tsp: 16-bit, "
                     "the longest distance = 65535); every reported length is re-measured in floating point. "
                     f"OR-Tools (guided local search, anytime) gets {FIG53_ORTOOLS_SECONDS:g} s per tour, its curve "
                     "is in fig5_3_ortools_anytime.csv; fast-tsp (anytime) uses its default budget "
                     "(skyloc.planning.tsp.fast_tsp_budget); benchmarks/bench_tsp.py measures both at their "
                     "defaults. CPU time is process time.")
    return rep


# --------------------------------------------------------------------------------------------
# Fig. 5.5
# --------------------------------------------------------------------------------------------

class _Fig55(TypedDict):
    """The setting of Fig. 5.5: the area's sides (m), r, h."""

    area: tuple[float, float]
    r: float
    h: float


FIG55: _Fig55 = {"area": (500.0, 500.0), "r": 100.0, "h": 30.0}


def _fig55_tsp() -> str:
    return "lkh" if "lkh" in available_tsp_methods() else "two-opt"


def _fig55_tasks(ctx):
    plan = {"kind": "localizer", "area": list(FIG55["area"]), "r": FIG55["r"], "h": FIG55["h"], "tsp": _fig55_tsp(),
            "seed": ctx.seed}
    return [task(attack_task, cost=100.0, plan=plan, model=m, attacks=280 if ctx.quick else 10_000, seed=ctx.seed)
            for m in ("thesis", "field")]


@experiment("fig5.5", "Example LocalizerBee path (Q = 500 x 500, r = 100, h = 30)", tasks=_fig55_tasks,
            decisions="docs/decisions/ch5.md#5-localizerbee-grid")
def fig5_5(ctx, results):
    area, r, h = Area(*FIG55["area"]), FIG55["r"], FIG55["h"]
    tsp = _fig55_tsp()
    t0 = time.perf_counter()
    plan = plan_localizer_bee(area, r, h, tsp=tsp, seed=ctx.seed)
    seconds = time.perf_counter() - t0
    grid = localizer_grid(area, r, h)
    cov = check_localizer_coverage(plan.waypoints, area.qx, area.qy, r, h, samples=21 if ctx.quick else 101)
    plan.save(ctx.outdir / "fig5_5_plan.json")
    ctx.files.append("fig5_5_plan.json")
    ctx.save_figure(plot_secure_plan(plan), "fig5_5")
    ctx.write_table("fig5_5_waypoints", {"x": plan.waypoints[:, 0], "y": plan.waypoints[:, 1]})
    rep = Report()
    rep.add("T_x", 83.33, round(grid.t_x, 2), unit="m", holds=abs(grid.t_x - 83.33) < 0.01)
    rep.add("T_y", 83.33, round(grid.t_y, 2), unit="m", holds=abs(grid.t_y - 83.33) < 0.01)
    rep.add("triangle rows ceil(Q_y/T_y,max)", None, grid.n_y)
    rep.add("whole triangles per row 2 ceil(Q_x/L_max) - 1", None, 2 * grid.n_x - 1)
    rep.add("waypoints", None, plan.n_waypoints)
    rep.add("path length", None, round(plan.length, 1), unit="m", note=f"TSP backend {tsp}")
    rep.add("planning time", None, round(seconds, 3), unit="s")
    rep.add("every point of Q in a verifiable triangle (independent check)", True, cov["ok"], holds=cov["ok"])
    _security_report(rep, plan, {t.params["model"]: results[t] for t in _fig55_tasks(ctx)})
    return rep


@lru_cache(maxsize=8)
def _bee_plan(spec_json: str):
    """The bee plan a :func:`attack_task` attacks, rebuilt from its JSON description (deterministic)."""
    spec = json.loads(spec_json)
    kind = spec["kind"]
    if kind == "localizer":
        return plan_localizer_bee(Area(*spec["area"]), spec["r"], spec["h"], tsp=spec["tsp"], seed=spec["seed"])
    P = FIG57_PARAMS
    pri = deploy_uniform(Area(*spec["area"]), spec["n"], task_generator(spec["seed"], spec["n"], 0))
    if kind == "verifier":
        return plan_verifier_bee(pri, P["r"], P["h"], P["eps_p"], seed=0, tsp="two-opt")
    return plan_precise_verifier_bee(pri, P["r"], P["h"], P["eps_p"], seed=0, tsp="two-opt", eps_s=P["eps_s"],
                                     eps_l=P["eps_l_factor"] * P["eps_s"], beta_min=math.radians(P["beta_min_deg"]))


def attack_task(plan: dict, model: str, attacks: int, seed: int) -> dict:
    """Task: :func:`~skyloc.secure.attack.simulate_attacks` on a bee plan under one threat model."""
    from ..secure.attack import simulate_attacks
    from ..secure.threat import FIELD, THESIS

    m = {"thesis": THESIS, "field": FIELD}[model]
    return to_jsonable(simulate_attacks(_bee_plan(json.dumps(plan, sort_keys=True)), attacks=attacks, seed=seed,
                                        model=m))


def _security_lines(rep: Report, plan, attacks: int, seed: int) -> dict:
    """Attack ``plan`` here in the thesis's setting and under the field threat model (every strategy,
    the optimizing adversary included) and add the lines of :func:`_security_report`."""
    from ..secure.attack import simulate_attacks
    from ..secure.threat import FIELD, THESIS

    out = {m.name: to_jsonable(simulate_attacks(plan, attacks=attacks, seed=seed, model=m)) for m in (THESIS, FIELD)}
    return _security_report(rep, plan, out)


def _security_report(rep: Report, plan, out: dict) -> dict:
    """One security line (accepted displaced, both models) and the honest acceptance per model."""
    total = sum(r["accepted_displaced"] for r in out.values())
    detail = "; ".join(f"{k} (error bound {r['error_bound_m']:g} m): rejected {r['rejected']}, accepted within "
                       f"the bound {r['accepted_honest']}, thesis rules alone {r['thesis_rule_accepted_displaced']} "
                       "displaced" for k, r in out.items())
    any_res = next(iter(out.values()))
    rep.add(f"{plan.algorithm}: attacks accepted although displaced beyond the error bound "
            f"({any_res['attacks']} attacks per model, thesis and field models, {len(any_res['strategies'])} "
            "strategies incl. optimizing)", 0, total, holds=total == 0, note=detail)
    for k, r in out.items():
        q = r["honest"]["certified_bound_quantiles_m"]
        rep.add(f"{plan.algorithm}, {k} model: honest nodes accepted (error bound {r['error_bound_m']:g} m)", None,
                round(100 * r["honest"]["accepted_rate"], 2), unit="%",
                note=f"honest certified bound median {q.get('q50', float('nan')):.2f} m, "
                     f"90 % {q.get('q90', float('nan')):.2f} m")
    return out


# --------------------------------------------------------------------------------------------
# Fig. 5.7
# --------------------------------------------------------------------------------------------

def _fig57_setting(quick: bool):
    P = FIG57_PARAMS
    sizes = (4, 8) if quick else (10, 25, 50, 75, 100, 150, 200)
    sets = 2 if quick else 35
    area = Area(300.0, 300.0) if quick else Area(*P["area"])
    return area, sizes, sets


FIG57_PLANNERS = ("verifier-bee", "precise-verifier-bee")


def fig5_7_plan(seed: int, n: int, j: int, area: list, planner: str) -> list:
    """Task: VerifierBee or PreciseVerifierBee on prior-position set ``j`` of ``n`` nodes, the path
    checked by the independent checker: ``[length, CPU s, waypoints, ok]``."""
    P = FIG57_PARAMS
    r, h, eps_p, eps_s = P["r"], P["h"], P["eps_p"], P["eps_s"]
    pri = deploy_uniform(Area(*area), n, task_generator(seed, n, j))
    planners: dict[str, tuple[Callable[..., Plan], dict[str, float]]] = {
        "verifier-bee": (plan_verifier_bee, {}),
        "precise-verifier-bee": (plan_precise_verifier_bee,
                                 {"eps_s": eps_s, "eps_l": P["eps_l_factor"] * eps_s,
                                  "beta_min": math.radians(P["beta_min_deg"])})}
    fn, kw = planners[planner]
    c0 = time.process_time()
    pl = fn(pri, r, h, eps_p, seed=j, tsp="two-opt", **kw)
    sec = time.process_time() - c0
    g = pl.guarantee
    chk = check_verification_path(pl.waypoints, pri, r, h, g["r_tol"], g.get("d_min", 0.0),
                                  math.radians(g.get("beta_min_deg", 0.0)))
    return [pl.length, sec, pl.n_waypoints, bool(chk["ok"])]


def _fig57_tasks(ctx):
    area, sizes, sets = _fig57_setting(ctx.quick)
    a = [area.qx, area.qy]
    runs = [task(fig5_7_plan, cost=float(n) ** 2, seed=ctx.seed, n=n, j=j, area=a, planner=p)
            for n in sizes for j in range(sets) for p in FIG57_PLANNERS]
    n_sec = max(n for n in sizes if n <= 100)
    attacks = [task(attack_task, cost=100.0, plan={"kind": kind, "area": a, "n": n_sec, "seed": ctx.seed}, model=m,
                    attacks=140 if ctx.quick else 10_000, seed=ctx.seed)
               for kind in ("verifier", "precise") for m in ("thesis", "field")]
    return runs, attacks, _sensitivity_tasks(ctx)


@experiment("fig5.7", "LocalizerBee, VerifierBee and PreciseVerifierBee versus the number of nodes",
            tasks=lambda ctx: [t for ts in _fig57_tasks(ctx) for t in ts],
            decisions="docs/decisions/ch5.md#7-fig-57-parameters")
def fig5_7(ctx, results):
    import pandas as pd

    P = FIG57_PARAMS
    r, h, eps_p, eps_s = P["r"], P["h"], P["eps_p"], P["eps_s"]
    eps_l = P["eps_l_factor"] * eps_s
    area, sizes, sets = _fig57_setting(ctx.quick)
    lb_area = area
    t0 = time.process_time()
    lb = plan_localizer_bee(lb_area, r, h, tsp="two-opt", seed=ctx.seed)
    lb_seconds = time.process_time() - t0
    lb_cov = check_localizer_coverage(lb.waypoints, lb_area.qx, lb_area.qy, r, h, samples=21 if ctx.quick else 41)
    runs, attacks, sens = _fig57_tasks(ctx)
    rows = []
    for t in runs:
        n, j, name = t.params["n"], t.params["j"], t.params["planner"]
        length, sec, nw, ok = results[t]
        rows.append({"n": n, "set": j, "planner": name, "length_m": length, "cpu_s": sec,
                     "waypoints": nw, "constraints_ok": ok})
        if name == FIG57_PLANNERS[-1]:
            rows.append({"n": n, "set": j, "planner": "localizer-bee", "length_m": lb.length, "cpu_s": lb_seconds,
                         "waypoints": lb.n_waypoints, "constraints_ok": lb_cov["ok"]})
    df = pd.DataFrame(rows)
    ctx.write_table("fig5_7_runs", df)
    summ = df.groupby(["n", "planner"]).agg(length_m=("length_m", "mean"), length_max=("length_m", "max"),
                                            cpu_s=("cpu_s", "mean"), waypoints=("waypoints", "mean"),
                                            constraints_ok=("constraints_ok", "all")).reset_index()
    ctx.write_table("fig5_7_summary", summ)

    _length_time_figure(ctx, summ, "planner", "nodes", "mean path length (km)", "mean processing time (s)",
                        "fig5_7")

    rep = Report()
    rep.notes.append(f"Parameters (not printed in the thesis, ours): Q = {area.qx:g} x {area.qy:g} m, r = {r:g} m, "
                     f"h = {h:g} m, eps_P = r_tol = {eps_p:g} m, eps_s = {eps_s:g} m, eps_L = {eps_l:g} m, "
                     f"beta_min = {P['beta_min_deg']:g} deg (d_min from Eq. 3.9), {sets} prior-position sets, "
                     "TSP backend two-opt. CPU time is process time of one core.")
    all_ok = bool(df["constraints_ok"].all())
    rep.add("every path satisfies its constraints (independent checker, all sets)", True, all_ok, holds=all_ok)
    piv = df.pivot_table(index=["n", "set"], columns="planner", values="length_m")
    vb_short = bool(((piv["verifier-bee"] <= piv["precise-verifier-bee"] + 1e-6)
                     & (piv["verifier-bee"] <= piv["localizer-bee"] + 1e-6)).all())
    rep.add("VerifierBee always shortest", True, vb_short, holds=vb_short)
    mean = summ.pivot(index="n", columns="planner", values="length_m")
    over = [int(n) for n in mean.index if mean.loc[n, "precise-verifier-bee"] > mean.loc[n, "localizer-bee"]]
    rep.add("smallest n where PreciseVerifierBee (mean) is longer than LocalizerBee", "about 100",
            over[0] if over else f"none up to {max(sizes)}", holds=None,
            note=f"LocalizerBee: {lb.length:.0f} m on this area")
    for name in ("verifier-bee", "precise-verifier-bee"):
        y = mean[name].to_numpy()
        x = np.log(mean.index.to_numpy(float))
        if len(x) >= 3:
            A = np.vstack([np.ones_like(x), x]).T
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            pred = A @ coef
            r2 = 1 - np.sum((y - pred) ** 2) / max(np.sum((y - y.mean()) ** 2), 1e-12)
            rep.add(f"{name}: fit length = a + b ln n, R^2", "grows logarithmically", round(float(r2), 4),
                    holds=bool(r2 >= 0.95), note=f"a = {coef[0]:.0f} m, b = {coef[1]:.0f} m")
    if 100 in sizes:
        pv = df[(df.n == 100) & (df.planner == "precise-verifier-bee")]
        vb = df[(df.n == 100) & (df.planner == "verifier-bee")]
        # Fig. 5.7a plots average lengths; "max 8.4 km with PreciseVerifierBee and 100 nodes" is
        # its highest point, i.e. the mean at 100 nodes (docs/decisions/ch5.md).
        rep.add("PreciseVerifierBee mean length at 100 nodes (highest point of Fig. 5.7a)", 8400,
                round(float(pv.length_m.mean()), 0), unit="m", holds=bool(pv.length_m.mean() <= 8400))
        rep.add("PreciseVerifierBee longest path over the sets at 100 nodes", None,
                round(float(pv.length_m.max()), 0), unit="m")
        rep.add("PreciseVerifierBee mean time at 100 nodes", 40, round(float(pv.cpu_s.mean()), 2), unit="s",
                holds=bool(pv.cpu_s.mean() <= 4.0), note="issue target <= 4 s")
        rep.add("VerifierBee mean time at 100 nodes", None, round(float(vb.cpu_s.mean()), 2), unit="s",
                holds=bool(vb.cpu_s.mean() <= 4.0), note="issue target <= 4 s")
        rep.add("VerifierBee slower than PreciseVerifierBee at 100 nodes", True,
                bool(vb.cpu_s.mean() > pv.cpu_s.mean()), holds=None)
    rep.add("LocalizerBee planning time", "negligible", round(lb_seconds, 3), unit="s")
    # the security property on one prior-position set of the largest size up to 100 nodes
    for k in (0, 2):
        plan = _bee_plan(json.dumps(attacks[k].params["plan"], sort_keys=True))
        _security_report(rep, plan, {t.params["model"]: results[t] for t in attacks[k:k + 2]})
    _fig57_sensitivity_report(ctx, rep, results)
    for rr in summ.itertuples():
        rep.add(f"mean length n={rr.n} {rr.planner}", None, round(rr.length_m, 0), unit="m")
    return rep


#: Fig. 5.7 sensitivity (issue 10): PreciseVerifierBee against LocalizerBee at these (r, eps_P).
FIG57_SENSITIVITY = ((150.0, 1.0), (150.0, 4.0), (200.0, 1.0), (200.0, 4.0))


def _sensitivity_setting(quick: bool):
    P = FIG57_PARAMS
    area = Area(300.0, 300.0) if quick else Area(*P["area"])
    sizes = (4, 8) if quick else (25, 50, 75, 100, 150)
    sets = 1 if quick else 8
    return area, sizes, sets


def fig5_7_sensitivity_set(seed: int, n: int, j: int, r: float, eps_p: float, area: list) -> float:
    """Task: PreciseVerifierBee's path length on prior set ``j`` of ``n`` nodes at (r, eps_P)."""
    P = FIG57_PARAMS
    eps_s = P["eps_s"]
    pri = deploy_uniform(Area(*area), n, task_generator(seed, n, j))
    return plan_precise_verifier_bee(pri, r, P["h"], eps_p, eps_s=eps_s, eps_l=P["eps_l_factor"] * eps_s,
                                     beta_min=math.radians(P["beta_min_deg"]), seed=j, tsp="two-opt").length


def _sensitivity_tasks(ctx):
    """The sensitivity grid. Its point at Fig. 5.7's own (r, eps_P) is the figure's PreciseVerifierBee
    run on the same prior-position set (same deployment, seed and arguments): that task is
    declared instead, so the runner plans it once for both (``_sensitivity_length`` reads it)."""
    P = FIG57_PARAMS
    area, sizes, sets = _sensitivity_setting(ctx.quick)
    a = [area.qx, area.qy]

    fig_area = _fig57_setting(ctx.quick)[0]
    shared = a == [fig_area.qx, fig_area.qy]

    def one(r, eps_p, n, j):
        if shared and (r, eps_p) == (P["r"], P["eps_p"]):
            return task(fig5_7_plan, cost=float(n) ** 2, seed=ctx.seed, n=n, j=j, area=a,
                        planner="precise-verifier-bee")
        return task(fig5_7_sensitivity_set, cost=float(n) ** 2, seed=ctx.seed, n=n, j=j, r=r, eps_p=eps_p, area=a)

    return [one(r, eps_p, n, j) for r, eps_p in FIG57_SENSITIVITY for n in sizes for j in range(sets)]


def _sensitivity_length(value) -> float:
    """A sensitivity task's path length: a float, or ``fig5_7_plan``'s ``[length, ...]``."""
    return float(value[0]) if isinstance(value, list) else float(value)


def _fig57_sensitivity(ctx, rep: Report) -> None:
    """Run the sensitivity grid here (serially, no store) and add its lines: ad-hoc use of one part."""
    _fig57_sensitivity_report(ctx, rep, ctx.compute(_sensitivity_tasks(ctx)))


def _fig57_sensitivity_report(ctx, rep: Report, results) -> None:
    """Where PreciseVerifierBee (mean length) overtakes LocalizerBee, for r in {150, 200} m and
    eps_P in {1, 4} m (the thesis prints neither r nor eps_P for Fig. 5.7: docs/decisions/ch5.md, Sec. 7)."""
    import matplotlib.pyplot as plt
    import pandas as pd

    P = FIG57_PARAMS
    h = P["h"]
    area, sizes, sets = _sensitivity_setting(ctx.quick)
    tasks = iter(_sensitivity_tasks(ctx))
    rows = []
    for r, eps_p in FIG57_SENSITIVITY:
        lb = plan_localizer_bee(area, r, h, tsp="two-opt", seed=ctx.seed).length
        for n in sizes:
            lengths = [_sensitivity_length(results[next(tasks)]) for _ in range(sets)]
            rows.append({"r": r, "eps_p": eps_p, "n": n, "pvb_mean_m": float(np.mean(lengths)),
                         "pvb_max_m": float(np.max(lengths)), "lb_m": lb, "sets": sets})
    df = pd.DataFrame(rows)
    ctx.write_table("fig5_7_sensitivity", df)
    fig, ax = plt.subplots(figsize=(6, 4))
    for (r, eps_p), g in df.groupby(["r", "eps_p"]):
        line, = ax.plot(g["n"], g["pvb_mean_m"] / 1000, "o-", label=f"PreciseVerifierBee r={r:g}, eps_P={eps_p:g}")
        ax.axhline(g["lb_m"].iloc[0] / 1000, ls="--", lw=0.8, color=line.get_color())
    ax.set(xlabel="nodes", ylabel="mean path length (km)", title="dashed: LocalizerBee at the same r")
    ax.legend(fontsize=7)
    ctx.save_figure(fig, "fig5_7_sensitivity")
    for (r, eps_p), g in df.groupby(["r", "eps_p"]):
        over = g[g["pvb_mean_m"] > g["lb_m"]]["n"]
        rep.add(f"sensitivity r={r:g} m, eps_P={eps_p:g} m: smallest n where PreciseVerifierBee (mean of {sets} sets) "
                "is longer than LocalizerBee", "about 100",
                int(over.iloc[0]) if len(over) else f"none up to {max(sizes)}", holds=None,
                note=f"LocalizerBee {g['lb_m'].iloc[0]:.0f} m; PreciseVerifierBee at n = {max(sizes)}: "
                     f"{g['pvb_mean_m'].iloc[-1]:.0f} m")


def _length_time_figure(ctx, summ, by: str, xlabel: str, length_label: str, time_label: str, name: str,
                        log_time: bool = False) -> None:
    """Two panels shared by Figs. 5.3 and 5.7: mean length (km) and mean time versus n, one line per ``by``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for label, g in summ.groupby(by):
        axes[0].plot(g["n"], g["length_m"] / 1000, "o-", label=label)
        axes[1].plot(g["n"], g["cpu_s"], "o-", label=label)
    axes[0].set(xlabel=xlabel, ylabel=length_label)
    axes[1].set(xlabel=xlabel, ylabel=time_label)
    if log_time:
        axes[1].set_yscale("log")
    axes[0].legend(fontsize=8)
    ctx.save_figure(fig, name)
