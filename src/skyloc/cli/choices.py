"""Shell completion for options whose values are a set known only at run time or checked by the library.

Options with a fixed set are typed ``Literal[...]`` where they are declared (typer makes them a
choice: checked, listed in ``--help``, completed). The ones here keep the library's own check and
its message (an extensible registry such as the TSP backends, repeatable options, planner
parameters declared in the registry) and only gain completion (``skyloc --install-completion``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable


def completer(values: Iterable[str] | Callable[[], Iterable[str]]) -> Callable[[str], list[str]]:
    """A typer ``autocompletion`` callback offering ``values`` (or what ``values()`` returns) that start as typed."""

    def complete(incomplete: str) -> list[str]:
        pool = values() if callable(values) else values
        return [v for v in pool if v.startswith(incomplete)]

    return complete


def tsp_backends() -> list[str]:
    """The registered TSP backends (imported only when a shell asks)."""
    from ..planning.tsp import tsp_methods

    return tsp_methods()


def experiment_ids() -> list[str]:
    """``skyloc reproduce``'s arguments: every registered experiment and ``all``."""
    from ..experiments.registry import all_experiments

    return [e.id for e in all_experiments()] + ["all"]


def simulated_planners() -> list[str]:
    """The planners with a simulator (``compare``, ``sweep``)."""
    from ..workflows.registry import planners

    return [e.name for e in planners() if e.simulate is not None]


def attack_strategies() -> list[str]:
    """The adversary strategies of ``secure attack --strategy``."""
    from ..secure.adversaries import STRATEGIES

    return list(STRATEGIES)
