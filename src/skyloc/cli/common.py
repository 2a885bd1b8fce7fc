"""Options shared by the planner commands (``plan omni|dir``, ``simulate omni|dir``, ``compare``)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import typer

from ..scenario import Area, Drone, Radio, Scenario

__all__ = ["AreaOpt", "AltitudeOpt", "RangeOpt", "PrecisionOpt", "IwOpt", "EpsSOpt", "GammaDOpt",
           "GammaHOpt", "JsonOpt", "OutOpt", "PlotOpt", "NodesOpt", "MissionsOpt", "SeedOpt",
           "DeploymentOpt", "CellOpt", "NodesFileOpt", "build_scenario"]

AreaOpt = Annotated[str, typer.Option("--area", help="Deployment area QXxQY in metres.")]
AltitudeOpt = Annotated[float, typer.Option("--altitude", help="Flight altitude h (m).")]
RangeOpt = Annotated[float, typer.Option("--range", "-r", help="Communication range r (m).")]
PrecisionOpt = Annotated[float, typer.Option("--precision", help="Required localization precision eps_L (m).")]
IwOpt = Annotated[float, typer.Option("--iw", help="Inter-waypoint distance I_w (m).")]
EpsSOpt = Annotated[float, typer.Option("--eps-s", max=100.0, help="Instrumental slant precision eps_s (m).")]
GammaDOpt = Annotated[float, typer.Option("--gamma-d", max=1e3, help="Rolling (GPS) precision gamma_d (m).")]
GammaHOpt = Annotated[float, typer.Option("--gamma-h", max=1e3, help="Altitude precision gamma_h (m).")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Machine-readable JSON on stdout.")]
OutOpt = Annotated[Optional[Path], typer.Option("--out", "-o", help="Write the result (JSON) to this file.")]
PlotOpt = Annotated[Optional[Path], typer.Option("--plot", help="Write a PNG plot to this file.")]
NodesOpt = Annotated[int, typer.Option("--nodes", "-n", help="Sensors per deployment.")]
MissionsOpt = Annotated[int, typer.Option("--missions", help="Missions (deployments) to simulate.")]
SeedOpt = Annotated[int, typer.Option("--seed", min=0, help="Master seed; mission i is reproducible alone.")]
DeploymentOpt = Annotated[Literal["cells", "uniform"], typer.Option("--deployment", help="'cells' (one per cell, Sec. 4.4) or 'uniform'.")]
CellOpt = Annotated[float, typer.Option("--cell", help="Cell side (m) for --deployment cells.")]
NodesFileOpt = Annotated[Optional[Path], typer.Option("--nodes-file", help="CSV deployment (x,y per line) instead of random ones.")]


def build_scenario(area: str, altitude: float, range_: float, eps_s: float = 0.10,
                   gamma_d: float = 0.0, gamma_h: float = 0.0, error: str = "uniform") -> Scenario:
    """Scenario from CLI values (raises SkylocError on bad values)."""
    return Scenario(Area.parse(area), Radio(r=range_, eps_s=eps_s, error=error),
                    Drone(h=altitude, gamma_d=gamma_d, gamma_h=gamma_h))
