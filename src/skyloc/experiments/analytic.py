"""Analytic figures of the thesis: OMNI's diamond angles and DIR's beta_min against theta.

The angle beta in OMNI's diamonds (Figs. 4.4, 4.5) and DIR's beta_min against the half beamwidth
theta (Figs. 7.10, 7.11).

Each figure puts a closed form beside a numerical computation and checks one against the other:
the closed forms below; the numerical side is :func:`skyloc.model.geometry.beta_min` (the three
angles of the lines P w_i, Fig. 2.9) evaluated on a dense grid of points, which knows nothing of
the formulas.

* OMNI (Sec. 4.3.2, Theorem 3): the nodes of the diamond Delta(V) (vertices C_V = V, D_V, A_V,
  B_V) are ranged from V_S = (x_S, y_V - sqrt3 x), V_N = (x_S, y_V + sqrt3 x) on scan S^i and
  V'' = (x_S - H, y_V) on S^{i-1}, x = x_V - x_S. At A_V = V - (2 I_w / sqrt3, 0) the line to V''
  is horizontal and those to V_S, V_N are symmetric, so the smallest angle is
  beta(A_V) = 2 arctan((x - 2 I_w / sqrt3) / (sqrt3 x)), which at the stripe's first vertex
  (A_V at d_min / 2 from S^i) is Eq. (4.3). At V itself beta = pi / 3 (Theorem 3).
* DIR (Theorem 7): a node measured by three sectors of different types (up+ at w1, hor+ at w2,
  dw+ at w3, Fig. 7.9) has beta_min >= pi/3 - 2 theta, attained at the polygon's leftmost point P'
  (Fig. 7.11's "alpha = 2 pi/6 - 2 theta").

The thesis prints the figures without their I_w, d_min or sector placement; ours are in
docs/decisions/reproduce.md (section "Analytic figures").
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from ..model.antennas import in_sector
from ..model.geometry import beta_min
from ..planning.omni import omni_beta_min, omni_d_max, omni_d_min
from .registry import Report, experiment

__all__ = ["omni_diamond_waypoints", "beta_at_a", "dir_sector_setup", "dir_polygon_beta", "FIG44"]

SQRT3 = math.sqrt(3.0)
#: Fig. 4.4's setting: V at 70 m from S^i (as printed); h, r, eps_L, I_w ours (V must lie in the
#: stripe [d_min/2, (d_max - 2 I_w)/2] of Sec. 4.3.2, which holds for I_w = 2 m, not for 5 or 10 m).
FIG44 = {"x_v": 70.0, "h": 15.0, "r": 150.0, "eps_l": 0.3, "i_w": 2.0, "eps_s": 0.10}
#: Figs. 7.10/7.11: theta = 10 deg as printed; the sector placement is a DIR design at h = 15 m,
#: r = 150 m, I_w = 5 m with d_min = (I_w / 2) / tan(theta) (Eq. 7.1).
FIG711 = {"theta_deg": 10.0, "h": 15.0, "r": 150.0, "i_w": 5.0}


def omni_diamond_waypoints(x_v: float, i_w: float, inter_scan: float) -> np.ndarray:
    """Ground waypoints V_S, V'', V_N of the diamond of vertex V = (x_v, 0), scan S^i at x = 0 (Theorem 3)."""
    return np.array([[0.0, -SQRT3 * x_v], [-inter_scan, 0.0], [0.0, SQRT3 * x_v]])


def beta_at_a(x_v: ArrayLike, i_w: float) -> np.ndarray:
    """The smallest angle of Delta(V): beta(A_V) = 2 arctan((x_V - 2 I_w/sqrt3) / (sqrt3 x_V)) (rad).

    Sec. 4.3.2 (Eq. 4.3 when A_V is at d_min/2 from the scan).
    """
    x = np.asarray(x_v, float)
    return 2.0 * np.arctan((x - 2.0 * i_w / SQRT3) / (SQRT3 * x))


def _diamond_grid(x_v: float, i_w: float, k: int):
    """Points of Delta(V) for V = (x_v, 0): a k x k grid in the diamond's (u, v) parameters, corners included."""
    u, v = np.meshgrid(np.linspace(0.0, 1.0, k), np.linspace(0.0, 1.0, k))
    c = np.array([x_v, 0.0])
    d = c + np.array([-i_w / SQRT3, -i_w])
    b = c + np.array([-i_w / SQRT3, i_w])
    # P = A + u (D - A) + v (B - A), A = C - (2 I_w / sqrt3, 0): a parallelogram = the diamond
    a = c - np.array([2 * i_w / SQRT3, 0.0])
    pts = a + u.ravel()[:, None] * (d - a) + v.ravel()[:, None] * (b - a)
    return pts, u, v


def _omni_setting():
    s = FIG44
    d_min = omni_d_min(s["eps_l"], s["h"], s["i_w"], s["eps_s"])
    d_max = omni_d_max(s["r"], s["h"])
    return d_min, d_max, (d_max - d_min - 2 * s["i_w"]) / 2.0


@experiment("fig4.4", "OMNI: the angle beta(P) in a diamond Delta(V), V at 70 m from the scan",
            decisions="docs/decisions/reproduce.md#7-analytic-figures-figs-44-45-710-711")
def fig4_4(ctx, results) -> Report:
    s = FIG44
    d_min, d_max, H = _omni_setting()
    k = 81 if ctx.quick else 241
    pts, u, v = _diamond_grid(s["x_v"], s["i_w"], k)
    w = omni_diamond_waypoints(s["x_v"], s["i_w"], H)
    beta = np.degrees(beta_min(pts, np.broadcast_to(w, (len(pts), 3, 2))))
    ctx.write_table("fig4.4", pd.DataFrame({"x": pts[:, 0], "y": pts[:, 1], "beta_deg": beta}))
    fig, ax = plt.subplots(figsize=(5.5, 6))
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=beta, s=4, cmap="viridis", marker="s")
    fig.colorbar(sc, ax=ax, label="beta(P) (deg)")
    a = np.array([s["x_v"] - 2 * s["i_w"] / SQRT3, 0.0])
    ax.plot(*a, "r^", label="A_V")
    ax.plot(s["x_v"], 0.0, "k^", label="V = C_V")
    ax.set(xlabel="x from the scan S^i (m)", ylabel="y (m)", aspect="equal",
           title=f"beta(P) in Delta(V), x_V = {s['x_v']:g} m, I_w = {s['i_w']:g} m, H = {H:.1f} m")
    ax.legend(fontsize=8)
    ctx.save_figure(fig, "fig4.4")

    r = Report()
    i = int(np.argmin(beta))
    closed = math.degrees(float(beta_at_a(s["x_v"], s["i_w"])))
    r.add("min over the diamond of beta(P), numerical, equals the closed form beta(A_V)", "beta(A_V) is the minimum",
          round(float(beta[i]), 6), "deg", holds=abs(float(beta[i]) - closed) < 1e-9,
          note=f"closed form {closed:.6f} deg; {k}x{k} grid, corners included")
    at_a = bool(np.hypot(*(pts[i] - a)) < 1e-9)
    r.add("the minimum is at the vertex A_V (Fig. 4.4)", "yes", "yes" if at_a else f"at {pts[i].round(3)}",
          holds=at_a)
    bv = math.degrees(float(beta_min(np.array([s["x_v"], 0.0]), w)))
    r.add("beta(V) = pi/3 (Theorem 3)", 60.0, round(bv, 9), "deg", holds=abs(bv - 60.0) < 1e-9)
    r.notes.append(f"Setting: h = {s['h']:g} m, r = {s['r']:g} m, eps_L = {s['eps_l']:g} m, I_w = {s['i_w']:g} m "
                   f"(d_min = {d_min:.2f} m, Table 4.1; H = {H:.2f} m); V at {s['x_v']:g} m from S^i as printed. "
                   "The thesis gives neither I_w nor H for Fig. 4.4 (docs/decisions/reproduce.md).")
    return r


@experiment("fig4.5", "OMNI: beta(A_V) = min over Delta(V) of beta(P), versus x_V",
            decisions="docs/decisions/reproduce.md#7-analytic-figures-figs-44-45-710-711")
def fig4_5(ctx, results) -> Report:
    s = FIG44
    d_max = omni_d_max(s["r"], s["h"])
    k = 31 if ctx.quick else 81
    rows = []
    for i_w in (2.0, 5.0, 10.0):
        d_min = omni_d_min(s["eps_l"], s["h"], i_w, s["eps_s"])
        H = (d_max - d_min - 2 * i_w) / 2.0
        # V from the stripe's first vertex (A_V at d_min/2) to its far edge (d_max - 2 I_w)/2
        xs = np.linspace(d_min / 2 + 2 * i_w / SQRT3, (d_max - 2 * i_w) / 2, 12 if ctx.quick else 40)
        for x in xs:
            pts, *_ = _diamond_grid(float(x), i_w, k)
            b = beta_min(pts, np.broadcast_to(omni_diamond_waypoints(float(x), i_w, H), (len(pts), 3, 2)))
            rows.append({"i_w": i_w, "d_min": d_min, "x_v": float(x),
                         "beta_a_closed_deg": math.degrees(float(beta_at_a(x, i_w))),
                         "beta_min_numeric_deg": math.degrees(float(b.min()))})
    df = pd.DataFrame(rows)
    ctx.write_table("fig4.5", df)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for i_w, g in df.groupby("i_w"):
        line, = ax.plot(g.x_v, g.beta_a_closed_deg, "-", label=f"I_w = {i_w:g} m, closed form")
        ax.plot(g.x_v, g.beta_min_numeric_deg, "o", ms=3, color=line.get_color(), mfc="none",
                label=f"I_w = {i_w:g} m, min over the diamond (grid)")
    ax.axhline(60, color="k", lw=0.6, ls=":")
    ax.set(xlabel="x_V: distance of V from the scan S^i (m)", ylabel="beta(A_V) (deg)",
           title=f"h = {s['h']:g} m, r = {s['r']:g} m, eps_L = {s['eps_l']:g} m")
    ax.legend(fontsize=7)
    ctx.save_figure(fig, "fig4.5")

    r = Report()
    gap = float((df.beta_a_closed_deg - df.beta_min_numeric_deg).abs().max())
    r.add("closed form beta(A_V) vs numerical minimum over each diamond (max gap)", 0, float(f"{gap:.3g}"), "deg",
          holds=gap < 1e-9, note=f"{len(df)} diamonds, {k}x{k} points each")
    inc = bool(all(np.all(np.diff(g.sort_values("x_v").beta_min_numeric_deg) > 0) for _, g in df.groupby("i_w")))
    r.add("beta(A_V) increases with x_V (Fig. 4.5)", "yes", "yes" if inc else "no", holds=inc)
    eq43 = max(abs(math.degrees(float(beta_at_a(d_min / 2 + 2 * i_w / SQRT3, i_w)))
                   - math.degrees(float(omni_beta_min(d_min, i_w)))) for i_w, d_min in
               df.groupby("i_w").d_min.first().items())
    r.add("at the stripe's first vertex beta(A_V) = beta_min of Eq. (4.3) (max gap)", 0, float(f"{eq43:.3g}"), "deg",
          holds=eq43 < 1e-9)
    r.add("beta(A_V) stays below pi/3", "< 60", round(float(df.beta_min_numeric_deg.max()), 4), "deg",
          holds=bool(df.beta_min_numeric_deg.max() < 60))
    return r


def dir_sector_setup(theta: float, h: float = FIG711["h"], r: float = FIG711["r"], i_w: float = FIG711["i_w"]
                     ) -> tuple[np.ndarray, np.ndarray, float]:
    """Three sectors of different types measuring one area (Fig. 7.9): up+ at w1, hor+ at w2, dw+ at w3.

    d_min = (I_w/2) / tan(theta) (Eq. 7.1 solved for d_min), H = (d_max - d_min - 2 I_w)/2 (Sec. 7.3.1);
    w1, w3 on scan S (x = 0) placed so that the up+ and dw+ axes cross at the middle of the stripe
    Z (x = d_min/2 + H/2); w2 on the previous scan (x = -H) with its hor+ axis through that point.
    Returns ``(waypoints (3, 2), orientations (3,), d_max)``.
    """
    d_max = math.sqrt(r * r - h * h)
    d_min = (i_w / 2) / math.tan(theta)
    H = (d_max - d_min - 2 * i_w) / 2
    xc = d_min / 2 + H / 2
    w = np.array([[0.0, -SQRT3 * xc], [-H, 0.0], [0.0, SQRT3 * xc]])
    return w, np.array([math.pi / 3, 0.0, -math.pi / 3]), d_max


def dir_polygon_beta(theta: float, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """beta_min (radians) on a k x k grid of the polygon of :func:`dir_sector_setup`'s sectors.

    The polygon is measured by the three sectors; returns beta_min, the points, the leftmost point
    P' and beta there.
    """
    w, psi, d_max = dir_sector_setup(theta)
    xs = np.linspace(0.0, d_max, k)
    ys = np.linspace(-d_max / 2, d_max / 2, k)
    X, Y = np.meshgrid(xs, ys)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    inside = np.all([in_sector(w[i], pts, psi[i], theta, d_max) for i in range(3)], axis=0)
    pts = pts[inside]
    b = beta_min(pts, np.broadcast_to(w, (len(pts), 3, 2)))
    p_left = np.array([w[2, 1] * math.tan(math.pi / 6 - theta), 0.0])  # edges of up+ and dw+ meet on y = 0
    return pts, b, p_left, float(beta_min(p_left, w))


@experiment("fig7.10", "DIR: beta_min versus the half beamwidth theta (Theorem 7)",
            decisions="docs/decisions/reproduce.md#7-analytic-figures-figs-44-45-710-711")
def fig7_10(ctx, results) -> Report:
    thetas = np.radians(np.linspace(2.0, 28.0, 10 if ctx.quick else 27))
    k = 121 if ctx.quick else 401
    rows = []
    for th in thetas:
        pts, b, p_left, b_left = dir_polygon_beta(float(th), k)
        rows.append({"theta_deg": math.degrees(th), "bound_deg": math.degrees(math.pi / 3 - 2 * th),
                     "min_grid_deg": math.degrees(float(b.min())), "beta_at_p_left_deg": math.degrees(b_left),
                     "points": len(pts)})
    df = pd.DataFrame(rows)
    ctx.write_table("fig7.10", df)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    ax.plot(df.theta_deg, df.bound_deg, "-", label="pi/3 - 2 theta (Theorem 7)")
    ax.plot(df.theta_deg, df.min_grid_deg, "o", mfc="none", label="min over the polygon (grid)")
    ax.plot(df.theta_deg, df.beta_at_p_left_deg, "x", label="beta at the leftmost point P'")
    ax.set(xlabel="theta (deg)", ylabel="beta_min (deg)", title="Three sectors up+, hor+, dw+ (Fig. 7.9)")
    ax.legend(fontsize=8)
    ctx.save_figure(fig, "fig7.10")
    r = Report()
    above = float((df.min_grid_deg - df.bound_deg).min())
    r.add("min over the polygon >= pi/3 - 2 theta, every theta", ">= 0", float(f"{above:.3g}"), "deg",
          holds=above >= -1e-9, note=f"{len(df)} values of theta, {k}x{k} grid")
    tight = float((df.beta_at_p_left_deg - df.bound_deg).abs().max())
    r.add("the bound is attained at P' (|beta(P') - (pi/3 - 2 theta)|, max)", 0, float(f"{tight:.3g}"), "deg",
          holds=tight < 1e-9)
    gap = float((df.min_grid_deg - df.bound_deg).max())
    r.add("grid minimum minus the bound (max over theta: resolution)", None, round(gap, 4), "deg")
    return r


@experiment("fig7.11", "DIR: heat map of the minimum angle over the polygon of three sectors, theta = 10 deg",
            decisions="docs/decisions/reproduce.md#7-analytic-figures-figs-44-45-710-711")
def fig7_11(ctx, results) -> Report:
    th = math.radians(FIG711["theta_deg"])
    pts, b, p_left, b_left = dir_polygon_beta(th, 161 if ctx.quick else 481)
    w, psi, d_max = dir_sector_setup(th)
    bd = np.degrees(b)
    ctx.write_table("fig7.11", pd.DataFrame({"x": pts[:, 0], "y": pts[:, 1], "beta_min_deg": bd}))
    fig, ax = plt.subplots(figsize=(6.5, 5))
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=bd, s=2, cmap="gray", vmin=40, vmax=60)
    fig.colorbar(sc, ax=ax, label="beta_min (deg)")
    ax.plot(w[:, 0], w[:, 1], "r^")
    for name, p in zip(("w1 (up+)", "w2 (hor+)", "w3 (dw+)"), w):
        ax.annotate(name, p, fontsize=8)
    ax.plot(*p_left, "bo", label=f"P' (beta = {math.degrees(b_left):.2f} deg)")
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="theta = 10 deg: minimum angle in the polygon")
    ax.legend(fontsize=8)
    ctx.save_figure(fig, "fig7.11")
    r = Report()
    r.add("smallest minimum angle in the polygon (grid)", "> 40", round(float(bd.min()), 4), "deg",
          holds=bool(bd.min() >= 40 - 1e-9), note=f"{len(pts)} points")
    r.add("beta at the leftmost point P' (alpha = 2 pi/6 - 2 theta)", 40.0, round(math.degrees(b_left), 9), "deg",
          holds=abs(math.degrees(b_left) - 40.0) < 1e-9)
    j = int(np.argmin(bd))
    near = float(np.hypot(*(pts[j] - p_left)))
    r.add("the grid's worst point is near P' (distance)", "the leftmost point", round(near, 2), "m",
          holds=None, note=f"P' = ({p_left[0]:.2f}, {p_left[1]:.2f}) m")
    d_min = (FIG711["i_w"] / 2) / math.tan(th)
    r.notes.append(f"Sector placement (ours, the thesis draws it without numbers): h = {FIG711['h']:g} m, r = "
                   f"{FIG711['r']:g} m, I_w = {FIG711['i_w']:g} m, d_min = (I_w/2)/tan(theta) = {d_min:.2f} m; "
                   f"w1 = ({w[0, 0]:.1f}, {w[0, 1]:.1f}), w2 = ({w[1, 0]:.1f}, {w[1, 1]:.1f}), "
                   f"w3 = ({w[2, 0]:.1f}, {w[2, 1]:.1f}) m, sector radius d_max = {d_max:.2f} m.")
    return r
