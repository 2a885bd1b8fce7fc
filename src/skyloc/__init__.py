"""skyloc: localize ground sensors with a drone that ranges them over IR-UWB.

The curated public API is re-exported here; see docs/architecture.md for the module map.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .exceptions import InfeasibleError, InputFileError, ParameterError, SkylocError
from .scenario import Area, Drone, Radio, Scenario, deploy_cells, deploy_uniform, load_deployment_csv

__all__ = [
    "__version__",
    "SkylocError", "ParameterError", "InfeasibleError", "InputFileError",
    "Area", "Radio", "Drone", "Scenario", "deploy_cells", "deploy_uniform", "load_deployment_csv",
]
