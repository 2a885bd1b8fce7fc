"""Baseline experiments: RF against DIR, the classic trajectories, every planner compared.

RF against DIR (Fig. 7.16), the classic trajectories (Fig. 2.4), and every planner compared on
the same deployments (``tab7.3``, not in the thesis).

* ``fig7.16`` -- path length of DIR and of RF for n in {50, 100, 250, 500} on 500 x 500 m, r = 150 m,
  h = 15 m, 35 missions: DIR planned for eps_L = 1 m (I_w = 2 m); RF with the settings of Sec. 7.5
  (minimum angle 15 degrees, b_i in {1, 2} m) and the minimum chord as printed (r = 150 m) and at
  60 m (:data:`READINGS`). Panels (b), (c): the minimum chord's effect on RF's error and path (n = 100).
* ``fig2.4`` -- SCAN, DOUBLESCAN, HILBERT, S-CURVES, LMAT and a random-waypoint path on one area,
  with their lengths and the thesis's statements about them.
* ``tab7.3`` -- OMNI, DIR, RF and the six classic paths on 500 x 500 m, n = 100, 35 missions, same
  deployments and noise (:func:`~skyloc.workflows.compare.compare_planners`), and which baseline
  beats DIR on length at equal worst error (a resolution sweep of the classic paths).

Each configuration's campaign (one :func:`~skyloc.workflows.compare.compare_planners` call) is
one task; the master seed of the campaigns with n nodes is the one chapter 7's experiments use,
so DIR's numbers here are theirs.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .._json import to_jsonable
from ..plotting import plot_plan
from ..scenario import Area, Drone, Radio, Scenario
from ..workflows.compare import compare_planners, comparison_rows, plot_comparison
from ..workflows.registry import get_planner

if TYPE_CHECKING:
    from .runner import Results, RunContext
from .registry import Report, experiment
from .tasks import task

__all__ = ["CLASSIC", "ALL_PLANNERS", "rf_campaign"]

AREA = (500.0, 500.0)
R, H, EPS_S = 150.0, 15.0, 0.10
CLASSIC = ["scan", "double-scan", "hilbert", "s-curves", "lmat", "random-waypoint"]
ALL_PLANNERS = ["omni", "dir", "rf", *CLASSIC]
#: Sec. 7.5's RF settings and claims (the thesis prints no numbers for Fig. 7.16).
THESIS_RF = {"min_chord": "r = 150 m", "min_angle_deg": 15, "b_i": [1, 2], "error_m": "about 1",
             "claim": "RF's path is four times or more DIR's, grows with n; DIR's does not depend on n"}


def _scenario() -> Scenario:
    return Scenario(Area(*AREA), Radio(R, EPS_S), Drone(H))


def _seed(ctx, n: int) -> int:
    """Master seed of the campaigns with n nodes (the one of experiments/ch7.py)."""
    return int(ctx.rng(7, n).integers(0, 2 ** 31 - 1))


def compare_task(names: list, params: dict, n: int, missions: int, seed: int, sim: dict | None = None) -> dict:
    """Task: :func:`compare_planners` of one configuration on this module's scenario (JSON form)."""
    return to_jsonable(compare_planners(names, _scenario(), params, n_nodes=n, missions=missions, seed=seed,
                                        sim_options=sim))


def _compare_task(ctx, names, params, n: int, missions: int, sim=None):
    cost = float(n * missions) * (20.0 if "rf" in names else 1.0)
    return task(compare_task, cost=cost, label=f"{'+'.join(names)} n={n}", names=list(names), params=params, n=n,
                missions=missions, seed=_seed(ctx, n), sim=sim)


def _compare(ctx, results, names, params, n: int, missions: int, sim=None) -> dict:
    """The stored :func:`compare_task` of one configuration."""
    return results[_compare_task(ctx, names, params, n, missions, sim)]


def _rf_params(b: float, min_chord: float | None) -> dict:
    rf = {"beacon_interval": b, "max_legs": RF_MAX_LEGS}
    if min_chord is not None:
        rf["min_chord"] = min_chord
    return {"rf": rf}


def rf_campaign(ctx: RunContext, results: Results, n: int, missions: int, b: float,
                min_chord: float | None = None) -> dict:
    """RF missions (Sec. 7.5 settings unless ``min_chord`` is given).

    The ``rf`` entry of :func:`compare_planners`, from the results of the experiment's tasks.
    """
    return _compare(ctx, results, ["rf"], _rf_params(b, min_chord), n, missions)["rf"]


def _dir_campaign(ctx, results, n: int, missions: int, precision: float, i_w: float) -> dict:
    return _compare(ctx, results, ["dir"], {"precision": precision, "i_w": i_w}, n, missions)["dir"]


# ---------------------------------------------------------------------------------------------
# Fig. 7.16
# ---------------------------------------------------------------------------------------------

#: Readings of Sec. 7.5's "minimum chord length r = 150 m" flown in Fig. 7.16 (docs/decisions/baselines.md):
#: as printed (150 m = r), and 60 m (0.4 rho), the shortest threshold keeping RF's mean error near 1 m at b_i = 1 m.
READINGS = {"r = 150 m (printed)": None, "60 m (0.4 rho)": 60.0}
RF_MAX_LEGS = 20000


def _fig716_setting(quick: bool):
    ns, missions = ([10, 25], 2) if quick else ([50, 100, 250, 500], 35)
    bs = [1.0, 2.0]
    n_b = ns[0] if quick else 100
    m_b = missions if quick else 15
    chords = [0.0, R] if quick else [0.0, 30.0, 60.0, 90.0, 120.0, R, 200.0]
    return ns, missions, bs, n_b, m_b, chords


def _fig716_tasks(ctx):
    ns, missions, bs, n_b, m_b, chords = _fig716_setting(ctx.quick)
    out = [_compare_task(ctx, ["rf"], _rf_params(b, READINGS[lab]), n, missions)
           for lab in READINGS for n in ns for b in bs]
    out += [_compare_task(ctx, ["dir"], {"precision": 1.0, "i_w": 2.0}, n, missions) for n in ns]
    out += [_compare_task(ctx, ["rf"], _rf_params(b, ch), n_b, m_b) for ch in chords for b in bs]
    return out


@experiment("fig7.16", "Path length of DIR and RF when the experimental error is about 1 m", tasks=_fig716_tasks,
            decisions="docs/decisions/baselines.md#6-the-minimum-chord-length-r--150-m")
def fig7_16(ctx, results) -> Report:
    from scipy import stats

    rep = Report()
    ns, missions, bs, n_b, m_b, chords = _fig716_setting(ctx.quick)
    rows, lengths = [], []
    configs = [(lab, n, b) for lab in READINGS for n in ns for b in bs]
    for lab, n, b in configs:
        ch = READINGS[lab]
        c = rf_campaign(ctx, results, n, missions, b, ch)
        rows.append({"algorithm": "rf", "reading": lab, "n": n, "b_i": b, "min_chord": R if ch is None else ch,
                     **_row(c)})
        lengths += [{"reading": lab, "b_i": b, "n": n, "path_length_m": v} for v in _lengths(c)]
    for n in ns:
        d = _dir_campaign(ctx, results, n, missions, 1.0, 2.0)
        rows.append({"algorithm": "dir", "reading": "", "n": n, "b_i": None, "min_chord": None, **_row(d)})
    df = pd.DataFrame(rows)
    per_mission = pd.DataFrame(lengths)
    # (b) the minimum chord: its effect on RF's error and path, one n
    rho = math.sqrt(R ** 2 - H ** 2)
    sweep = []
    cfg_b = [(c, b) for c in chords for b in bs]
    for ch, b in cfg_b:
        c = rf_campaign(ctx, results, n_b, m_b, b, ch)
        sweep.append({"n": n_b, "b_i": b, "min_chord": ch, "min_chord_over_rho": ch / rho, **_row(c),
                      "chords_per_node": c["chords_per_node"], "chords_kept_per_node": c["chords_kept_per_node"],
                      "kept_fraction": c["chords_kept_per_node"] / max(c["chords_per_node"], 1e-12)})
    ds = pd.DataFrame(sweep)
    ctx.write_table("fig7.16", df)
    ctx.write_table("fig7.16_missions", per_mission)
    ctx.write_table("fig7.16_min_chord", ds)
    _plot_7_16(ctx, df, ds, rho)

    dir_len = df[df.algorithm == "dir"].path_length_m
    rep.add("DIR path does not depend on n", "yes", f"{dir_len.iloc[0] / 1000:.3f} km for every n"
            if dir_len.nunique() == 1 else "no", holds=bool(dir_len.nunique() == 1))
    dl = float(dir_len.iloc[0])
    for lab in READINGS:
        for b in bs:
            s = df[(df.algorithm == "rf") & (df.reading == lab) & (df.b_i == b)].sort_values("n")
            ratio = s.path_length_m / dl
            rep.add(f"RF path / DIR path, min chord {lab}, b_i = {b:g} m, n = {'/'.join(map(str, s.n))}", ">= 4",
                    " / ".join(f"{v:.1f}" for v in ratio), holds=bool((ratio >= 4).all()),
                    note="RF km: " + " / ".join(f"{v / 1000:.1f}" for v in s.path_length_m)
                         + (f"; gave up (step limit {RF_MAX_LEGS} legs) in {int(s.gave_up.sum())} missions, "
                            "their length counts as the envelope's" if s.gave_up.sum() else ""))
            pm = per_mission[(per_mission.reading == lab) & (per_mission.b_i == b)]
            rho_s, p = stats.spearmanr(pm.n, pm.path_length_m) if pm.n.nunique() > 1 else (float("nan"), 1.0)
            mono = bool(np.all(np.diff(s.path_length_m.to_numpy()) > 0))
            rep.add(f"RF path grows with n, min chord {lab}, b_i = {b:g} m", "yes",
                    f"Spearman {rho_s:.2f} (p = {p:.2g}); means {'increasing' if mono else 'not monotone'}",
                    holds=bool(rho_s > 0 and p < 0.05),
                    note="95 % CI (km): " + " / ".join(f"[{lo / 1000:.0f}, {hi / 1000:.0f}]"
                                                        for lo, hi in zip(s.path_ci_lo, s.path_ci_hi)))
            rep.add(f"RF mean error, min chord {lab}, b_i = {b:g} m (mean over n)", "about 1",
                    round(float(s.mean_error.mean()), 3), "m",
                    note=f"mean worst error eps_L_bar {s.worst_error.mean():.2f} m; localized "
                         f"{100 * s.localized_fraction.min():.1f} % or more")
        both = float(df[(df.algorithm == "rf") & (df.reading == lab)].mean_error.mean())
        rep.add(f"RF mean error over b_i in {{1, 2}} m and every n, min chord {lab}", "about 1", round(both, 3), "m",
                holds=bool(0.5 <= both <= 1.5))
    d = df[df.algorithm == "dir"]
    rep.add("DIR experimental worst error at eps_L = 1 m (mean over n)", "<= 1", round(float(d.worst_error.mean()), 3),
            "m", holds=bool((d.max_worst_error <= 1.0).all()))
    lit, none = ds[ds.min_chord == R], ds[ds.min_chord == 0.0]
    for b in bs:
        a_, z_ = lit[lit.b_i == b].iloc[0], none[none.b_i == b].iloc[0]
        rep.add(f"(b) minimum chord r = 150 m vs none, b_i = {b:g} m, n = {n_b}: mean error", "",
                f"{a_.mean_error:.2f} vs {z_.mean_error:.2f}", "m",
                note=f"eps_L_bar {a_.worst_error:.2f} vs {z_.worst_error:.2f} m; path {a_.path_length_m / 1000:.1f} "
                     f"vs {z_.path_length_m / 1000:.1f} km; chords kept {100 * a_.kept_fraction:.0f} % vs 100 %")
    rep.notes.append(
        "The thesis prints no numbers for Fig. 7.16, only the claims above. RF: random-waypoint path over Q, "
        "a beacon every b_i m, chords = maximal runs of heard beacons, two kept chords at >= 15 degrees, the "
        f"drone stops when all n nodes are localized (step limit {RF_MAX_LEGS} legs). 'Minimum chord length "
        "r = 150 m' is flown as printed and at 60 m; panel (b) and fig7.16_min_chord.csv sweep it "
        "(docs/decisions/baselines.md). RF and DIR fly the same deployments; the two b_i fly the same random "
        "paths (common random numbers).")
    return rep


def _lengths(c: dict) -> list[float]:
    v = c.get("path_lengths_m")
    return list(v) if v is not None else [c["path_length_m"]] * int(c["missions"])


def _row(c: dict) -> dict:
    lo, hi = c["path_length_ci95"]
    return {"path_length_m": c["path_length_m"], "path_ci_lo": lo, "path_ci_hi": hi,
            "mean_error": c["mean_error"], "worst_error": c["worst_error"], "ci95_lo": c["ci95"][0],
            "ci95_hi": c["ci95"][1], "max_worst_error": c["max_worst_error"],
            "localized_fraction": c["localized_fraction"], "gave_up": c.get("gave_up", 0),
            "beacons_sent": c.get("beacons_sent"), "missions": c["missions"]}


def _plot_7_16(ctx, df, ds, rho) -> None:
    fig = Figure(figsize=(13, 4))
    ax, ax2, ax3 = fig.subplots(1, 3)
    styles = {(lab, b): (ls, mk) for lab, ls in zip(READINGS, ("-", "--")) for b, mk in ((1.0, "o"), (2.0, "s"))}
    for (lab, b), (ls, mk) in styles.items():
        s = df[(df.algorithm == "rf") & (df.reading == lab) & (df.b_i == b)].sort_values("n")
        ax.errorbar(s.n, s.path_length_m / 1000, yerr=[(s.path_length_m - s.path_ci_lo).clip(lower=0) / 1000,
                                                      (s.path_ci_hi - s.path_length_m) / 1000],
                    ls=ls, marker=mk, capsize=3, label=f"RF, min chord {lab}, b_i = {b:g} m")
    d = df[df.algorithm == "dir"].sort_values("n")
    ax.plot(d.n, d.path_length_m / 1000, "k-", marker="^", label="DIR, eps_L = 1 m, I_w = 2 m")
    ax.plot(d.n, 4 * d.path_length_m / 1000, "k:", label="4 x DIR")
    ax.set_yscale("log")
    ax.set(xlabel="n", ylabel="path length (km)", title="(a) Fig. 7.16: DIR and RF")
    ax.legend(fontsize=6)
    for b, mk in ((1.0, "o"), (2.0, "s")):
        s = ds[ds.b_i == b].sort_values("min_chord")
        ax2.plot(s.min_chord, s.mean_error, marker=mk, label=f"mean error, b_i = {b:g}")
        ax2.plot(s.min_chord, s.worst_error, marker=mk, ls="--", label=f"eps_L_bar, b_i = {b:g}")
        ax3.plot(s.min_chord, s.path_length_m / 1000, marker=mk, label=f"b_i = {b:g} m")
    for a in (ax2, ax3):
        a.axvline(R, color="k", lw=0.8, ls=":")
        a.axvline(rho, color="0.5", lw=0.8, ls="--")
        a.set_xlabel("minimum chord length (m); dotted r, dashed rho")
        a.set_yscale("log")
    ax2.axhline(1.0, color="k", lw=0.6)
    ax2.set(ylabel="error (m)", title=f"(b) RF error vs minimum chord, n = {int(ds.n.iloc[0])}")
    ax3.set(ylabel="path length (km)", title="(c) RF path vs minimum chord")
    ax2.legend(fontsize=6)
    ax3.legend(fontsize=7)
    fig.tight_layout()
    ctx.save_figure(fig, "fig7.16")


# ---------------------------------------------------------------------------------------------
# Fig. 2.4
# ---------------------------------------------------------------------------------------------

@experiment("fig2.4", "The classic mobile-anchor trajectories on one area",
            decisions="docs/decisions/baselines.md#2-the-trajectories-where-sec-221-gives-only-a-picture")
def fig2_4(ctx, results) -> Report:
    rep = Report()
    sc = _scenario()
    rows, plans = [], {}
    for name in CLASSIC:
        entry = get_planner(name)  # the trajectories themselves (Fig. 2.4): no guarantee to check
        seeded = {"seed": int(ctx.rng(24).integers(2 ** 31))} if name == "random-waypoint" else {}
        plan = entry.make_plan(sc, **seeded)
        plans[name] = plan
        s = entry.plan_summary(plan)
        rows.append({"planner": name, "path_length_m": plan.length, "survey_length_m": s["survey_length_m"],
                     "return_length_m": s["return_length_m"], "n_waypoints": plan.n_waypoints,
                     "beacon_interval": s["beacon_interval"],
                     "resolution": s.get("spacing", s.get("resolution", s.get("side", s.get("legs")))),
                     "order": s.get("order"), "coverage_radius_m": _coverage_radius(plan, sc)})
    df = pd.DataFrame(rows)
    ctx.write_table("fig2.4", df)
    fig = Figure(figsize=(13, 8.5))
    axes = fig.subplots(2, 3).ravel()
    panel = {"scan": "(a) ", "double-scan": "(b) ", "hilbert": "(c) ", "s-curves": "(d) ", "lmat": "(f) "}
    for ax, name in zip(axes, CLASSIC):
        plot_plan(plans[name], ax=ax, title=f"{panel.get(name, '')}{name.upper()}: {plans[name].length / 1000:.2f} km",
                  max_waypoints=2000)
    fig.tight_layout()
    ctx.save_figure(fig, "fig2.4")
    by = df.set_index("planner")
    ratio = by.survey_length_m["double-scan"] / by.survey_length_m["scan"]
    rep.add("DOUBLESCAN path about twice SCAN's (same spacing)", "doubled", round(float(ratio), 3),
            holds=bool(abs(ratio - 2) < 0.05), note="survey parts; with the flights back "
            f"{by.path_length_m['double-scan'] / by.path_length_m['scan']:.3f}")
    hp = plans["hilbert"]
    n = int(hp.params["order"])
    cell = hp.params["cell"][0]
    seg = np.hypot(*np.diff(np.asarray(hp.polyline)[:-1], axis=0).T)
    ok = bool(len(seg) == 4 ** n - 1 and np.allclose(seg, cell))
    rep.add(f"HILBERT level {n}: 4^n cells joined by segments of one cell side", "4^n segments",
            f"{len(seg)} = 4^{n} - 1 segments of {cell:g} m", holds=ok,
            note="4^n centres need 4^n - 1 segments; the thesis's '4^n line segments' counts one more")
    rep.add("largest distance from a point of Q to the path, SCAN / S-CURVES", "S-CURVES leave the corners",
            f"{by.coverage_radius_m['scan']:.1f} / {by.coverage_radius_m['s-curves']:.1f}", "m",
            note="with semicircles of radius spacing/4 the corners are no worse than SCAN's (decision)")
    rep.notes.append("Defaults derived from rho = sqrt(r^2 - h^2) = "
                     f"{math.sqrt(R ** 2 - H ** 2):.2f} m: spacing and Hilbert cells <= rho/2, LMAT side rho, "
                     "beacons every 2 m. Z-CURVE (Fig. 2.4e) is not implemented (not in the issue's list).")
    return rep


def _coverage_radius(plan, sc, step: float = 5.0) -> float:
    """Largest distance from a grid point of Q to the flown path (ranging waypoints, dense)."""
    from scipy.spatial import cKDTree

    from ..planning.baselines import sample_polyline

    pts = sample_polyline(np.asarray(plan.polyline)[:-1], 1.0)[0]
    gx = np.arange(0.0, sc.area.qx + 1e-9, step)
    gy = np.arange(0.0, sc.area.qy + 1e-9, step)
    grid = np.stack(np.meshgrid(gx, gy), -1).reshape(-1, 2)
    return float(cKDTree(pts).query(grid)[0].max())


# ---------------------------------------------------------------------------------------------
# Table: every planner on the same deployments
# ---------------------------------------------------------------------------------------------

TAB73_PARAMS = {"precision": 0.3, "i_w": 2.0}


def _tab73_tasks(ctx):
    n, missions = (15, 2) if ctx.quick else (100, 35)
    out = [_compare_task(ctx, [name], TAB73_PARAMS, n, missions) for name in ALL_PLANNERS]
    out += [_compare_task(ctx, [name], {**TAB73_PARAMS, name: {opt: value}}, n, missions)
            for name, opt, value in _frontier_points(ctx.quick)]
    return out


@experiment("tab7.3", "All planners on the same deployments: 500 x 500, n = 100, 35 missions (not in the thesis)",
            tasks=_tab73_tasks,
            decisions="docs/decisions/baselines.md#8-finding-under-the-thesiss-noise-model-classic-paths-beat-dir-on-length-at-equal-error")
def tab7_3(ctx, results) -> Report:
    rep = Report()
    n, missions = (15, 2) if ctx.quick else (100, 35)
    params = TAB73_PARAMS
    parts = {}
    for name in ALL_PLANNERS:
        parts[name] = _compare(ctx, results, [name], params, n, missions)[name]
    summary = {**parts, "planners": ALL_PLANNERS, "seed": _seed(ctx, n), "n_nodes": n, "missions": missions,
               "same_deployments": True}
    df = pd.DataFrame(comparison_rows(summary))
    ctx.write_table("tab7.3", df)
    ctx.save_figure(plot_comparison(summary, f"{missions} missions of {n} nodes on 500 x 500 m, r = 150 m, "
                                             "h = 15 m, eps_L = 0.3 m, I_w = beacon interval = 2 m"), "tab7.3")
    d = parts["dir"]
    guaranteed = [k for k in ALL_PLANNERS if parts[k]["guarantee"] is not None]
    short = min(guaranteed, key=lambda k: parts[k]["path_length_m"])
    rep.add("shortest path with a guarantee", "DIR", short.upper(), holds=short == "dir",
            note=", ".join(f"{k}: {parts[k]['path_length_m'] / 1000:.2f} km" for k in guaranteed))
    rep.add("DIR shorter than OMNI and RF", "yes",
            f"{d['path_length_m'] / 1000:.2f} vs {parts['omni']['path_length_m'] / 1000:.2f} and "
            f"{parts['rf']['path_length_m'] / 1000:.1f} km", "",
            holds=bool(d["path_length_m"] < min(parts["omni"]["path_length_m"], parts["rf"]["path_length_m"])))
    beat = [k for k in CLASSIC if parts[k]["path_length_m"] < d["path_length_m"]
            and parts[k]["worst_error"] <= d["worst_error"] and parts[k]["max_worst_error"] <= d["max_worst_error"]
            and parts[k]["localized_fraction"] == 1.0]
    rep.add("classic paths (defaults) shorter than DIR, eps_L_bar and max eps_L(M) <= DIR's, all localized", "",
            ", ".join(beat) or "none",
            note=f"DIR eps_L_bar {d['worst_error']:.4f} m with {d['measurements_per_node']:.1f} ranges/node; "
                 + ", ".join(f"{k} {parts[k]['worst_error']:.4f} m / {parts[k]['measurements_per_node']:.0f}"
                             for k in CLASSIC))
    # the frontier: coarser resolutions, shortest classic path that still matches DIR's error
    front = _frontier(ctx, results, n, missions, params, d)
    ctx.write_table("tab7.3_frontier", pd.DataFrame(front))
    ok = [f for f in front if f["matches_dir"]]
    if ok:
        best = min(ok, key=lambda f: f["path_length_m"])
        rep.add("shortest classic path at DIR's worst error or better (resolution sweep; eps_L_bar and max)", "",
                f"{best['planner']} {best['option']}={best['value']:.1f} m: {best['path_length_m'] / 1000:.2f} km",
                note=f"DIR {d['path_length_m'] / 1000:.2f} km; eps_L_bar {best['worst_error']:.4f} vs "
                     f"{d['worst_error']:.4f} m, max {best['max_worst_error']:.4f} vs {d['max_worst_error']:.4f} m; "
                     f"{best['measurements_per_node']:.0f} vs "
                     f"{d['measurements_per_node']:.1f} ranges per node; no guarantee")
    rep.notes.append(
        "Every planner flies the same deployments and noise keys (mission.campaign seeds); the random paths "
        "(random-waypoint, RF) are drawn afresh per mission. Classic paths use the generic least-squares "
        "mission over every range (mission.least_squares). Under the thesis's error model (independent "
        "uniform slant errors) averaging hundreds of ranges beats three well-placed ones; the classic paths "
        "promise nothing a priori, need 100x more ranging exchanges, and their advantage would vanish under "
        "errors that do not average out (a common bias, multipath). See docs/decisions/baselines.md.")
    return rep


_SWEEPS = {"scan": "spacing", "double-scan": "spacing", "hilbert": "resolution", "s-curves": "spacing",
           "lmat": "side"}


def _frontier_points(quick: bool) -> list[tuple[str, str, float]]:
    """(planner, option, value) of the resolution sweep: factors of rho, capped at the area's side."""
    rho = math.sqrt(R ** 2 - H ** 2)
    factors = [0.5, 1.0, 2.0] if quick else [0.5, 0.75, 1.0, 1.5, 2.0, 3.0]
    out = []
    for name, opt in _SWEEPS.items():
        seen = set()
        for f in factors:
            value = min(f * rho, AREA[0])
            if value not in seen:
                seen.add(value)
                out.append((name, opt, value))
    return out


def _frontier(ctx, results, n, missions, params, d) -> list[dict]:
    rho = math.sqrt(R ** 2 - H ** 2)
    out = []
    for name, opt, value in _frontier_points(ctx.quick):
        if True:
            c = _compare(ctx, results, [name], {**params, name: {opt: value}}, n, missions)[name]
            out.append({"planner": name, "option": opt, "value": value, "factor_of_rho": value / rho,
                        "path_length_m": c["path_length_m"], "worst_error": c["worst_error"],
                        "max_worst_error": c["max_worst_error"], "mean_error": c["mean_error"],
                        "localized_fraction": c["localized_fraction"],
                        "measurements_per_node": c["measurements_per_node"],
                        "matches_dir": bool(c["localized_fraction"] == 1.0 and c["worst_error"] <= d["worst_error"]
                                            and c["max_worst_error"] <= d["max_worst_error"]),
                        "shorter_than_dir": bool(c["path_length_m"] < d["path_length_m"])})
    return out
