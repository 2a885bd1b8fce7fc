"""Chapter 6 experiments: directional-antenna meshes (Table 6.1, Figs. 6.3-6.6).

Every "ours" number is computed: Table 6.1 and Fig. 6.3 from :mod:`skyloc.model.gain` (closed
forms, cross-checked by quadrature of Eq. (6.11)); Figs. 6.4-6.6 by building DF-RGG / DI-RGG /
omnidirectional random graphs with :mod:`skyloc.connectivity` and measuring the share of nodes
in the largest component. Each graph is one task (:func:`graph_task`), stored as soon as it is
built, so an interrupted ``skyloc reproduce fig6.6`` resumes where it stopped.

Setting (docs/decisions/ch6.md): unit-area disc; ``c(m) = log log m`` in Eq. (6.5) for the
reference power ``P_T^o`` (the value the thesis's Fig. 6.6 scale factors imply).
"""

from __future__ import annotations

import math
import time

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..connectivity import mesh_connectivity, sample_mesh
from ..model.gain import (
    TABLE_6_1_N,
    FadingGain,
    IdealGain,
    OmniGain,
    alpha_opt_fading,
    alpha_opt_ideal,
    fading_g0,
    table_6_1,
    theta_of_n,
)
from ..seeding import SeedLike, task_generator
from .registry import Report, experiment
from .tasks import task

__all__ = ["FIG_6_6_F", "G0_PRINTED", "RULE_OF_THUMB_LIMIT", "TABLE_6_1", "c_reference", "run_graph"]

#: Table 6.1 as printed (thesis values shown beside ours, never used as ours):
#: n -> (theta_deg, gamma_ideal, alpha_ideal, gamma_fading, alpha_fading).
TABLE_6_1 = {
    16: (16.74, 0.008652, 0.0519, 0.009640, 0.0952468),
    32: (11.88, 0.004357, 0.0263, 0.004896, 0.0483396),
    64: (8.41, 0.002186, 0.0132, 0.0024673, 0.024355),
    128: (5.95, 0.001095, 0.0066, 0.0012385, 0.0122246),
    256: (4.21, 0.000548, 0.0033, 0.00620, 0.00612419),
    512: (2.98, 0.000274, 0.0016, 0.00031, 0.00306508),
    1024: (2.10, 0.000137, 8.34e-04, 0.00015, 0.00153329),
    2048: (1.49, 6.86e-05, 4.17e-04, 7.76e-05, 0.00076683),
    4096: (1.05, 3.42e-05, 2.08e-04, 3.88e-05, 0.000383462),
    8192: (0.74, 1.71e-05, 1.04e-04, 1.94e-05, 0.000191743),
}
#: As printed: number of decimals of each cell (trailing zeros matter: 0.00620 has 5).
_TABLE_6_1_DECIMALS = {
    16: (2, 6, 4, 6, 7), 32: (2, 6, 4, 6, 7), 64: (2, 6, 4, 7, 6), 128: (2, 6, 4, 7, 7),
    256: (2, 6, 4, 5, 8), 512: (2, 6, 4, 5, 8), 1024: (2, 6, 6, 5, 8), 2048: (2, 7, 6, 7, 8),
    4096: (2, 7, 6, 7, 9), 8192: (2, 7, 6, 7, 9),
}
_COLS = ("theta_deg", "gamma_ideal", "alpha_ideal", "gamma_fading", "alpha_fading")
#: G_f^n(0) printed in Sec. 6.3.1.
G0_PRINTED = {2: 5.09, 4: 9.05, 6: 13.038}
#: Scale coefficients F printed in Sec. 6.5 for c(m) = -log log m, -log^2 log m, -2 sqrt(log m).
FIG_6_6_F = (0.64984, 0.41382, 0.37443)
#: alpha_f*(n) / alpha_i*(theta(n)) tends to 4 / (pi ln 2) (derived in docs/decisions/ch6.md).
RULE_OF_THUMB_LIMIT = 4.0 / (math.pi * math.log(2.0))

_MODEL_CODE = {"fading": 1, "ideal": 2, "omni": 0}


def c_reference(m: int) -> float:
    """``c(m) = log log m``: the reference of Eq. (6.5) used for ``P_T^o`` in our experiments."""
    return math.log(math.log(m))


def _gain(model: str, n: int):
    if model == "fading":
        return FadingGain(n)
    if model == "ideal":
        return IdealGain.matching(n)
    return OmniGain()


def run_graph(model: str, n: int, m: int, alpha: float | None, c: float, rng: SeedLike) -> dict:
    """Build one graph (``alpha=None``: optimal power) and summarize it (JSON-able)."""
    t0 = time.perf_counter()
    mesh = sample_mesh(m, _gain(model, n), alpha, c=c, seed=rng)
    res = mesh_connectivity(mesh)
    return {"model": model, "n": n, "m": m, "alpha": mesh.alpha, "c": c,
            "largest": res.largest_component_fraction, "edges": res.edges,
            "components": res.components, "isolated": res.isolated,
            "seconds": time.perf_counter() - t0}


def graph_task(seed: int, exp_code: int, model: str, n: int, m: int, rep: int, alpha: float | None,
               c: float) -> dict:
    """Task: one graph of :func:`run_graph`.

    Its deployment is drawn from ``task_generator(seed, exp_code, model code, n, m, rep)``.
    """
    return run_graph(model, n, m, alpha, c, task_generator(seed, exp_code, _MODEL_CODE[model], n, m, rep))


def _job(ctx, exp_code: int, model: str, n: int, m: int, rep: int, alpha: float | None, c: float):
    """The task of one graph.

    The deployment depends on (experiment, model, n, m, rep) but NOT on the power: the points of
    one curve share their nodes (common random numbers), so a curve is monotone in power by
    construction and its shape is not blurred by resampling.
    """
    return task(graph_task, cost=float(m), label=f"{model} n={n} m={m}", seed=ctx.seed, exp_code=exp_code,
                model=model, n=n, m=m, rep=rep, alpha=None if alpha is None else float(alpha), c=float(c))


# ---------------------------------------------------------------------------------- Table 6.1

def _unit(decimals: int) -> float:
    return 10.0 ** (-decimals)


@experiment("tab6.1", "Theta(n), connection probabilities and optimal power levels",
            decisions="docs/decisions/ch6.md#4-table-61-the-misprint-and-how-the-other-cells-compare")
def tab6_1(ctx, results) -> Report:
    r = Report()
    rows = table_6_1(TABLE_6_1_N, numeric=True)
    out = []
    bad = []
    worst_rel = {c: 0.0 for c in _COLS}
    for row in rows:
        n = row["n"]
        rec = dict(row)
        for col, thesis, dec in zip(_COLS, TABLE_6_1[n], _TABLE_6_1_DECIMALS[n]):
            ours = row[col]
            # a printed cell holds if within one unit of its last digit (the thesis truncates)
            # or 0.2 % (its numerical integration of Eq. (6.11) is slightly off; see notes)
            ok = abs(ours - thesis) <= max(_unit(dec), 2e-3 * abs(thesis))
            rec[f"{col}_thesis"] = thesis
            rec[f"{col}_holds"] = ok
            worst_rel[col] = max(worst_rel[col], abs(ours - thesis) / abs(thesis)) if ok else worst_rel[col]
            if not ok:
                bad.append((n, col, thesis, ours))
        out.append(rec)
        r.add(f"gamma_f n={n}", TABLE_6_1[n][3], float(f"{row['gamma_fading']:.4g}"),
              holds=rec["gamma_fading_holds"],
              note="" if rec["gamma_fading_holds"] else "misprint: decimal point slipped")
        r.add(f"alpha_f* n={n}", TABLE_6_1[n][4], float(f"{row['alpha_fading']:.6g}"),
              holds=rec["alpha_fading_holds"])
    ctx.write_table("tab6.1", pd.DataFrame(out))
    for col in ("theta_deg", "gamma_ideal", "alpha_ideal"):
        ok = all(rec[f"{col}_holds"] for rec in out)
        r.add(f"{col} (all 10 rows, printed precision)", "Table 6.1", "reproduced" if ok else "differs",
              holds=ok, note=f"largest relative gap {worst_rel[col]:.2g}")
    for n, printed in G0_PRINTED.items():
        dec = len(str(printed).split(".")[1])
        ours = fading_g0(n)
        r.add(f"G_f^{n}(0)", printed, round(ours, dec + 2), holds=round(ours, dec) == printed)
    ratios = [row["alpha_fading"] / row["alpha_ideal"] for row in rows]
    r.add("alpha_f*(n) / alpha_i*(theta(n)) (rule of thumb)", 2.0,
          f"{min(ratios):.3f}..{max(ratios):.3f}", holds=all(1.8 <= x <= 2.2 for x in ratios),
          note=f"tends to 4/(pi ln 2) = {RULE_OF_THUMB_LIMIT:.4f}")
    quad = max(abs(row["gamma_fading_numeric"] / row["gamma_fading"] - 1) for row in rows)
    r.add("quadrature of Eq. (6.11) vs closed form (max rel. gap)", None, float(f"{quad:.2g}"), holds=quad < 1e-7)
    for n, col, thesis, ours in bad:
        r.notes.append(f"Misprint: Table 6.1 prints {col} = {thesis:g} for n = {n}; the right value is "
                       f"{ours:.6g} (thesis/ours = {thesis / ours:.3g}; the neighbours halve with each "
                       f"doubling of n, and the printed alpha_f* = 1/(gamma G(0)^2) of that row agrees "
                       f"with {ours:.4g}, not with {thesis:g}).")
    g16 = 1.0 / (TABLE_6_1[16][4] * fading_g0(16) ** 2)
    r.notes.append(
        "gamma_f in closed form: gamma_f(n) = (C(n, n/2) / 2^(n+1))^2 (averaging Eq. (6.11) over the "
        "distance first gives (E[G]/G(0))^2), equal to the literal double quadrature of Eqs. (6.9)/(6.11) "
        f"to {quad:.1g}. The thesis's alpha_f* column is 0.1 % high at n = 16 (it implies "
        f"gamma_f = {g16:.6f}, while its own gamma_f column prints 0.009640 and the exact value is "
        f"{rows[0]['gamma_fading']:.6f}): a small error of its numerical integration, fading with n.")
    r.notes.append(
        f"Rule of thumb alpha_f* = 2 alpha_i*(theta(n)): our ratio is {min(ratios):.3f}-{max(ratios):.3f} "
        f"over n = 16..8192, approaching 4/(pi ln 2) = {RULE_OF_THUMB_LIMIT:.4f} (alpha_f* ~ pi/(2n), "
        f"alpha_i* ~ pi^2 ln2/(8n)): 'about double', closer to 1.84.")
    return r


# ---------------------------------------------------------------------------------- Fig 6.3

@experiment("fig6.3", "Optimal power level versus n (fading) and versus theta (ideal)",
            decisions="docs/decisions/ch6.md#5-the-rule-of-thumb-α_fn--2-α_iθn")
def fig6_3(ctx, results) -> Report:
    r = Report()
    ns = [2 ** k for k in range(1, 14)]
    af = [alpha_opt_fading(n) for n in ns]
    th_deg = np.linspace(0.25, 90.0, 360)
    ai = [alpha_opt_ideal(math.radians(t)) for t in th_deg]
    tn = [math.degrees(theta_of_n(n)) for n in TABLE_6_1_N]
    ai_n = [alpha_opt_ideal(theta_of_n(n)) for n in TABLE_6_1_N]
    ctx.write_table("fig6.3a", {"n": ns, "alpha_f_opt": af})
    ctx.write_table("fig6.3b", {"theta_deg": th_deg, "alpha_i_opt": ai})
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].loglog(ns, af, "o-")
    ax[0].set_xlabel("n")
    ax[0].set_ylabel(r"$\alpha_f^*(n)$")
    ax[0].set_title("(a) fading model, Eq. (6.13)")
    ax[1].plot(th_deg, ai, "-")
    ax[1].plot(tn, ai_n, "x", label=r"$\theta(n)$, n = 16..8192")
    ax[1].set_xlabel(r"$\theta$ (degrees)")
    ax[1].set_ylabel(r"$\alpha_i^*(\theta)$")
    ax[1].set_title("(b) ideal model, Eq. (6.14)")
    ax[1].legend()
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
    ctx.save_figure(fig, "fig6.3")
    big = [n for n in ns if n >= 16]
    slope = np.polyfit(np.log(big), np.log([alpha_opt_fading(n) for n in big]), 1)[0]
    r.add("alpha_f*(16)", TABLE_6_1[16][4], float(f"{af[ns.index(16)]:.6g}"),
          holds=abs(af[ns.index(16)] / TABLE_6_1[16][4] - 1) < 2e-3)
    r.add("alpha_f*(8192)", TABLE_6_1[8192][4], float(f"{af[-1]:.6g}"),
          holds=abs(af[-1] / TABLE_6_1[8192][4] - 1) < 2e-3)
    r.add("log-log slope of alpha_f*(n), n >= 16", "decreasing in n", round(float(slope), 4),
          holds=bool(np.all(np.diff(af) < 0)), note="alpha_f* ~ pi/(2n): slope -> -1")
    r.add("alpha_i*(theta) increasing in theta", "yes", bool(np.all(np.diff(ai) > 0)),
          holds=bool(np.all(np.diff(ai) > 0)))
    r.add("alpha_i*(90 deg)", None, round(ai[-1], 4),
          note="(pi (1 - cos 90deg) / (2 pi/2))^2 = 1: a half-plane sector needs the omni power")
    r.add("theta(n) range over Table 6.1 (deg)", "[0.74, 16.74]", f"[{min(tn):.3f}, {max(tn):.3f}]",
          holds=abs(min(tn) - 0.74) < 0.01 and abs(max(tn) - 16.74) < 0.01)
    ratios = [a / b for a, b in zip([alpha_opt_fading(n) for n in TABLE_6_1_N], ai_n)]
    r.add("alpha_f*(n) / alpha_i*(theta(n))", 2.0, f"{min(ratios):.3f}..{max(ratios):.3f}",
          holds=all(1.8 <= x <= 2.2 for x in ratios))
    return r


# ---------------------------------------------------------------------------------- Fig 6.4

def _fig64_sizes(quick: bool):
    if quick:
        return 2000, (16, 256), (0.2, 1.0, 2.0)
    return 500_000, (16, 64, 256, 1024, 4096, 8192), (0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0)


def _fig64_tasks(ctx):
    m, ns, factors = _fig64_sizes(ctx.quick)
    return [(n, f, _job(ctx, 64, "fading", n, m, 0, f * alpha_opt_fading(n), c_reference(m)))
            for n in ns for f in factors]


@experiment("fig6.4", "Connectivity percentage versus alpha in the fading model",
            tasks=lambda ctx: [t for *_, t in _fig64_tasks(ctx)],
            decisions="docs/decisions/ch6.md#11-what-our-numbers-say-about-figs-6466-seed-0-skyloc-reproduce-fig64fig65fig66")
def fig6_4(ctx, results) -> Report:
    r = Report()
    m, ns, factors = _fig64_sizes(ctx.quick)
    rows = []
    for n, f, t in _fig64_tasks(ctx):
        rows.append({**results[t], "factor": f, "alpha_opt": alpha_opt_fading(n)})
    df = pd.DataFrame(rows)
    ctx.write_table("fig6.4", df)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for n in ns:
        d = df[df.n == n].sort_values("alpha")
        line, = ax.semilogx(d.alpha, 100 * d.largest, "-o", ms=3, label=f"n = {n}")
        star = d[d.factor == 1.0]
        ax.plot(star.alpha, 100 * star.largest, "x", color=line.get_color(), ms=10, mew=2)
    ax.set_xlabel(r"power level $\alpha$")
    ax.set_ylabel("connectivity (% of nodes in the largest component)")
    ax.set_title(f"DF-RGG, m = {m}, c(m) = log log m; x: $\\alpha_f^*(n)$")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ctx.save_figure(fig, "fig6.4")
    gains = {}
    for n in ns:
        d = df[df.n == n].set_index("factor")
        at = float(d.loc[1.0, "largest"])
        dbl = float(d.loc[2.0, "largest"])
        top = float(d["largest"].max())
        gains[n] = dbl - at
        if n <= 4096:
            r.add(f"n={n}: connectivity at alpha* (2 alpha*)", "saturated at alpha*",
                  f"{100 * at:.2f} % ({100 * dbl:.2f} %)", "%", holds=dbl - at <= 0.02,
                  note=f"max over alpha {100 * top:.2f} %; criterion: doubling alpha adds <= 2 points")
        else:
            r.add(f"n={n}: connectivity at alpha* (2 alpha*)", "still rising after alpha*",
                  f"{100 * at:.2f} % ({100 * dbl:.2f} %)", "%", holds=dbl - at > 0.02,
                  note="criterion: doubling alpha adds > 2 points")
    r.notes.append("Gain in connectivity from alpha* to 2 alpha*, by n: "
                   + ", ".join(f"n={n}: {100 * g:+.2f} pts" for n, g in gains.items())
                   + f" (m = {m}, one graph per point, seed {ctx.seed}).")
    return r


# ---------------------------------------------------------------------------------- Fig 6.5

def _fig65_sizes(quick: bool):
    if quick:
        return (300, 1000), (16, 256), lambda m: 2
    ms = (1000, 2000, 5000, 10_000, 20_000, 50_000, 100_000, 200_000, 500_000)
    return ms, (16, 64, 256, 1024), lambda m: max(1, min(10, 100_000 // m))


def _fig65_tasks(ctx):
    ms, ns, reps = _fig65_sizes(ctx.quick)
    curves = [("omni", 0)] + [("fading", n) for n in ns] + [("ideal", n) for n in ns]
    return [_job(ctx, 65, model, n, m, k, None, c_reference(m))
            for model, n in curves for j, m in enumerate(ms) for k in range(reps(m))]


@experiment("fig6.5", "Connectivity percentage at alpha* versus m (fading, ideal, omnidirectional)",
            tasks=_fig65_tasks,
            decisions="docs/decisions/ch6.md#11-what-our-numbers-say-about-figs-6466-seed-0-skyloc-reproduce-fig64fig65fig66")
def fig6_5(ctx, results) -> Report:
    r = Report()
    ms, ns, reps = _fig65_sizes(ctx.quick)
    curves = [("omni", 0)] + [("fading", n) for n in ns] + [("ideal", n) for n in ns]
    rows = [results[t] for t in _fig65_tasks(ctx)]
    raw = pd.DataFrame(rows)
    ctx.write_table("fig6.5_raw", raw)
    agg = raw.groupby(["model", "n", "m"], as_index=False).agg(
        largest=("largest", "mean"), sd=("largest", "std"), reps=("largest", "size"), alpha=("alpha", "first"))
    ctx.write_table("fig6.5", agg)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for model, n in curves:
        d = agg[(agg.model == model) & (agg.n == n)].sort_values("m")
        label = "omnidirectional (alpha = 1)" if model == "omni" else (
            f"fading n = {n}" if model == "fading" else f"ideal theta({n}) = {math.degrees(theta_of_n(n)):.2f} deg")
        ax.semilogx(d.m, 100 * d.largest, "-" if model != "ideal" else "--",
                    marker="o" if model == "fading" else ("s" if model == "ideal" else "^"), ms=3, label=label,
                    color="k" if model == "omni" else f"C{ns.index(n)}")
    ax.set_xlabel("m (nodes)")
    ax.set_ylabel("connectivity (%) at alpha*")
    ax.set_title("Connectivity at the optimal power, c(m) = log log m")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ctx.save_figure(fig, "fig6.5")

    def val(model, n, m):
        return float(agg[(agg.model == model) & (agg.n == n) & (agg.m == m)].largest.iloc[0])

    big, small = max(ms), min(ms)
    omni_big = val("omni", 0, big)
    low = min(val(mod, n, big) for mod, n in curves)
    r.add(f"lowest connectivity at alpha*, m = {big}", "high, comparable to omni",
          f"{100 * low:.2f} % (omni {100 * omni_big:.2f} %)", "%", holds=low >= 0.9)
    # more directional needs more density: at small m connectivity falls with n
    fad_small = [val("fading", n, small) for n in ns]
    r.add(f"fading: connectivity at m = {small} decreases with n", "yes",
          " > ".join(f"{100 * v:.1f}" for v in fad_small), "%",
          holds=bool(np.all(np.diff(fad_small) < 0)))
    beats = [(mod, n) for mod, n in curves if mod != "omni" and val(mod, n, small) > val("omni", 0, small)]
    r.add(f"some directional model beats omni at m = {small}", "moderate directionality may",
          ", ".join(f"{mod} {n}" for mod, n in beats) or "none", holds=bool(beats),
          note=f"omni {100 * val('omni', 0, small):.1f} %")
    for n in ns:
        r.add(f"n={n}: fading / ideal connectivity at m = {big}", None,
              f"{100 * val('fading', n, big):.2f} / {100 * val('ideal', n, big):.2f}", "%")
    return r


# ---------------------------------------------------------------------------------- Fig 6.6

def _fig66_sizes(quick: bool):
    if quick:
        return 3000, (16, 256)
    return 500_000, (16, 64, 256, 1024)


def _c_values(m: int):
    L = math.log(m)
    ll = math.log(L)
    return [("log log m (reference)", ll), ("-log log m", -ll), ("-log^2 log m", -ll ** 2),
            ("-2 sqrt(log m)", -2 * math.sqrt(L))]


def _fig66_tasks(ctx):
    m, ns = _fig66_sizes(ctx.quick)
    cs = _c_values(m)
    return [(i, _job(ctx, 66, model, n, m, 0, None, c)) for model in ("fading", "ideal") for n in ns
            for i, (_, c) in enumerate(cs)]


@experiment("fig6.6", "Connectivity percentage versus c(m) at m = 5e5",
            tasks=lambda ctx: [t for _, t in _fig66_tasks(ctx)],
            decisions="docs/decisions/ch6.md#6-cm-of-the-reference-power-log-log-m-from-the-fig-66-scale-factors")
def fig6_6(ctx, results) -> Report:
    r = Report()
    m, ns = _fig66_sizes(ctx.quick)
    cs = _c_values(m)
    L = math.log(m)
    c_ref = cs[0][1]
    # F = (r / r_o)^2 = (log m + c) / (log m + c_ref): the power scale of the directional alpha*
    L5 = math.log(500_000)
    F5 = [(L5 + c) / (L5 + math.log(L5)) for c in (-math.log(L5), -math.log(L5) ** 2, -2 * math.sqrt(L5))]
    L1 = math.log(100_000)
    F1e5 = (L1 - math.log(L1)) / (L1 + math.log(L1))
    for (name, _), thesis, ours in zip(cs[1:], FIG_6_6_F, F5):
        r.add(f"scale F for c(m) = {name} (m = 5e5)", thesis, round(ours, 5), holds=abs(ours - thesis) < 5e-5)
    r.notes.append(
        "The printed scale coefficients F = (r/r_o)^2 are (log m + c)/(log m + log log m): the reference "
        "r_o uses c(m) = log log m (so we use it for P_T^o throughout ch. 6). F for -log^2 log m and "
        f"-2 sqrt(log m) match at m = 5e5; the printed 0.64984 for -log log m is the value at m = 1e5 "
        f"({F1e5:.5f}); at m = 5e5 it is {F5[0]:.5f}.")
    rows = []
    for i, t in _fig66_tasks(ctx):
        c = cs[i][1]
        rows.append({**results[t], "c_name": cs[i][0], "F": (L + c) / (L + c_ref)})
    df = pd.DataFrame(rows)
    ctx.write_table("fig6.6", df)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for model in ("fading", "ideal"):
        for n in ns:
            d = df[(df.model == model) & (df.n == n)].sort_values("c")
            ax.plot(d.c, 100 * d.largest, "-o" if model == "fading" else "--s", ms=4, color=f"C{ns.index(n)}",
                    label=f"{model} n = {n}" if model == "fading" else f"ideal theta({n})")
    ax.set_xlabel("c(m)")
    ax.set_ylabel("connectivity (%) at F alpha*")
    ax.set_title(f"m = {m}; c(m) in {{-2 sqrt(log m), -log^2 log m, -log log m, log log m}}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ctx.save_figure(fig, "fig6.6")
    drops = {}
    for model in ("fading", "ideal"):
        for n in ns:
            d = df[(df.model == model) & (df.n == n)].sort_values("c")
            mono = bool(np.all(np.diff(d.largest.to_numpy()) >= -1e-3))
            drops[(model, n)] = float(d.largest.iloc[-1] - d.largest.iloc[0])
            r.add(f"{model} n={n}: connectivity falls as c(m) decreases", "yes",
                  " < ".join(f"{100 * v:.1f}" for v in d.largest), "%", holds=mono)
    fd = [drops[("fading", n)] for n in ns]
    r.add("drop (reference -> -2 sqrt(log m)) grows with n (fading)", "sharpening for higher n",
          ", ".join(f"{100 * v:.1f}" for v in fd), "pts", holds=bool(np.all(np.diff(fd) > 0)))
    return r
