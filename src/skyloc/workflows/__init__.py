"""The application layer: one function per use case, between the CLI and the algorithms.

Each use case takes typed inputs (a :class:`~skyloc.scenario.Scenario`, a request object, a
registry entry) and returns a report object; nothing here prints. The CLI parses, calls one
workflow and prints; experiments, benchmarks and the demo call workflows too.

* :mod:`.registry` -- the planner registry (:func:`get_planner`; entry point group ``skyloc.planners``);
* :mod:`.catalog`, :mod:`.baselines` -- the registry entries of the thesis's planners and the baselines;
* :mod:`.run` -- plan -> independent check -> sorties -> mission files (:func:`plan_run`), and the
  Monte Carlo campaign of one planner (:func:`simulate_run`, with the range log of mission 0);
* :mod:`.compare` -- every planner on the same deployments and noise (:func:`compare_planners`);
* :mod:`.auto` -- ``plan auto``: the shortest mission that keeps the guarantee (:func:`plan_auto`);
* :mod:`.sorties` -- a split plan flown sortie by sortie (:func:`simulate_sorties`, :func:`split_sorties`).

Layers (docs/architecture.md): nothing in ``planning/``, ``mission/``, ``secure/``, ``field/`` or
``model/`` imports this package; tests/test_layering.py enforces it.
"""

from __future__ import annotations

#: Where each name lives; imported on first use (PEP 562), so that listing the planners stays cheap.
_API = {
    "PlannerEntry": ".registry", "get_planner": ".registry", "planner_names": ".registry", "planners": ".registry",
    "register_planner": ".registry", "lazy": ".registry",
    "PlanRequest": ".run", "PlanReport": ".run", "plan_run": ".run", "checked_plan": ".run",
    "CampaignRequest": ".run", "CampaignReport": ".run", "simulate_run": ".run",
    "compare_planners": ".compare", "plan_auto": ".auto", "simulate_sorties": ".sorties", "split_sorties": ".sorties",
}

__all__ = sorted(_API)


def __getattr__(name: str):
    try:
        module = _API[name]
    except KeyError:
        raise AttributeError(f"module 'skyloc.workflows' has no attribute {name!r}") from None
    import importlib

    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
