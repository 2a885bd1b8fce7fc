"""Range logs of simulated missions: what ``--log-out`` writes, and the closed-loop test logs.

:func:`record_to_log_arrays` turns what a protocol measured on a
:class:`~skyloc.mission.source.SimulatedSource` (``record=True``) into the plain arrays of
:func:`~skyloc.localize.rangelog.write_range_log`: the logged drone position is the *nominal*
waypoint (what GPS reports), the range is the one measured from the actual, displaced drone
(:func:`~skyloc.model.ranging.measure_keyed`), the time is the flight time to the waypoint.
:func:`simulate_log` flies a plan with a protocol, records it and optionally lengthens a fraction
of the ranges by 1-20 m (non-line-of-sight outliers), returning the arrays and the truth.
:func:`write_example` writes ``examples/range_log.csv`` and its truth file.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..seeding import SeedLike, as_generator

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..mission.result import MissionResult
    from ..mission.source import RangeRecord
    from ..planning.plan import Plan
    from ..scenario import Scenario

__all__ = ["SimulatedLog", "EXAMPLE", "record_to_log_arrays", "simulate_log", "write_example"]


def record_to_log_arrays(plan: Plan, record: RangeRecord, speed: float = 5.0, hold: float = 1.0,
                         node_names: ArrayLike | None = None) -> dict:
    """Arrays for :func:`~skyloc.localize.rangelog.write_range_log` from a protocol's :class:`RangeRecord`.

    Parameters
    ----------
    plan : the plan flown (waypoint indices of ``record`` refer to it).
    record : :class:`~skyloc.mission.source.RangeRecord` (wp, node, slant, altitude, orientation).
    speed : drone speed (m/s) along the waypoints, for the ``time`` column.
    hold : hover time (s) at each waypoint.
    node_names : optional id string per node index (default ``"n<index>"``).

    Every range is kept, also one below the altitude (noise right above a node): the error model
    of the localizer takes it (:func:`skyloc.localize.certify.annulus_bounds`).
    Returns a dict with keys ``time, node, x, y, z, range_, orientation`` (orientation only if
    the record has one) and ``dropped`` (0: kept for callers that report it).
    """
    rec = record.sorted()
    w = np.asarray(plan.waypoints, float)
    seg = np.r_[0.0, np.cumsum(np.hypot(*np.diff(w, axis=0).T))] if len(w) else np.zeros(0)
    t = seg / speed + hold * np.arange(len(w))
    keep = np.ones(len(rec.slant), bool)
    wi, ni = rec.wp[keep], rec.node[keep]
    names = np.asarray([f"n{i}" for i in ni] if node_names is None else np.asarray(node_names, object)[ni], object)
    out = {"time": t[wi], "node": names, "x": w[wi, 0], "y": w[wi, 1],
           "z": np.full(len(wi), float(rec.altitude)), "range_": rec.slant[keep], "dropped": int((~keep).sum())}
    if (rec.orientation >= 0).any():
        out["orientation"] = rec.orientation[keep]
    return out


@dataclass(frozen=True)
class SimulatedLog:
    """A simulated range log: the writer's arrays, which rows are NLOS, and the truth."""

    arrays: dict
    nlos: np.ndarray          # (m,) bool, the rows lengthened
    lengthening: np.ndarray   # (m,) metres added (0 where not NLOS)
    truth: dict               # node name -> (x, y)


def simulate_log(plan: Plan, nodes: ArrayLike, scenario: Scenario, key: int, protocol: str = "omni",
                 nlos_fraction: float = 0.0, nlos_range: tuple[float, float] = (1.0, 20.0), seed: SeedLike = 0,
                 speed: float = 5.0) -> SimulatedLog:
    """Fly ``plan`` with the OMNI or DIR protocol, record its ranges, lengthen a fraction of them.

    Parameters
    ----------
    plan, nodes, scenario, key : as for :func:`~skyloc.mission.omni.simulate_omni` (noise key).
    protocol : ``"omni"`` or ``"dir"`` (DIR logs carry the orientation of Tab. 7.1).
    nlos_fraction : fraction of the rows lengthened by a uniform amount in ``nlos_range`` (m).
    seed : randomness of the NLOS injection.
    """
    from ..mission.source import SimulatedSource

    simulate: Callable[..., MissionResult]
    if protocol == "omni":
        from ..mission.omni import simulate_omni as simulate
    elif protocol == "dir":
        from ..mission.dir import simulate_dir as simulate
    else:
        raise ValueError(f"protocol must be 'omni' or 'dir', got {protocol!r}")
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    src = SimulatedSource(plan, nodes, scenario, key, record=True)
    simulate(plan, nodes, scenario, key, source=src)
    arrays = record_to_log_arrays(plan, src.record(), speed=speed)
    rng = as_generator(seed)
    m = len(arrays["time"])
    nlos = rng.random(m) < nlos_fraction
    extra = np.where(nlos, rng.uniform(*nlos_range, m), 0.0)
    arrays["range_"] = arrays["range_"] + extra
    truth = {f"n{i}": (float(x), float(y)) for i, (x, y) in enumerate(nodes)}
    return SimulatedLog(arrays=arrays, nlos=nlos, lengthening=extra, truth=truth)


#: The shipped example: a small OMNI mission (a few hundred ranges) with drone position errors
#: and a few NLOS outliers.
EXAMPLE = dict(area=(60.0, 40.0), h=10.0, r=50.0, eps_s=0.10, gamma_d=0.3, gamma_h=0.1, precision=2.0, i_w=5.0,
               nodes=8, seed=7, nlos_fraction=0.04)


def write_example(log_path: str | os.PathLike, truth_path: str | os.PathLike, c: dict | None = None) -> SimulatedLog:
    """Write the example range log and its truth file (``node,x,y``), both atomically.

    The plan is OMNI for ``c['precision']`` in a world with the drone errors of ``c``; the log is
    what the OMNI protocol measured, ``c['nlos_fraction']`` of its ranges lengthened by 1-20 m.
    """
    from .._io import atomic_output
    from ..mission.campaign import campaign_deployment, campaign_noise_key
    from ..planning.omni import plan_omni
    from ..scenario import Area, Drone, Radio, Scenario
    from .rangelog import write_range_log

    c = dict(EXAMPLE, **(c or {}))
    world = Scenario(Area(*c["area"]), Radio(r=c["r"], eps_s=c["eps_s"]),
                     Drone(h=c["h"], gamma_d=c["gamma_d"], gamma_h=c["gamma_h"]))
    plan = plan_omni(Scenario(world.area, world.radio, world.drone), c["precision"], c["i_w"])
    nodes = campaign_deployment(world, c["nodes"], c["seed"], 0)
    log = simulate_log(plan, nodes, world, campaign_noise_key(c["seed"], 0), "omni", c["nlos_fraction"],
                       seed=c["seed"])
    a = log.arrays
    write_range_log(log_path, a["time"], a["node"], a["x"], a["y"], a["z"], a["range_"], a.get("orientation"))
    with atomic_output(truth_path) as fh:
        fh.write("node,x,y\n")
        for name, (x, y) in log.truth.items():
            fh.write(f"{name},{x:.6f},{y:.6f}\n")
    return log


def read_truth(path: str | os.PathLike) -> dict:
    """Read a truth file ``node,x,y`` into ``{node: (x, y)}``."""
    import pandas as pd

    df = pd.read_csv(Path(path), dtype={"node": str}, keep_default_na=False)
    return {str(r.node): (float(r.x), float(r.y)) for r in df.itertuples()}
