"""The demo behind ``make demo``: the main job on built-in defaults.

Part 1 shows the ch. 3 error model (ground error bounds and exact worst case over d, and the
localization precision they allow). Part 2, when the planners are installed, plans OMNI and DIR
for the same requirement and flies both on the same deployment.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypedDict

import matplotlib.pyplot as plt
import numpy as np

from ._io import save_figure
from .model import errors as E

__all__ = ["run_demo", "DEMO_DEFAULTS"]



class DemoDefaults(TypedDict):
    """The demo's requirement and scenario (``make demo``'s built-in defaults)."""

    area: str
    h: float
    r: float
    eps_s: float
    gamma_d: float
    gamma_h: float
    precision: float
    i_w: float
    nodes: int
    seed: int


DEMO_DEFAULTS = DemoDefaults(area="500x500", h=15.0, r=150.0, eps_s=0.10, gamma_d=0.6, gamma_h=0.1,
                             precision=0.3, i_w=2.0, nodes=100, seed=0)


def _error_model(out: Path) -> tuple[list, dict, Path]:
    c = DEMO_DEFAULTS
    h, eps, gd, gh = c["h"], c["eps_s"], c["gamma_d"], c["gamma_h"]
    ds = np.array([5.0, 10.0, 20.0, 40.0, 80.0, 140.0])
    rows, js = [], []
    for d in ds:
        inst = float(E.ground_error_instrumental(d, h, eps))
        comb = float(E.ground_error_combined(d, h, eps, gd, gh))
        worst = float(E.ground_error_worst(d, h, eps, gd, gh))
        el = float(E.localization_precision(comb, np.pi / 3))
        rows.append((f"{d:g}", inst, comb, worst, el))
        js.append({"d": d, "instrumental_eq3_1": inst, "combined_eq3_6": comb, "exact_worst": worst,
                   "E_L_beta60_eq3_9": el})
    d = np.linspace(2, 145, 300)
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    ax[0].plot(d, E.ground_error_instrumental(d, h, eps), label="instrumental, Eq. (3.1)")
    ax[0].plot(d, E.ground_error_combined(d, h, eps, gd, gh), label="combined, Eq. (3.6)")
    ax[0].plot(d, E.ground_error_worst(d, h, eps, gd, gh), ":", label="exact worst case")
    ax[0].set(xlabel="ground distance d (m)", ylabel="ground error E_d (m)", ylim=(0, 2.5),
              title=f"h = {h:g} m, eps_s = {eps}, gamma_d = {gd}, gamma_h = {gh}")
    ax[0].legend()
    for b in (60, 30, 15):
        ax[1].plot(d, E.localization_precision(E.ground_error_instrumental(d, h, eps), np.deg2rad(b)),
                   label=f"beta_min = {b} deg")
    ax[1].set(xlabel="d_min (m)", ylabel="E_L (m)", ylim=(0, 2), title="Eq. (3.9), instrumental error only")
    ax[1].legend()
    png = out / "error_model.png"
    save_figure(fig, png, dpi=120)
    plt.close(fig)
    table = ("Ground error and precision (ch. 3)",
             ["d (m)", "E_d Eq.3.1", "E_d Eq.3.6", "exact worst", "E_L @60deg"], rows)
    return [table], {"error_model": js}, png


def run_demo(out: str | Path) -> dict:
    """Run the demo into ``out``; return tables, text lines and a JSON-able dict for the CLI."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tables, js, png = _error_model(out)
    lines = [f"error-model plot: {png}"]
    mission_demo: Callable[[Path, DemoDefaults], tuple[list, dict, list[str]]] | None
    try:
        from .demo_mission import mission_demo  # planners present?
    except ImportError:
        mission_demo = None
    if mission_demo is not None:
        t2, j2, l2 = mission_demo(out, DEMO_DEFAULTS)
        tables += t2
        js.update(j2)
        lines += l2
    return {"tables": tables, "lines": lines, "json": js}
