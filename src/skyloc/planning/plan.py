"""The :class:`Plan`: what every static-path planner returns, and its JSON form.

A plan is the polyline the drone flies (including the flight back home, which counts in the
length), the ranging waypoints in flight order with their scan index and number, and the
guarantee it was built for. Later stages (mission simulation, mission export, plotting) read
only this object, so every planner (OMNI, DIR, bees, baselines) is interchangeable downstream.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import InputFileError

__all__ = ["Plan", "polyline_length"]


def polyline_length(points: np.ndarray) -> float:
    """Length of the polyline through ``points`` (m, 2), in order."""
    p = np.asarray(points, dtype=float)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


@dataclass(frozen=True)
class Plan:
    """A static path.

    Attributes
    ----------
    algorithm : str
        ``"omni"``, ``"dir"``, ``"localizer-bee"``, ...
    waypoints : ndarray (m, 2)
        Ground projections of the ranging waypoints, in flight order.
    scan : ndarray (m,) of int
        Index of the vertical scan holding each waypoint (-1 when the planner has no scans).
    number : ndarray (m,) of int
        Waypoint number along its scan, bottom-up from 0 (Sec. 4.3.1); -1 when not applicable.
    polyline : ndarray (p, 2)
        Vertices of the flown path from start back to start.
    altitude : float
        Flight altitude h (m).
    guarantee : dict
        What the plan promises, e.g. ``{"precision": 0.3, "d_min": 19.29, "d_max": 149.25}``.
    params : dict
        Everything needed to rebuild the plan (area, r, eps_s, i_w, ...).
    """

    algorithm: str
    waypoints: np.ndarray
    scan: np.ndarray
    number: np.ndarray
    polyline: np.ndarray
    altitude: float
    guarantee: dict[str, Any] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Path length in metres, flight back to the start included."""
        return polyline_length(self.polyline)

    @property
    def n_waypoints(self) -> int:
        return int(len(self.waypoints))

    def to_dict(self) -> dict[str, Any]:
        return {
            "algorithm": self.algorithm,
            "altitude": self.altitude,
            "path_length_m": self.length,
            "guarantee": self.guarantee,
            "params": self.params,
            "waypoints": np.asarray(self.waypoints).tolist(),
            "scan": np.asarray(self.scan).tolist(),
            "number": np.asarray(self.number).tolist(),
            "polyline": np.asarray(self.polyline).tolist(),
        }

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_dict()))
        return path

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Plan":
        try:
            return cls(
                algorithm=str(d["algorithm"]),
                waypoints=np.asarray(d["waypoints"], dtype=float).reshape(-1, 2),
                scan=np.asarray(d["scan"], dtype=int),
                number=np.asarray(d["number"], dtype=int),
                polyline=np.asarray(d["polyline"], dtype=float).reshape(-1, 2),
                altitude=float(d["altitude"]),
                guarantee=dict(d.get("guarantee", {})),
                params=dict(d.get("params", {})),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputFileError(f"Not a skyloc plan: {exc}. Write one with `skyloc plan ... --out plan.json`.") from None

    @classmethod
    def load(cls, path: str | Path) -> "Plan":
        path = Path(path)
        if not path.is_file():
            raise InputFileError(f"Plan file {path} does not exist.")
        try:
            d = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise InputFileError(f"{path} is not valid JSON ({exc.msg} at line {exc.lineno}).") from None
        return cls.from_dict(d)
