"""``skyloc precision``: the ch. 3 error model at given distances (Eqs. 3.1-3.9)."""

from __future__ import annotations

from typing import Annotated

import typer

from ..planning.contract import Param
from ..planning.params import ALTITUDE, BETA_MIN_DEG, EPS_S, GAMMA_D, GAMMA_H
from .common import JsonOpt, option
from .output import emit_json, print_table

__all__ = ["precision", "register"]

_D = Param("d", "--ground-distance", float, None, "Ground distance d (m).", "m", gt=0, le=1e6)


def precision(
    d: Annotated[list[float], typer.Option(
        "--ground-distance", "--d", help="Ground distance(s) d (m); repeat the option.")] = [10.0, 20.0, 40.0],  # noqa: B006
    altitude: option(ALTITUDE) = ALTITUDE.default,
    eps_s: option(EPS_S) = EPS_S.default,
    gamma_d: option(GAMMA_D) = GAMMA_D.default,
    gamma_h: option(GAMMA_H) = GAMMA_H.default,
    beta_min_deg: option(BETA_MIN_DEG, help="Smallest angle at the node (deg).", optional=False) = 60.0,
    json_: JsonOpt = False,
) -> None:
    """Ground error E_d (Eqs. 3.1, 3.6 and the exact worst case) and precision E_L (Eq. 3.9)."""
    import numpy as np

    from ..model import errors as E

    ds = np.asarray([_D.check(v) for v in d], float)
    beta = np.deg2rad(beta_min_deg)
    with np.errstate(divide="ignore"):
        inst = E.ground_error_instrumental(ds, altitude, eps_s)
        comb = E.ground_error_combined(ds, altitude, eps_s, gamma_d, gamma_h)
    worst = E.ground_error_worst(ds, altitude, eps_s, gamma_d, gamma_h)
    el = E.localization_precision(comb, beta)
    el_exact = E.localization_precision(worst, beta)
    rows = [{"d": float(a), "E_d_instrumental": float(b), "E_d_combined": float(c), "E_d_exact_worst": float(w),
             "E_L": float(x), "E_L_exact_E_d": float(y)}
            for a, b, c, w, x, y in zip(ds, inst, comb, worst, el, el_exact)]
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
