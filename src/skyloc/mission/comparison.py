"""Moved: ``compare`` is :mod:`skyloc.workflows.compare` (a use case over the registry; issue 22).

This old name is the new module for one release.
"""

from .._compat import alias

alias(__name__, "skyloc.workflows.compare")
