"""The one exception family a user can cause.

Every error that bad input can trigger (impossible precision, altitude above range,
malformed file, unwritable output) is a :class:`SkylocError`. Its message is one line that names
the violated constraint and a way out; the CLI prints it to stderr and exits with code 2.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["SkylocError", "ParameterError", "InfeasibleError", "InputFileError", "OutputError",
           "CheckFailedError", "NoResultError"]


class SkylocError(Exception):
    """Root of all user-facing skyloc errors: catch this one to catch every user mistake.

    Parameters
    ----------
    message : str
        One line naming the problem (the option or parameter as the user gave it, in the user's
        units) and a way out.

    See Also
    --------
    ParameterError, InfeasibleError, InputFileError, OutputError, CheckFailedError

    Examples
    --------
    >>> import skyloc
    >>> try:
    ...     skyloc.Area(-1, 500)
    ... except skyloc.SkylocError as exc:
    ...     print(exc)
    The 'qx' parameter of Area must be > 0. Got -1 instead.
    """


class ParameterError(SkylocError, ValueError):
    """A parameter is outside its valid domain (e.g. a negative spacing).

    Also a :class:`ValueError`, so code written against the standard exceptions still catches it.

    Parameters
    ----------
    message : str
        ``The '<name>' parameter of <where> must be <rule>. Got <value> instead.`` for the
        declarative checks (:mod:`skyloc._validate`), or one line naming the CLI option.

    Examples
    --------
    >>> import skyloc
    >>> try:
    ...     skyloc.Radio(r=150, error="laplace")
    ... except ValueError as exc:
    ...     print(type(exc).__name__, exc)
    ParameterError The 'error' parameter of Radio must be 'uniform' or 'gaussian'. Got 'laplace' instead.
    """


class InfeasibleError(SkylocError):
    """The requested guarantee cannot be met with the given geometry or radio.

    Besides its one-line message it carries, as data, the ``constraint`` that fails (e.g.
    ``"Eq. (4.2)"``) and ``suggestions``: parameter values that would work, keyed by parameter
    name (e.g. ``{"i_w": 14.92, "h": 44.1}``), so that callers (``plan auto``, the registry's
    ``design``) can act on them without parsing text.

    Parameters
    ----------
    message : str
        One line: the constraint that fails, in the user's terms, and a way out.
    constraint : str, optional
        The equation, theorem or rule that fails, e.g. ``"Eq. (4.2)"``.
    suggestions : mapping of str to float, optional
        Parameter values (SI units, keyed by the parameter's keyword) that would be feasible.

    Attributes
    ----------
    constraint : str or None
        As given.
    suggestions : dict of str to float
        A copy of ``suggestions`` (empty when none were given).

    Examples
    --------
    >>> exc = InfeasibleError("I_w = 20 m is too large (Eq. 4.2).", constraint="Eq. (4.2)",
    ...                       suggestions={"i_w": 14.92})
    >>> exc.constraint, exc.suggestions, str(exc)
    ('Eq. (4.2)', {'i_w': 14.92}, 'I_w = 20 m is too large (Eq. 4.2).')
    """

    def __init__(self, message: str, constraint: str | None = None,
                 suggestions: Mapping[str, float] | None = None) -> None:
        super().__init__(message)
        self.constraint = constraint
        self.suggestions = dict(suggestions or {})


class InputFileError(SkylocError):
    """A file given by the user is missing or malformed.

    Parameters
    ----------
    message : str
        One line naming the file (and line, when there is one) and what is wrong with it.

    Examples
    --------
    >>> from skyloc import load_deployment_csv
    >>> try:
    ...     load_deployment_csv("no-such-file.csv")
    ... except InputFileError as exc:
    ...     print(exc)
    Deployment file no-such-file.csv does not exist.
    """

    # set only on a range log refused for its bad rows (skyloc.localize.solve.localize_log), absent
    # otherwise (read with getattr): the BadRow list and their total count
    bad_rows: list
    n_bad: int


class OutputError(SkylocError):
    """An output file cannot be written (missing folder, a folder in its place, disk full, ...).

    Parameters
    ----------
    message : str
        One line naming the path and the reason.
    """


class CheckFailedError(SkylocError):
    """A plan or result failed its independent checker: it is not printed or written as a success.

    Parameters
    ----------
    message : str
        One line naming what failed the check.
    """


class NoResultError(SkylocError):
    """A command ran to the end but produced nothing usable (e.g. no node of a range log localized).

    Its outputs are written (they say why); the CLI then prints this one line and exits with code 2,
    so a script never takes an empty result for a success.
    """


def caused_by_interrupt(exc: BaseException | None) -> bool:
    """True when a KeyboardInterrupt is in ``exc``'s cause or context chain.

    A Ctrl-C that lands inside compiled code (a numba dispatcher returning, a C++ search) comes
    back wrapped, e.g. as ``SystemError(... returned a result with an exception set)`` raised from
    the KeyboardInterrupt; the CLI and the TSP backends treat it as the interrupt it is.
    """
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False
