"""Field-like range logs for the campaigns of issue 24: raised antennas, drone errors, optimizing liars.

The protocol simulators (:mod:`skyloc.localize.simlog`) fly ground nodes. A field log differs:
a sensor's antenna sits on a stake (height a in [0, a_max]), the drone is anywhere within gamma_d
(horizontally) and gamma_h (vertically) of the position it logs, and a compromised node lies.
This module draws such logs *exactly inside* a stated model (Sec. 3.2 plus the antenna height),
so that a certified bound that fails on them is a bug, and counts what the localizer printed:

* :func:`honest_arrays` -- every waypoint within range of each node logs one range; the drone's
  offset, the vertical error and the instrumental noise are drawn uniformly within the model, or
  (a share ``extreme`` of the rows) on its boundary, where a wrong bound breaks first;
* :func:`liar_arrays` -- the optimizing adversary of :mod:`skyloc.secure.optimizer` chooses the
  replies of each liar against the verifier of ch. 5 (one LocalizerBee flight, the field threat
  model of :mod:`skyloc.secure.threat`);
* :func:`bound_report`, :func:`secure_report` -- nodes printed outside their bound.

``benchmarks/bench_localize_field.py`` runs both campaigns; ``tests/test_localize_field.py`` runs
reduced ones and a hypothesis property over antenna heights and drone errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..seeding import SeedLike, as_generator
from .rangelog import RECORD_DTYPE

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..planning.plan import Plan
    from ..secure.threat import ThreatModel

__all__ = ["FieldWorld", "bound_report", "honest_arrays", "lawnmower", "liar_arrays", "records", "secure_report"]


@dataclass(frozen=True)
class FieldWorld:
    """The world a field log is drawn from (every error within these bounds).

    eps_s : instrumental slant precision (m); gamma_d, gamma_h : the drone's horizontal and
    vertical position error bounds (m); node_height_max : antennas anywhere in [0, a_max] (m);
    h : logged flight altitude (m); r : communication range (3-D slant, m).
    """

    eps_s: float = 0.10
    gamma_d: float = 1.0
    gamma_h: float = 1.0
    node_height_max: float = 2.0
    h: float = 15.0
    r: float = 60.0


def lawnmower(qx: float, qy: float, spacing: float, step: float) -> np.ndarray:
    """Waypoints of a back-and-forth flight over [0, qx] x [0, qy]: scans ``spacing`` apart, one every ``step``."""
    ys = np.arange(0.0, qy + 1e-9, spacing)
    xs = np.arange(0.0, qx + 1e-9, step)
    rows = [np.column_stack([xs if i % 2 == 0 else xs[::-1], np.full(len(xs), y)]) for i, y in enumerate(ys)]
    return np.concatenate(rows)


def _disc(rng, n, radius, extreme):
    """Draw n offsets uniform in the disc of ``radius`` (per row), or on its circle where ``extreme``."""
    rad = np.where(extreme, radius, radius * np.sqrt(rng.random(n)))
    th = rng.uniform(0.0, 2.0 * math.pi, n)
    return np.column_stack([rad * np.cos(th), rad * np.sin(th)])


def _sym(rng, n, bound, extreme):
    """Draw n values uniform in [-bound, bound] (per row), or +-bound where ``extreme``."""
    return np.where(extreme, bound * rng.choice([-1.0, 1.0], n), rng.uniform(-1.0, 1.0, n) * bound)


def honest_arrays(waypoints: ArrayLike, nodes: ArrayLike, world: FieldWorld, seed: SeedLike = 0, extreme: float = 0.5,
                  per_row_gamma: tuple[float, float] | None = None, heights: ArrayLike | None = None,
                  orientation: bool = False) -> dict:
    """The range log of honest nodes in ``world`` (arrays for :func:`~skyloc.localize.rangelog.write_range_log`).

    Every waypoint whose true slant to a node is within ``world.r`` logs one range. The drone really
    is at the logged waypoint plus an offset within gamma_d and a vertical error within gamma_h; the
    node's antenna at its height (``heights``, default uniform in [0, a_max]); the range is the true
    3-D distance plus noise within eps_s. A share ``extreme`` of the rows takes every error at the
    model's boundary. With ``per_row_gamma = (lo, hi)`` each row has its own gamma_d, gamma_h uniform
    in [lo, hi], its errors are drawn within them and the log carries them (columns gamma_d, gamma_h).
    With ``orientation`` each row also logs the DIR register (Tab. 7.1) whose sector, seen from the
    actual drone, holds the node: the orientation d with |azimuth - d pi/3| <= pi/6.

    Returns the writer's arrays plus ``truth`` {node name: (x, y)}, ``heights`` and ``below_altitude``
    (rows whose range is shorter than the logged altitude: bad rows for the former reader).
    """
    rng = as_generator(seed)
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(nodes, float).reshape(-1, 2)
    a = rng.uniform(0.0, world.node_height_max, len(p)) if heights is None else np.asarray(heights, float)
    g = np.hypot(w[None, :, 0] - p[:, None, 0], w[None, :, 1] - p[:, None, 1])
    near = np.hypot(g, world.h) <= world.r + world.gamma_d + world.gamma_h
    ni, wi = np.nonzero(near)
    m = len(ni)
    ext = rng.random(m) < extreme
    if per_row_gamma is None:
        gd, gh = np.full(m, world.gamma_d), np.full(m, world.gamma_h)
    else:
        gd, gh = rng.uniform(*per_row_gamma, m), rng.uniform(*per_row_gamma, m)
    wt = w[wi] + _disc(rng, m, gd, ext)
    zt = world.h + _sym(rng, m, gh, ext)
    slant = np.sqrt(np.sum((wt - p[ni]) ** 2, 1) + (zt - a[ni]) ** 2)
    s = np.maximum(slant + _sym(rng, m, np.full(m, world.eps_s), ext), 0.0)
    keep = slant <= world.r
    azim = np.arctan2(p[ni, 1] - wt[:, 1], p[ni, 0] - wt[:, 0])
    reg = np.mod(np.rint(azim / (math.pi / 3)), 6).astype(np.int64)
    ni, wi, s, gd, gh, reg = ni[keep], wi[keep], s[keep], gd[keep], gh[keep], reg[keep]
    names = np.array([f"n{i}" for i in range(len(p))], object)
    out = {"time": np.arange(len(s), dtype=float), "node": names[ni], "x": w[wi, 0], "y": w[wi, 1],
           "z": np.full(len(s), world.h), "range_": s,
           "truth": {f"n{i}": (float(x), float(y)) for i, (x, y) in enumerate(p)}, "heights": a,
           "below_altitude": int((s < world.h).sum())}
    if per_row_gamma is not None:
        out["gamma_d"], out["gamma_h"] = gd, gh
    if orientation:
        out["orientation"] = reg
    return out


def liar_arrays(plan: Plan, liars: int, honest: int = 0, seed: SeedLike = 0, model: ThreatModel | None = None
                ) -> dict:
    """The range log of a LocalizerBee flight with ``liars`` optimizing liars (and ``honest`` honest nodes).

    The world and the adversary are those of :func:`skyloc.secure.attack.simulate_attacks` under
    ``model`` (default the field threat model): each liar stands at z_max and replies what the
    optimizing adversary (:mod:`skyloc.secure.optimizer`) finds best against the verifier of ch. 5
    (enlarging, shortening by at most eps_s + delta_r, suppressing exchanges). Rows are logged at the
    planned waypoints and altitude (what the drone believes). Returns the writer's arrays plus
    ``truth`` and ``liar`` {node name: bool}.
    """
    from ..secure import attack
    from ..secure.threat import FIELD

    model = FIELD if model is None else model
    c = attack._campaign(plan, None, None, None, True, model, None)
    rng = as_generator(seed)
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("node", "x", "y", "range_")}
    truth, liar = {}, {}
    for kind, n, tag in (("optimizing", liars, "liar"), ("none", honest, "honest")):
        if n <= 0:
            continue
        p, claim, fake = attack.draw_victims(c, kind, n, rng)
        b = attack.observe(c, p, rng, z=np.full(n, model.node_height_max) if kind != "none" else None)
        replies, drop = attack.strategy_replies(c, kind, b, claim, fake, rng)
        use = b.mask & ~drop
        i, j = np.nonzero(use)
        cols["node"].append(np.array([f"{tag}{t}" for t in i], object))
        cols["x"].append(b.w[i, j, 0])
        cols["y"].append(b.w[i, j, 1])
        cols["range_"].append(replies[i, j])
        for t in range(n):
            truth[f"{tag}{t}"] = (float(p[t, 0]), float(p[t, 1]))
            liar[f"{tag}{t}"] = kind != "none"
    out: dict[str, Any] = {k: np.concatenate(v) for k, v in cols.items()}
    m = len(out["range_"])
    out.update({"time": np.arange(m, dtype=float), "z": np.full(m, float(plan.altitude)), "truth": truth,
                "liar": liar})
    return out


def records(arrays: dict) -> tuple[np.ndarray, list[str]]:
    """The :data:`~skyloc.localize.rangelog.RECORD_DTYPE` records and node names of ``arrays`` (no file)."""
    names, ids = np.unique(np.asarray(arrays["node"], str), return_inverse=True)
    m = len(ids)
    rec = np.zeros(m, RECORD_DTYPE)
    rec["line"] = np.arange(2, m + 2)
    rec["node"] = ids
    rec["time"], rec["x"], rec["y"], rec["z"], rec["range"] = (arrays[k] for k in ("time", "x", "y", "z", "range_"))
    rec["orientation"] = arrays.get("orientation", -1)
    rec["quality"] = np.nan
    rec["gamma_d"] = arrays.get("gamma_d", np.nan)
    rec["gamma_h"] = arrays.get("gamma_h", np.nan)
    return rec, [str(v) for v in names]


def _error(d: dict, truth: dict) -> float:
    tx, ty = truth[d["node"]]
    return math.hypot(d["x"] - tx, d["y"] - ty)


def bound_report(nodes: list[dict], truth: dict) -> dict:
    """How many localized nodes lie outside their certified bound (must be 0), with the worst excess."""
    loc = [d for d in nodes if d["x"] is not None]
    excess = [_error(d, truth) - d["bound_m"] for d in loc]
    return {"nodes": len(nodes), "localized": len(loc), "outside_bound": sum(e > 1e-9 for e in excess),
            "worst_excess_m": max(excess, default=None),
            "worst_error_m": max((_error(d, truth) for d in loc), default=None),
            "median_bound_m": float(np.median([d["bound_m"] for d in loc])) if loc else None}


def secure_report(nodes: list[dict], truth: dict, liar: dict) -> dict:
    """Accepted nodes of ``localize --secure`` printed outside their secure bound (must be 0).

    ``least_squares_outside_secure_bound`` counts the same with the least-squares point (what was
    printed before issue 24).
    """
    acc = [d for d in nodes if d.get("secure", {}).get("accepted")]
    out = {"accepted": len(acc), "accepted_liars": sum(liar[d["node"]] for d in acc)}
    printed = [_error(d, truth) - d["secure"]["bound_m"] for d in acc]
    ls = [math.hypot(d["least_squares"]["x"] - truth[d["node"]][0], d["least_squares"]["y"] - truth[d["node"]][1])
          - d["secure"]["bound_m"] for d in acc if "least_squares" in d]
    out.update({"printed_outside_secure_bound": sum(e > 1e-9 for e in printed),
                "liars_printed_outside_secure_bound": sum(e > 1e-9 for e, d in zip(printed, acc) if liar[d["node"]]),
                "least_squares_outside_secure_bound": sum(e > 1e-9 for e in ls),
                "worst_printed_excess_m": max(printed, default=None),
                "worst_least_squares_excess_m": max(ls, default=None)})
    return out
