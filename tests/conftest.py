"""Test-wide settings: matplotlib draws to files (the library itself never switches the backend)."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

try:  # no hypothesis deadline anywhere: an example's run time depends on the machine, not on the code
    from hypothesis import settings

    settings.register_profile("skyloc", deadline=None)
    settings.load_profile("skyloc")
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    pass
