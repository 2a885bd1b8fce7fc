"""Moved: the planner registry is :mod:`skyloc.workflows.registry` (the application layer, issue 22).

:class:`Param`, :class:`Design` and :class:`CheckResult` are :mod:`skyloc.planning.contract`'s; this
old name is the new module for one release.
"""

from .._compat import alias

alias(__name__, "skyloc.workflows.registry")
