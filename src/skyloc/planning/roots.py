"""``brentq``: scipy's Brent root finder for the planners' inverse designs, without scipy.optimize's start-up.

OMNI's d_min (Eq. 4.4), DIR's d_min (Eq. 7.2) and the design limits are roots of scalar functions
found by ``scipy.optimize.brentq``. Importing ``scipy.optimize`` costs about 0.4-0.8 s (it loads
scipy's array-API layer, which loads numpy.f2py, numpy.testing, ...): more than a whole
``skyloc plan omni`` without it (issue 27). A hand-written solver would not do: the plans (and so the
protocol fingerprints and every printed d_min) depend on the last bits of the root, which only the
same iteration gives. So this module calls the same compiled routine, ``scipy.optimize._zeros``,
loaded from scipy's installed files without running ``scipy/optimize/__init__.py``; where that private
module is not found (another scipy layout) it falls back to ``scipy.optimize.brentq`` itself.
``tests/test_roots.py`` checks the two give the same bits (docs/decisions/perf.md, sec. 11).
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import math
import sys
from collections.abc import Callable
from typing import Any

__all__ = ["brentq"]

#: scipy.optimize.brentq's default tolerances and its smallest accepted rtol (4 machine epsilons).
_XTOL, _RTOL, _MAXITER = 2e-12, 8.881784197001252e-16, 100
_MIN_RTOL = 4 * sys.float_info.epsilon

_zeros: Any = None


def _compiled() -> Any:
    """The compiled ``scipy.optimize._zeros`` module (cached), or None where it cannot be loaded alone."""
    global _zeros
    if _zeros is None:
        _zeros = sys.modules.get("scipy.optimize._zeros") or _load() or False
    return _zeros or None


def _load() -> Any:
    try:
        scipy_spec = importlib.util.find_spec("scipy")
        if scipy_spec is None or not scipy_spec.submodule_search_locations:
            return None
        import scipy  # noqa: F401  (scipy/__init__ is cheap; the extension needs it initialised)

        dirs = [f"{d}/optimize" for d in scipy_spec.submodule_search_locations]
        found = importlib.machinery.PathFinder.find_spec("_zeros", dirs)
        if found is None or not isinstance(found.loader, importlib.machinery.ExtensionFileLoader):
            return None
        spec = importlib.util.spec_from_file_location("scipy.optimize._zeros", found.origin)
        if spec is None or spec.loader is None:
            return None
        module = importlib.util.module_from_spec(spec)  # registers itself, as `import scipy.optimize` would
        spec.loader.exec_module(module)
        return module if callable(getattr(module, "_brentq", None)) else None
    except (ImportError, OSError, AttributeError):
        return None


def _no_nan(f: Callable[[float], float]) -> Callable[..., float]:
    """``f`` refusing a NaN value (scipy.optimize.brentq's check: a NaN cannot be bracketed)."""

    def g(x: float, *args: Any) -> float:
        fx = f(x, *args)
        if math.isnan(fx):
            raise ValueError(f"The function value at x={x} is NaN; solver cannot continue.")
        return fx

    return g


def brentq(f: Callable[[float], float], a: float, b: float, xtol: float = _XTOL, rtol: float = _RTOL,
           maxiter: int = _MAXITER) -> float:
    """A root of ``f`` in the bracket [a, b] (f(a) and f(b) of opposite signs), by Brent's method.

    The result of ``scipy.optimize.brentq(f, a, b, xtol=xtol, rtol=rtol, maxiter=maxiter)``, bit for
    bit: within ``xtol + rtol |x|`` of a root.

    Parameters
    ----------
    f : callable
        Continuous scalar function of one float.
    a, b : float
        The bracket's ends.
    xtol, rtol : float, optional
        Absolute and relative tolerance on the root (rtol >= 4 machine epsilons).
    maxiter : int, optional
        Iteration limit (RuntimeError beyond it).

    Returns
    -------
    float
        The root.

    Raises
    ------
    ValueError
        f(a) and f(b) of the same sign, a NaN value, or a tolerance out of range.

    Examples
    --------
    >>> round(brentq(lambda x: x * x - 2.0, 0.0, 2.0), 12)
    1.414213562373
    """
    if xtol <= 0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < _MIN_RTOL:
        raise ValueError(f"rtol too small ({rtol:g} < {_MIN_RTOL:g})")
    zeros = _compiled()
    if zeros is None:
        from scipy.optimize import brentq as scipy_brentq

        return float(scipy_brentq(f, a, b, xtol=xtol, rtol=rtol, maxiter=maxiter))
    return float(zeros._brentq(_no_nan(f), float(a), float(b), float(xtol), float(rtol), int(maxiter), (),
                               False, True))
