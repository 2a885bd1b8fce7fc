"""Many missions over random deployments, shared by every planner (Secs. 4.4, 7.5).

Mission ``i`` of a campaign with master seed ``s`` uses the deployment drawn from
``task_generator(s, i, 0)`` and the measurement noise keyed by ``task_generator(s, i, 1)``: so
OMNI and DIR compared on the same seed see the same deployments, and any single mission can
be recomputed alone.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from ..planning.plan import Plan
from ..scenario import DEFAULT_CELL, Scenario, deploy_cells, deploy_uniform
from ..seeding import task_generator
from .result import MissionResult

__all__ = ["Simulator", "campaign_deployment", "campaign_noise_key", "run_campaign"]


#: A mission simulator: ``simulate(plan, nodes, scenario, seed, **options) -> MissionResult``. A
#: Callable of any arguments: each protocol has its own keyword options, which a Protocol with
#: ``**options`` would refuse (a callable matches it only if it takes every keyword).
Simulator = Callable[..., MissionResult]


def campaign_deployment(scenario: Scenario, n_nodes: int, seed: int, mission: int,
                        deployment: str = "cells", cell: float = DEFAULT_CELL) -> np.ndarray:
    """Deployment of mission ``mission``: ``"cells"`` (Sec. 4.4 rule) or ``"uniform"``."""
    rng = task_generator(seed, mission, 0)
    if deployment == "cells":
        return deploy_cells(scenario.area, n_nodes, rng, cell=cell)
    if deployment == "uniform":
        return deploy_uniform(scenario.area, n_nodes, rng)
    from ..exceptions import ParameterError

    raise ParameterError(f"Unknown deployment {deployment!r}; use 'cells' or 'uniform'.")


def campaign_noise_key(seed: int, mission: int) -> int:
    """Integer key of the measurement noise of mission ``mission``."""
    return int(task_generator(seed, mission, 1).integers(0, 2**63 - 1))


def run_campaign(simulate: Simulator, plan: Plan, scenario: Scenario, n_nodes: int, missions: int,
                 seed: int = 0, deployment: str = "cells", cell: float = DEFAULT_CELL,
                 progress: Callable[..., Iterable] | None = None, fixed_nodes: np.ndarray | None = None,
                 **options) -> list[MissionResult]:
    """Run ``missions`` missions of ``simulate`` on fresh deployments of ``n_nodes`` nodes.

    With ``fixed_nodes`` (e.g. a deployment read from CSV) every mission flies over those nodes
    and only the measurement noise changes from mission to mission. Mission i's deployment and
    noise derive from ``(seed, i)`` alone, so every planner compared on a campaign sees the same
    ones and one mission can be recomputed by itself (Sec. 7.5's protocol: M missions per point).

    Parameters
    ----------
    simulate : callable
        ``simulate(plan, nodes, scenario, key, **options) -> MissionResult`` (e.g. ``simulate_dir``).
    plan : Plan
        The path flown by every mission.
    scenario : Scenario
        Area, radio and drone of the deployments and of the measurement model.
    n_nodes : int
        Nodes per deployment.
    missions : int
        Number of missions M.
    seed : int, optional
        Master seed of the campaign.
    deployment : {"cells", "uniform"}, optional
        One node per cell of side ``cell`` (Sec. 4.4) or uniform over the area.
    cell : float, optional
        Cell side (m) of the ``"cells"`` deployment.
    progress : callable, optional
        A progress wrapper ``progress(iterable, total=, description=)``.
    fixed_nodes : array of shape (n, 2), optional
        Fly every mission over these nodes instead of fresh deployments.
    **options
        Passed to ``simulate``.

    Returns
    -------
    list of MissionResult
        One result per mission, in mission order.

    Examples
    --------
    >>> from skyloc import Area, Drone, Radio, Scenario, plan_dir, simulate_dir
    >>> sc = Scenario(Area(200, 150), Radio(r=150), Drone(h=15))
    >>> results = run_campaign(simulate_dir, plan_dir(sc, 0.6, 5.0), sc, n_nodes=30, missions=3, seed=0)
    >>> len(results), all(r.worst_error <= 0.6 for r in results)
    (3, True)
    """
    it: Iterable[int] = range(missions)
    if progress is not None:
        it = progress(it, total=missions, description=f"{plan.algorithm} missions")
    out = []
    for i in it:
        nodes = (np.asarray(fixed_nodes, float) if fixed_nodes is not None
                 else campaign_deployment(scenario, n_nodes, seed, i, deployment, cell))
        out.append(simulate(plan, nodes, scenario, campaign_noise_key(seed, i), **options))
    return out
