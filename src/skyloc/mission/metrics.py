"""Statistics over missions: the error bound and its 95 % confidence interval (Sec. 7.5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = ["mean_ci95", "summarize_missions"]


def mean_ci95(values: Sequence[float], lower: float | None = None) -> tuple[float, tuple[float, float]]:
    """Mean and Student-t 95 % confidence interval of ``values`` (NaNs ignored).

    ``lower``: a bound the quantity cannot go below (0 for an error or a length); the interval is
    cut there. The true mean lies above the bound, so the cut interval covers it whenever the
    Student-t one does (the same >= 95 %); with few missions the t interval would otherwise reach
    below zero (docs/decisions/suite.md).
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), (float("nan"), float("nan"))
    m = float(v.mean())
    if v.size == 1:
        return m, (m, m)
    half = float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size))
    lo = m - half if lower is None else max(m - half, float(lower))
    return m, (lo, m + half)


def summarize_missions(results: Sequence, precision: float | None = None) -> dict:
    """Summary over missions: ``epsilon_L_bar = sum_i eps_L(M_i) / M`` with its CI, Sec. 7.5.

    Returns the JSON keys the CLI publishes: ``mission_worst_errors``, ``mean_worst_error``,
    ``ci95``, ``localized_fraction``, ``measurements`` (mean per mission),
    ``measurements_per_node``, ``nodes_per_mission``, ``not_localized`` (count per reason),
    ``nodes_not_localized``, ``all_localized``, ``precision``, ``all_within_precision`` (every node
    localized and within the precision in every mission).

    Parameters
    ----------
    results : sequence of MissionResult
        The missions of one campaign (:func:`skyloc.mission.campaign.run_campaign`).
    precision : float, optional
        The promised eps_L (m), to report whether every mission kept it.

    Returns
    -------
    dict
        The keys above; ``mean_worst_error`` is epsilon_L_bar and ``ci95`` its 95 % interval.

    Examples
    --------
    >>> from skyloc import Area, Drone, Radio, Scenario, plan_dir, simulate_dir
    >>> from skyloc.mission.campaign import run_campaign
    >>> sc = Scenario(Area(200, 150), Radio(r=150), Drone(h=15))
    >>> res = run_campaign(simulate_dir, plan_dir(sc, 0.6, 5.0), sc, n_nodes=30, missions=3, seed=0)
    >>> s = summarize_missions(res, precision=0.6)
    >>> s["missions"], s["localized_fraction"], s["all_within_precision"]
    (3, 1.0, True)
    """
    from ..reasons import count_reasons

    worst = [r.worst_error for r in results]
    mean, ci = mean_ci95(worst, lower=0.0)
    n_nodes = sum(len(r.nodes) for r in results)
    loc = sum(int(r.localized.sum()) for r in results)
    out = {
        "missions": len(results),
        "mission_worst_errors": worst,
        "mean_worst_error": mean,
        "ci95": list(ci),
        "localized_fraction": loc / n_nodes if n_nodes else 1.0,
        "measurements": float(np.mean([r.measurements for r in results])) if results else 0.0,
        "trilaterations_per_node": (float(np.mean(np.concatenate([r.trilaterations for r in results])))
                                    if n_nodes else 0.0),
        "measurements_per_node": (sum(r.measurements for r in results) / n_nodes) if n_nodes else 0.0,
        "nodes_per_mission": int(len(results[0].nodes)) if results else 0,
        "precision": precision,
    }
    reasons: dict[str, int] = {}
    for r in results:
        for name, cnt in count_reasons(r.reason).items():
            reasons[name] = reasons.get(name, 0) + cnt
    out["not_localized"] = reasons
    out["nodes_not_localized"] = n_nodes - loc
    out["all_localized"] = loc == n_nodes
    if precision is not None:
        # a lost node is a promise broken too: every node localized, each within the precision
        out["all_within_precision"] = bool(loc == n_nodes and all(np.isnan(w) or w <= precision for w in worst))
    return out
