"""skyloc: localize ground sensors with a drone that ranges them over IR-UWB.

The library implements the PhD thesis *Localization of Terrestrial Objects Using a Drone with UWB
Antennas* (F. Betti Sorbelli): the error model of a flying anchor (ch. 3), precision-guaranteed
paths with omnidirectional (OMNI, ch. 4) and directional antennas (DIR, ch. 7), secure
localization and verification (LocalizerBee, VerifierBee, PreciseVerifierBee, ch. 5) and
directional meshes (ch. 6). Units are SI (metres, radians, seconds) throughout.

The curated public API is re-exported here (``skyloc.__all__``) and imported on first use; see
docs/architecture.md for the module map. The workflow: a :class:`Scenario`, a planner chosen by
name from the registry (:func:`get_planner`), its :class:`Plan` with a :class:`Guarantee`
re-checked by an independent checker, then a simulated mission (or a real range log,
:func:`localize_log`) localized by the planner's protocol.

>>> import skyloc
>>> sc = skyloc.Scenario(skyloc.Area(200, 150), skyloc.Radio(r=150), skyloc.Drone(h=15))
>>> omni = skyloc.get_planner("omni")
>>> plan = omni.make_plan(sc, precision=0.6, i_w=5.0)    # eps_L = 0.6 m (Theorem 4, Eq. 4.4)
>>> omni.check(plan).ok                                 # the independent checker agrees
True
>>> nodes = skyloc.deploy_cells(sc.area, 20, seed=1)
>>> result = omni.simulate(plan, nodes, sc, 1)          # mission with noise key 1
>>> result.localized_fraction, bool(result.worst_error <= 0.6)
(1.0, True)
>>> sc = skyloc.Scenario(skyloc.Area(500, 500), skyloc.Radio(r=150), skyloc.Drone(h=15))
>>> round(skyloc.plan_dir(sc, precision=0.3, i_w=2).length)
6033
"""

from __future__ import annotations

from typing import TYPE_CHECKING


def _version() -> str:
    """The installed distribution's version (pyproject.toml's, the one source); a bare source tree reads it."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("skyloc")
    except PackageNotFoundError:  # run from a checkout that was never installed (PYTHONPATH=src)
        import tomllib
        from pathlib import Path

        pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
        try:
            return tomllib.loads(pyproject.read_text())["project"]["version"]
        except (OSError, KeyError, tomllib.TOMLDecodeError):
            return "0+unknown"


__version__: str  # the installed version, read on first use (importlib.metadata costs start-up, issue 27)

#: Where each name of the curated API lives; imported on first use (PEP 562), so that
#: ``import skyloc`` and ``skyloc --help`` do not load numba, scipy or matplotlib.
_API = {
    "df_rgg": ".connectivity",
    "di_rgg": ".connectivity",
    "largest_component_fraction": ".connectivity",
    "LocalFrame": ".field.geodesy",
    "export_plan": ".field.export",
    "flight_estimate": ".field.flight_time",
    "load_field": ".field.areas",
    "InfeasibleError": ".exceptions",
    "InputFileError": ".exceptions",
    "ParameterError": ".exceptions",
    "SkylocError": ".exceptions",
    "all_experiments": ".experiments",
    "localize_log": ".localize",
    "run_experiment": ".experiments",
    "run_campaign": ".mission.campaign",
    "localize_dir": ".mission.dir",
    "simulate_dir": ".mission.dir",
    "simulate_least_squares": ".mission.least_squares",
    "summarize_missions": ".mission.metrics",
    "localize_omni": ".mission.omni",
    "simulate_omni": ".mission.omni",
    "Localization": ".mission.result",
    "MissionResult": ".mission.result",
    "RangeSource": ".mission.source",
    "ReplaySource": ".mission.source",
    "SimulatedSource": ".mission.source",
    "ground_error_combined": ".model.errors",
    "ground_error_instrumental": ".model.errors",
    "ground_error_worst": ".model.errors",
    "localization_precision": ".model.errors",
    "measure": ".model.ranging",
    "measure_keyed": ".model.ranging",
    "trilaterate": ".model.trilateration",
    "plan_localizer_bee": ".planning.bees",
    "plan_precise_verifier_bee": ".planning.bees",
    "plan_verifier_bee": ".planning.bees",
    "dir_d_min": ".planning.dir",
    "plan_dir": ".planning.dir",
    "omni_d_min": ".planning.omni",
    "plan_omni": ".planning.omni",
    "Guarantee": ".planning.plan",
    "Plan": ".planning.plan",
    "get_planner": ".workflows.registry",
    "planner_names": ".workflows.registry",
    "solve_tsp": ".planning.tsp",
    "Reason": ".reasons",
    "Area": ".scenario",
    "Drone": ".scenario",
    "Radio": ".scenario",
    "Scenario": ".scenario",
    "deploy_cells": ".scenario",
    "deploy_uniform": ".scenario",
    "load_deployment_csv": ".scenario",
    "simulate_attacks": ".secure",
    "verifiable_multilateration": ".secure",
    "write_mission_html": ".viewer",
    "check_planner": ".testing",
}

if TYPE_CHECKING:  # the names of _API for type checkers and IDEs (tests/test_typing.py keeps the two equal)
    from .connectivity import df_rgg, di_rgg, largest_component_fraction
    from .exceptions import InfeasibleError, InputFileError, ParameterError, SkylocError
    from .experiments import all_experiments, run_experiment
    from .field.areas import load_field
    from .field.export import export_plan
    from .field.flight_time import flight_estimate
    from .field.geodesy import LocalFrame
    from .localize import localize_log
    from .mission.campaign import run_campaign
    from .mission.dir import localize_dir, simulate_dir
    from .mission.least_squares import simulate_least_squares
    from .mission.metrics import summarize_missions
    from .mission.omni import localize_omni, simulate_omni
    from .mission.result import Localization, MissionResult
    from .mission.source import RangeSource, ReplaySource, SimulatedSource
    from .model.errors import (
        ground_error_combined,
        ground_error_instrumental,
        ground_error_worst,
        localization_precision,
    )
    from .model.ranging import measure, measure_keyed
    from .model.trilateration import trilaterate
    from .planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
    from .planning.dir import dir_d_min, plan_dir
    from .planning.omni import omni_d_min, plan_omni
    from .planning.plan import Guarantee, Plan
    from .planning.tsp import solve_tsp
    from .reasons import Reason
    from .scenario import (
        Area,
        Drone,
        Radio,
        Scenario,
        deploy_cells,
        deploy_uniform,
        load_deployment_csv,
    )
    from .secure import simulate_attacks, verifiable_multilateration
    from .testing import check_planner
    from .viewer import write_mission_html
    from .workflows.registry import get_planner, planner_names


def __getattr__(name: str):
    if name == "__version__":
        globals()[name] = version = _version()
        return version
    try:
        module = _API[name]
    except KeyError:
        raise AttributeError(f"module 'skyloc' has no attribute {name!r}") from None
    import importlib

    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))


__all__ = [
    "__version__",
    # errors and outcomes
    "SkylocError", "ParameterError", "InfeasibleError", "InputFileError", "Reason",
    # scenario
    "Area", "Radio", "Drone", "Scenario", "deploy_cells", "deploy_uniform", "load_deployment_csv",
    # ch. 3 model
    "ground_error_instrumental", "ground_error_combined", "ground_error_worst", "localization_precision",
    "measure", "measure_keyed", "trilaterate",
    # planners: the registry, the plan and its guarantee, the planners themselves
    "get_planner", "planner_names", "Plan", "Guarantee",
    "omni_d_min", "plan_omni", "dir_d_min", "plan_dir",
    "plan_localizer_bee", "plan_verifier_bee", "plan_precise_verifier_bee", "solve_tsp",
    # missions: range sources, protocols, results
    "SimulatedSource", "ReplaySource", "RangeSource", "localize_omni", "localize_dir", "Localization",
    "MissionResult", "simulate_omni", "simulate_dir", "simulate_least_squares", "run_campaign",
    "summarize_missions",
    # field: a polygon on the map, mission files, flight time, real range logs, the viewer
    "LocalFrame", "load_field", "export_plan", "flight_estimate", "localize_log", "write_mission_html",
    # secure
    "verifiable_multilateration", "simulate_attacks",
    # meshes
    "df_rgg", "di_rgg", "largest_component_fraction",
    # experiments
    "all_experiments", "run_experiment",
    # contract checks for planner authors
    "check_planner",
]
