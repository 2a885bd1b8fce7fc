"""Chapter 3 experiments: the error model of a flying anchor, simulated (we have no antennas).

The thesis's Figs. 3.10, 3.12 and 3.14 are field measurements; we reproduce them with the
simulated ranging of :mod:`skyloc.model.ranging` and put the thesis's bounds beside ours, so the
claims ("the error is bounded by Eq. (3.x)", "grows when d -> 0") are checked on simulated data.
Each random stream is one task (Fig. 3.10: the five cases share one stream, as they always did;
Figs. 3.12, 3.14: one task per altitude or panel); Fig. 3.9 is closed form.
"""

from __future__ import annotations

from typing import TypedDict

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..mission.metrics import mean_ci95
from ..model import errors as E
from ..model.geometry import beta_min
from ..model.ranging import measure
from ..model.trilateration import trilaterate
from ..scenario import Drone, Radio
from ..seeding import task_generator
from .registry import Report, experiment
from .tasks import task

EPS_S = 0.10
#: Drone position precision used to emulate the field flights of Figs. 3.12 and 3.14: the
#: smaller pair of the values the thesis fitted (Sec. 3.3.2). See docs/decisions/ch3.md.
FIELD_GAMMA_D, FIELD_GAMMA_H = 0.6, 0.1


@experiment("fig3.9", "Localization precision E_L over ground distance and beta_min (instrumental error only)",
            decisions="docs/decisions/ch3.md")
def fig3_9(ctx, results) -> Report:
    """``fig3.9``: Localization precision E_L over ground distance and beta_min (instrumental error only).

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    d = np.linspace(1.0 if ctx.quick else 0.5, 60.0, 30 if ctx.quick else 120)
    beta = np.deg2rad(np.linspace(5.0, 60.0, 12 if ctx.quick else 56))
    rows = []
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), sharey=True)
    for ax, h in zip(axes, (0.0, 15.0, 30.0)):
        D, B = np.meshgrid(d, beta)
        EL = E.localization_precision(E.ground_error_instrumental(D, h, EPS_S), B)
        rows.append(pd.DataFrame({"h": h, "d": D.ravel(), "beta_min_deg": np.rad2deg(B).ravel(), "E_L": EL.ravel()}))
        cs = ax.contourf(D, np.rad2deg(B), np.log10(EL), levels=20, cmap="viridis")
        ax.contour(D, np.rad2deg(B), EL, levels=[0.3, 0.6, 0.9, 2.0], colors="w", linewidths=0.8)
        ax.set_title(f"h = {h:g} m")
        ax.set_xlabel("ground distance d (m)")
        fig.colorbar(cs, ax=ax, label="log10 E_L (m)")
    axes[0].set_ylabel("beta_min (deg)")
    fig.suptitle("Eq. (3.9) with E_d from Eq. (3.1), eps_s = 0.10 m, gamma_d = gamma_h = 0")
    table = pd.concat(rows, ignore_index=True)
    ctx.write_table("fig3.9", table)
    ctx.save_figure(fig, "fig3.9")

    r = Report()
    t15 = table[table.h == 15.0]
    grid = t15.pivot(index="beta_min_deg", columns="d", values="E_L").to_numpy()
    dec_d = bool(np.all(np.diff(grid, axis=1) <= 1e-12))
    dec_b = bool(np.all(np.diff(grid, axis=0) <= 1e-12))
    r.add("E_L decreases with d (h = 15)", "yes", "yes" if dec_d else "no", holds=dec_d)
    r.add("E_L decreases with beta_min (h = 15)", "yes", "yes" if dec_b else "no", holds=dec_b)
    best = float(E.localization_precision(E.ground_error_instrumental(60.0, 15.0, EPS_S), np.pi / 3))
    worst = float(E.localization_precision(E.ground_error_instrumental(d[0], 15.0, EPS_S), np.deg2rad(5)))
    r.add("E_L at d = 60 m, beta_min = 60 deg, h = 15", None, best, "m")
    r.add(f"E_L at d = {d[0]:g} m, beta_min = 5 deg, h = 15", None, worst, "m")
    r.notes.append("The thesis does not state the altitude of Fig. 3.9; at h = 0 E_L does not depend on d, "
                   "so the figure must use h > 0. We plot h = 0, 15 and 30 m (docs/decisions/ch3.md).")
    return r


def _prearranged(d, h_nom, offsets, n_samples, rng):
    """Emulated antennas at fixed displaced positions W~ (Sec. 3.3.1): errors over e_s samples."""
    errs = []
    for ox, oh in offsets:
        e_s = rng.uniform(-EPS_S, EPS_S, (n_samples, d.size))
        errs.append(np.abs(E.ground_error_signed(d[None, :], h_nom, e_s, ox, 0.0, oh)))
    return np.concatenate(errs, axis=0)


#: The emulated antenna displacements of Fig. 3.10 (a)-(d) (Sec. 3.3.1).
class _Case(TypedDict):
    """One panel of Fig. 3.10: altitude, the antennas' offsets (m), gamma_d, gamma_h, the bound's equation."""

    h: float
    offsets: list[tuple[int, int]]
    gd: float
    gh: float
    bound: str


FIG3_10_CASES: dict[str, _Case] = {
    "a_h0": dict(h=0.0, offsets=[(0, 0)], gd=0.0, gh=0.0, bound="3.1"),
    "a_h5": dict(h=5.0, offsets=[(0, 0)], gd=0.0, gh=0.0, bound="3.1"),
    "b": dict(h=5.0, offsets=[(1, 0), (-1, 0)], gd=1.0, gh=0.0, bound="3.2"),
    "c": dict(h=4.0, offsets=[(0, 1), (0, -1)], gd=0.0, gh=1.0, bound="3.5"),
    "d": dict(h=4.0, offsets=[(1, 1), (1, -1), (-1, 1), (-1, -1)], gd=1.0, gh=1.0, bound="3.7"),
}


def _fig310_sizes(quick: bool):
    return np.linspace(0.0, 20.0, 21 if quick else 81), 20 if quick else 200


def fig3_10_errors(seed: int, quick: bool) -> dict:
    """Task: mean and max |E_d| over the e_s samples of every case of Fig. 3.10 (one stream, in case order)."""
    d, n = _fig310_sizes(quick)
    rng = task_generator(seed, 0)
    out = {}
    for name, c in FIG3_10_CASES.items():
        err = _prearranged(d, c["h"], c["offsets"], n, rng)
        out[name] = {"mean": err.mean(0).tolist(), "max": err.max(0).tolist()}
    return out


@experiment("fig3.10", "Pre-arranged antennas: simulated ground error beside the bounds (3.1), (3.2), (3.5), (3.7)",
            tasks=lambda ctx: [task(fig3_10_errors, seed=ctx.seed, quick=ctx.quick)],
            decisions="docs/decisions/ch3.md")
def fig3_10(ctx, results) -> Report:
    """``fig3.10``: Pre-arranged antennas: simulated ground error beside the bounds (3.1), (3.2), (3.5), (3.7).

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    d, n = _fig310_sizes(ctx.quick)
    sim = results[task(fig3_10_errors, seed=ctx.seed, quick=ctx.quick)]
    rows, r = [], Report()
    fig, axes = plt.subplots(1, 4, figsize=(17, 4))
    panel = {"a_h0": 0, "a_h5": 0, "b": 1, "c": 2, "d": 3}
    for name, c in FIG3_10_CASES.items():
        mean, mx = np.asarray(sim[name]["mean"]), np.asarray(sim[name]["max"])
        with np.errstate(divide="ignore", invalid="ignore"):
            approx = E.ground_error_combined(d, c["h"], EPS_S, c["gd"], c["gh"])
        worst = E.ground_error_worst(d, c["h"], EPS_S, c["gd"], c["gh"])
        rows.append(pd.DataFrame({"case": name, "d": d, "mean_abs_error": mean, "max_abs_error": mx,
                                  f"bound_eq{c['bound']}": approx, "exact_worst": worst}))
        ax = axes[panel[name]]
        ax.plot(d, mean, "o-", ms=3, label=f"simulated mean |E_d| ({name})")
        ax.plot(d, np.where(np.isfinite(approx), approx, np.nan), "--", label=f"Eq. ({c['bound']})")
        ax.plot(d, worst, ":", label="exact worst case")
        ax.set_ylim(0, 1.6 if c["gd"] or c["gh"] else 0.5)
        ax.set_xlabel("d (m)")
        ax.legend(fontsize=7)
        within_exact = bool(np.all(mx <= worst + 1e-9))
        r.add(f"({name}) every simulated error <= exact worst case", "—", within_exact, holds=within_exact)
        far = d >= 5
        frac = float(np.mean(mx[far] <= approx[far] + 1e-9))
        r.add(f"({name}) share of d >= 5 m where max error <= Eq. ({c['bound']})", "bounded", frac,
              holds=frac == 1.0)
        if name == "a_h0":
            r.add("(a) h = 0: max error (instrumental precision)", 0.07, float(mx.max()), "m",
                  note="thesis measured DecaWave hardware; we simulate eps_s = 0.10")
        if name == "a_h5":
            h0 = rows[0]["mean_abs_error"].to_numpy()
            ratio = float(mean[1] / h0[1]) if h0[1] > 0 else float("nan")
            r.add("(a) h = 5 vs h = 0 mean error at d = smallest > 0", ">= 2x as d -> 0", ratio, "x",
                  holds=ratio >= 2)
    axes[0].set_title("(a) W~ = W, h = 0 and 5")
    axes[1].set_title("(b) W~ = (+-1, 0, 5)")
    axes[2].set_title("(c) W~ = (0, 0, 4 +- 1)")
    axes[3].set_title("(d) W~ = (+-1, 0, 4 +- 1)")
    axes[0].set_ylabel("ground error (m)")
    ctx.write_table("fig3.10", pd.concat(rows, ignore_index=True))
    ctx.save_figure(fig, "fig3.10")
    r.notes.append("Eqs. (3.2)-(3.7) are first-order in gamma/d. Expanding the exact conversion shows the "
                   "second-order terms they drop: rolling away adds gamma_d^2/(2d) to Eq. (3.2), an uplift adds "
                   "gamma_h^2/(2d) to Eq. (3.5), and even the instrumental error alone, when it underestimates, "
                   "exceeds the tangent-line Eq. (3.1) by a second-order term (0.1424 vs 0.1414 m at d = h = 5 m). "
                   "With the 1 m displacements of this setup and d <= 20 m these terms "
                   "(0.025-0.1 m at d = 5-20 m) exceed the instrumental error, so the simulated maximum can sit "
                   "above Eqs. (3.2), (3.5), (3.7) while never exceeding the exact worst case. The thesis reports its "
                   "measured curves as 'satisfactorily' close, which is what we see for the mean.")
    return r


FIG3_12_MEASUREMENTS = 30


def _fig312_d(quick: bool) -> np.ndarray:
    return np.arange(3.0, 41.0, 3.0 if quick else 1.0)


def fig3_12_errors(seed: int, k: int, h: float, quick: bool) -> list:
    """Task: |E_d| of the hovering drone at altitude ``h`` (stream ``k``): one row per distance."""
    d = _fig312_d(quick)
    drone = Drone(h=h, gamma_d=FIELD_GAMMA_D, gamma_h=FIELD_GAMMA_H)
    pts = np.column_stack([np.repeat(d, FIG3_12_MEASUREMENTS), np.zeros(d.size * FIG3_12_MEASUREMENTS)])
    m = measure(np.zeros(2), pts, drone, Radio(eps_s=EPS_S), task_generator(seed, k))
    return np.abs(m.ground - m.true_ground).reshape(d.size, FIG3_12_MEASUREMENTS).tolist()


def _fig312_tasks(ctx):
    return [task(fig3_12_errors, seed=ctx.seed, k=k, h=h, quick=ctx.quick) for k, h in enumerate((15.0, 30.0))]


@experiment("fig3.12", "Hovering drone: mean ground error with 95% CI beside Eq. (3.7)", tasks=_fig312_tasks,
            decisions="docs/decisions/ch3.md")
def fig3_12(ctx, results) -> Report:
    """``fig3.12``: Hovering drone: mean ground error with 95% CI beside Eq. (3.7).

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    d = _fig312_d(ctx.quick)
    n_meas = FIG3_12_MEASUREMENTS
    rows, r = [], Report()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    means = {}
    for t in _fig312_tasks(ctx):
        h = t.params["h"]
        err = np.asarray(results[t])
        stats = [mean_ci95(e) for e in err]
        mean = np.array([s[0] for s in stats])
        lo = np.array([s[1][0] for s in stats])
        hi = np.array([s[1][1] for s in stats])
        means[h] = mean
        rows.append(pd.DataFrame({"h": h, "d": d, "mean_abs_error": mean, "ci_low": lo, "ci_high": hi,
                                  "max_abs_error": err.max(1),
                                  "exact_worst": E.ground_error_worst(d, h, EPS_S, FIELD_GAMMA_D, FIELD_GAMMA_H)}))
        ax.errorbar(d, mean, yerr=[mean - lo, hi - mean], fmt="o-", ms=3, capsize=2, label=f"simulated h = {h:g}")
        for gd, gh in ((0.6, 0.1), (1.2, 0.2)):
            ax.plot(d, E.ground_error_combined(d, h, EPS_S, gd, gh), "--", lw=0.8,
                    label=f"Eq. (3.7) h={h:g}, gd={gd}, gh={gh}")
        wc = bool(np.all(err.max(1) <= E.ground_error_worst(d, h, EPS_S, FIELD_GAMMA_D, FIELD_GAMMA_H) + 1e-9))
        r.add(f"h = {h:g}: every simulated error <= exact worst case", "—", wc, holds=wc)
        inc = bool(mean[0] > mean[-1])
        r.add(f"h = {h:g}: error larger at d = 3 than at d = 40", "yes", f"{mean[0]:.3f} vs {mean[-1]:.3f}", "m",
              holds=inc)
    higher = bool(means[30.0][0] > means[15.0][0])
    r.add("error larger at h = 30 than at h = 15 (small d)", "yes",
          f"{means[30.0][0]:.3f} vs {means[15.0][0]:.3f}", "m", holds=higher)
    ax.set_xlabel("ground distance d (m)")
    ax.set_ylabel("|E_d| (m)")
    ax.set_ylim(0, 3)
    ax.legend(fontsize=7)
    ctx.write_table("fig3.12", pd.concat(rows, ignore_index=True))
    ctx.save_figure(fig, "fig3.12")
    r.notes.append(f"Simulated drone: rolling uniform in a disc of radius {FIELD_GAMMA_D} m, altitude error uniform "
                   f"in +-{FIELD_GAMMA_H} m, e_s uniform in +-{EPS_S} m; {n_meas} measurements per d.")
    return r


def _triangles_equilateral(d):
    ang = np.pi / 2 + np.array([0, 2 * np.pi / 3, 4 * np.pi / 3])
    return d[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], -1)[None]


def _triangles_isosceles(d, beta):
    # Apex opposite the base; base vertices at +-beta from the east: beta_min = beta (lines mod pi).
    apex = np.broadcast_to(np.array([-d, 0.0]), (beta.size, 2))
    b1 = d * np.stack([np.cos(beta), np.sin(beta)], -1)
    b2 = d * np.stack([np.cos(beta), -np.sin(beta)], -1)
    return np.stack([apex, b1, b2], 1)


def _localize_trials(W, n_trials, drone, rng):
    """Trilaterate P = origin from each triangle ``W`` (k, 3, 2), ``n_trials`` times."""
    k = W.shape[0]
    Wr = np.repeat(W, n_trials, axis=0)
    m = measure(Wr, np.zeros(2), drone, Radio(eps_s=EPS_S), rng)
    res = trilaterate(Wr, m.ground)
    err = np.hypot(*res.position.T).reshape(k, n_trials)
    return err, res.ok.reshape(k, n_trials)


FIG3_14_H = 15.0


def _fig314_geometry(panel: str, quick: bool):
    """Triangles of panel (a) (equilateral, over d) or (b) (isosceles at d = 40 m, over beta_min)."""
    if panel == "a":
        d = np.arange(1.0, 46.0, 4.0 if quick else 1.0)
        return d, _triangles_equilateral(d)
    bdeg = np.linspace(5.0, 60.0, 12 if quick else 56)
    return bdeg, _triangles_isosceles(40.0, np.deg2rad(bdeg))


def fig3_14_trials(seed: int, panel: str, quick: bool) -> dict:
    """Task: localization errors and success of every trilateration of one panel of Fig. 3.14."""
    _, W = _fig314_geometry(panel, quick)
    drone = Drone(h=FIG3_14_H, gamma_d=FIELD_GAMMA_D, gamma_h=FIELD_GAMMA_H)
    err, ok = _localize_trials(W, 20 if quick else 200, drone, task_generator(seed, 0 if panel == "a" else 1))
    return {"err": err.tolist(), "ok": ok.tolist()}


def _fig314_tasks(ctx):
    return [task(fig3_14_trials, seed=ctx.seed, panel=p, quick=ctx.quick) for p in ("a", "b")]


@experiment("fig3.14", "Localization error: (a) beta_min = 60 deg over d, (b) d = 40 m over beta_min",
            tasks=_fig314_tasks, decisions="docs/decisions/ch3.md")
def fig3_14(ctx, results) -> Report:
    """``fig3.14``: Localization error: (a) beta_min = 60 deg over d, (b) d = 40 m over beta_min.

    The reduce step: the tables, the figure and the comparisons with the thesis.
    """
    h = FIG3_14_H
    n = 20 if ctx.quick else 200
    r, rows = Report(), []
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    ta, tb = _fig314_tasks(ctx)
    # (a)
    d, W = _fig314_geometry("a", ctx.quick)
    bm = beta_min(np.zeros((len(d), 2)), W)
    err, ok = np.asarray(results[ta]["err"], float), np.asarray(results[ta]["ok"], bool)
    bound = E.localization_precision(E.ground_error_combined(d, h, EPS_S, FIELD_GAMMA_D, FIELD_GAMMA_H), bm)
    bound_exact = E.localization_precision(E.ground_error_worst(d, h, EPS_S, FIELD_GAMMA_D, FIELD_GAMMA_H), bm)
    mean_a = np.nanmean(err, 1)
    rows.append(pd.DataFrame({"panel": "a", "d": d, "beta_min_deg": np.rad2deg(bm), "mean_error": mean_a,
                              "max_error": np.nanmax(err, 1), "bound_eq3.9": bound, "bound_eq3.9_exact_Ed": bound_exact,
                              "localized": ok.mean(1)}))
    axes[0].plot(d, mean_a, "o-", ms=3, label="simulated mean")
    axes[0].plot(d, np.nanmax(err, 1), "x", ms=3, label="simulated max")
    axes[0].plot(d, bound, "--", label="Eq. (3.9) with Eq. (3.7)")
    axes[0].set(xlabel="d (m)", ylabel="E_L (m)", ylim=(0, 6), title="(a) beta_min = 60 deg, equilateral")
    axes[0].legend(fontsize=8)
    far = d >= 10
    frac = float(np.mean(np.nanmax(err, 1)[far] <= bound[far]))
    r.add("(a) share of d >= 10 m with max error <= Eq. (3.9)", "bounded", frac, holds=frac == 1.0)
    dec = bool(mean_a[0] > mean_a[-1])
    r.add("(a) error grows as d decreases", "yes", f"{mean_a[0]:.2f} at d={d[0]:g} vs {mean_a[-1]:.2f} at d={d[-1]:g}",
          "m", holds=dec)
    # (b)
    bdeg, W = _fig314_geometry("b", ctx.quick)
    bm = beta_min(np.zeros((len(bdeg), 2)), W)
    err, ok = np.asarray(results[tb]["err"], float), np.asarray(results[tb]["ok"], bool)
    bound = E.localization_precision(E.ground_error_combined(40.0, h, EPS_S, FIELD_GAMMA_D, FIELD_GAMMA_H), bm)
    mean_b = np.nanmean(err, 1)
    rows.append(pd.DataFrame({"panel": "b", "d": 40.0, "beta_min_deg": np.rad2deg(bm), "mean_error": mean_b,
                              "max_error": np.nanmax(err, 1), "bound_eq3.9": bound, "localized": ok.mean(1)}))
    axes[1].plot(bdeg, mean_b, "o-", ms=3, label="simulated mean")
    axes[1].plot(bdeg, np.nanmax(err, 1), "x", ms=3, label="simulated max")
    axes[1].plot(bdeg, bound, "--", label="Eq. (3.9) with Eq. (3.7)")
    axes[1].set(xlabel="beta_min (deg)", ylabel="E_L (m)", ylim=(0, 15), title="(b) d = 40 m, isosceles")
    axes[1].legend(fontsize=8)
    geo = bool(np.allclose(np.rad2deg(bm), bdeg))
    r.add("(b) constructed triangles have the intended beta_min", "—", geo, holds=geo)
    fracb = float(np.mean(np.nanmax(err, 1) <= bound))
    r.add("(b) share of beta_min with max error <= Eq. (3.9)", "bounded", fracb, holds=fracb == 1.0)
    decb = bool(mean_b[0] > mean_b[-1])
    r.add("(b) error grows as beta_min decreases", "yes", f"{mean_b[0]:.2f} at 5 deg vs {mean_b[-1]:.2f} at 60 deg",
          "m", holds=decb)
    ctx.write_table("fig3.14", pd.concat(rows, ignore_index=True))
    ctx.save_figure(fig, "fig3.14")
    r.notes.append(f"Simulated flight at h = {h:g} m with gamma_d = {FIELD_GAMMA_D}, gamma_h = {FIELD_GAMMA_H}, "
                   f"eps_s = {EPS_S}; {n} trilaterations per geometry (the thesis does not state h).")
    return r
