"""The mission viewer: one self-contained HTML page of a plan and, optionally, a mission's outcome.

:func:`write_mission_html` writes a page with everything inline (no script, style, font or tile
from the network): the area Q (or the field polygon when ``plan.params`` holds one), the path
with its direction and start, the waypoints (hover: index, scan, number, hold time), the nodes,
the estimates with their certified error circles, the nodes without a position with their
reason, and a summary panel (algorithm, guarantee, path length, flight time -- the plan file's,
else the flight model's for the default drone (or the plan's ``speed``), said so --, localized
fraction, worst error, worst bound). On the map (issue 24): a scale bar, a north arrow and a
lat/lon readout under the cursor when the plan has an origin (``params["frame"]`` of a plan made
from a map, or ``frame=``), and markers and error circles never smaller than ``MIN_MARKER_PX`` /
``MIN_CIRCLE_PX`` on screen (at whole-mission zoom a 0.3 m circle is half a pixel); enlarged
circles are counted, and where several would fall in one cell of 2 ``MIN_CIRCLE_PX`` only one is
drawn (the others counted as merged). The page is a small hand-written canvas program
(``viewer_assets/``): drawing 1e5 points and circles on a 2D canvas takes tens of milliseconds,
hover uses a uniform grid, so it stays responsive for 1e4 waypoints and 1e5 nodes without a
library (docs/decisions/localize.md, Sec. 5). After every draw the page exposes what it drew as
``data-*`` attributes of ``<body>`` (``waypoints``, ``nodes``, ``estimates``, ``circles``,
``circles-enlarged``, ``circles-merged``, ``not-localized``, ``scale-m``, ``scale-px``, ``north-deg``, ``cursor-lat``,
``cursor-lon``, ``render-ms``, ``ready``): the browser test reads them.

The lat/lon readout evaluates a cubic polynomial fitted (least squares, :func:`_geo_fit`) to the
plan's own :class:`~skyloc.field.geodesy.LocalFrame` (pyproj) over the drawn extent: the page needs no
projection library, and the fit's largest error on a finer grid is stored (``fit_error_m``, well
under a millimetre over a few km) and shown.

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
    from .field.geodesy import LocalFrame
    from .mission.result import MissionResult
    from .planning.plan import Plan

__all__ = ["RESULTS_FORMAT", "mission_results_payload", "payload_to_view", "read_positions", "read_results",
           "read_truth_nodes", "write_mission_html", "write_result_html"]

#: ``format`` of the SIM.json results document.
RESULTS_FORMAT = "skyloc-mission-results"

#: Smallest on-screen half-size of a waypoint/node/estimate marker, and radius of an error circle (CSS px).
MIN_MARKER_PX = 2.5
MIN_CIRCLE_PX = 4.0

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


def _flight_time_row(plan, carried) -> list[str]:
    """The flight time the plan carries (its file's ``flight_time_s``), else the flight model's."""
    if carried is None and hasattr(plan.params, "get"):
        carried = plan.params.get("flight_time_s")
    if carried is not None:
        return ["flight time", f"{float(carried) / 60:.1f} min ({float(carried):.0f} s)"]
    from .field.flight_time import flight_estimate
    from .scenario import Drone

    speed = plan.params.get("speed") if hasattr(plan.params, "get") else None
    try:
        drone = Drone(h=float(plan.altitude), **({"cruise_speed": float(speed)} if speed else {}))
        est = flight_estimate(plan, drone)
    except Exception as exc:  # noqa: BLE001 - a plan the flight model cannot fly: say why, do not fail the page
        return ["flight time", f"unknown ({type(exc).__name__})"]
    who = f"{float(speed):g} m/s" if speed else "default drone"
    return ["flight time", f"{est.flight_time_s / 60:.1f} min ({est.flight_time_s:.0f} s; flight model, {who})"]


def _geo_fit(frame, extent, degree: int = 3) -> dict:
    """Polynomials lat(x, y), lon(x, y) fitted to ``frame`` (pyproj) over ``extent`` for the page's readout.

    Least squares on a 13 x 13 grid over the extent grown by half its size each way, in coordinates
    centred and scaled to [-1, 1]; the error is measured on a 41 x 41 grid (m, via 111 km per degree).
    """
    x0, y0, x1, y1 = extent
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    half = max(x1 - x0, y1 - y0, 1.0)  # the extent grown by half each side: the readout beyond the plan

    def basis(x, y):
        u, v = (np.asarray(x) - cx) / half, (np.asarray(y) - cy) / half
        return np.column_stack([u ** i * v ** j for i in range(degree + 1) for j in range(degree + 1 - i)])

    g = np.linspace(-1, 1, 13) * half
    gx, gy = [a.ravel() for a in np.meshgrid(cx + g, cy + g)]
    lat, lon = frame.to_wgs84(np.column_stack([gx, gy]))
    A = basis(gx, gy)
    c_lat, c_lon = (np.linalg.lstsq(A, b, rcond=None)[0] for b in (lat, lon))
    t = np.linspace(-1, 1, 41) * half
    tx, ty = [a.ravel() for a in np.meshgrid(cx + t, cy + t)]
    tl, tn = frame.to_wgs84(np.column_stack([tx, ty]))
    At = basis(tx, ty)
    err = np.hypot((At @ c_lat - tl) * 111_320.0, (At @ c_lon - tn) * 111_320.0 * np.cos(np.radians(tl)))
    b = math.radians(frame.heading_deg)
    return {"origin": [frame.origin_lat, frame.origin_lon], "heading_deg": frame.heading_deg,
            # true north in local (x, y): E = x sin b - y cos b, N = x cos b + y sin b (field.md sec. 1)
            "north": [math.cos(b), math.sin(b)],
            "center": [cx, cy], "scale": half, "degree": degree,
            "terms": [[i, j] for i in range(degree + 1) for j in range(degree + 1 - i)],
            "lat": c_lat.tolist(), "lon": c_lon.tolist(), "fit_error_m": float(err.max())}


def _extent(plan, nodes, estimates) -> tuple[float, float, float, float]:
    pts = [np.asarray(plan.polyline, float).reshape(-1, 2), np.asarray(plan.waypoints, float).reshape(-1, 2)]
    for a in (nodes, estimates):
        if a is not None:
            pts.append(np.asarray(a, float).reshape(-1, 2))
    p = np.vstack(pts)
    p = p[np.isfinite(p).all(1)]
    if not len(p):
        return 0.0, 0.0, 1.0, 1.0
    return float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()), float(p[:, 1].max())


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
    rows.append(_flight_time_row(plan, s.pop("flight_time_s", None)))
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
                       title: str | None = None, hold: ArrayLike | None = None,
                       frame: LocalFrame | None = None) -> Path:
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
    frame : LocalFrame, optional
        Places the plan on the map (north arrow, lat/lon readout); default ``plan.params["frame"]``.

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
    if frame is None and hasattr(plan.params, "get") and plan.params.get("frame") is not None:
        from .field.geodesy import LocalFrame

        frame = LocalFrame.from_dict(plan.params["frame"])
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
        "geo": None if frame is None else _geo_fit(frame, _extent(plan, nodes, estimates)),
        "min_marker_px": MIN_MARKER_PX, "min_circle_px": MIN_CIRCLE_PX,
    }
    if frame is not None:
        data["summary_rows"].append(["origin", f"{frame.origin_lat:.6f}, {frame.origin_lon:.6f}, heading "
                                               f"{frame.heading_deg:g} deg (readout within "
                                               f"{1000 * data['geo']['fit_error_m']:.2g} mm)"])
    else:
        data["summary_rows"].append(["origin", "none: no north arrow, no lat/lon (plan from a map, or view --origin)"])
    blob = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    page = (_asset("viewer.html").replace("__TITLE__", _html_escape(title)).replace("__CSS__", _asset("viewer.css"))
            .replace("__JS__", _asset("viewer.js")).replace("__DATA__", blob))
    return atomic_write_text(path, page)


def _html_escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def mission_results_payload(result: MissionResult) -> dict[str, Any]:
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


def read_truth_nodes(path: str | os.PathLike, ids: Sequence | None = None) -> np.ndarray:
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


def write_result_html(path: str | os.PathLike, plan: Plan, result: MissionResult, summary: dict | None = None,
                      title: str | None = None) -> Path:
    """The page of a simulated mission: ``write_mission_html(path, plan, **payload of result)``."""
    kw = payload_to_view(mission_results_payload(result))
    kw["summary"] = {**kw["summary"], **(summary or {})}
    return write_mission_html(path, plan, title=title, **kw)
