"""Re-exports at the import paths of the previous release (issue 22 moved the use cases to ``workflows/``).

A module that moved up the layering whole keeps its old name for one release with
``alias(__name__, "skyloc.workflows.x")``: the old name *is* the new module (``sys.modules``), so
``monkeypatch.setattr(old_module, ...)`` still reaches the code. A module some of whose names moved
keeps them with ``__getattr__ = moved("skyloc.workflows.x", [names])``: looked up on first use
(PEP 562). Nothing in skyloc imports the old paths, so no lower layer loads an upper one;
tests/test_layering.py tells these re-exports (listed by tools/import_map.py) from real upward
imports. Remove them in the next release.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterable
from typing import Any

__all__ = ["alias", "moved"]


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
