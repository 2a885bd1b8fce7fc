"""The public kernel surface of :mod:`skyloc.model`: numba machinery and the kernels others call.

Issue 22: no module reaches into another one's private names; the kernels of other packages (the
fused mission kernel of mission/least_squares.py) call the ones below.

The machinery, defined here:

* :class:`LazyKernels` -- a module's numba kernels, jitted (or loaded from numba's on-disk cache) on
  first use, so that importing a module never imports numba;
* :func:`parallel_lock` -- the one lock every parallel numba launch of skyloc takes (numba's default
  "workqueue" threading layer aborts on concurrent launches, docs/decisions/perf.md);
* :func:`serial_kernels` / :func:`serial_kernels_here` -- a worker thread of a parallel mission runs
  the serial (GIL-free) kernels only.

The scalar kernels, defined next to the formula they implement and forwarded from here:

* :func:`node_hash`, :func:`pair_key` (:mod:`~skyloc.model.ranging`) -- the counter-based key of a
  pair (waypoint key, node key) under a mission key (``key_hash(key)``), as
  :func:`~skyloc.model.ranging.keyed_uniforms`;
* :func:`pair_measurement` (:mod:`~skyloc.model.ranging`) -- one pair measured from its key
  (Secs. 3.2, 4.4, 7.5): ``(slant, ground, below, in_range)``, the arithmetic of
  :func:`~skyloc.model.ranging.measure_keyed_at`;
* :func:`solve_node` (:mod:`~skyloc.model.trilateration`) -- Eq. (3.8) of one node over the CSR
  rows ``lo:hi``, the node solver of :func:`~skyloc.model.trilateration.trilaterate_csr`;
* :func:`ensure_compiled` -- jit the two modules' kernels; call it before the first call of a
  kernel that calls one of the above.

Why forwarded, not imported: :class:`LazyKernels` rebinds a kernel's module name to its compiled
dispatcher on first use, and numba resolves ``kernels.pair_measurement`` in a kernel by an
attribute look-up at compile time. A name copied into this module at import time would stay the
plain Python function, which a numba kernel cannot call; the module ``__getattr__`` below always
returns the current binding in the defining module. Call them as ``kernels.NAME`` inside a kernel
(``from skyloc.model import kernels``), after :func:`ensure_compiled`.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # the forwarded kernels, for readers and checkers (run time: __getattr__ below)
    from .ranging import node_hash, pair_key, pair_measurement
    from .trilateration import solve_node

__all__ = ["LazyKernels", "parallel_lock", "serial_kernels", "serial_kernels_here", "ensure_compiled",
           "node_hash", "pair_key", "pair_measurement", "solve_node"]

#: The forwarded scalar kernels: name -> the module of skyloc.model that defines (and compiles) it.
_FORWARDED = {"node_hash": "ranging", "pair_key": "ranging", "pair_measurement": "ranging",
              "solve_node": "trilateration"}


class LazyKernels:
    """numba kernels of one module, jitted (or loaded from numba's on-disk cache) on first use.

    Decorate plain functions with :meth:`register`; :meth:`ensure` imports numba, jits them and
    rebinds their names in the module namespace (so kernels calling kernels see the compiled
    ones, and ``_prange`` becomes ``numba.prange``). Importing the module never imports numba.
    ``error_model="numpy"``: a division by zero gives inf/NaN instead of raising inside ``prange``.
    Parallel launches are serialized by :func:`parallel_lock`.
    """

    def __init__(self, namespace: dict[str, Any]) -> None:
        self._ns = namespace
        self._todo: list[tuple[str, dict[str, Any]]] = []
        self._ready = False
        self._compile_lock = threading.Lock()

    def register(self, **options: Any) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        """A decorator: jit the function with these numba options on :meth:`ensure`."""
        def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
            self._todo.append((fn.__name__, options))
            return fn
        return deco

    def ensure(self) -> None:
        """Jit the registered functions once (in registration order) and rebind their names."""
        if self._ready:
            return
        with self._compile_lock:
            if self._ready:
                return
            import numba

            self._ns["_prange"] = numba.prange
            for name, options in self._todo:
                self._ns[name] = numba.njit(cache=True, error_model="numpy", **options)(self._ns[name])
            self._ready = True


_PARALLEL_LOCK = threading.Lock()


def parallel_lock() -> threading.Lock:
    """The lock that serializes every parallel numba launch of skyloc.

    numba's "workqueue" threading layer aborts on concurrent launches from two Python threads
    (docs/decisions/perf.md).
    """
    return _PARALLEL_LOCK


_THREAD = threading.local()


def serial_kernels() -> bool:
    """True in a thread that runs the serial kernels only (see :func:`serial_kernels_here`)."""
    return getattr(_THREAD, "serial", False)


def serial_kernels_here(on: bool = True) -> None:
    """Make the calling thread use the serial (GIL-free) kernels of the model and mission modules.

    A worker thread of a parallel mission (one core each) sets it.
    """
    _THREAD.serial = bool(on)


def ensure_compiled() -> None:
    """Jit the kernels of :mod:`~skyloc.model.ranging` and :mod:`~skyloc.model.trilateration` (once)."""
    from . import ranging, trilateration  # here: both import this module

    ranging.KERNELS.ensure()
    trilateration.KERNELS.ensure()


def __getattr__(name: str) -> Any:
    """The current binding of a forwarded kernel in its module (the module docstring says why)."""
    module = _FORWARDED.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__package__}.{module}"), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
