"""The one exception family a user can cause.

Every error that bad input can trigger (impossible precision, altitude above range,
malformed file) is a :class:`SkylocError`. Its message is one line that names the
violated constraint and a way out; the CLI prints it to stderr and exits with code 2.
"""

from __future__ import annotations

__all__ = ["SkylocError", "ParameterError", "InfeasibleError", "InputFileError"]


class SkylocError(Exception):
    """Root of all user-facing skyloc errors."""


class ParameterError(SkylocError, ValueError):
    """A parameter is outside its valid domain (e.g. a negative spacing)."""


class InfeasibleError(SkylocError):
    """The requested guarantee cannot be met with the given geometry or radio."""


class InputFileError(SkylocError):
    """A file given by the user is missing or malformed."""
