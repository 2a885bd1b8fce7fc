"""Scan plans in their own frame: rotation into the area's frame, and scans clipped to a field.

The scan planners (OMNI, Sec. 4.3.1; DIR, Sec. 7.3.1) lay vertical scans over a rectangle
Q = [0, Q_x] x [0, Q_y]. To scan a field along its long axis, or a rectangle along x, they plan in a
*canonical* frame, where the scans are vertical and the field's bounding rectangle is Q, and the
plan is placed into the area's frame by a rigid :class:`PlanTransform` (area = R(angle) canon +
offset). The plan's waypoints and polyline are stored in the area's frame (what the user, the
viewer and the export see); the protocols and checkers work in the canonical frame
(:func:`canonical`), where the diamond lattice (Sec. 4.3.2) and the six antenna orientations
(Table 7.1, relative to the scans) are defined. Distances do not change under the transform, so
ranges are frame-free.

:func:`clip_scans` keeps, on every scan, the run of waypoints between the first and the last one a
field needs and drops the scans it does not need; the drone flies the kept runs in order,
alternately up and down, and back to its start (the same polyline as the full plan when every
waypoint is kept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .plan import Plan, thaw

__all__ = ["PlanTransform", "transform_of", "canonical", "place", "clip_scans", "scan_segments"]


@dataclass(frozen=True)
class PlanTransform:
    """Rigid map from the canonical frame to the area's: ``p = R(angle) q + offset`` (angle in rad).

    >>> t = PlanTransform(math.pi / 2, (10.0, 0.0))
    >>> t.to_area([[1.0, 0.0]]).round(9).tolist(), t.to_canonical([[10.0, 1.0]]).round(9).tolist()
    ([[10.0, 1.0]], [[1.0, 0.0]])
    """

    angle: float = 0.0
    offset: tuple[float, float] = (0.0, 0.0)

    @property
    def is_identity(self) -> bool:
        """True for the identity map (no rotation, no offset)."""
        return self.angle == 0.0 and self.offset == (0.0, 0.0)

    def _r(self) -> np.ndarray:
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([[c, -s], [s, c]])

    def to_area(self, q: ArrayLike) -> np.ndarray:
        """Canonical points (..., 2) in the area's frame."""
        q = np.asarray(q, float)
        return q if self.is_identity else q @ self._r().T + np.asarray(self.offset)

    def to_canonical(self, p: ArrayLike) -> np.ndarray:
        """Area points (..., 2) in the canonical frame."""
        p = np.asarray(p, float)
        return p if self.is_identity else (p - np.asarray(self.offset)) @ self._r()

    def rotate_to_canonical(self, v: ArrayLike) -> np.ndarray:
        """Directions (..., 2) in the canonical frame (the translation does not apply)."""
        v = np.asarray(v, float)
        return v if self.angle == 0.0 else v @ self._r()

    def to_dict(self) -> dict[str, Any]:
        """The JSON form ``{"angle_rad": ..., "offset": [x, y]}`` (a plan's ``params["frame"]``)."""
        return {"angle_rad": self.angle, "offset": list(self.offset)}

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> PlanTransform:
        """Inverse of :meth:`to_dict`; an empty or missing form is the identity."""
        if not d:
            return cls()
        return cls(float(d["angle_rad"]), (float(d["offset"][0]), float(d["offset"][1])))


def transform_of(plan: Plan) -> PlanTransform:
    """The plan's transform (identity for a plan made in the area's own frame)."""
    return PlanTransform.from_dict(plan.params.get("transform"))


def canonical(plan: Plan) -> Plan:
    """The plan in its canonical frame (the plan itself when its transform is the identity)."""
    t = transform_of(plan)
    if t.is_identity:
        return plan
    params = thaw(plan.params)
    params.pop("transform", None)
    return Plan(plan.algorithm, t.to_canonical(plan.waypoints), plan.scan, plan.number,
                t.to_canonical(plan.polyline), plan.altitude, plan.guarantee, params)


def place(plan: Plan, transform: PlanTransform, **params: Any) -> Plan:
    """A canonical ``plan`` placed in the area's frame by ``transform``, with extra ``params``."""
    p = thaw(plan.params)
    p.update(params)
    if not transform.is_identity:
        p["transform"] = transform.to_dict()
    return Plan(plan.algorithm, transform.to_area(plan.waypoints), plan.scan, plan.number,
                transform.to_area(plan.polyline), plan.altitude, plan.guarantee, p)


def scan_segments(plan: Plan) -> list[tuple[int, int]]:
    """``(first, last + 1)`` flight-index ranges of the plan's scans, in flight order."""
    s = np.asarray(plan.scan)
    if s.size == 0:
        return []
    cut = np.flatnonzero(np.diff(s) != 0) + 1
    starts = np.concatenate([[0], cut])
    ends = np.concatenate([cut, [s.size]])
    return list(zip(starts.tolist(), ends.tolist()))


def clip_scans(plan: Plan, keep: np.ndarray) -> Plan:
    """A new plan keeping, on every scan, the waypoints from the first to the last with ``keep``.

    Scans without one are dropped; the kept runs are flown in order, alternately up and down,
    then back to the start. The guarantee and params are those of ``plan``.
    """
    keep = np.asarray(keep, bool)
    order = np.argsort(plan.scan, kind="stable")
    wps, scans, numbers, poly = [], [], [], []
    up = True
    for k in np.unique(plan.scan):
        idx = order[plan.scan[order] == k]
        idx = idx[np.argsort(plan.number[idx], kind="stable")]  # bottom-up
        sel = np.flatnonzero(keep[idx])
        if not sel.size:
            continue
        run = idx[sel[0]: sel[-1] + 1]
        if not up:
            run = run[::-1]
        wps.append(plan.waypoints[run])
        scans.append(plan.scan[run])
        numbers.append(plan.number[run])
        poly += [plan.waypoints[run[0]], plan.waypoints[run[-1]]]
        up = not up
    if not wps:
        raise ValueError("no waypoint kept")
    poly.append(poly[0])
    return Plan(plan.algorithm, np.concatenate(wps), np.concatenate(scans), np.concatenate(numbers),
                np.asarray(poly), plan.altitude, plan.guarantee, thaw(plan.params))
