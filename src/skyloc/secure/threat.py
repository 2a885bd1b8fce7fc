"""The threat model of secure localization, written down (Secs. 5.3-5.4, ch. 3; docs/decisions/ch5.md).

Verifiable multilateration (Sec. 5.3) is provably secure only within a model of what the world and
the adversary can do. The thesis's model (Sec. 5.4.1) has every node on the ground, an exact drone
position (gamma_d = gamma_h = 0) and ideal distance bounding. A field deployment has none of the
three: a compromised node may put its antenna on a pole, the drone's GPS and barometer err by about
a metre (ch. 3: gamma_d = gamma_h = 1 m for the 3DR Solo), and PHY-level attacks on IR-UWB
(early-detect / late-commit) can shorten a measured distance a little. :class:`ThreatModel` holds
the parameters of that model; :func:`ThreatModel.assumptions` is what the ``secure`` commands print
(help and ``--json``).

The adversary **can**: delay, relay or drop any reply (enlarge a distance by any amount, or suppress
it); choose its own ranging noise anywhere in [-eps_s, eps_s]; shorten a distance by up to
delta_r = ``distance_reduction`` through the PHY; place its antenna at any height in
[0, z_max = ``node_height_max``]; know the whole plan, the acceptance rule and the drone's position
errors.

The adversary **cannot**: shorten a distance by more than eps_s + delta_r (the responses of distance
bounding are unpredictable before the challenge arrives, Sec. 5.3); share or learn the key of
another node (Sec. 5.4.1); move during the flight (a node has one position for every exchange);
displace the drone by more than gamma_d horizontally or gamma_h vertically from the position it
believes it is at (the drone's own navigation errors, not under the adversary's control).

Under this model every reply s'_i of waypoint W_i = (w_i, h) implies, for the node's true ground
position p (proof in docs/decisions/ch5.md, Sec. "Threat model"):

    |p - w_i| <= R_i = gamma_d + sqrt(max((s'_i + eps_s + delta_r)^2 - v^2, 0)),
    v = max(h - gamma_h - z_max, 0),

and conversely every p satisfying all these inequalities is consistent with the replies, so the
discs D(w_i, R_i) intersect exactly in the set of positions the node may have
(:func:`ground_radius`). With every parameter at 0 except eps_s, R_i is the ground upper bound
sqrt((s' + eps_s)^2 - h^2) of :func:`skyloc.secure.bounding.ground_upper_bound`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._validate import check_nonnegative

if TYPE_CHECKING:
    from ..field.terrain import DEM
from ..exceptions import ParameterError

__all__ = [
    "FIELD",
    "PRESETS",
    "THESIS",
    "ThreatModel",
    "default_error_bound",
    "ground_radius",
    "threat_model",
    "over_relief",
]

#: CLI option of each parameter (for messages naming what the user typed) and its aliases.
CLI_OPTIONS = {
    "eps_s": ("--eps-s",),
    "node_height_max": ("--node-height-max", "--z-max"),
    "gamma_d": ("--gamma-d",),
    "gamma_h": ("--gamma-h",),
    "distance_reduction": ("--distance-reduction", "--delta-r"),
}


@dataclass(frozen=True)
class ThreatModel:
    """Parameters of the threat model (module docstring).

    Attributes
    ----------
    eps_s : float
        Instrumental slant precision (m), Sec. 3.2: the ranging error is in [-eps_s, eps_s] and
        the adversary may choose it.
    node_height_max : float
        z_max (m): the node's antenna is anywhere in [0, z_max] above the ground.
    gamma_d, gamma_h : float
        Rolling and altitude precision of the drone (m), Sec. 3.2: the drone is within gamma_d
        horizontally and gamma_h vertically of the position it believes it is at.
    distance_reduction : float
        delta_r (m): how much a PHY-level attack can shorten a distance-bounding measurement.
    name : str
        Preset name (``"field"``, ``"thesis"``) or ``"custom"``.
    terrain : str or None
        What the heights stand on: None is the thesis's flat ground at the take-off altitude (the
        outputs say "assumes flat ground at the take-off altitude", and z_max must also cover any
        relief); over a DEM (:func:`over_relief`) z_max is the antenna above the local ground plus
        the relief the DEM puts under the nodes, and this says which DEM.
    """

    eps_s: float = 0.10
    node_height_max: float = 2.0
    gamma_d: float = 1.0
    gamma_h: float = 1.0
    distance_reduction: float = 0.30
    name: str = "field"
    terrain: str | None = None

    def __post_init__(self) -> None:
        for f in ("eps_s", "node_height_max", "gamma_d", "gamma_h", "distance_reduction"):
            object.__setattr__(self, f, check_nonnegative(f, getattr(self, f), "ThreatModel"))

    def replace(self, **changes) -> ThreatModel:
        """A copy with some parameters changed (named ``"custom"`` unless a name is given)."""
        if "name" not in changes:
            differs = any(v != getattr(self, k) for k, v in changes.items() if k != "terrain")
            changes["name"] = "custom" if differs else self.name
        return replace(self, **changes)

    def vertical_clearance(self, h: float) -> float:
        """The least vertical gap v = max(h - gamma_h - z_max, 0) between drone and antenna (m)."""
        return max(float(h) - self.gamma_h - self.node_height_max, 0.0)

    def check_altitude(self, h: float, where: str = "the threat model") -> None:
        """Refuse an altitude at which the node's antenna may be level with the drone.

        Raises
        ------
        ParameterError
            h <= gamma_h + z_max: a reply then bounds nothing but the slant itself.
        """
        if not float(h) > self.gamma_h + self.node_height_max:
            raise ParameterError(
                f"Altitude h = {h:g} m is not above gamma_h + node height max = "
                f"{self.gamma_h:g} + {self.node_height_max:g} m ({where}); fly higher or lower --node-height-max.")

    @property
    def is_thesis(self) -> bool:
        """True for the thesis's setting: ground nodes, exact drone position, ideal distance bounding."""
        return self.node_height_max == self.gamma_d == self.gamma_h == self.distance_reduction == 0.0

    def assumptions(self) -> dict:
        """What the adversary can and cannot do, with the numbers (the ``assumptions`` of ``--json``)."""
        return {
            "threat_model": self.name,
            "parameters": {k: v for k, v in asdict(self).items() if k not in ("name", "terrain")},
            "terrain": self.terrain if self.terrain is not None else _flat_statement(),
            "adversary_can": [
                "delay, relay or drop any reply (enlarge a measured distance by any amount, or suppress it)",
                f"choose its own ranging noise anywhere in [-eps_s, eps_s] = [-{self.eps_s:g}, {self.eps_s:g}] m",
                f"shorten a distance by up to delta_r = {self.distance_reduction:g} m through PHY-level attacks",
                (f"put its antenna at any height in [0, {self.node_height_max:g}] m above the take-off ground "
                 "(its antenna above the local ground plus the relief the DEM puts under the nodes)"
                 if self.terrain is not None else
                 f"put its antenna at any height in [0, {self.node_height_max:g}] m (flat ground: this budget "
                 "also covers any relief)"),
                "know the plan, the acceptance rule and the drone's position errors",
            ],
            "adversary_cannot": [
                (f"shorten a distance by more than eps_s + delta_r = {self.eps_s + self.distance_reduction:g} m "
                 "(distance bounding, Sec. 5.3)"),
                "share or learn the key of another node (Sec. 5.4.1)",
                "move during the flight (one position for every exchange)",
                (f"displace the drone beyond gamma_d = {self.gamma_d:g} m horizontally or gamma_h = "
                 f"{self.gamma_h:g} m vertically from where it believes it is"),
            ],
            "guarantee": "an accepted position is within the certified bound (<= the error bound) of the "
                         "node's true ground position whenever the world stays within these parameters",
        }

    def help_text(self) -> str:
        """One paragraph for the CLI help."""
        return (f"Threat model '{self.name}': the adversary may delay, relay or drop replies, choose its noise "
                f"within +-{self.eps_s:g} m, shorten distances by up to {self.distance_reduction:g} m (PHY), stand "
                f"at any height up to {self.node_height_max:g} m; the drone errs by up to {self.gamma_d:g} m "
                f"(horizontal) and {self.gamma_h:g} m (vertical). It cannot shorten more, share keys or move "
                "during the flight.")


#: Field defaults, safe for a user who knows nothing more (docs/decisions/ch5.md, "Defaults"):
#: antennas on poles or boxes up to 2 m, the GPS/barometer precision of ch. 3 (1 m each), and one
#: pulse width of a 500 MHz IR-UWB channel (2 ns x c / 2 = 0.3 m) of early-detect/late-commit gain.
FIELD = ThreatModel(eps_s=0.10, node_height_max=2.0, gamma_d=1.0, gamma_h=1.0, distance_reduction=0.30,
                    name="field")

#: The thesis's setting (Sec. 5.4.1): ground nodes, exact drone position, ideal distance bounding.
THESIS = ThreatModel(eps_s=0.10, node_height_max=0.0, gamma_d=0.0, gamma_h=0.0, distance_reduction=0.0,
                     name="thesis")

PRESETS = {"field": FIELD, "thesis": THESIS}


def _flat_statement() -> str:
    from ..field.terrain import FLAT_STATEMENT

    return FLAT_STATEMENT


def over_relief(model: ThreatModel, ground: DEM, xy: ArrayLike, home: tuple[float, float] = (0.0, 0.0)
                ) -> ThreatModel:
    """The threat model over a DEM: z_max = the antenna above the local ground + the relief above the take-off.

    ``model.node_height_max`` is then the antenna's height above its *local* ground (a pole, a box); a
    node at P has its antenna at most DEM(P) - DEM(home) + accuracy + that above the take-off ground the
    drone's altitude h is measured from, and only the least vertical gap v = h - gamma_h - z_max enters
    the ground radius (module docstring), so z_max becomes the antenna + max(0, the DEM's maximum over
    the nodes' region ``xy`` (points, local metres; the disc around them) - DEM(home)) + accuracy (the
    DEM's exact range, :func:`skyloc.field.terrain_localize.ground_range`). Nodes below the take-off only
    widen v: no credit is taken for them.

    Parameters
    ----------
    model : ThreatModel
        With ``node_height_max`` the antenna's height above the local ground.
    ground : a ``Ground`` of :mod:`skyloc.field.terrain` (``DEM`` or ``FlatGround``).
    xy : (n, 2) points whose enclosing disc holds every node (e.g. the area's corners, or the priors).
    home : the take-off point (local metres), the datum of the drone's altitude.

    Examples
    --------
    >>> from skyloc.field.terrain import FlatGround
    >>> m = over_relief(FIELD, FlatGround(300.0), [[0, 0], [100, 50]])
    >>> m.node_height_max, m.terrain, m.assumptions()["terrain"]
    (2.0, None, 'assumes flat ground at the take-off altitude')
    """
    from ..field.terrain_localize import ground_range

    p = np.asarray(xy, float).reshape(-1, 2)
    lo, hi = p.min(axis=0), p.max(axis=0)
    centre = 0.5 * (lo + hi)
    _, top = ground_range(ground, centre[None], [0.5 * float(np.hypot(*(hi - lo)))])
    base = float(ground.height(np.asarray(home, float).reshape(1, 2))[0])
    relief = max(0.0, float(top[0]) - base) + float(ground.accuracy)
    if getattr(ground, "flat", False):
        return model
    return model.replace(node_height_max=model.node_height_max + relief, terrain=ground.statement)


def default_error_bound(model: ThreatModel) -> float:
    """The error bound (m) used when none is given: 1 m in the thesis's setting, 5 m otherwise.

    1 m is 2 eps_L for eps_L = 5 eps_s (Sec. 5.8). With node heights up to 2 m and 1 m drone
    errors the median honest certified bound is about 4 m (docs/decisions/ch5.md, "Defaults"), so
    1 m would reject every honest node.
    """
    return 1.0 if model.is_thesis else 5.0


def threat_model(preset: str | ThreatModel | None = "field", **overrides) -> ThreatModel:
    """A preset (``"field"`` or ``"thesis"``) with some parameters overridden (``None`` keeps the preset's).

    Raises
    ------
    ParameterError
        unknown preset, or a negative parameter (the message names its CLI option).

    Examples
    --------
    >>> m = threat_model("thesis", node_height_max=2.0)
    >>> m.name, m.node_height_max, m.gamma_d
    ('custom', 2.0, 0.0)
    >>> threat_model("field").assumptions()["parameters"]["distance_reduction"]
    0.3
    """
    if isinstance(preset, ThreatModel):
        base = preset
    else:
        key = "field" if preset is None else str(preset).lower()
        if key not in PRESETS:
            raise ParameterError(f"--threat-model {preset!r} is unknown; choose {' or '.join(PRESETS)}.")
        base = PRESETS[key]
    changes = {}
    for k, v in overrides.items():
        if v is None:
            continue
        if k not in CLI_OPTIONS:
            raise ParameterError(f"Unknown threat-model parameter {k!r}; choose from {', '.join(CLI_OPTIONS)}.")
        fv = float(v)
        if not (math.isfinite(fv) and fv >= 0):
            raise ParameterError(f"{CLI_OPTIONS[k][0]} must be a finite number >= 0 (m). Got {v!r} instead.")
        changes[k] = fv
    return base.replace(**changes) if changes else base


def ground_radius(slant: ArrayLike, h: float, model: ThreatModel) -> tuple[np.ndarray, np.ndarray]:
    """R_i = gamma_d + sqrt(max((s' + eps_s + delta_r)^2 - v^2, 0)), and where the reply is possible.

    The ground disc D(w_i, R_i) holds the node's true ground position under ``model`` (module
    docstring; proof in docs/decisions/ch5.md). Reduces to
    :func:`skyloc.secure.bounding.ground_upper_bound` in the thesis's setting.

    Parameters
    ----------
    slant : array
        Measured slant distances s' (m).
    h : float
        Altitude the drone believes it flies at (m).
    model : ThreatModel

    Returns
    -------
    radius : array
        R_i (m).
    possible : array of bool
        False where s' + eps_s + delta_r < v: no position, height and drone error explain the reply
        (the node would have to be closer than the least vertical gap).
    """
    s = np.asarray(slant, float) + model.eps_s + model.distance_reduction
    v = model.vertical_clearance(h)
    return model.gamma_d + np.sqrt(np.maximum(s * s - v * v, 0.0)), s >= v
