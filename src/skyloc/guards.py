"""Guards on the size of the work a command is about to start.

A typo (``--iw 1e-4``, ``--range 1e9``, ``--nodes 1e8``) must not start hours of computation or
eat all the memory: commands estimate the waypoints, (waypoint, node) pairs and memory before they
start, and refuse above a limit with one line naming the estimate and the option to change.
"""

from __future__ import annotations

import math

from .exceptions import ParameterError

__all__ = ["MAX_WAYPOINTS", "MAX_PAIRS", "MAX_MEMORY_BYTES", "check_waypoints", "check_pairs", "check_memory",
           "estimate_pairs", "estimate_localizer_bee_waypoints", "estimate_verifier_bee_waypoints"]

#: A plan with more waypoints than this is refused (2e6 waypoints: a 20 km x 20 km OMNI plan at I_w = 2 m).
MAX_WAYPOINTS = 2_000_000
#: Simulated (waypoint, node) exchanges above this are refused (about half an hour of simulation here).
MAX_PAIRS = 2e10
#: Memory a command may plan to allocate (bytes).
MAX_MEMORY_BYTES = 8 * 2**30


def check_waypoints(n: float, what: str = "The plan", hint: str = "raise --iw or plan a smaller area") -> None:
    """Refuse a plan of more than :data:`MAX_WAYPOINTS` waypoints."""
    if not math.isfinite(n) or n > MAX_WAYPOINTS:
        raise ParameterError(f"{what} would have {_fmt(n)} waypoints (limit {_fmt(MAX_WAYPOINTS)}): {hint}.")


def estimate_pairs(n_waypoints: float, n_nodes: float, reach: float, area_m2: float, missions: int = 1) -> float:
    """Estimated (waypoint, node) pairs within reach over a campaign.

    Each node hears the waypoints of a disc of radius ``reach`` (at the plan's waypoint density),
    at most all of them.
    """
    density = n_waypoints / max(area_m2, 1.0)
    per_node = min(n_waypoints, density * math.pi * reach * reach)
    return per_node * n_nodes * missions


def estimate_localizer_bee_waypoints(qx: float, qy: float, r: float, h: float) -> float:
    """An upper bound of LocalizerBee's lattice points on a QX x QY area (Sec. 5.5), before building it.

    The triangles' sides are at most L_max = sqrt(r^2 - h^2); a row of ``ceil(QX / L_max)``
    triangles has at most that many plus two points, and the rows are at least
    ``sqrt(3) / 2 L_max`` apart (``planning.bees.localizer_grid``). 0 when r <= h (the planner refuses
    that itself, naming both).
    """
    if not (r > h >= 0):
        return 0.0
    l_max = math.sqrt(r * r - h * h)
    return (math.ceil(qx / l_max) + 2.0) * (math.ceil(qy / (math.sqrt(3.0) / 2.0 * l_max)) + 1.0)


def estimate_verifier_bee_waypoints(n_nodes: float) -> float:
    """The waypoints of a VerifierBee / PreciseVerifierBee plan: three per prior, and home (Secs. 5.6-5.7)."""
    return 3.0 * n_nodes + 1.0


def check_pairs(pairs: float, hint: str = "fewer --nodes or --missions, or a larger --iw") -> None:
    """Refuse a campaign of more than :data:`MAX_PAIRS` simulated exchanges."""
    if not math.isfinite(pairs) or pairs > MAX_PAIRS:
        raise ParameterError(f"This campaign would simulate about {_fmt(pairs)} ranging exchanges (limit "
                             f"{_fmt(MAX_PAIRS)}): {hint}.")


def check_memory(n_bytes: float, what: str, hint: str) -> None:
    """Refuse work that would allocate more than :data:`MAX_MEMORY_BYTES`."""
    if not math.isfinite(n_bytes) or n_bytes > MAX_MEMORY_BYTES:
        raise ParameterError(f"{what} needs about {n_bytes / 2**30:.3g} GiB of memory (limit "
                             f"{MAX_MEMORY_BYTES / 2**30:g} GiB): {hint}.")


def _fmt(x: float) -> str:
    return f"{x:,.0f}" if math.isfinite(x) and x < 1e15 else f"{x:.3g}"
