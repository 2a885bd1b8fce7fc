"""The mission viewer: one self-contained HTML page of a plan and, optionally, a mission's outcome.

:func:`write_mission_html` writes a page with everything inline (no script, style, font or tile
from the network): the area Q (or the field polygon when ``plan.params`` holds one), the path
with its direction and start, the waypoints (hover: index, scan, number, hold time), the nodes,
the estimates with their certified error circles, the nodes without a position with their
reason, and a summary panel (algorithm, guarantee, path length, flight time when known,
localized fraction, worst error, worst bound). The page is a small hand-written canvas program
(``viewer_assets/``): drawing 1e5 points and circles on a 2D canvas takes tens of milliseconds,
hover uses a uniform grid, so it stays responsive for 1e4 waypoints and 1e5 nodes without a
library (docs/decisions/localize.md, Sec. 5). After every draw the page exposes what it drew as
``data-*`` attributes of ``<body>`` (``waypoints``, ``nodes``, ``estimates``, ``circles``,
``not-localized``, ``render-ms``, ``ready``): the browser test reads them.

The results a page shows come from a simulation (:func:`mission_results_payload` of a
:class:`~skyloc.mission.result.MissionResult`, the ``SIM.json`` format read by
:func:`read_results`) or from ``skyloc localize -o positions.csv`` (:func:`read_positions`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ._io import atomic_write_text
from .exceptions import InputFileError
from .reasons import Reason

if TYPE_CHECKING:
    from .planning.plan import Plan

__all__ = ["RESULTS_FORMAT", "mission_results_payload", "payload_to_view", "read_positions", "read_results",
           "read_truth_nodes", "write_mission_html", "write_result_html"]

#: ``format`` of the SIM.json results document.
RESULTS_FORMAT = "skyloc-mission-results"

#: Plan parameters that may hold a field polygon [[x, y], ...] in local metres.
_POLYGON_KEYS = ("field_polygon", "polygon", "field")


def _asset(name: str) -> str:
    return resources.files("skyloc.viewer_assets").joinpath(name).read_text(encoding="utf-8")


def _flat(a, digits: int = 3) -> list | None:
    """(n, 2) or (n,) array -> flat list rounded to mm, None for NaN (JSON has no NaN)."""
    if a is None:
        return None
    v = np.asarray(a, float).ravel()
    out = np.round(v, digits).tolist()
    return [x if math.isfinite(x) else None for x in out]


def _ring(v) -> list | None:
    try:
        p = np.asarray(v, float).reshape(-1, 2)
    except (TypeError, ValueError):
        return None
    return p.round(3).tolist() if len(p) >= 3 and np.isfinite(p).all() else None


def _polygon(plan) -> list | None:
    """Rings [exterior, holes...] of the field in local metres, or None.

    From ``params["field"]`` of a field plan (:meth:`skyloc.field.areas.Field.to_dict`:
    ``exterior``, ``holes``) or a plain [[x, y], ...].
    """
    for k in _POLYGON_KEYS:
        v = plan.params.get(k) if hasattr(plan.params, "get") else None
        if v is None:
            continue
        if hasattr(v, "get") and "exterior" in v:
            rings = [_ring(v["exterior"])] + [_ring(h) for h in (v.get("holes") or [])]
        else:
            rings = [_ring(v)]
        if rings[0] is not None:
            return [r for r in rings if r is not None]
    return None


def _summary_rows(plan, nodes, estimates, bounds, reasons, summary: dict | None) -> list[list[str]]:
    g = plan.guarantee
    rows = [["algorithm", plan.algorithm]]
    if g.precision is not None:
        rows.append(["guarantee", f"eps_L = {g.precision:g} m" + (f" ({g.basis})" if g.basis else "")])
    else:
        rows.append(["guarantee", "none"])
    if g.d_min is not None:
        rows.append(["d_min", f"{g.d_min:.2f} m"])
    rows.append(["path length", f"{plan.length / 1000:.3f} km"])
    rows.append(["waypoints", f"{plan.n_waypoints}"])
    s = dict(summary or {})
    ft = s.pop("flight_time_s", None)
    speed = plan.params.get("speed") if hasattr(plan.params, "get") else None
    if ft is None and hasattr(plan.params, "get"):
        ft = plan.params.get("flight_time_s")
    if ft is None and speed:
        ft = plan.length / float(speed)
    rows.append(["flight time", f"{ft / 60:.1f} min" if ft is not None else "unknown (no speed in the plan)"])
    n = len(reasons) if reasons is not None else (len(estimates) if estimates is not None else
                                                  (len(nodes) if nodes is not None else 0))
    if n:
        loc = (np.array([r == Reason.LOCALIZED.label for r in reasons]) if reasons is not None
               else np.isfinite(np.asarray(estimates, float)).all(1))
        rows.append(["nodes", f"{n}"])
        rows.append(["localized", f"{loc.sum()} ({loc.mean():.1%})"])
        if nodes is not None and estimates is not None:
            err = np.hypot(*(np.asarray(estimates, float) - np.asarray(nodes, float)).T)
            err = err[np.isfinite(err)]
            rows.append(["worst error", f"{err.max():.3f} m" if err.size else "n/a"])
        if bounds is not None:
            b = np.asarray(bounds, float)
            b = b[np.isfinite(b)]
            rows.append(["worst error bound", f"{b.max():.3f} m" if b.size else "n/a"])
    for k, v in s.items():
        rows.append([str(k), f"{v:.4g}" if isinstance(v, float) else str(v)])
    return rows


def write_mission_html(path: str | os.PathLike, plan: Plan, nodes: np.ndarray | Sequence | None = None,
                       estimates: np.ndarray | Sequence | None = None, bounds: np.ndarray | Sequence | None = None,
                       reasons: Sequence | None = None, summary: dict | None = None, ids: Sequence | None = None,
                       title: str | None = None, hold: ArrayLike | None = None) -> Path:
    """Write the mission page (self-contained HTML), atomically.

    The page needs no network: the script, the styles and the data are inlined.

    Parameters
    ----------
    path : str or PathLike
        The .html file.
    plan : Plan
        The plan drawn (:class:`~skyloc.planning.plan.Plan`): path, waypoints, field or area.
    nodes : array_like, shape (n, 2), optional
        True node positions, or None (a real flight: unknown).
    estimates : array_like, shape (n, 2), optional
        Estimated positions, NaN where not localized.
    bounds : array_like, shape (n,), optional
        Certified error bounds (m), NaN where none; drawn as circles around the estimates.
    reasons : sequence, optional
        Labels (or :class:`~skyloc.reasons.Reason` codes) of each node's outcome.
    summary : dict, optional
        Extra key -> value rows of the panel (``flight_time_s`` is shown as the flight time).
    ids : sequence, optional
        Node ids shown on hover.
    title : str, optional
        Page title (default: the algorithm and the path length).
    hold : float or array_like, optional
        Hold time per waypoint (s), scalar or (m,); default ``plan.params["hold_s"]`` if any.

    Returns
    -------
    Path
        The page written (atomically).

    Raises
    ------
    InputFileError
        Per-node arrays of different lengths.
    OutputError
        The page cannot be written.

    Examples
    --------
    >>> import os, tempfile
    >>> from skyloc import Area, Drone, Radio, Scenario, get_planner
    >>> plan = get_planner("omni").make_plan(Scenario(Area(200, 150), Radio(r=150), Drone(h=15)),
    ...                                      precision=0.6, i_w=5.0)
    >>> page = write_mission_html(os.path.join(tempfile.mkdtemp(), "mission.html"), plan,
    ...                           nodes=[[50.0, 40.0]], estimates=[[50.1, 39.9]], bounds=[0.3], reasons=[0])
    >>> page.name, page.read_text().startswith("<!DOCTYPE html>")
    ('mission.html', True)
    """
    m = plan.n_waypoints
    if reasons is not None:
        reasons = [Reason.label_of(int(r)) if isinstance(r, (int, np.integer)) else str(r) for r in reasons]
    n_sets = [len(x) for x in (nodes, estimates, bounds, reasons, ids) if x is not None]
    if n_sets and len(set(n_sets)) > 1:
        raise InputFileError(f"The viewer got per-node data of different lengths {sorted(set(n_sets))}; "
                             "give nodes, estimates, bounds and reasons for the same nodes.")
    if hold is None and hasattr(plan.params, "get"):
        hold = plan.params.get("hold_s")
    if hold is not None and not np.isscalar(hold):
        hold = _flat(hold, 2)
    title = title or f"{plan.algorithm.upper()} mission: {plan.length / 1000:.2f} km, {m} waypoints"
    area = plan.params.get("area") if hasattr(plan.params, "get") else None
    data = {
        "title": title,
        "area": [float(area[0]), float(area[1])] if area is not None and len(area) == 2 else None,
        "polygon": _polygon(plan),
        "polyline": _flat(plan.polyline),
        "waypoints": _flat(plan.waypoints),
        "scan": np.asarray(plan.scan).tolist(),
        "number": np.asarray(plan.number).tolist(),
        "hold": hold,
        "nodes": _flat(nodes),
        "estimates": _flat(estimates),
        "bound": _flat(bounds, 4),
        "reason": reasons,
        "ids": [str(i) for i in ids] if ids is not None else None,
        "summary_rows": _summary_rows(plan, nodes, estimates, bounds, reasons, summary),
    }
    blob = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    page = (_asset("viewer.html").replace("__TITLE__", _html_escape(title)).replace("__CSS__", _asset("viewer.css"))
            .replace("__JS__", _asset("viewer.js")).replace("__DATA__", blob))
    return atomic_write_text(path, page)


def _html_escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def mission_results_payload(result) -> dict[str, Any]:
    """The SIM.json results of one simulated mission (what ``skyloc view --results`` reads).

    Keys: ``format`` (:data:`RESULTS_FORMAT`), ``version`` 1, ``nodes`` [[x, y]] true positions,
    ``estimates`` [[x, y] or null], ``bound_m`` [m or null] (the protocol's Eq. (3.9) bound of the
    final geometry where it reports one, ``result.extra["bound"]``), ``reason`` [label],
    ``reason_code`` [int], ``localized`` [bool], ``measurements``, ``localized_fraction``,
    ``worst_error_m``.
    """
    est = np.asarray(result.estimates, float)
    bound = result.extra.get("bound") if hasattr(result, "extra") else None
    b = None
    if bound is not None:
        b = np.asarray(bound, float).reshape(-1)
        b = np.where(np.asarray(result.localized, bool), b, np.nan)
    worst = result.worst_error
    return {
        "format": RESULTS_FORMAT, "version": 1,
        "nodes": np.round(np.asarray(result.nodes, float), 6).tolist(),
        "estimates": [None if not np.isfinite(p).all() else [round(float(p[0]), 6), round(float(p[1]), 6)]
                      for p in est],
        "bound_m": None if b is None else [float(v) if math.isfinite(v) else None for v in b],
        "bound_basis": "Eq. (3.9) at the final ranging geometry" if b is not None else None,
        "reason": [Reason.label_of(c) for c in np.asarray(result.reason)],
        "reason_code": [int(c) for c in np.asarray(result.reason)],
        "localized": [bool(v) for v in np.asarray(result.localized)],
        "measurements": int(result.measurements),
        "localized_fraction": float(result.localized_fraction),
        "worst_error_m": float(worst) if math.isfinite(worst) else None,
    }


def payload_to_view(payload: dict) -> dict[str, Any]:
    """Keyword arguments of :func:`write_mission_html` from a results payload."""
    est = np.array([[np.nan, np.nan] if p is None else p for p in payload["estimates"]], float).reshape(-1, 2)
    b = payload.get("bound_m")
    return {"nodes": np.asarray(payload["nodes"], float).reshape(-1, 2), "estimates": est,
            "bounds": None if b is None else np.array([np.nan if v is None else v for v in b], float),
            "reasons": list(payload["reason"]),
            "summary": {**{k: payload[k] for k in ("measurements",) if k in payload},
                        **({"bound basis": payload["bound_basis"]} if payload.get("bound_basis") else {})}}


def read_results(path: str | os.PathLike, mission: int = 0) -> dict[str, Any]:
    """Read SIM.json: the :func:`payload_to_view` keyword arguments of a results payload.

    The file holds a results payload, or a document holding one under ``mission_results`` (a
    list: mission ``mission``).
    """
    path = Path(path)
    if path.is_dir():
        raise InputFileError(f"Results file {path} is a folder; give the JSON of `skyloc simulate ... --out`.")
    try:
        doc = json.loads(path.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise InputFileError(f"Results file {path} does not exist.") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputFileError(f"{path} is not a JSON results file ({type(exc).__name__}).") from None
    if isinstance(doc, dict) and doc.get("format") != RESULTS_FORMAT and "mission_results" in doc:
        doc = doc["mission_results"]
    if isinstance(doc, list):
        if not doc or not 0 <= mission < len(doc):
            raise InputFileError(f"{path} holds {len(doc)} missions; --mission must be in 0..{len(doc) - 1}.")
        doc = doc[mission]
    if not isinstance(doc, dict) or doc.get("format") != RESULTS_FORMAT:
        raise InputFileError(f"{path} holds no mission results (format {RESULTS_FORMAT!r}); write them with "
                             "`skyloc simulate ... --out SIM.json`.")
    return payload_to_view(doc)


def read_positions(path: str | os.PathLike) -> dict[str, Any]:
    """Read ``skyloc localize -o positions.csv``: ids, estimates, bounds and reasons."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"Positions file {path} does not exist.")
    try:
        df = pd.read_csv(path, dtype={"node": str}, keep_default_na=False, na_values=[""])
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as exc:
        raise InputFileError(f"{path} is not a positions CSV ({type(exc).__name__}).") from None
    need = {"node", "x", "y", "bound_m", "reason"}
    if not need <= set(df.columns):
        raise InputFileError(f"{path} lacks the column(s) {', '.join(sorted(need - set(df.columns)))}; "
                             "write it with `skyloc localize LOG.csv -o positions.csv`.")
    return {"ids": df["node"].astype(str).tolist(),
            "estimates": df[["x", "y"]].to_numpy(float), "bounds": df["bound_m"].to_numpy(float),
            "reasons": df["reason"].astype(str).tolist()}


def read_truth_nodes(path: str | os.PathLike, ids=None) -> np.ndarray:
    """True node positions from ``--nodes-file``: ``node,x,y`` (matched to ``ids``) or ``x,y`` (in order)."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"Nodes file {path} does not exist.")
    head = path.read_text(encoding="utf-8", errors="replace").splitlines()[:1]
    if head and head[0].replace(" ", "").lower().startswith("node,"):
        try:
            df = pd.read_csv(path, dtype={"node": str}, keep_default_na=False)
            pos = {str(r.node): (float(r.x), float(r.y)) for r in df.itertuples()}
        except (ValueError, AttributeError, UnicodeDecodeError, pd.errors.ParserError) as exc:
            raise InputFileError(f"{path} is not a node,x,y file ({type(exc).__name__}).") from None
        if ids is None:
            return np.array(list(pos.values()), float).reshape(-1, 2)
        missing = [i for i in ids if i not in pos]
        if missing:
            raise InputFileError(f"{path} has no position for node {missing[0]!r} ({len(missing)} missing).")
        return np.array([pos[i] for i in ids], float).reshape(-1, 2)
    from .scenario import load_deployment_csv

    pts = load_deployment_csv(path)
    if ids is not None and len(pts) != len(ids):
        raise InputFileError(f"{path} holds {len(pts)} x,y rows for {len(ids)} nodes; give node,x,y to match by id.")
    return pts


def write_result_html(path: str | os.PathLike, plan, result, summary: dict | None = None,
                      title: str | None = None) -> Path:
    """The page of a simulated mission: ``write_mission_html(path, plan, **payload of result)``."""
    kw = payload_to_view(mission_results_payload(result))
    kw["summary"] = {**kw["summary"], **(summary or {})}
    return write_mission_html(path, plan, title=title, **kw)
