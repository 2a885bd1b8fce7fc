"""Re-exports at the import paths of the previous release (issue 22 moved the use cases to ``workflows/``).

A module that moved up the layering whole keeps its old name for one release with
``alias(__name__, "skyloc.workflows.x")``: the old name *is* the new module (``sys.modules``), so
``monkeypatch.setattr(old_module, ...)`` still reaches the code. A module some of whose names moved
keeps them with ``__getattr__ = moved("skyloc.workflows.x", [names])``: looked up on first use
(PEP 562). Nothing in skyloc imports the old paths, so no lower layer loads an upper one;
tests/test_layering.py tells these re-exports (listed by tools/import_map.py) from real upward
imports. Remove them in the next release.

:func:`plan_params` is the other compatibility rule: plan files written before the planners put
their per-planner behaviour into ``Plan.params`` get it by algorithm name (:func:`legacy_plan_params`).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterable
from typing import Any

__all__ = ["alias", "moved", "legacy_plan_params", "plan_params"]


def alias(old: str, target: str) -> None:
    """Make the module being imported as ``old`` the module ``target`` (a whole module moved).

    Parameters
    ----------
    old : str
        ``__name__`` of the old module (the one calling this, at its top level).
    target : str
        Absolute name of the module that replaced it, e.g. ``"skyloc.workflows.auto"``.
    """
    sys.modules[old] = importlib.import_module(target)


def moved(target: str, names: Iterable[str] | None = None) -> Callable[[str], Any]:
    """A module ``__getattr__`` forwarding ``names`` (all names when None) to the module ``target``.

    Parameters
    ----------
    target : str
        Absolute name of the module that now holds the names, e.g. ``"skyloc.workflows.registry"``.
    names : iterable of str, optional
        The names that moved; others raise AttributeError. None forwards every name (a whole module moved).

    Returns
    -------
    callable
        ``__getattr__(name)`` for the old module.

    Examples
    --------
    >>> getattr_ = moved("skyloc.workflows.registry", ["get_planner"])
    >>> getattr_("get_planner").__module__
    'skyloc.workflows.registry'
    """
    allowed = None if names is None else frozenset(names)

    def __getattr__(name: str) -> Any:
        if (allowed is not None and name not in allowed) or (allowed is None and name.startswith("__")):
            raise AttributeError(f"module has no attribute {name!r}")
        return getattr(importlib.import_module(target), name)

    return __getattr__


def legacy_plan_params(algorithm: str) -> dict[str, Any]:
    """COMPATIBILITY: the per-planner facts by algorithm name, for plans that do not carry them.

    The planners write these keys into ``Plan.params`` (docs/plan-format.md); a plan file written
    before they did is read with the rule the readers switched on by name until then. This is the
    only place that rule by name remains; remove it when such files need no longer be read.

    Parameters
    ----------
    algorithm : str
        The plan's ``algorithm``.

    Returns
    -------
    dict
        ``antenna_switches`` and ``ranging_hovers`` (the hover at each ranging waypoint:
        ``dir`` the 6 orientations of Table 7.1, ``*-bee`` one ranging hover, others none),
        ``scan_rule`` (``"lattice"`` OMNI / ``"bands"`` DIR: cut between scans and checked so;
        ``"waypoints"``: routed and checked as waypoints), ``scan_overlap`` (the shared scans a
        cut starts from: OMNI 1, DIR 2) and ``yaw`` (``"x-axis"``: DIR keeps its nose on the
        x-axis bearing; ``"free"``).
    """
    if algorithm == "dir":
        return {"antenna_switches": 6, "ranging_hovers": 0, "scan_rule": "bands", "scan_overlap": 2,
                "yaw": "x-axis"}
    if algorithm == "omni":
        return {"antenna_switches": 0, "ranging_hovers": 0, "scan_rule": "lattice", "scan_overlap": 1,
                "yaw": "free"}
    return {"antenna_switches": 0, "ranging_hovers": 1 if algorithm.endswith("bee") else 0,
            "scan_rule": "waypoints", "scan_overlap": 1, "yaw": "free"}


def plan_params(plan: Any) -> dict[str, Any]:
    """``plan.params`` with every key of :func:`legacy_plan_params` it lacks taken by name (COMPATIBILITY).

    Parameters
    ----------
    plan : Plan
        Read: ``algorithm`` and ``params``.

    Returns
    -------
    dict
        A new dict; the plan's own keys win.
    """
    return {**legacy_plan_params(plan.algorithm), **dict(plan.params or {})}
