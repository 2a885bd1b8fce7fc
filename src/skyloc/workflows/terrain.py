"""Relief in the application layer (issue 26): the DEM under a request, terrain plans in ``plan auto`` and ``compare``.

* :class:`TerrainRequest` -- what ``--dem`` asks for (the file or a ``Ground``, the local frame that places
  the area's corner (0, 0) on it, the stated accuracy, the flight ``amsl | follow | auto``);
  :meth:`TerrainRequest.ground` reads the DEM over the area padded by 3 r (the reach of any waypoint).
* :func:`checked_plan_on_dem` -- the OMNI/DIR design over the DEM (:func:`skyloc.planning.relief.plan_on_terrain_auto`)
  and its independent check (:func:`~skyloc.planning.relief.check_terrain_plan`); a failing check is never
  returned. ``plan``, ``simulate``, ``plan auto`` and ``compare`` ``--dem`` all go through it.
* :func:`terrain_source` -- the missions of a terrain plan fly over the DEM
  (:class:`~skyloc.mission.terrain.TerrainSource`: nodes on the DEM + a DEM error, the drone at its AMSL
  altitudes), through the planner's own ``simulate`` (the protocols run unchanged).
* :func:`plan_auto_on_terrain` -- ``plan auto --dem``: the flat search's best configurations (per
  algorithm, then overall), each designed over the DEM in both flights (constant AMSL and terrain
  following, or the one asked for), checked, ranked by their flight time over the relief
  (:func:`~skyloc.planning.relief.terrain_flight_time`) and verified by Monte Carlo missions over the
  DEM, best first; the first that survives wins.
* :func:`one_sortie` -- a terrain plan flies as one sortie: it is **not** split (the sortie splitter cuts
  flat plans); a plan one charge does not fly is refused with the way out.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import CheckFailedError, InfeasibleError, ParameterError

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from numpy.typing import ArrayLike

    from ..field.flight_time import FlightEstimate
    from ..field.terrain import Ground
    from ..mission.terrain import TerrainSource
    from ..planning.contract import CheckResult
    from ..planning.relief import TerrainPlan
    from ..planning.sorties import Sorties
    from ..scenario import Drone, Scenario
    from .auto import AutoRequest, _Evaluator

__all__ = ["TerrainRequest", "checked_plan_on_dem", "terrain_source", "terrain_estimate", "one_sortie",
           "plan_auto_on_terrain", "TERRAIN_PLANNERS", "NO_SPLIT"]

#: The planners with a terrain design (planning/relief.py).
TERRAIN_PLANNERS = ("omni", "dir")
#: The way out when a terrain plan would need sorties.
NO_SPLIT = ("a --dem plan is not split into sorties (the splitter cuts flat plans): plan a smaller area per "
            "flight, or give a longer --battery-m / --endurance")


@dataclass(frozen=True)
class TerrainRequest:
    """``--dem`` of a command.

    ``dem`` (a raster file, or a ``Ground`` of :mod:`skyloc.field.terrain`), ``frame`` (the
    :class:`~skyloc.field.geodesy.LocalFrame` of the area's corner (0, 0)), ``accuracy`` (m; None: the
    file's metadata, else 2 m) and ``mode`` (``amsl``, ``follow`` or ``auto``).
    """

    dem: Any
    frame: Any = None
    accuracy: float | None = None
    mode: str = "auto"

    def __post_init__(self) -> None:
        from ..planning.relief import MODE_CHOICES

        if self.mode not in MODE_CHOICES:
            raise ParameterError(f"--terrain-mode must be one of {', '.join(MODE_CHOICES)}, got {self.mode!r}.")
        if isinstance(self.dem, (str, Path)) and self.frame is None:
            raise ParameterError("--dem needs --origin LAT,LON (where the area's corner (0, 0) is on the DEM).")

    def ground(self, qx: float, qy: float, r: float) -> Ground:
        """The DEM over the area padded by 3 r (the reach of any waypoint and more), or the given ``Ground``."""
        if not isinstance(self.dem, (str, Path)):
            return self.dem
        from ..field.terrain import open_dem

        pad = 3.0 * float(r)
        return open_dem(self.dem, self.frame, self.accuracy, bounds=(-pad, -pad, float(qx) + pad, float(qy) + pad))


def checked_plan_on_dem(algorithm: str, scenario: Scenario, precision: float, i_w: float, ground: Ground,
                        mode: str = "auto", tail: str = ".") -> tuple[TerrainPlan, CheckResult]:
    """The terrain plan of ``algorithm`` over ``ground`` and its independent check: (TerrainPlan, CheckResult).

    Raises
    ------
    InfeasibleError
        the relief cannot be absorbed (the numbers and what would work, :mod:`skyloc.planning.relief`).
    CheckFailedError
        the plan fails its independent check (``tail`` ends the message); it is never returned.
    """
    from ..planning.relief import check_terrain_plan, plan_on_terrain_auto

    if algorithm not in TERRAIN_PLANNERS:
        raise ParameterError(f"--dem: {algorithm} has no terrain design; the planners with one are "
                             f"{', '.join(TERRAIN_PLANNERS)} (drop --dem to plan {algorithm} on flat ground).")
    tp = plan_on_terrain_auto(algorithm, scenario, float(precision), float(i_w), ground, mode=mode)
    check = check_terrain_plan(tp, ground)
    if not check.ok:
        raise CheckFailedError(f"The {algorithm} plan over the DEM fails its independent check: "
                               f"{'; '.join(map(str, check.failures[:2]))}{tail}")
    return tp, check


def terrain_source(tp: TerrainPlan, nodes: ArrayLike, world: Scenario, key: int, ground: Ground) -> TerrainSource:
    """The range source of one mission of the terrain plan ``tp`` over ``ground`` (nodes on it, DEM errors drawn)."""
    from ..mission.terrain import TerrainSource

    return TerrainSource(tp.plan, np.asarray(nodes, float).reshape(-1, 2), world, key, tp.z, ground, ground,
                         tp.antenna)


def terrain_estimate(tp: TerrainPlan, drone: Drone, battery_m: float | None = None) -> FlightEstimate:
    """The flight estimate of a terrain plan: the flat model's, with the time and 3-D length over the relief.

    (:func:`~skyloc.planning.relief.terrain_flight_time`, :func:`~skyloc.planning.relief.path_length_3d`) and
    the battery verdict against the same limits as a flat plan's.
    """
    from ..field.flight_time import flight_estimate
    from ..planning.relief import path_length_3d, terrain_flight_time
    from ..planning.sorties import _drone_for, _limits

    est = flight_estimate(tp.plan, _drone_for(drone, battery_m))
    t = float(terrain_flight_time(tp, drone)["flight_time_s"])
    length = path_length_3d(tp)
    length_limit, time_limit = _limits(drone, battery_m)
    ok = bool(t <= time_limit and length <= length_limit)
    return replace(est, flight_time_s=t, path_length_m=length, battery_ok=ok, margin_s=time_limit - t,
                   margin_fraction=(time_limit - t) / time_limit if time_limit else 0.0,
                   range_margin_m=None if est.range_margin_m is None else length_limit - length)


def one_sortie(tp: TerrainPlan, est: FlightEstimate, drone: Drone, battery_m: float | None = None) -> Sorties:
    """The terrain plan as its single sortie (:class:`~skyloc.planning.sorties.Sorties` of one), or refused."""
    from ..planning.sorties import Sortie, Sorties, _limits

    length_limit, time_limit = _limits(drone, battery_m)
    if not est.battery_ok:
        raise InfeasibleError(f"The plan over the DEM flies {est.flight_time_s:.0f} s / {est.path_length_m:.0f} m, "
                              f"more than one charge ({time_limit:.0f} s / {length_limit:.0f} m): {NO_SPLIT}.",
                              constraint="battery")
    s = Sortie(tp.plan, 0, 0, np.arange(tp.plan.n_waypoints), None, est)
    return Sorties(tp.plan, (s,), 1, battery_m, time_limit, "one sortie (a terrain plan is not split)",
                   home=(float(tp.plan.polyline[0][0]), float(tp.plan.polyline[0][1])), length_limit_m=length_limit)


# ---------------------------------------------------------------------------------------------
# plan auto --dem
# ---------------------------------------------------------------------------------------------

def _configs(ev, final: dict, algorithms, per_algorithm: int = 3) -> list:
    """The configurations to design over the DEM: the finalists, then the best typable ones of each algorithm."""
    from .auto import Candidate

    out = {c.key: c for c in final.values()}
    for alg in algorithms:
        # configurations a user would type (the grid, the thesis's table, the finalists' roundings), not the
        # Nelder-Mead's raw points
        ranked = sorted((c for c in ev.memo.values() if c.algorithm == alg and c.feasible
                         and c.origin in ("grid", "thesis table", "rounded")), key=Candidate.objective)
        mine = [c for c in out.values() if c.algorithm == alg]
        for c in ranked:
            if len(mine) >= per_algorithm:
                break
            if c.key not in out:
                out[c.key] = c
                mine.append(c)
    return sorted(out.values(), key=Candidate.objective)


def plan_auto_on_terrain(req: AutoRequest, ev: _Evaluator, final: dict, algorithms: Iterable[str], ground: Ground,
                         say: Callable[[str], None]) -> tuple:
    """``plan auto --dem`` after the flat search (module doc).

    Returns (winner, tp, entry, check, estimate, sorties, verification, the other terrain candidates).

    Raises
    ------
    InfeasibleError
        no configuration's terrain design absorbs the relief within one charge (each one's reason).
    CheckFailedError
        every terrain design was refuted by the Monte Carlo missions over the DEM.
    """
    from .auto import Candidate, _verify
    from .registry import get_planner

    modes = ("follow", "amsl") if req.terrain.mode == "auto" else (req.terrain.mode,)
    tried: list[tuple] = []
    cands: list = []
    for c0 in _configs(ev, final, algorithms):
        sc = ev.scenario(c0.h)
        for mode in modes:
            c = Candidate(c0.algorithm, c0.h, c0.i_w, False, origin=f"terrain {mode}")
            cands.append(c)
            try:
                tp, chk = checked_plan_on_dem(c.algorithm, sc, req.precision, c.i_w, ground, mode)
            except (InfeasibleError, CheckFailedError) as exc:
                c.constraint, c.reason = getattr(exc, "constraint", None) or "relief", str(exc)
                c.status = "infeasible" if isinstance(exc, InfeasibleError) else "refuted"
                c.why = f"{c.origin}: {exc}"
                continue
            est = terrain_estimate(tp, sc.drone, req.battery_m)
            c.feasible, c.built, c.d_min = True, True, tp.plan.guarantee.d_min
            c.flight_time_s, c.path_length_m, c.fits = est.flight_time_s, est.path_length_m, est.battery_ok
            c.sorties, c.mission_time_s = 1, est.flight_time_s
            if not est.battery_ok:
                c.status, c.why = "battery", f"{c.origin}: one charge does not fly it and {NO_SPLIT}"
                continue
            tried.append((c, tp, chk, est, sc))
    tried.sort(key=lambda t: t[0].flight_time_s)
    if tried:
        say(f"{len(tried)} terrain designs over the DEM; verifying the fastest first")
    for c, tp, chk, est, sc in tried:
        entry = get_planner(c.algorithm)
        sp = one_sortie(tp, est, sc.drone, req.battery_m)
        ver = _verify(entry, tp.plan, sc, sp, req.verify, req.verify_nodes, req.seed,
                      source=lambda pts, key, tp=tp, sc=sc: terrain_source(tp, pts, sc, key, ground))
        c.verification = ver
        if ver["verified"]:
            for o, *_ in tried:
                if o is not c and not o.status:
                    o.status = "longer"
                    o.why = f"{o.origin}: {o.flight_time_s - c.flight_time_s:+.0f} s over the relief"
            return c, tp, entry, chk, est, sp, ver, [o for o in cands if o is not c]
        c.status, c.why = "refuted", f"{c.origin}: refuted by Monte Carlo over the DEM: {ver['summary']}"
    if not tried:
        why = "; ".join(f"{o.algorithm} h={o.h:g} I_w={o.i_w:g} {o.why}" for o in cands[:2])
        raise InfeasibleError(f"No terrain design of plan auto keeps the guarantee over the DEM in one flight: {why}",
                              constraint="relief")
    raise CheckFailedError("Every terrain design of plan auto was refuted by the Monte Carlo missions over the DEM ("
                           + "; ".join(f"{o.algorithm} {o.why}" for o, *_ in tried[:3])
                           + "); nothing is returned.")
