"""The :class:`Plan`: what every planner returns, its typed :class:`Guarantee`, and its JSON form.

A plan is the polyline the drone flies (including the flight back home, which counts in the
length), the ranging waypoints in flight order with their scan index and number, and the
guarantee it was built for. Later stages (mission simulation, mission export, plotting, the
viewer) read only this object, so every planner (OMNI, DIR, bees, baselines) is interchangeable
downstream.

Plans are values: equal plans compare equal (``==`` compares the arrays), their arrays are
read-only and their ``params`` a read-only mapping, so a plan handed to a simulator or an export
cannot be changed behind the planner's back.
"""

from __future__ import annotations

import json
import math
import types
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import InputFileError

__all__ = ["Guarantee", "Plan", "polyline_length", "freeze", "thaw"]


def polyline_length(points: np.ndarray) -> float:
    """Length of the polyline through ``points`` (m, 2), in order.

    >>> polyline_length(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 0.0]]))
    9.0
    """
    p = np.asarray(points, dtype=float)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def freeze(obj: Any) -> Any:
    """Deep read-only copy of JSON-like data: dicts become read-only mappings, lists tuples."""
    if isinstance(obj, Mapping):
        return types.MappingProxyType({str(k): freeze(v) for k, v in obj.items()})
    if isinstance(obj, (list, tuple)):
        return tuple(freeze(v) for v in obj)
    if isinstance(obj, np.ndarray):
        return freeze(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def thaw(obj: Any) -> Any:
    """Inverse of :func:`freeze`: plain dicts and lists (what ``json.dumps`` takes)."""
    if isinstance(obj, Mapping):
        return {k: thaw(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [thaw(v) for v in obj]
    return obj


#: Old dictionary keys read as typed fields (``theorem`` was the basis, ``eps_L`` the precision).
_ALIASES = {"theorem": "basis", "eps_L": "precision"}


@dataclass(frozen=True)
class Guarantee(Mapping):
    """What a plan promises, typed; an empty guarantee (``not g``) promises nothing.

    A guarantee states the constraints of the thesis's precise localization (Definitions 1 and 2:
    d_min, d_max, beta_min) and the precision epsilon_L they imply by Eq. (3.9), together with
    what the promise covers and the theorem it rests on. Each planner's independent checker
    (``get_planner(name).check``) re-verifies it on the plan.

    Each parameter is also an attribute. A guarantee is also a read-only mapping (its JSON
    view): ``g["d_min"]``, ``g.get("theta")``; it compares equal to a mapping with the same JSON
    view.

    Parameters
    ----------
    precision : float or None
        The precision epsilon_L (m): every covered node is localized within this distance (Eq. 3.9).
    d_min, d_max : float or None
        Smallest and largest ground distance of a ranging waypoint (m), Eqs. (4.1), (4.4), (7.2).
    beta_min : float or None
        Smallest angle of the ranging triangle seen from the node (rad), Eqs. (4.3), Theorem 7.
    covers : str
        What the promise is about: ``"area"`` (every point of Q), ``"polygon"`` (of a field),
        ``"priors"`` (the tolerance circles of prior positions, ch. 5), or ``""``.
    basis : str
        The theorem or equation the promise rests on, e.g. ``"Theorem 4, Eq. (4.4)"``.
    extra : mapping
        Planner-specific numbers (DIR's ``theta``, the bees' ``r_tol``, ``l_max``, ...).

    Raises
    ------
    TypeError, ValueError
        A numeric field that is not a number.

    Examples
    --------
    >>> g = Guarantee(precision=0.3, d_min=19.29, covers="area", extra={"theta": 0.05})
    >>> g["theta"], g.get("beta_min"), bool(Guarantee())
    (0.05, None, False)
    """

    precision: float | None = None
    d_min: float | None = None
    d_max: float | None = None
    beta_min: float | None = None
    covers: str = ""
    basis: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("precision", "d_min", "d_max", "beta_min"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, float(v))
        object.__setattr__(self, "extra", freeze(dict(self.extra)))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | Guarantee | None) -> Guarantee:
        """A guarantee from its JSON view (unknown keys go to ``extra``; old keys are read).

        Parameters
        ----------
        d : mapping, Guarantee or None
            A :meth:`to_dict` result (``theorem`` and ``eps_L``, the keys of older plan files, are
            read as ``basis`` and ``precision``); a Guarantee is returned as is, None gives the
            empty guarantee.

        Returns
        -------
        Guarantee

        Examples
        --------
        >>> Guarantee.from_dict({"eps_L": 0.3, "theta": 0.1}).precision
        0.3
        """
        if isinstance(d, Guarantee):
            return d
        typed = {f.name for f in fields(cls)} - {"extra"}
        kw: dict[str, Any] = {}
        extra: dict[str, Any] = {}
        for k, v in dict(d or {}).items():
            name = _ALIASES.get(k, k)
            if name in typed and name not in kw:
                kw[name] = v
            elif name not in typed:
                extra[k] = v
        return cls(**kw, extra=extra)

    def to_dict(self) -> dict[str, Any]:
        """The JSON view: typed fields that are set, then ``extra``."""
        out: dict[str, Any] = {}
        for f in fields(self):
            if f.name == "extra":
                continue
            v = getattr(self, f.name)
            if v is not None and v != "":
                out[f.name] = v
        out.update(thaw(self.extra))
        return out

    @property
    def promised(self) -> bool:
        """True when the plan promises a precision."""
        return self.precision is not None

    def require(self, name: str) -> float:
        """The bound ``name`` (``precision``, ``d_min``, ``d_max`` or ``beta_min``), which must be set.

        Raises
        ------
        InputFileError
            The guarantee does not give it (a plan of another planner, or an edited file).

        Examples
        --------
        >>> Guarantee(d_max=40.0).require("d_max")
        40.0
        >>> Guarantee(precision=0.3).require("d_min")
        Traceback (most recent call last):
        ...
        skyloc.exceptions.InputFileError: The plan's guarantee gives no d_min: re-plan it with its planner.
        """
        value = getattr(self, name) if name in ("precision", "d_min", "d_max", "beta_min") else None
        if value is None:
            raise InputFileError(f"The plan's guarantee gives no {name}: re-plan it with its planner.")
        return float(value)

    # --- read-only mapping over the JSON view ---------------------------------------------
    def __getitem__(self, key: str) -> Any:
        d = self.to_dict()
        if key in d:
            return d[key]
        alias = _ALIASES.get(key)
        if alias is not None and alias in d:
            return d[alias]
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_dict())

    def __len__(self) -> int:
        return len(self.to_dict())

    def __bool__(self) -> bool:
        return len(self) > 0

    __hash__ = None  # type: ignore[assignment]

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Mapping):
            return _json_equal(self.to_dict(), dict(other))
        return NotImplemented


def _json_equal(a: Any, b: Any) -> bool:
    """Equality of JSON-like values, NaN equal to NaN."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_json_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_json_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def _readonly(a: Any, dtype: type) -> np.ndarray:
    arr: np.ndarray = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Plan:
    """A static path: what every planner returns and every later stage reads.

    Each parameter is also an attribute (arrays read-only, ``params`` a read-only mapping).
    ``length`` is the length of ``polyline`` (m), flight back home included.

    Parameters
    ----------
    algorithm : str
        Registry name of the planner: ``"omni"``, ``"dir"``, ``"localizer-bee"``, ...
    waypoints : ndarray (m, 2)
        Ground projections of the ranging waypoints, in flight order (read-only).
    scan : ndarray (m,) of int
        Index of the vertical scan holding each waypoint (-1 when the planner has no scans).
    number : ndarray (m,) of int
        Waypoint number along its scan, bottom-up from 0 (Sec. 4.3.1); -1 when not applicable.
    polyline : ndarray (p, 2)
        Vertices of the flown path from start back to start.
    altitude : float
        Flight altitude h (m).
    guarantee : Guarantee
        What the plan promises (a plain dict is converted).
    params : mapping
        Everything needed to rebuild the plan (area, r, eps_s, i_w, ...), read-only.

    Raises
    ------
    InputFileError
        ``scan`` or ``number`` do not have one entry per waypoint (also raised for a malformed plan
        file by :meth:`from_dict` and :meth:`load`).

    See Also
    --------
    skyloc.get_planner : The registry that builds plans by planner name.

    Examples
    --------
    >>> p = Plan("demo", [[0, 0], [10, 0]], [-1, -1], [-1, -1], [[0, 0], [10, 0], [0, 0]], 15.0)
    >>> p.length, p == Plan.from_dict(p.to_dict())
    (20.0, True)
    """

    algorithm: str
    waypoints: np.ndarray
    scan: np.ndarray
    number: np.ndarray
    polyline: np.ndarray
    altitude: float
    guarantee: Guarantee = field(default_factory=Guarantee)
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "algorithm", str(self.algorithm))
        set_(self, "waypoints", _readonly(self.waypoints, float).reshape(-1, 2))
        set_(self, "scan", _readonly(self.scan, np.int64).reshape(-1))
        set_(self, "number", _readonly(self.number, np.int64).reshape(-1))
        set_(self, "polyline", _readonly(self.polyline, float).reshape(-1, 2))
        set_(self, "altitude", float(self.altitude))
        set_(self, "guarantee", Guarantee.from_dict(self.guarantee))
        set_(self, "params", freeze(dict(self.params)))
        m = len(self.waypoints)
        if self.scan.shape != (m,) or self.number.shape != (m,):
            raise InputFileError(
                f"Not a valid plan: {m} waypoints but {self.scan.size} scan and {self.number.size} number entries.")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Plan):
            return NotImplemented
        return (self.algorithm == other.algorithm and self.altitude == other.altitude
                and all(np.array_equal(getattr(self, a), getattr(other, a))
                        for a in ("waypoints", "scan", "number", "polyline"))
                and self.guarantee == other.guarantee
                and _json_equal(thaw(self.params), thaw(other.params)))

    __hash__ = None  # type: ignore[assignment]

    @property
    def length(self) -> float:
        """Path length in metres, flight back to the start included."""
        return polyline_length(self.polyline)

    @property
    def n_waypoints(self) -> int:
        """Number of ranging waypoints."""
        return int(len(self.waypoints))

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (what ``skyloc plan NAME --out`` writes and :meth:`from_dict` reads)."""
        from .plan_format import FORMAT, VERSION

        return {
            "format": FORMAT,
            "version": VERSION,
            "algorithm": self.algorithm,
            "altitude": self.altitude,
            "path_length_m": self.length,
            "guarantee": self.guarantee.to_dict(),
            "params": thaw(self.params),
            "waypoints": self.waypoints.tolist(),
            "scan": self.scan.tolist(),
            "number": self.number.tolist(),
            "polyline": self.polyline.tolist(),
        }

    def save(self, path: str | Path) -> Path:
        """Write the plan as JSON (:meth:`to_dict`), atomically.

        Parameters
        ----------
        path : str or Path
            The file to write (replaced whole, never left partial).

        Returns
        -------
        Path
            The path written.

        Raises
        ------
        OutputError
            The file cannot be written.
        """
        from .._io import atomic_write_text
        from .._json import to_jsonable

        return atomic_write_text(path, json.dumps(to_jsonable(self.to_dict())))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Plan:
        """Rebuild a plan from :meth:`to_dict`.

        Parameters
        ----------
        d : mapping
            The JSON form (docs/plan-format.md; files without ``format``/``version`` are read as
            version 1); ``path_length_m`` is ignored (recomputed from the polyline).

        Returns
        -------
        Plan

        Raises
        ------
        InputFileError
            ``d`` is not a valid skyloc plan: one line naming the field
            (:func:`skyloc.planning.plan_format.validate_plan_dict`).
        """
        from .plan_format import validate_plan_dict

        validate_plan_dict(d)
        try:
            if not isinstance(d, Mapping):
                raise TypeError("the top level is not a JSON object")
            plan = cls(
                algorithm=str(d["algorithm"]),
                waypoints=np.asarray(d["waypoints"], dtype=float).reshape(-1, 2),
                scan=np.asarray(d["scan"], dtype=np.int64),
                number=np.asarray(d["number"], dtype=np.int64),
                polyline=np.asarray(d["polyline"], dtype=float).reshape(-1, 2),
                altitude=float(d["altitude"]),
                guarantee=Guarantee.from_dict(d.get("guarantee") or {}),
                params=dict(d.get("params") or {}),
            )
        except InputFileError:
            raise
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise InputFileError(
                f"Not a skyloc plan ({type(exc).__name__}: {exc}); write one with `skyloc plan ... --out plan.json`."
            ) from None
        if not (np.isfinite(plan.waypoints).all() and np.isfinite(plan.polyline).all()
                and math.isfinite(plan.altitude)):
            raise InputFileError("Not a valid skyloc plan: non-finite coordinates or altitude.")
        return plan

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """Read a plan written by :meth:`save` (or ``skyloc plan NAME --out``).

        Parameters
        ----------
        path : str or Path
            A plan JSON file.

        Returns
        -------
        Plan

        Raises
        ------
        InputFileError
            The file is missing, not UTF-8, not JSON or not a skyloc plan.
        """
        path = Path(path)
        if not path.is_file():
            raise InputFileError(f"Plan file {path} does not exist.")
        try:
            d = json.loads(path.read_bytes().decode("utf-8"))
        except UnicodeDecodeError:
            raise InputFileError(
                f"{path} is not a text (UTF-8) file; give a plan written by `skyloc plan --out`.") from None
        except json.JSONDecodeError as exc:
            raise InputFileError(f"{path} is not valid JSON ({exc.msg} at line {exc.lineno}).") from None
        except RecursionError:
            raise InputFileError(f"{path} is nested too deeply to be a skyloc plan.") from None
        try:
            return cls.from_dict(d)
        except InputFileError as exc:
            raise InputFileError(f"{path}: {exc}") from None
