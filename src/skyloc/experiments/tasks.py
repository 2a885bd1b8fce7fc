"""Tasks: the independent units of work an experiment (or a sweep) declares.

A :class:`Task` names a module-level function by ``module:qualname`` and the keyword
parameters it is called with (JSON values only: numbers, strings, booleans, lists, mappings).
A task is a pure function of its parameters -- every random stream it needs is derived from
integer seeds among them (``skyloc.seeding.task_generator``) -- so it can run on any worker, in
any order, and its result can be stored under a key of its parameters (:mod:`.store`).

Results are JSON-able values; the runner always hands the reduce step the *decoded stored*
value (:func:`encode` then :func:`decode`), so a fresh run and a resumed one see the same bits.

This module is imported by the experiment modules (it is part of their code fingerprint): keep
it small and free of run-time machinery.
"""

from __future__ import annotations

import hashlib
import importlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Task", "task", "encode", "decode", "canonical", "resolve"]


def canonical(obj: Any) -> str:
    """Canonical JSON of ``obj`` (sorted keys, no spaces): equal parameters give equal text.

    Floats are written with ``repr`` (shortest round-trip form), so 0.3 and 0.30000000000000004
    are different parameters, as they should be.
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def encode(value: Any) -> str:
    """JSON text of a task result (NaN and infinities allowed: Python's JSON round-trips them)."""
    return json.dumps(value, separators=(",", ":"), allow_nan=True)


def decode(text: str) -> Any:
    """Inverse of :func:`encode`."""
    return json.loads(text)


def _freeze(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return tuple(sorted((str(k), _freeze(v)) for k, v in obj.items()))
    if isinstance(obj, (list, tuple)):
        return ("__list__",) + tuple(_freeze(v) for v in obj)
    return obj


@dataclass(frozen=True)
class Task:
    """One unit of work: ``resolve(fn)(**params)``.

    Attributes
    ----------
    fn : ``"package.module:function"`` of a module-level function.
    params : its keyword arguments (JSON values; integer seeds among them).
    cost : relative cost estimate used to schedule long tasks first (not part of the key).
    label : short human-readable name (progress, warnings); not part of the key.
    """

    fn: str
    params: Mapping[str, Any]
    cost: float = field(default=1.0, compare=False)
    label: str = field(default="", compare=False)

    def __hash__(self) -> int:
        return hash((self.fn, _freeze(self.params)))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Task) and self.fn == other.fn and canonical(self.params) == canonical(other.params)

    @property
    def module(self) -> str:
        """The module of the task's function (the part of ``fn`` before the colon)."""
        return self.fn.partition(":")[0]

    def params_json(self) -> str:
        """The task's parameters as canonical JSON (its key in the store)."""
        return canonical(self.params)

    def key(self, experiment: str, seed: int, code: str) -> str:
        """Store key: a hash of (experiment, function, parameters, master seed, code fingerprint)."""
        text = canonical({"exp": experiment, "fn": self.fn, "params": self.params, "seed": int(seed),
                          "code": code})
        return hashlib.sha256(text.encode()).hexdigest()

    def run(self) -> Any:
        """Call the function here (in this process)."""
        return resolve(self.fn)(**self.params)


def task(func: Callable, cost: float = 1.0, label: str = "", **params: Any) -> Task:
    """The task calling module-level ``func(**params)``."""
    return Task(f"{func.__module__}:{func.__qualname__}", params, cost=cost, label=label)


def resolve(fn: str) -> Callable:
    """The function named ``module:qualname``."""
    module, _, name = fn.partition(":")
    obj: Any = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj
