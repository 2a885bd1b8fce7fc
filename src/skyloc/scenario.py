"""Scenario types shared by every planner: area, radio, drone, deployments (Secs. 4.2, 4.4, 7.2).

Units are SI (metres). A deployment is a float array of shape (n, 2) of ground positions.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._validate import Param, check_int, check_nonnegative, check_positive
from .exceptions import InputFileError, ParameterError
from .seeding import SeedLike, as_generator

__all__ = [
    "Area", "Radio", "Drone", "Scenario",
    "deploy_cells", "deploy_uniform", "load_deployment_csv", "save_deployment_csv",
    "DEFAULT_CELL", "reach",
    "AREA", "ALTITUDE", "RANGE", "EPS_S", "GAMMA_D", "GAMMA_H", "SCENARIO_PARAMS", "NODE_HEIGHT_MAX",
    "DISTANCE_REDUCTION",
]

# --- the declarations of the scenario's parameters (listed with all the others in skyloc.planning.params;
# every CLI option of these names is generated from them) ---
AREA = Param("area", "--area", str, "500x500", "Deployment area QXxQY: metres, or with units (500mx300m, 0.5kmx0.3km).",
             "m")
ALTITUDE = Param("h", "--altitude", float, 15.0, "Flight altitude h (m).", "m", ge=0, le=1e4)
RANGE = Param("r", "--range", float, 150.0, "Communication range r (m).", "m", gt=0, le=1e5, aliases=("-r",))
EPS_S = Param("eps_s", "--eps-s", float, 0.10, "Instrumental slant precision eps_s (m).", "m", gt=0, le=100)
GAMMA_D = Param("gamma_d", "--gamma-d", float, 0.0, "Rolling (GPS) precision gamma_d (m).", "m", ge=0, le=1e3)
GAMMA_H = Param("gamma_h", "--gamma-h", float, 0.0, "Altitude precision gamma_h (m).", "m", ge=0, le=1e3)
SCENARIO_PARAMS = (AREA, ALTITUDE, RANGE, EPS_S, GAMMA_D, GAMMA_H)

# The world parameters of the threat model (skyloc.secure.threat names its options from them; None keeps
# the preset's value): declared here, beside the scenario, because secure/ sits below planning/ and
# importing the skyloc.secure package from planning/params.py would load its numba kernels at start-up.
NODE_HEIGHT_MAX = Param("node_height_max", "--node-height-max", float, None,
                        "Highest antenna of a node above the ground z_max (m); field 2, thesis 0.", "m", ge=0, le=1e3,
                        aliases=("--z-max",))
DISTANCE_REDUCTION = Param("distance_reduction", "--distance-reduction", float, None,
                           "PHY-level distance reduction budget delta_r (m): how much an attack on the radio can "
                           "shorten a distance-bounding measurement; field 0.3 (one 2 ns pulse), thesis 0. Set it "
                           "from your radio's security analysis.", "m", ge=0, le=1e3, aliases=("--delta-r",))

#: Side (m) of the deployment cells holding at most one sensor.  The thesis says "at most one
#: sensor in every square of size 25 m" on 500 x 500 with n up to 500; 25 m x 25 m squares would
#: hold only 400 sensors, so we read it as squares of 25 m^2 (5 m x 5 m). See docs/decisions.md.
DEFAULT_CELL = 5.0


#: Smallest field (m^2), rectangle (``--area``) or polygon (:mod:`skyloc.field.areas`): 100 m^2 is far
#: below any scan (d_min alone is ~17-45 m at eps_L = 0.3, Tables 4.1/7.2); a smaller one is a slip
#: (a zoomed-in click, or kilometres typed as metres).
MIN_AREA_M2 = 100.0


@dataclass(frozen=True)
class Area:
    """The rectangular deployment area Q = [0, Q_x] x [0, Q_y] (Sec. 4.2).

    Parameters
    ----------
    qx, qy : float
        Sides Q_x and Q_y (m), finite and > 0. The thesis takes Q_x >= Q_y without loss of
        generality; skyloc accepts either (the planners choose the scan direction).

    Raises
    ------
    ParameterError
        A side is not finite and > 0.

    Examples
    --------
    >>> q = Area(500, 300)
    >>> q, str(q)
    (Area(qx=500, qy=300), '500x300')
    >>> q.contains(np.array([[0.0, 0.0], [600.0, 10.0]]))
    array([ True, False])
    """

    qx: float
    qy: float

    def __post_init__(self) -> None:
        check_positive("qx", self.qx, "Area")
        check_positive("qy", self.qy, "Area")

    @classmethod
    def parse(cls, text: str) -> Area:
        """Parse ``"QXxQY"``: metres, or with a unit on each side (``m``, ``km``; ``X`` or ``*`` also separate).

        Plain numbers are metres (``500x300``); ``500mx300m`` and ``0.5kmx0.3km`` say so. An area
        below :data:`MIN_AREA_M2` (100 m^2, also the polygon minimum of :mod:`skyloc.field.areas`) is
        refused: ``0.5x0.3`` would be a 0.15 m^2 field, almost surely kilometres typed without their
        unit (issue 24).

        Parameters
        ----------
        text : str
            The area as the user typed it (``--area``).

        Returns
        -------
        Area

        Raises
        ------
        ParameterError
            Not of the form QXxQY, a side not finite and > 0, or less than 100 m^2 (the message
            names ``--area`` and the reading with units).

        Examples
        --------
        >>> Area.parse("500x300")
        Area(qx=500.0, qy=300.0)
        >>> Area.parse("0.5kmx0.3km")
        Area(qx=500.0, qy=300.0)
        """
        num = r"((?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*(km|m)?"
        m = re.fullmatch(rf"\s*{num}\s*[xX*]\s*{num}\s*", str(text), flags=re.IGNORECASE)
        try:
            qx, qy = (float(m.group(i)) * (1000.0 if (m.group(i + 1) or "").lower() == "km" else 1.0)  # type: ignore[union-attr]  # None: caught below
                      for i in (1, 3))
        except (AttributeError, ValueError):
            raise ParameterError(f"--area {text!r} is not of the form QXxQY in metres, e.g. 500x500 "
                                 "(or with units: 500mx300m, 0.5kmx0.3km).") from None
        if not (math.isfinite(qx) and math.isfinite(qy) and qx > 0 and qy > 0):
            raise ParameterError(f"--area {text!r}: both sides must be finite and > 0 m, e.g. 500x500.")
        if qx * qy < MIN_AREA_M2:
            raise ParameterError(
                f"--area {text!r} is {qx:g} m x {qy:g} m = {qx * qy:g} m^2, below the {MIN_AREA_M2:g} m^2 "
                f"of the smallest field: plain numbers are metres; for kilometres write "
                f"{qx:g}kmx{qy:g}km ({qx * 1000:g}x{qy * 1000:g}).")
        return cls(qx, qy)

    def contains(self, points: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Boolean mask of the points that lie inside Q (closed, widened by ``tol``).

        Parameters
        ----------
        points : array_like, shape (n, 2)
            Ground positions (m).
        tol : float, default 0
            Margin (m) added on every side.

        Returns
        -------
        ndarray of bool, shape (n,)
        """
        p = np.asarray(points, dtype=float)
        return ((p[:, 0] >= -tol) & (p[:, 0] <= self.qx + tol)
                & (p[:, 1] >= -tol) & (p[:, 1] <= self.qy + tol))

    def __str__(self) -> str:
        return f"{self.qx:g}x{self.qy:g}"


@dataclass(frozen=True)
class Radio:
    """The IR-UWB link: communication range r = min(r_drone, r_node) and slant precision eps_s.

    The range r bounds the slant distance of a measurement (Sec. 4.2); eps_s bounds the
    instrumental error |e_s| (Sec. 3.2; IR-UWB: 0.10 m).

    Parameters
    ----------
    r : float, default 150
        Communication range r (m), > 0 (Sec. 7.5: 150 m for the DecaWave antenna).
    eps_s : float, default 0.10
        Instrumental slant precision eps_s (m), >= 0.
    error : {"uniform", "gaussian"}, default "uniform"
        Distribution of the instrumental error e_s: ``"uniform"`` on [-eps_s, eps_s] as in
        Secs. 4.4 and 7.5, or ``"gaussian"`` with standard deviation eps_s / 3 (so
        |e_s| <= eps_s with probability 99.7 %).

    Raises
    ------
    ParameterError
        r not > 0, eps_s not >= 0, or an unknown ``error``.

    Examples
    --------
    >>> Radio()
    Radio(r=150.0, eps_s=0.1, error='uniform')
    """

    r: float = 150.0
    eps_s: float = 0.10
    error: str = "uniform"

    def __post_init__(self) -> None:
        check_positive("r", self.r, "Radio")
        check_nonnegative("eps_s", self.eps_s, "Radio")
        if self.error not in ("uniform", "gaussian"):
            raise ParameterError(
                f"The 'error' parameter of Radio must be 'uniform' or 'gaussian'. Got {self.error!r} instead.")


@dataclass(frozen=True)
class Drone:
    """The flying anchor: altitude h and the precisions gamma_d, gamma_h of its position (Sec. 3.2).

    The remaining fields are the flight model of :func:`skyloc.field.flight_time.flight_estimate`
    (SI units). Defaults: the thesis's reference drone, a DJI Phantom 4 Pro, "capable of running
    about 13 km in practical tests" (Sec. 5.8); sources per field in docs/decisions/field.md, sec. 6.

    Parameters
    ----------
    h : float, default 15
        Flight altitude h (m), >= 0 (and below the range r: see :class:`Scenario`).
    gamma_d, gamma_h : float, default 0
        Rolling (GPS) and altitude precision (m), >= 0, of Eqs. (3.2)-(3.7). The planners of
        chs. 4 and 7 assume both 0 (Secs. 4.2, 7.2).
    cruise_speed : float, default 7.0
        Cruise speed (m/s): 13 km in the spec's 30 min is 7.2 m/s (P-mode maximum is 13.9 m/s).
    climb_rate, descent_rate : float, default 5.0 and 3.0
        Vertical speeds (m/s): DJI spec, P-mode maximum ascent / descent.
    accel : float, default 2.5
        Horizontal acceleration and braking at stops (m/s^2): ArduPilot WPNAV_ACCEL default;
        PX4's MPC_ACC_HOR is 3; DJI publishes none.
    takeoff_s, landing_s : float, default 5.0 each
        Durations (s): arming, spin-up and lift-off; final slow touchdown (ours).
    antenna_switch_s : float, default 0.0
        Hover per orientation at a waypoint (s), DIR. DIR's drone carries six directional antennas
        (Sec. 7.2): "the drone can send at the same time the beacons in all six orientations using
        an array of directional antennas ... it can slow down instead of hovering", so the default
        is no hover. A drone that emulates the array by rotating one antenna (or itself) must
        hover: 0.5 s per orientation (a 60 degree yaw at the spec's 150 deg/s plus 0.1 s for
        beacon, ack and distance, ours) gives 3 s per waypoint.
    ranging_hover_s : float, default 2.0
        Hover at a waypoint to settle and range (s), bee plans (ours).
    endurance_s : float, default 1800
        Flight time of a charge (s): DJI spec "max flight time approx. 30 minutes".
    range_m : float or None, default 13000
        Distance of a charge (m): the thesis's practical range (Sec. 5.8), already a practical
        figure, so no reserve is taken from it; None: no range limit.
    battery_reserve : float, default 0.2
        Fraction of ``endurance_s`` kept for landing in wind / aborts, in [0, 1) (ours).

    Raises
    ------
    ParameterError
        A value outside its domain (negative altitude, non-positive speed, reserve >= 1, ...).

    Examples
    --------
    >>> d = Drone(h=30)
    >>> d.h, d.gamma_d, d.cruise_speed
    (30, 0.0, 7.0)
    """

    h: float = 15.0
    gamma_d: float = 0.0
    gamma_h: float = 0.0
    cruise_speed: float = 7.0
    climb_rate: float = 5.0
    descent_rate: float = 3.0
    accel: float = 2.5
    takeoff_s: float = 5.0
    landing_s: float = 5.0
    antenna_switch_s: float = 0.0
    ranging_hover_s: float = 2.0
    endurance_s: float = 1800.0
    range_m: float | None = 13000.0
    battery_reserve: float = 0.2

    def __post_init__(self) -> None:
        check_nonnegative("h", self.h, "Drone")
        check_nonnegative("gamma_d", self.gamma_d, "Drone")
        check_nonnegative("gamma_h", self.gamma_h, "Drone")
        for name in ("cruise_speed", "climb_rate", "descent_rate", "accel", "endurance_s"):
            check_positive(name, getattr(self, name), "Drone")
        for name in ("takeoff_s", "landing_s", "antenna_switch_s", "ranging_hover_s"):
            check_nonnegative(name, getattr(self, name), "Drone")
        if self.range_m is not None:
            check_positive("range_m", self.range_m, "Drone")
        v = float(self.battery_reserve)
        if not (math.isfinite(v) and 0.0 <= v < 1.0):
            raise ParameterError(
                f"The 'battery_reserve' parameter of Drone must be in [0, 1). Got {self.battery_reserve!r} instead.")


@dataclass(frozen=True)
class Scenario:
    """Area, radio and drone: everything a planner needs except the sensors.

    Parameters
    ----------
    area : Area
        The deployment area Q.
    radio : Radio, default Radio()
        Range r and slant precision eps_s.
    drone : Drone, default Drone()
        Altitude h, position precisions and flight model.

    Raises
    ------
    ParameterError
        h >= r: no ground point is within range (Eq. 4.1 has no real d_max).

    Examples
    --------
    >>> sc = Scenario(Area(500, 500), Radio(r=150), Drone(h=15))
    >>> round(sc.d_max, 2)
    149.25
    """

    area: Area
    radio: Radio = Radio()
    drone: Drone = Drone()

    def __post_init__(self) -> None:
        if self.drone.h >= self.radio.r:
            raise ParameterError(
                f"Altitude h = {self.drone.h:g} m is not below the range r = {self.radio.r:g} m: "
                "no ground point is reachable; fly lower or use a longer-range radio.")

    @property
    def d_max(self) -> float:
        """Largest ground distance of a reachable node, d_max = sqrt(r^2 - h^2), Eq. (4.1)."""
        return math.sqrt(self.radio.r ** 2 - self.drone.h ** 2)


def reach(scenario: Scenario) -> float:
    """Largest ground distance at which a node may still be in slant range of the actual drone.

    sqrt(r^2 - (h - gamma_h)^2) + gamma_d: a safe superset of Eq. (4.1)'s d_max under position errors.
    """
    h_low = max(scenario.drone.h - scenario.drone.gamma_h, 0.0)
    return math.sqrt(max(scenario.radio.r ** 2 - h_low ** 2, 0.0)) + scenario.drone.gamma_d


def deploy_cells(area: Area, n: int, seed: SeedLike = None, cell: float = DEFAULT_CELL) -> np.ndarray:
    """The thesis's deployment: n sensors, at most one per ``cell`` x ``cell`` square (Sec. 4.4).

    Chooses n distinct cells of the grid covering Q uniformly at random, then a uniform point in
    each. The thesis's "at most one sensor in every square of size 25 m" is read as squares of
    25 m^2 (the default ``cell`` of 5 m; see :data:`DEFAULT_CELL`).

    Parameters
    ----------
    area : Area
        The deployment area Q.
    n : int
        Number of sensors, >= 0.
    seed : int, numpy.random.Generator or None
        Randomness (:func:`skyloc.seeding.as_generator`).
    cell : float, default DEFAULT_CELL
        Side of the cells (m), > 0.

    Returns
    -------
    ndarray, shape (n, 2)
        Ground positions (m), inside Q, at most one per cell.

    Raises
    ------
    ParameterError
        n not an integer >= 0, ``cell`` not > 0, or Q holds fewer than n cells.

    Examples
    --------
    >>> p = deploy_cells(Area(500, 500), 100, seed=1)
    >>> p.shape, bool(Area(500, 500).contains(p).all())
    ((100, 2), True)
    >>> len(np.unique(np.floor(p / DEFAULT_CELL), axis=0))   # 100 distinct cells
    100
    """
    n = check_int("n", n, "deploy_cells", 0)
    cell = check_positive("cell", cell, "deploy_cells")
    rng = as_generator(seed)
    nx, ny = int(area.qx // cell), int(area.qy // cell)
    if nx * ny < n:
        raise ParameterError(
            f"Area {area} holds only {nx * ny} cells of {cell:g} m, fewer than n = {n}: "
            "use a smaller --cell or fewer nodes.")
    idx = rng.choice(nx * ny, size=n, replace=False)
    ix, iy = np.divmod(idx, ny)
    pts = np.column_stack([ix, iy]).astype(float) + rng.random((n, 2))
    return pts * cell


def deploy_uniform(area: Area, n: int, seed: SeedLike = None) -> np.ndarray:
    """Positions of n sensors drawn independently and uniformly on Q.

    Parameters
    ----------
    area : Area
        The deployment area Q.
    n : int
        Number of sensors, >= 0.
    seed : int, numpy.random.Generator or None
        Randomness (:func:`skyloc.seeding.as_generator`).

    Returns
    -------
    ndarray, shape (n, 2)
        Ground positions (m) in Q.

    Raises
    ------
    ParameterError
        n not an integer >= 0.

    Examples
    --------
    >>> deploy_uniform(Area(100, 50), 3, seed=0).shape
    (3, 2)
    """
    n = check_int("n", n, "deploy_uniform", 0)
    rng = as_generator(seed)
    return rng.random((n, 2)) * np.array([area.qx, area.qy])


def load_deployment_csv(path: str | Path) -> np.ndarray:
    """Read a deployment from CSV: one ``x,y`` per line (m), an optional header line ``x,y``.

    Blank lines and lines starting with ``#`` are skipped; columns after the second are ignored.

    Parameters
    ----------
    path : str or Path
        The CSV file (UTF-8).

    Returns
    -------
    ndarray, shape (n, 2)
        The positions, n >= 1.

    Raises
    ------
    InputFileError
        The file is missing, a folder, not UTF-8, holds a malformed or non-finite row
        (named ``file:line``), or holds no row at all.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "nodes.csv")
    >>> with open(path, "w") as fh:
    ...     for line in ["x,y", "10,20", "# a comment", "30.5,40"]:
    ...         print(line, file=fh)
    >>> load_deployment_csv(path)
    array([[10. , 20. ],
           [30.5, 40. ]])
    """
    path = Path(path)
    if path.is_dir():
        raise InputFileError(f"Deployment file {path} is a folder; give a CSV file of x,y lines.")
    if not path.is_file():
        raise InputFileError(f"Deployment file {path} does not exist.")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise InputFileError(f"{path} is not a text (UTF-8) file; give a CSV file of x,y lines.") from None
    rows: list[tuple[float, float]] = []
    import io

    with io.StringIO(text, newline="") as fh:
        for lineno, row in enumerate(csv.reader(fh), start=1):
            if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
                continue
            if lineno == 1 and row[0].strip().lower() == "x":
                continue
            if len(row) < 2:
                raise InputFileError(f"{path}:{lineno}: expected 'x,y', got {','.join(row)!r}.")
            try:
                x, y = float(row[0]), float(row[1])
            except ValueError:
                raise InputFileError(
                    f"{path}:{lineno}: 'x,y' must be numbers in metres, got {','.join(row)!r}.") from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise InputFileError(f"{path}:{lineno}: coordinates must be finite.")
            rows.append((x, y))
    if not rows:
        raise InputFileError(f"{path} holds no 'x,y' rows.")
    return np.array(rows, dtype=float)


def save_deployment_csv(points: np.ndarray, path: str | Path) -> Path:
    """Write a deployment as CSV with header ``x,y`` (inverse of :func:`load_deployment_csv`).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Ground positions (m), written with 6 decimals.
    path : str or Path
        The file to write.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    np.savetxt(path, np.asarray(points, dtype=float), delimiter=",", header="x,y", comments="", fmt="%.6f")
    return path
