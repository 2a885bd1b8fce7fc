"""The plan file format: one versioned, declarative schema, checked on every read of a plan.

Every command that reads a plan file (``plot``, ``export``, ``view``, ``secure check``,
``secure attack --plan``) goes through :meth:`skyloc.planning.plan.Plan.load`, which checks the
file against :data:`SCHEMA` here before any number is used: a missing, ill-typed, non-finite or
out-of-range field is one line naming the field (``params.r must be a number > 0; got -5``).
``docs/plan-format.md`` describes the format; :func:`json_schema` gives the same rules as a JSON
Schema document (the tests check that both agree).

Version 1 writes ``"format": "skyloc-plan"`` and ``"version": 1``. Files without them (written
before the format was versioned, "version 0") have the same fields and are read the same way; a
file of a newer version is refused with the way out (a newer skyloc).

Hand-written rather than ``jsonschema`` at run time: JSON Schema's ``number`` accepts NaN and
Infinity (which Python's ``json`` reads), its messages name schema paths rather than the user's
field, and it would be one more runtime dependency for ~100 lines of rules.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import InputFileError

__all__ = ["FORMAT", "VERSION", "Rule", "SCHEMA", "GUARANTEE", "PARAMS", "REQUIRED", "validate_plan_dict",
           "json_schema"]

#: The value of the ``format`` key of a plan file.
FORMAT = "skyloc-plan"
#: The version this skyloc writes (and the newest it reads).
VERSION = 1


@dataclass(frozen=True)
class Rule:
    """One field: its kind and bounds.

    ``kind`` is ``number`` (finite, not a boolean), ``integer``, ``string``, ``object``, ``point``
    (``[x, y]`` of numbers), ``points`` (a list of points), ``integers`` (a list of integers) or
    ``triangles`` (a list of three waypoint indices each).
    """

    kind: str
    gt: float | None = None
    ge: float | None = None
    le: float | None = None
    doc: str = ""

    def describe(self) -> str:
        """The rule in words, as the error message and the docs say it."""
        base = {"number": "a number", "integer": "an integer", "string": "a string", "object": "a JSON object",
                "point": "a point [x, y] of numbers", "points": "a list of points [x, y]",
                "integers": "a list of integers", "triangles": "a list of [i, j, k] waypoint indices"}[self.kind]
        bounds = [f"> {self.gt:g}" if self.gt is not None else "", f">= {self.ge:g}" if self.ge is not None else "",
                  f"<= {self.le:g}" if self.le is not None else ""]
        b = " and ".join(x for x in bounds if x)
        if not b:
            return base
        return f"{base} {b}" if self.kind in ("number", "integer") else f"{base}, each {b}"


def _n(**kw) -> Rule:
    return Rule("number", **kw)


#: Top-level fields (all required except ``format``, ``version``, ``guarantee`` and ``params``).
SCHEMA: dict[str, Rule] = {
    "format": Rule("string", doc=f'"{FORMAT}" (absent in files written before version 1)'),
    "version": Rule("integer", ge=0, le=VERSION, doc="format version (absent: 0, read as 1)"),
    "algorithm": Rule("string", doc="registry name of the planner"),
    "altitude": _n(gt=0, doc="flight altitude h (m)"),
    "waypoints": Rule("points", doc="ranging waypoints, ground projection (m), in flight order"),
    "scan": Rule("integers", ge=-1, doc="scan index of each waypoint (-1: none)"),
    "number": Rule("integers", ge=-1, doc="number of each waypoint along its scan (-1: none)"),
    "polyline": Rule("points", doc="vertices of the flown path, start to start (m)"),
    "guarantee": Rule("object", doc="what the plan promises (below)"),
    "params": Rule("object", doc="what rebuilds the plan (below)"),
    "path_length_m": _n(ge=0, doc="written for people; recomputed from the polyline on reading"),
}
_OPTIONAL_TOP = {"format", "version", "guarantee", "params", "path_length_m"}

#: Keys of ``guarantee`` that are checked when present (other keys are the planner's and pass as they are).
GUARANTEE: dict[str, Rule] = {
    "precision": _n(gt=0, doc="epsilon_L (m), Eq. (3.9)"),
    "eps_L": _n(gt=0, doc="older name of precision"),
    "d_min": _n(ge=0, doc="smallest ground distance of a ranging waypoint (m)"),
    "d_max": _n(gt=0, doc="largest ground distance of a ranging waypoint (m)"),
    "beta_min": _n(ge=0, le=math.pi, doc="smallest angle of the ranging triangle (rad)"),
    "beta_min_deg": _n(ge=0, le=180, doc="the same in degrees (bees)"),
    "r_tol": _n(ge=0, doc="tolerance radius around a prior position (m), Sec. 5.6"),
    "l_max": _n(gt=0, doc="longest side of a verifiable triangle (m), Sec. 5.5"),
    "theta": _n(ge=0, doc="DIR's angle (rad)"),
    "covers": Rule("string", doc='"area", "polygon", "priors" or ""'),
    "basis": Rule("string", doc="the theorem or equation the promise rests on"),
    "theorem": Rule("string", doc="older name of basis"),
}

#: Keys of ``params`` that are checked when present.
PARAMS: dict[str, Rule] = {
    "area": Rule("point", gt=0, doc="area Q: [qx, qy] (m)"),
    "r": _n(gt=0, doc="communication range r (m)"),
    "h": _n(gt=0, doc="altitude h (m)"),
    "eps_s": _n(gt=0, doc="instrumental slant precision (m)"),
    "eps_p": _n(ge=0, doc="prior precision (m), verification bees"),
    "i_w": _n(gt=0, doc="inter-waypoint distance (m)"),
    "precision": _n(gt=0, doc="epsilon_L asked for (m)"),
    "gamma_d": _n(ge=0, doc="rolling (GPS) precision (m)"),
    "gamma_h": _n(ge=0, doc="altitude precision (m)"),
    "beacon_interval": _n(gt=0, doc="beacon interval b_i (m), baselines"),
    "legs": Rule("integer", ge=1, doc="random legs (random-waypoint, rf)"),
    "seed": Rule("integer", ge=0, doc="the seed of a random path"),
    "min_chord": _n(ge=0, doc="rf: shortest chord (m)"),
    "min_angle": _n(gt=0, le=math.pi / 2, doc="rf: smallest angle between chords (rad)"),
    "t_x": _n(gt=0, doc="localizer-bee: triangle width (m)"),
    "t_y": _n(gt=0, doc="localizer-bee: triangle height (m)"),
    "priors": Rule("points", doc="verification bees: prior positions (m)"),
    "home": Rule("point", doc="where the path starts and ends (m)"),
    "refly_of": Rule("object", doc="a re-fly plan (skyloc join --refly-out): the algorithm and waypoint "
                                   "indices of the plan it completes; it has no guarantee of its own"),
    "triangles": Rule("triangles", ge=0, doc="bees: each triangle's waypoint indices"),
    "antenna_switches": Rule("integer", ge=0, doc="antenna switches hovered at each waypoint (DIR: 6)"),
    "ranging_hovers": Rule("integer", ge=0, doc="hovers of the drone's ranging_hover_s at each waypoint (bees: 1)"),
    "scan_rule": Rule("string", doc='sorties: "lattice" (OMNI), "bands" (DIR) or "waypoints"'),
    "scan_overlap": Rule("integer", ge=1, doc="sorties: shared scans a cut starts from (OMNI 1, DIR 2)"),
    "yaw": Rule("string", doc='export: "x-axis" (DIR keeps the x-axis heading) or "free"'),
}

_BASELINE = ("area", "r", "h", "eps_s", "beacon_interval")
#: What each algorithm's readers need: (params keys, guarantee keys). Unknown algorithms: the generic rules.
REQUIRED: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "omni": (("area", "r", "h", "eps_s", "i_w"), ("precision", "d_min")),
    "dir": (("area", "r", "h", "eps_s", "i_w"), ("precision", "d_min")),
    "localizer-bee": (("area", "r", "t_x", "t_y", "triangles"), ("l_max",)),
    "verifier-bee": (("r", "priors"), ("r_tol", "d_max")),
    "precise-verifier-bee": (("r", "priors"), ("r_tol", "d_max", "d_min", "beta_min_deg", "precision")),
    **{name: (_BASELINE, ()) for name in ("scan", "double-scan", "hilbert", "s-curves", "lmat")},
    "random-waypoint": ((*_BASELINE, "legs", "seed"), ()),
    "rf": ((*_BASELINE, "legs", "seed", "min_chord", "min_angle"), ()),
}


def _bad(field: str, rule: Rule | str, value: Any) -> None:
    what = rule.describe() if isinstance(rule, Rule) else rule
    shown = repr(value)
    if len(shown) > 40:
        shown = shown[:37] + "..."
    raise InputFileError(f"Not a skyloc plan: '{field}' must be {what}; got {shown}. Write the plan again "
                         "with `skyloc plan ... --out plan.json` (the format: docs/plan-format.md).")


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def _in_bounds(v: float, rule: Rule) -> bool:
    return ((rule.gt is None or v > rule.gt) and (rule.ge is None or v >= rule.ge)
            and (rule.le is None or v <= rule.le))


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _array(v: Any, kinds: str, width: int | None) -> np.ndarray | None:
    """``v`` as an array of dtype kind in ``kinds``, shape (n,) or (n, width), finite; else None.

    Whole arrays at once: a plan has up to millions of waypoints.
    """
    if not isinstance(v, (list, tuple, np.ndarray)):
        return None
    if len(v) == 0:
        return np.zeros((0,) if width is None else (0, width))
    try:
        a = np.asarray(v)
    except ValueError:  # ragged
        return None
    shape_ok = a.ndim == 1 if width is None else (a.ndim == 2 and a.shape[1] == width)
    if a.dtype.kind not in kinds or not shape_ok or not np.isfinite(a).all():
        return None
    return a


def _check(field: str, rule: Rule, v: Any) -> None:
    k = rule.kind
    if k == "string":
        ok = isinstance(v, str)
    elif k == "object":
        ok = isinstance(v, Mapping)
    elif k == "number":
        ok = _is_num(v) and _in_bounds(v, rule)
    elif k == "integer":
        ok = _is_int(v) and _in_bounds(v, rule)
    else:
        width, kinds = {"point": (None, "if"), "points": (2, "if"), "integers": (None, "i"),
                        "triangles": (3, "i")}[k]
        a = _array(v, kinds, width)
        ok = a is not None and (k != "point" or len(a) == 2)
        if ok and a is not None and a.size:
            lo_ok = (rule.gt is None or a.min() > rule.gt) and (rule.ge is None or a.min() >= rule.ge)
            ok = bool(lo_ok and (rule.le is None or a.max() <= rule.le))
    if not ok:
        _bad(field, rule, v)


def validate_plan_dict(d: Any) -> None:
    """Check a plan file's JSON against the format; raise :class:`InputFileError` naming the field.

    Parameters
    ----------
    d : object
        The parsed JSON of a plan file (a version-0 file, without ``format`` and ``version``, is read
        as version 1).

    Raises
    ------
    InputFileError
        One line naming the first field that breaks its rule, or a file of a newer version.

    Examples
    --------
    >>> validate_plan_dict({"algorithm": "omni", "altitude": -15.0})
    Traceback (most recent call last):
    ...
    skyloc.exceptions.InputFileError: Not a skyloc plan: 'altitude' must be a number > 0; got -15.0. ...
    """
    if not isinstance(d, Mapping):
        _bad("(top level)", "a JSON object", type(d).__name__)
    if "format" in d and d["format"] != FORMAT:
        _bad("format", f'"{FORMAT}"', d["format"])
    if "version" in d and _is_int(d["version"]) and d["version"] > VERSION:
        raise InputFileError(f"This plan file is format version {d['version']}; this skyloc reads versions up to "
                             f"{VERSION}: upgrade skyloc (pip install -U skyloc) or write the plan again.")
    for name, rule in SCHEMA.items():
        if name not in d:
            if name not in _OPTIONAL_TOP:
                _bad(name, f"present ({rule.describe()})", "nothing")
            continue
        if name in ("guarantee", "params") and d[name] is None:
            continue
        _check(name, rule, d[name])
    m = len(d["waypoints"])
    for name in ("scan", "number"):
        if len(d[name]) != m:
            _bad(name, f"a list of {m} integers (one per waypoint)", f"{len(d[name])} entries")
    if len(d["polyline"]) < 1:
        _bad("polyline", "a list of at least one point", d["polyline"])
    need_p, need_g = REQUIRED.get(str(d["algorithm"]), ((), ()))
    refly = (d.get("params") or {}).get("refly_of") is not None
    if refly:  # it completes another plan's flight: no guarantee, triangles index the original's waypoints
        need_g = ()
    for part, rules, need in (("guarantee", GUARANTEE, need_g), ("params", PARAMS, need_p)):
        sub = d.get(part) or {}
        for key in need:
            if sub.get(key) is None:
                _bad(f"{part}.{key}", f"present for a {d['algorithm']} plan ({rules[key].describe()})", "nothing")
        for key, rule in rules.items():
            if sub.get(key) is not None:
                _check(f"{part}.{key}", rule, sub[key])
    r = (d.get("params") or {}).get("r")
    if r is not None and r <= d["altitude"]:  # a slant range no longer than the altitude reaches no node
        _bad("params.r", f"a range > the altitude ({d['altitude']:g} m)", r)
    tris = (d.get("params") or {}).get("triangles")
    if tris is not None and len(tris) and not refly and int(np.max(tris)) >= m:
        _bad("params.triangles", f"indices of the {m} waypoints (0 to {m - 1})", int(np.max(tris)))


def json_schema() -> dict[str, Any]:
    """The same rules as a JSON Schema (draft 2020-12) document, for other tools and for the docs.

    JSON Schema cannot say "finite" (Python reads NaN and Infinity) nor the per-algorithm and
    per-waypoint rules; :func:`validate_plan_dict` is the reference.
    """
    num = {"type": "number"}

    def one(rule: Rule) -> dict[str, Any]:
        bounds = {k: v for k, v in (("exclusiveMinimum", rule.gt), ("minimum", rule.ge), ("maximum", rule.le))
                  if v is not None}
        scalar = {"number": {**num, **bounds}, "integer": {"type": "integer", **bounds}}
        k = rule.kind
        if k in scalar:
            return {**scalar[k], "description": rule.doc}
        if k in ("string", "object"):
            return {"type": k, "description": rule.doc}
        pt = {"type": "array", "items": {**num, **bounds}, "minItems": 2, "maxItems": 2}
        if k == "point":
            return {**pt, "description": rule.doc}
        if k == "points":
            return {"type": "array", "items": pt, "description": rule.doc}
        if k == "integers":
            return {"type": "array", "items": {"type": "integer", **bounds}, "description": rule.doc}
        return {"type": "array", "items": {"type": "array", "items": {"type": "integer", **bounds}, "minItems": 3,
                                           "maxItems": 3}, "description": rule.doc}

    props = {k: one(r) for k, r in SCHEMA.items()}
    props["format"]["const"] = FORMAT
    props["guarantee"] = {"type": ["object", "null"], "properties": {k: one(r) for k, r in GUARANTEE.items()}}
    props["params"] = {"type": ["object", "null"], "properties": {k: one(r) for k, r in PARAMS.items()}}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "skyloc plan file",
            "type": "object", "required": sorted(set(SCHEMA) - _OPTIONAL_TOP), "properties": props}
