"""The registry of named experiments, one per thesis table or figure (ids like ``fig3.9``, ``tab4.1``).

An experiment is a grid of independent tasks and a reduce step, registered with
:func:`experiment`: ``tasks(ctx) -> list[Task]`` declares the tasks (parameter point x
deployment seed, see :mod:`skyloc.experiments.tasks`; closed-form experiments declare none) and
the decorated ``reduce(ctx, results) -> Report`` receives every task's result
(``results[task]``), writes its data with ``ctx.write_table`` and its plot with
``ctx.save_figure``, and returns a :class:`Report` putting the thesis's value or claim beside
ours. The runner (:mod:`skyloc.experiments.runner`) executes the tasks (on any executor, through
the store) and turns the report into ``summary.md``; the experiment never loops over its grid.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..exceptions import ParameterError

if TYPE_CHECKING:
    from .runner import RunContext

__all__ = ["Experiment", "Comparison", "Report", "experiment", "get", "all_experiments"]


@dataclass(frozen=True)
class Comparison:
    """One line of a report: a quantity, the thesis's value or claim, and ours.

    ``holds`` is True/False when the line is a checkable claim, None when it is informative.
    """

    quantity: str
    thesis: object
    ours: object
    unit: str = ""
    holds: bool | None = None
    note: str = ""


@dataclass
class Report:
    """What an experiment returns: comparisons against the thesis plus free-text notes."""

    comparisons: list[Comparison] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def add(self, quantity: str, thesis: object, ours: object, unit: str = "",
            holds: bool | None = None, note: str = "") -> None:
        """Add one comparison row: the quantity, the thesis's value, ours, and whether it holds."""
        self.comparisons.append(Comparison(quantity, thesis, ours, unit, holds, note))


@dataclass(frozen=True)
class Experiment:
    """A registered experiment: its reduce step ``func(ctx, results)`` and its task grid ``tasks(ctx)``.

    ``decisions`` names the docs/decisions section explaining where our setting or result differs.
    """

    id: str
    title: str
    func: Callable[[RunContext, dict], Report]
    chapter: int
    tasks: Callable[[RunContext], list] | None = None
    decisions: str = ""

    def __lt__(self, other: Experiment) -> bool:
        return _sort_key(self.id) < _sort_key(other.id)


_REGISTRY: dict[str, Experiment] = {}


def _sort_key(exp_id: str) -> tuple:
    kind, rest = re.match(r"([a-z]+)(.*)", exp_id).groups()  # type: ignore[union-attr]  # ids start with a letter
    nums = tuple(int(p) if p.isdigit() else 0 for p in re.split(r"[.]", rest) if p)
    return (nums, kind)


def experiment(id: str, title: str, tasks: Callable | None = None, decisions: str = "") -> Callable:
    """Register the reduce step ``func(ctx, results)`` under ``id``.

    ``id`` is ``fig<ch>.<n>`` or ``tab<ch>.<n>``, ``tasks`` the task grid ``tasks(ctx) -> list[Task]``
    (None: a closed-form experiment, no tasks), ``decisions`` the docs/decisions section that
    explains it (``"docs/decisions/ch4.md#fig-47"``).
    """
    m = re.fullmatch(r"(fig|tab)(\d+)\.(\d+)", id)
    if not m:
        raise ValueError(f"experiment id {id!r} must look like fig3.9 or tab4.1")

    def deco(func: Callable) -> Callable:
        if id in _REGISTRY:
            raise ValueError(f"experiment {id} registered twice")
        _REGISTRY[id] = Experiment(id, title, func, int(m.group(2)), tasks, decisions)
        return func

    return deco


#: Modules whose import registers experiments (explicit discovery: a module is listed here or it
#: is not an experiment module). A listed module that does not exist yet is skipped.
EXPERIMENT_MODULES: list[str] = ["ch3", "ch4", "ch5", "ch6", "ch7", "baselines", "analytic"]


def _load_all() -> None:
    import importlib

    for name in EXPERIMENT_MODULES:
        importlib.import_module(f"{__package__}.{name}")


def all_experiments() -> list[Experiment]:
    """Every registered experiment, in thesis order (chapter, then number; figures before tables).

    Importing the modules of :data:`EXPERIMENT_MODULES` registers them; each is one table or
    figure of the thesis, or an analytic figure it plots (Figs. 4.4, 4.5, 7.10, 7.11).

    Returns
    -------
    list of Experiment
        ``id`` (``fig3.9``, ``tab4.1``, ...), ``title``, ``chapter``, the reduce step ``func``,
        the task grid ``tasks`` (None for a closed form) and the ``decisions`` section that
        explains where ours differs.

    Examples
    --------
    >>> from skyloc import all_experiments
    >>> exps = all_experiments()
    >>> exps[0].chapter <= exps[-1].chapter
    True
    >>> e = next(e for e in exps if e.id == "tab4.1")
    >>> e.chapter, e.tasks is None
    (4, True)
    """
    _load_all()
    return sorted(_REGISTRY.values())


def get(exp_id: str) -> Experiment:
    """The experiment ``exp_id``; a :class:`ParameterError` lists the known ids otherwise."""
    _load_all()
    try:
        return _REGISTRY[exp_id]
    except KeyError:
        known = ", ".join(e.id for e in sorted(_REGISTRY.values()))
        raise ParameterError(f"Unknown experiment {exp_id!r}; known: {known} (see skyloc reproduce --list).") from None
