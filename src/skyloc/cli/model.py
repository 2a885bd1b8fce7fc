"""``skyloc precision``: the ch. 3 error model at given distances (Eqs. 3.1-3.9)."""

from __future__ import annotations

from typing import Annotated

import typer

from ..planning.params import GAMMA_D, GAMMA_H
from ..planning.contract import Param
from .common import JsonOpt
from .output import emit_json, print_table

__all__ = ["precision", "register"]

_D = Param("d", "--ground-distance", float, None, "Ground distance d (m).", "m", gt=0, le=1e6)
_H = Param("h", "--altitude", float, 15.0, "Flight altitude h (m).", "m", ge=0, le=1e4)
_BETA = Param("beta_min", "--beta-min", float, 60.0, "Smallest angle at the node (deg).", "deg", gt=0, le=60)
_EPS = Param("eps_s", "--eps-s", float, 0.10, "Instrumental slant precision eps_s (m).", "m", ge=0, le=100)


def precision(
    d: Annotated[list[float], typer.Option(
        "--ground-distance", "--d", help="Ground distance(s) d (m); repeat the option.")] = [10.0, 20.0, 40.0],  # noqa: B006
    altitude: Annotated[float, typer.Option("--altitude", help="Flight altitude h (m).")] = 15.0,
    eps_s: Annotated[float, typer.Option("--eps-s", help="Instrumental slant precision eps_s (m).")] = 0.10,
    gamma_d: Annotated[float, typer.Option("--gamma-d", help="Rolling (GPS) precision gamma_d (m).")] = 0.0,
    gamma_h: Annotated[float, typer.Option("--gamma-h", help="Altitude precision gamma_h (m).")] = 0.0,
    beta_min_deg: Annotated[float, typer.Option("--beta-min", help="Smallest angle at the node (deg).")] = 60.0,
    json_: JsonOpt = False,
) -> None:
    """Ground error E_d (Eqs. 3.1, 3.6 and the exact worst case) and precision E_L (Eq. 3.9)."""
    import numpy as np

    from ..model import errors as E

    altitude, eps_s = _H.check(altitude), _EPS.check(eps_s)
    gamma_d, gamma_h = GAMMA_D.check(gamma_d), GAMMA_H.check(gamma_h)
    beta_min_deg = _BETA.check(beta_min_deg)
    ds = np.asarray([_D.check(v) for v in d], float)
    beta = np.deg2rad(beta_min_deg)
    with np.errstate(divide="ignore"):
        inst = E.ground_error_instrumental(ds, altitude, eps_s)
        comb = E.ground_error_combined(ds, altitude, eps_s, gamma_d, gamma_h)
    worst = E.ground_error_worst(ds, altitude, eps_s, gamma_d, gamma_h)
    el = E.localization_precision(comb, beta)
    el_exact = E.localization_precision(worst, beta)
    rows = [{"d": float(a), "E_d_instrumental": float(b), "E_d_combined": float(c), "E_d_exact_worst": float(w),
             "E_L": float(x), "E_L_exact_E_d": float(y)} for a, b, c, w, x, y in zip(ds, inst, comb, worst, el, el_exact)]
    if json_:
        emit_json({"altitude": altitude, "eps_s": eps_s, "gamma_d": gamma_d, "gamma_h": gamma_h,
                   "beta_min_deg": beta_min_deg, "rows": rows})
        return
    print_table(f"h = {altitude:g} m, eps_s = {eps_s}, gamma_d = {gamma_d}, gamma_h = {gamma_h}, "
                f"beta_min = {beta_min_deg:g} deg",
                ["d (m)", "E_d (3.1)", "E_d (3.6)", "E_d exact", "E_L (3.9)", "E_L exact E_d"],
                [(r["d"], r["E_d_instrumental"], r["E_d_combined"], r["E_d_exact_worst"], r["E_L"],
                  r["E_L_exact_E_d"]) for r in rows])


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    app.command("precision")(precision)
