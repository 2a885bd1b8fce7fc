"""Seed handling in one place.

Every function that draws random numbers takes ``seed: int | numpy.random.Generator | None``
and normalizes it with :func:`as_generator`. Independent streams for parallel tasks
(missions, deployments) come from :func:`spawn`, built on ``SeedSequence.spawn``, so a
result can be recomputed exactly from its recorded integer seed and task index.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SeedLike", "as_generator", "spawn", "task_generator"]

SeedLike = int | np.random.Generator | np.random.SeedSequence | None


def as_generator(seed: SeedLike) -> np.random.Generator:
    """Return a ``numpy.random.Generator`` for ``seed`` (a Generator is returned unchanged)."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def spawn(seed: int | np.random.SeedSequence, n: int) -> list[np.random.Generator]:
    """``n`` independent generators derived from ``seed`` with ``SeedSequence.spawn``."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return [np.random.default_rng(s) for s in ss.spawn(n)]


def task_generator(seed: int, *task: int) -> np.random.Generator:
    """The generator of one task, addressed by integers (e.g. ``(config, mission)``).

    Equal to the stream ``SeedSequence(seed, spawn_key=task)``: a task can be recomputed
    alone, in any order and on any worker, which is what resumable campaigns need.
    """
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(int(t) for t in task)))
