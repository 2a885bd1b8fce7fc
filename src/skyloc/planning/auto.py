"""Moved: ``plan auto`` is :mod:`skyloc.workflows.auto` (a use case: it plans, checks and flies missions; issue 22).

This old name is the new module for one release.
"""

from .._compat import alias

alias(__name__, "skyloc.workflows.auto")
