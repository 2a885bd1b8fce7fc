"""Parameter definitions shared by planners, the CLI and its generated robustness tests.

Each :class:`~skyloc.planning.contract.Param` carries the keyword the library takes (SI units),
the CLI option, the default, the constraint and the help: the one place where a parameter is
described. Scenario parameters (area, altitude, radio, drone errors) are common to every planner;
they and the threat model's world parameters (antenna height, distance reduction) are declared in
:mod:`skyloc.scenario`, below :mod:`skyloc.secure.threat` which names its options from them, and
listed here with the others.
Every CLI option of these names is generated from them (:func:`skyloc.cli.common.option`): one
option, one meaning, one bound in every command; a command may only choose another default (or a
help sentence saying what the option does *there*), never another bound.
"""

from __future__ import annotations

import math

from ..scenario import (
    ALTITUDE,
    AREA,
    DISTANCE_REDUCTION,
    EPS_S,
    GAMMA_D,
    GAMMA_H,
    NODE_HEIGHT_MAX,
    RANGE,
    SCENARIO_PARAMS,
)
from .contract import Param

__all__ = ["HEADING", "SCAN_DIRECTION", "FIELD", "SCENARIO_PARAMS", "AREA", "ALTITUDE", "RANGE", "EPS_S",
           "GAMMA_D", "GAMMA_H", "PRECISION", "IW", "TSP", "SEED", "PRIOR_PRECISION", "HOME", "BETA_MIN_DEG",
           "PRECISION_FACTOR", "BATTERY_M", "DRONES", "NODES", "MISSIONS", "CELL", "ORIGIN", "NODE_HEIGHT_MAX",
           "DISTANCE_REDUCTION", "ERROR_BOUND", "HONEST_NODES", "ATTACKS", "DEM", "DEM_ACCURACY",
           "TERRAIN_MODE", "POINTS", "TIME_LIMIT"]


PRECISION = Param("precision", "--precision", float, 0.3, "Required localization precision eps_L (m).", "m", gt=0,
                  le=1e3)
IW = Param("i_w", "--iw", float, 2.0, "Inter-waypoint distance I_w (m).", "m", gt=0, le=1e4)
HEADING = Param("heading", "--heading", float, None, "Compass bearing of the local x axis (degrees from north).", "deg",
                ge=-360, le=360)
ORIGIN = Param("origin", "--origin", str, None,
               "LAT,LON[,ALT_AMSL] of the local origin (0, 0): degrees WGS84, metres above sea level.")
TSP = Param("tsp", "--tsp", str, None,
            "TSP backend (two-opt, ortools, fast-tsp, lkh, christofides, exact); default: the fastest good one.")
SEED = Param("seed", "--seed", int, 0, "Seed of the randomized parts (TSP kicks, random priors).", ge=0)
PRIOR_PRECISION = Param("eps_p", "--prior-precision", float, 1.0, "Prior position precision eps_P = r_tol (m).",
                        "m", gt=0, le=1e4)
HOME = Param("home", "--home", str, "0,0", "Home waypoint X,Y in metres.")
BETA_MIN_DEG = Param("beta_min", "--beta-min", float, None, "beta_min in degrees (d_min follows from Eq. 3.9).",
                     "deg", gt=0, le=60, to_si=math.radians)
PRECISION_FACTOR = Param("precision_factor", "--precision-factor", float, 5.0, "eps_L = factor x eps_s (thesis: 5).",
                         gt=0, le=1e4)
BATTERY_M = Param("battery_m", "--battery-m", float, None,
                  "Distance one charge flies (m); a mission that does not fit is split into sorties that each do.",
                  "m", ge=1, le=1e7)
DRONES = Param("drones", "--drones", int, 1, "Drones flying the sorties at once (the split minimizes the makespan).",
               ge=1, le=1000)
NODES = Param("nodes", "--nodes", int, 100, "Sensors per deployment.", ge=1, aliases=("-n",))
MISSIONS = Param("missions", "--missions", int, 35, "Missions (deployments) to simulate.", ge=1)
CELL = Param("cell", "--cell", float, 5.0, "Cell side (m) for --deployment cells.", "m", ge=1e-3, le=1e5)
SCAN_DIRECTION = Param("scan_direction", "--scan-direction", str, "auto",
                       "Direction of the scans: auto (the shortest path; ties: y), y or x of the area.",
                       choices=("auto", "y", "x"))
FIELD = Param("field", "--area-file", object, None,
              "Field polygon (GeoJSON, KML/KMZ or ESRI Shapefile; holes allowed) to plan instead of --area.")

ERROR_BOUND = Param("error_bound", "--error-bound", float, None,
                    "Largest certified displacement (m) of an accepted position; default 5 (field) or 1 (thesis).",
                    "m", ge=0, le=1e4)
HONEST_NODES = Param("honest_nodes", "--honest-nodes", int, 2000,
                     "Honest nodes simulated to report the acceptance (0: skip).", ge=0)
ATTACKS = Param("attacks", "--attacks", int, 10_000, "Number of attacks.", ge=1)
# ``secure tsp``: the TSP backends compared on random waypoints
POINTS = Param("points", "--points", int, 100, "Random waypoints (home included).", ge=1)
TIME_LIMIT = Param("time_limit", "--time-limit", float, None, "Seconds per solve (anytime backends).", "s",
                   ge=1e-3, le=3600)

# issue 26: relief (skyloc.field.terrain, skyloc.planning.relief)
DEM = Param("dem", "--dem", str, None,
            "Ground elevation model: a GeoTIFF or any raster rasterio reads, any CRS; needs --origin.")
DEM_ACCURACY = Param("dem_accuracy", "--dem-accuracy", float, None,
                     "Vertical accuracy of --dem (m); default the file's metadata, else 2 m (Copernicus GLO-30 "
                     "relative LE90).", "m", ge=0, le=100)
TERRAIN_MODE = Param("terrain_mode", "--terrain-mode", str, "auto",
                     "With --dem: follow (each waypoint at DEM + altitude), amsl (one constant altitude) or auto "
                     "(the feasible one with the shorter flight time).", choices=("auto", "follow", "amsl"))
