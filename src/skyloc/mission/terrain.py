"""Missions over relief: nodes on the terrain, the drone at its AMSL altitudes (issue 26).

:class:`TerrainSource` is a :class:`~skyloc.mission.source.SimulatedSource` whose world has
heights. The true node antenna is at G(P) + a, G the *true* ground (the DEM plus an error of at
most the DEM accuracy, keyed per node), a drawn in the antenna range; the drone at waypoint i is
at its AMSL altitude z_i plus the altitude error, displaced by the rolling (the noise model of
Secs. 3.2, 4.4, 7.5, keyed per pair as in :func:`~skyloc.model.ranging.keyed_uniforms`). It
measures s' = |W~ P| + e_s and converts with the relative height it *believes*,

    h^ = z_i - B(P^) - a_nom,

B the ground the drone believes in (the DEM, or flat ground at the take-off for a flat planner's
user) read at the node's estimate P^. The protocol's estimate is not known when a pair is
measured, so P^ is modelled as P displaced by a keyed offset of length ``estimate_error``
(default the plan's eps_L: the converged iteration of
:func:`~skyloc.field.terrain_localize.localize_on_dem`, whose DEM read is within eps_L of P):
this is the s_max eps_L term of the vertical budget, exercised. The protocols (OMNI's
Sec. 4.3.3, DIR's Algorithms 2-3) run unchanged on it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..model.ranging import keyed_uniforms
from ..planning.plan import Plan
from ..scenario import Scenario
from .source import RangeBatch, SimulatedSource

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..field.terrain import Ground
    from ..planning.relief import NodeAntenna

__all__ = ["TerrainSource", "simulate_on_terrain"]

# noise streams beyond the four of the flat model (node-keyed: DEM error, antenna, estimate offset)
_NODE_WP = 2**62


class TerrainSource(SimulatedSource):
    """Ranges over relief (module doc).

    Parameters
    ----------
    plan, nodes, scenario, key, record : as :class:`SimulatedSource` (``scenario.drone`` gives the
        drone's errors gamma_d, gamma_h and ``scenario.radio`` r, eps_s; its h is not used).
    z : (n_wp,) AMSL altitude of each waypoint.
    truth : the ground the nodes stand on (a ``Ground``); ``dem_error`` <= its accuracy is added.
    belief : the ground the drone converts with (``truth`` for a DEM plan, flat for a flat planner).
    antenna : :class:`~skyloc.planning.relief.NodeAntenna` (true a uniform in it; the drone assumes the middle).
    estimate_error : length of the offset of the position at which the drone reads ``belief``.
    dem_error : largest DEM error drawn per node (default ``truth.accuracy``).
    """

    def __init__(self, plan: Plan, nodes: np.ndarray, scenario: Scenario, key: int, z: ArrayLike, truth: Ground,
                 belief: Ground, antenna: NodeAntenna, estimate_error: float | None = None,
                 dem_error: float | None = None, record: bool = False, node_keys: np.ndarray | None = None) -> None:
        super().__init__(plan, nodes, scenario, key, record=record, node_keys=node_keys)
        self._z = np.asarray(z, float)
        self._truth, self._belief, self._antenna = truth, belief, antenna
        r, gd = float(scenario.radio.r), float(scenario.drone.gamma_d)
        self._reach = r + gd  # relief may bring a node into range at any ground distance < r
        eps = plan.guarantee.precision if estimate_error is None else estimate_error
        self._est_err = float(eps or 0.0)
        acc = float(truth.accuracy if dem_error is None else dem_error)
        u = keyed_uniforms(key, np.full(self.n_nodes, _NODE_WP, np.int64), self.node_keys, 4)
        self._g_true = truth.height(self._nodes) + acc * (2 * u[0] - 1)
        self._a_true = antenna.lo + (antenna.hi - antenna.lo) * u[1]
        ang = 2 * math.pi * u[2]
        p_hat = self._nodes + self._est_err * np.column_stack([np.cos(ang), np.sin(ang)])
        self._g_belief = belief.height(p_hat)
        self._args = (plan, scenario, key, self._z, truth, belief, antenna, estimate_error, dem_error)

    def subset(self, idx: ArrayLike) -> TerrainSource:
        """A source over the nodes ``idx`` only, each keeping its noise and its drawn heights."""
        idx = np.asarray(idx, np.int64)
        plan, scenario, key, z, truth, belief, antenna, ee, de = self._args
        return TerrainSource(plan, self._nodes[idx], scenario, key, z, truth, belief, antenna, ee, de,
                             node_keys=self.node_keys[idx])

    @property
    def true_heights(self) -> np.ndarray:
        """(n,) AMSL height of each node's antenna (truth side, for diagnostics)."""
        return self._g_true + self._a_true

    def measure(self, wp_idx: ArrayLike, node_idx: ArrayLike) -> RangeBatch:
        """Measurements of the pairs with the true 3-D geometry and the believed relative height."""
        wi, ni = np.broadcast_arrays(np.asarray(wp_idx, np.int64), np.asarray(node_idx, np.int64))
        d, radio = self._scenario.drone, self._scenario.radio
        u = keyed_uniforms(self._key, wi, self.node_keys[ni])
        rho = d.gamma_d * np.sqrt(u[0])
        phi = 2.0 * np.pi * u[1]
        eh = d.gamma_h * (2.0 * u[2] - 1.0)
        es = radio.eps_s * (2.0 * u[3] - 1.0)
        W, P = self._plan.waypoints[wi], self._nodes[ni]
        dz = self._z[wi] + eh - self._g_true[ni] - self._a_true[ni]
        actual = np.sqrt((P[..., 0] - W[..., 0] - rho * np.cos(phi)) ** 2
                         + (P[..., 1] - W[..., 1] - rho * np.sin(phi)) ** 2 + dz ** 2)
        slant = actual + es
        h_hat = self._z[wi] - self._g_belief[ni] - self._antenna.nominal
        below = slant < np.abs(h_hat)
        ground = np.sqrt(np.where(below, 0.0, slant * slant - h_hat * h_hat))
        inr = actual <= radio.r
        batch = RangeBatch(in_range=inr, slant=np.where(inr, slant, 0.0), ground=np.where(inr, ground, 0.0),
                           below=below & inr)
        if self._recorder is not None:
            self._recorder.add(wi, ni, batch)
        return batch


def simulate_on_terrain(plan: Plan, nodes: ArrayLike, scenario: Scenario, seed: int, z: ArrayLike, truth: Ground,
                        belief: Ground, antenna: NodeAntenna,
                        estimate_error: float | None = None, dem_error: float | None = None) -> dict:
    """One mission of the plan's protocol over relief; the errors of the localized nodes.

    Returns a dict: ``errors`` (n,) (NaN where not localized), ``localized``, ``max_error``,
    ``localization`` (the protocol's :class:`~skyloc.mission.result.Localization`).
    """
    from .dir import localize_dir
    from .omni import localize_omni

    nodes = np.asarray(nodes, float).reshape(-1, 2)
    src = TerrainSource(plan, nodes, scenario, seed, z, truth, belief, antenna, estimate_error, dem_error)
    loc = (localize_omni if plan.algorithm == "omni" else localize_dir)(plan, src)
    err = np.hypot(*(loc.estimates - nodes).T)
    ok = loc.localized
    return {"errors": err, "localized": ok, "n_localized": int(ok.sum()), "n": len(nodes),
            "max_error": float(np.nanmax(err[ok])) if ok.any() else math.nan, "localization": loc}
