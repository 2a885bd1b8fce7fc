"""Moved: the thesis planners' registry entries are :mod:`skyloc.workflows.catalog` (issue 22).

This old name is the new module for one release.
"""

from .._compat import alias

alias(__name__, "skyloc.workflows.catalog")
