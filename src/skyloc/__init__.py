"""skyloc: localize ground sensors with a drone that ranges them over IR-UWB.

The curated public API is re-exported here; see docs/architecture.md for the module map.

>>> import skyloc
>>> sc = skyloc.Scenario(skyloc.Area(500, 500), skyloc.Radio(r=150), skyloc.Drone(h=15))
>>> round(skyloc.plan_dir(sc, precision=0.3, i_w=2).length)
6033
"""

from __future__ import annotations

__version__ = "0.1.0"

from .connectivity import df_rgg, di_rgg, largest_component_fraction
from .exceptions import InfeasibleError, InputFileError, ParameterError, SkylocError
from .experiments import all_experiments, run_experiment
from .mission.campaign import run_campaign
from .mission.dir import simulate_dir
from .mission.metrics import summarize_missions
from .mission.omni import simulate_omni
from .mission.result import MissionResult
from .model.errors import (ground_error_combined, ground_error_instrumental, ground_error_worst,
                           localization_precision)
from .model.ranging import measure, measure_keyed
from .model.trilateration import trilaterate
from .planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
from .planning.dir import dir_d_min, plan_dir
from .planning.omni import omni_d_min, plan_omni
from .planning.plan import Plan
from .planning.tsp import solve_tsp
from .scenario import Area, Drone, Radio, Scenario, deploy_cells, deploy_uniform, load_deployment_csv
from .secure import simulate_attacks, verifiable_multilateration

__all__ = [
    "__version__",
    # errors
    "SkylocError", "ParameterError", "InfeasibleError", "InputFileError",
    # scenario
    "Area", "Radio", "Drone", "Scenario", "deploy_cells", "deploy_uniform", "load_deployment_csv",
    # ch. 3 model
    "ground_error_instrumental", "ground_error_combined", "ground_error_worst", "localization_precision",
    "measure", "measure_keyed", "trilaterate",
    # planners
    "Plan", "omni_d_min", "plan_omni", "dir_d_min", "plan_dir",
    "plan_localizer_bee", "plan_verifier_bee", "plan_precise_verifier_bee", "solve_tsp",
    # missions
    "MissionResult", "simulate_omni", "simulate_dir", "run_campaign", "summarize_missions",
    # secure
    "verifiable_multilateration", "simulate_attacks",
    # meshes
    "df_rgg", "di_rgg", "largest_component_fraction",
    # experiments
    "all_experiments", "run_experiment",
]
