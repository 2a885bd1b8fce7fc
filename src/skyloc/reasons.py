"""One vocabulary of per-node outcomes, shared by every protocol, summary and JSON output.

A localization protocol (OMNI, DIR, generic least squares, a real range log) ends each node with a
:class:`Reason`: ``LOCALIZED`` or why not. The integer values are stable (they are stored in
arrays, result files and cached experiment parts); the labels are what summaries and ``--json``
print.

>>> Reason.DEGENERATE.label
'degenerate geometry'
>>> Reason.label_of(4)
'out of range'
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = ["Reason", "count_reasons"]


class Reason(IntEnum):
    """Why a node has (or has not) a position.

    An :class:`~enum.IntEnum`: the codes are the integers stored in arrays and result files, the
    members compare equal to them.

    Parameters
    ----------
    value : int
        A code 0..7 (``Reason(4) is Reason.OUT_OF_RANGE``); any other value raises ValueError.

    Attributes
    ----------
    ======================  ===========================================================
    ``LOCALIZED``           a position within the protocol's rules
    ``TOO_FEW``             fewer usable ranges than the protocol needs
    ``DEGENERATE``          collinear ranging waypoints (the mirror alias, Fig. 3.8a)
    ``NOT_FLOWN``           the ranging waypoints the protocol chose are not on the path
    ``OUT_OF_RANGE``        no waypoint heard the node
    ``NOT_CONVERGED``       the least-squares solver did not converge
    ``INCONSISTENT``        the ranges contradict each other beyond the error model
                            (e.g. non-line-of-sight outliers that cannot be explained)
    ``REJECTED``            a secure protocol rejected the position (ch. 5)
    ======================  ===========================================================

    Examples
    --------
    >>> Reason(4), Reason(4).label, Reason.LOCALIZED == 0
    (<Reason.OUT_OF_RANGE: 4>, 'out of range', True)
    """

    LOCALIZED = 0
    TOO_FEW = 1
    DEGENERATE = 2
    NOT_FLOWN = 3
    OUT_OF_RANGE = 4
    NOT_CONVERGED = 5
    INCONSISTENT = 6
    REJECTED = 7

    @property
    def label(self) -> str:
        """Human label used in summaries and JSON."""
        return _LABELS[self]

    @classmethod
    def label_of(cls, code: int) -> str:
        """Label of an integer code (``str(code)`` for unknown codes).

        Parameters
        ----------
        code : int
            A :class:`Reason` code, or any integer.

        Returns
        -------
        str
        """
        try:
            return cls(int(code)).label
        except ValueError:
            return str(code)


_LABELS = {
    Reason.LOCALIZED: "localized",
    Reason.TOO_FEW: "too few measurements",
    Reason.DEGENERATE: "degenerate geometry",
    Reason.NOT_FLOWN: "ranging waypoints not flown",
    Reason.OUT_OF_RANGE: "out of range",
    Reason.NOT_CONVERGED: "not converged",
    Reason.INCONSISTENT: "inconsistent ranges",
    Reason.REJECTED: "rejected",
}


def count_reasons(reason: np.ndarray) -> dict[str, int]:
    """Count the not-localized codes of ``reason`` by label, e.g. ``{"out of range": 3}``.

    Parameters
    ----------
    reason : array_like of int
        One :class:`Reason` code per node.

    Returns
    -------
    dict of str to int
        Label -> number of nodes, for every code other than ``LOCALIZED`` that occurs.

    Examples
    --------
    >>> count_reasons(np.array([0, 4, 4, 2]))
    {'degenerate geometry': 1, 'out of range': 2}
    """
    codes, counts = np.unique(np.asarray(reason, np.int64), return_counts=True)
    return {Reason.label_of(c): int(k) for c, k in zip(codes, counts) if c != Reason.LOCALIZED}
