"""Regenerate the example missions of examples/field.geojson: ``python examples/regenerate.py [OUT_DIR]``.

The plans cover the polygon itself (``skyloc plan omni|dir --area-file examples/field.geojson``):
each planner picks the scan direction with the shortest path and keeps, on every scan, only the
waypoints within the drone's reach of the field (skyloc.planning.fields); the local frame is the
default one (x east, origin at the field's south-west corner).

Settings: Fig. 7.15's h = 15 m, r = 150 m, eps_L = 0.3 m, OMNI at I_w = 2 m and DIR at I_w = 10 m;
PX4, altitudes relative to home, an inclusion geofence around field and route.
``tests/test_field_examples.py`` regenerates the files and compares them with the committed ones.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
FIELD = HERE / "field.geojson"
CONFIG = {"h": 15.0, "r": 150.0, "precision": 0.3, "i_w": {"omni": 2.0, "dir": 10.0}}
OUTPUTS = {"omni": "field_omni.plan", "dir": "field_dir.plan"}


def field_frame():
    """The example field in its default local frame (x east, origin at its south-west corner)."""
    from skyloc.field import load_field

    return load_field(FIELD)


def plans(field) -> dict:
    """OMNI and DIR plans of the field polygon (module docstring)."""
    from skyloc.planning.registry import get_planner
    from skyloc.scenario import Area, Drone, Radio, Scenario

    sc = Scenario(Area(1.0, 1.0), Radio(r=CONFIG["r"]), Drone(h=CONFIG["h"]))  # the field replaces the area
    return {algo: get_planner(algo).make_plan(sc, precision=CONFIG["precision"], i_w=CONFIG["i_w"][algo], field=field)
            for algo in ("omni", "dir")}


def regenerate(out_dir: str | Path = HERE) -> dict:
    """Write the example .plan files into ``out_dir``; return {algorithm: ExportResult}."""
    from skyloc.field import export_plan

    field = field_frame()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return {
        algo: export_plan(
            plan, field.frame, "qgc", out_dir / OUTPUTS[algo], fence=True, field=field.polygon
        )
        for algo, plan in plans(field).items()
    }


if __name__ == "__main__":  # pragma: no cover
    for algo, res in regenerate(sys.argv[1] if len(sys.argv) > 1 else HERE).items():
        print(f"{algo}: {res.path}: {res.n_items} items; {res.estimate.summary()}")
        for w in res.warnings:
            print(f"  warning: {w}")
