"""Issue 26's closing note: OMNI and DIR on a 10 % slope with a 15 m hill.

    python benchmarks/bench_terrain.py [--size 200] [--range 150] [--clearance 15] [--eps-omni 1.5]
        [--eps-dir 1.0] [--nodes 300] [--missions 2] [--dem-accuracy 0.1] [--split-hover S] [--json]
    python benchmarks/bench_terrain.py --localize [--nodes 300] [--every 10]     (localize --dem)

A DEM (UTM, 5 m pixels, written with rasterio) of ground = 300 m + 10 % along x + a Gaussian hill of
15 m (sigma 40 m) at the field's centre. For each protocol and each flight (constant AMSL, terrain
following, :func:`skyloc.planning.relief.plan_on_terrain`) it prints: the design's worst relative
height, path length (horizontal and 3-D), flight time (:func:`~skyloc.planning.relief.terrain_flight_time`),
the independent checker's verdict, the worst simulated error over the missions (nodes on the DEM,
:func:`skyloc.mission.terrain.simulate_on_terrain`) against eps_L, and the minimum clearance above the
DEM of the AMSL .plan read back (:func:`skyloc.field.terrain_export.export_terrain_plan`, its altitude
profile simplified) and its mission items before and after the simplification, with the flight time and the
missions flown at the simplified profile's altitudes (``exported_*``). Then the
*flat* plan of the same request (what a flat planner's user gets: altitude h above the take-off,
the drone converting with h) flown over the same terrain: its minimum clearance (negative: the
route runs into the ground), the nodes it localizes and its worst error.

``--localize``: a range log over the same terrain (the OMNI terrain-following plan, every ``--every``-th
waypoint, every pair in slant range; the field error model: the drone within 1 m / 1 m of its logged
position, antennas 0-2 m, the DEM within its accuracy; :func:`skyloc.localize.terrain.simulate_log_on_dem`)
localized with and without the DEM (``skyloc localize LOG [--dem DEM --origin ...]``): per run the nodes
localized, the worst error, the worst certified bound and how many errors exceed their bound.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from skyloc.field.geodesy import LocalFrame
from skyloc.field.polyline import arc_positions
from skyloc.field.terrain import FlatGround, local_dem, open_dem
from skyloc.field.terrain_export import export_terrain_plan, simplified_route
from skyloc.mission.terrain import simulate_on_terrain
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.planning.relief import (
    NodeAntenna,
    check_terrain_plan,
    densify,
    path_length_3d,
    plan_on_terrain,
    terrain_flight_time,
)
from skyloc.planning.terrain_mission import export_terrain_mission
from skyloc.scenario import Area, Drone, Radio, Scenario

FRAME = LocalFrame(43.0921, 12.3884, 300.0)


def relief(size: float):
    """10 % slope along x and a 15 m hill (sigma 40 m) at the field's centre."""
    c = size / 2.0
    return lambda x, y: 300.0 + 0.10 * x + 15.0 * np.exp(-((x - c) ** 2 + (y - c) ** 2) / (2 * 40.0 ** 2))


def _missions(plan, z, nodes_n, missions, size, sc, truth, belief, antenna, seed):
    worst, localized, total = 0.0, 0, 0
    for m in range(missions):
        nodes = np.random.default_rng(seed + m).uniform(0, size, (nodes_n, 2))
        res = simulate_on_terrain(plan, nodes, sc, seed + m, z, truth, belief, antenna)
        localized += res["n_localized"]
        total += res["n"]
        if res["n_localized"]:
            worst = max(worst, res["max_error"])
    return worst, localized, total


def run(size=200.0, r=150.0, clearance=15.0, eps=None, nodes=300, missions=2, dem_accuracy=0.1, i_w=2.0,
        seed=1, workdir=None, split_hover=None) -> dict:
    """Everything the closing note shows, as a dict (see the module docstring)."""
    eps = eps or {"omni": 1.5, "dir": 1.0}
    workdir = Path(workdir or tempfile.mkdtemp())
    margin = 2.5 * r + 50
    path = local_dem(workdir / "slope_hill.tif", FRAME, relief(size), (-margin, -margin, size + margin,
                     size + margin), pixel=5.0)
    dem = open_dem(path, FRAME, accuracy=dem_accuracy)
    sc = Scenario(Area(size, size), Radio(r, 0.10), Drone(clearance))
    antenna = NodeAntenna()
    out = {"dem": {"file": str(path), "accuracy_m": dem_accuracy, "pixel_m": 5.0,
                   "relief": "300 m + 10 % along x + 15 m hill (sigma 40 m) at the centre"},
           "scenario": {"size_m": size, "r_m": r, "clearance_m": clearance, "i_w_m": i_w}, "rows": []}
    for alg in ("omni", "dir"):
        for mode in ("amsl", "follow"):
            row = {"algorithm": alg, "mode": mode, "eps_L": eps[alg]}
            try:
                tp = plan_on_terrain(alg, sc, eps[alg], i_w, dem, mode, antenna)
            except Exception as e:  # a refusal is a result here: print it
                row["refused"] = str(e)
                out["rows"].append(row)
                continue
            t = terrain_flight_time(tp, sc.drone)
            chk = check_terrain_plan(tp, dem, samples=600)
            worst, loc, tot = _missions(tp.plan, tp.z, nodes, missions, size, sc, dem, dem, antenna, seed)
            # the read-back clearance of the simplified profile (field/terrain_export.py), and its item count
            # against the unsimplified route's (a PX4 board stores 500; planning/terrain_mission.py splits beyond)
            ex = export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl", sc.drone, max_items=10**6)
            # the profile actually written (simplified): its flight time and the missions flown at its altitudes
            xy, _, zs, _ = simplified_route(tp, dem, sc.drone)
            z_w = np.interp(arc_positions(xy, tp.plan.waypoints), np.r_[0.0, np.hypot(*np.diff(xy, axis=0).T).cumsum()],
                            zs)
            t_s = terrain_flight_time(replace(tp, z=z_w, route_xy=xy, route_z=zs), sc.drone)
            worst_s, loc_s, _ = _missions(tp.plan, z_w, nodes, missions, size, sc, dem, dem, antenna, seed)
            row.update(exported_flight_time_s=float(t_s["flight_time_s"]), exported_worst_error_m=worst_s,
                       exported_localized=f"{loc_s}/{tot}")
            if split_hover is not None:  # hovering at every waypoint: one item each, split for a PX4 board
                files, sp = export_terrain_mission(tp, dem, FRAME, workdir / f"{alg}_{mode}.plan", drone=sc.drone,
                                                   hover_s=split_hover)
                row.update(hover_files=len(files), hover_items=[e.n_items for e in files],
                           hover_split=None if sp is None else f"{sp.method}, check {sp.check.constraint}")
            row.update(h_design_m=tp.h_design, relative_height_range_m=[float(tp.relief.h_lo.min()),
                                                                        float(tp.relief.h_hi.max())],
                       path_length_m=tp.plan.length, path_length_3d_m=path_length_3d(tp),
                       flight_time_s=float(t["flight_time_s"]), check_ok=chk.ok, worst_error_m=worst,
                       localized=f"{loc}/{tot}", within_eps=bool(loc == tot and worst <= eps[alg]),
                       amsl_export_min_clearance_m=ex.min_clearance_m, amsl_export_items=ex.n_items,
                       amsl_export_items_unsimplified=ex.n_items_unsimplified)
            out["rows"].append(row)
        # the flat planner's plan of the same request, flown over the terrain (measured: it is expected to fail)
        flat = (plan_omni if alg == "omni" else plan_dir)(sc, eps[alg], i_w)
        home = float(dem.height(flat.polyline[:1])[0])
        z = np.full(flat.n_waypoints, home + clearance)
        route = densify(flat.polyline, 2.0)
        clear = float((home + clearance - dem.height(route)).min())
        worst, loc, tot = _missions(flat, z, nodes, missions, size, sc, dem, FlatGround(home), antenna, seed)
        out["rows"].append({"algorithm": alg, "mode": "flat planner (no DEM)", "eps_L": eps[alg],
                            "h_design_m": clearance, "path_length_m": flat.length,
                            "min_clearance_m": clear, "worst_error_m": worst, "localized": f"{loc}/{tot}",
                            "within_eps": bool(loc == tot and worst <= eps[alg])})
    return out


def localize_run(size=200.0, r=150.0, clearance=15.0, eps=1.5, nodes=300, every=10, dem_accuracy=0.1, seed=1,
                 workdir=None) -> dict:
    """``--localize`` (module doc): worst error versus certified bound, flat and over the DEM."""
    from skyloc.localize import LocalizeOptions, localize_log, write_range_log
    from skyloc.localize.terrain import localize_log_on_dem, simulate_log_on_dem

    workdir = Path(workdir or tempfile.mkdtemp())
    margin = 2.5 * r + 50
    path = local_dem(workdir / "slope_hill.tif", FRAME, relief(size), (-margin, -margin, size + margin,
                     size + margin), pixel=5.0)
    dem = open_dem(path, FRAME, accuracy=dem_accuracy)
    # the flight: the OMNI terrain-following plan of the closing note (the log then carries the field's errors)
    tp = plan_on_terrain("omni", Scenario(Area(size, size), Radio(r, 0.10), Drone(clearance)), eps, 2.0, dem, "follow")
    sel = np.arange(0, tp.plan.n_waypoints, every)
    pts = np.random.default_rng(seed).uniform(0, size, (nodes, 2))
    a = simulate_log_on_dem(tp.plan.waypoints[sel], tp.z[sel], pts, dem, r, 0.10, 1.0, 1.0, (0.0, 2.0), seed=seed)
    log = write_range_log(workdir / "ranges.csv", a["time"], a["node"], a["x"], a["y"], a["z"], a["range_"])
    truth = {f"N{j}": p for j, p in enumerate(a["truth"])}
    out = {"log": str(log), "dem": str(path), "rows": int(len(a["x"])), "nodes": nodes,
           "commands": [f"skyloc localize {log}", f"skyloc localize {log} --dem {path} --dem-accuracy {dem_accuracy} "
                        f"--origin {FRAME.origin_lat},{FRAME.origin_lon}"], "runs": {}}
    # a user without a DEM can only widen the node-height budget to cover the relief above the take-off
    xs, ys = np.meshgrid(np.linspace(0, size, 41), np.linspace(0, size, 41))
    budget = math.ceil(float(dem.height(np.stack([xs, ys], -1)).max() - dem.height(np.zeros((1, 2)))[0]) + 2.0)
    out["commands"].append(f"skyloc localize {log} --node-height-max {budget}")
    for name, run_ in (("flat (no --dem)", lambda: localize_log(log, LocalizeOptions(), frame=FRAME)),
                       (f"flat, --node-height-max {budget} (the relief + 2 m)",
                        lambda: localize_log(log, LocalizeOptions(node_height_max=budget), frame=FRAME)),
                       ("--dem", lambda: localize_log_on_dem(log, dem, LocalizeOptions(), frame=FRAME))):
        res = run_()
        loc = [d for d in res.nodes if d["x"] is not None]
        err = np.array([math.hypot(d["x"] - truth[d["node"]][0], d["y"] - truth[d["node"]][1]) for d in loc])
        bnd = np.array([d["bound_m"] for d in loc])
        out["runs"][name] = {"localized": f"{len(loc)}/{nodes}",
                             "worst_error_m": float(err.max()) if len(err) else None,
                             "worst_bound_m": float(bnd.max()) if len(bnd) else None,
                             "median_bound_m": float(np.median(bnd)) if len(bnd) else None,
                             "errors_beyond_bound": int((err > bnd).sum()), "terrain": res.to_dict()["terrain"]}
    return out


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.2f}" if math.isfinite(v) else str(v)
    return str(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=float, default=200.0)
    ap.add_argument("--range", type=float, default=150.0, dest="r")
    ap.add_argument("--clearance", type=float, default=15.0)
    ap.add_argument("--eps-omni", type=float, default=1.5)
    ap.add_argument("--eps-dir", type=float, default=1.0)
    ap.add_argument("--nodes", type=int, default=300)
    ap.add_argument("--missions", type=int, default=2)
    ap.add_argument("--dem-accuracy", type=float, default=0.1)
    ap.add_argument("--split-hover", type=float, default=None,
                    help="also export each terrain plan hovering S s at every waypoint, split for a PX4 board")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--localize", action="store_true", help="localize --dem: worst error vs bound, flat and DEM")
    ap.add_argument("--every", type=int, default=10, help="--localize: every k-th waypoint ranges")
    a = ap.parse_args(argv)
    if a.localize:
        out = localize_run(a.size, a.r, a.clearance, a.eps_omni, a.nodes, a.every, a.dem_accuracy)
        if a.json:
            print(json.dumps(out, indent=1))
            return 0
        print(f"log {out['log']}: {out['rows']} ranges of {out['nodes']} nodes over 300 m + 10 % + a 15 m hill")
        for c in out["commands"]:
            print("  " + c)
        for name, r in out["runs"].items():
            print(f"{name}: localized {r['localized']}, worst error {_fmt(r['worst_error_m'])} m, worst bound "
                  f"{_fmt(r['worst_bound_m'])} m (median {_fmt(r['median_bound_m'])} m), errors beyond their bound: "
                  f"{r['errors_beyond_bound']}")
        return 0
    out = run(a.size, a.r, a.clearance, {"omni": a.eps_omni, "dir": a.eps_dir}, a.nodes, a.missions, a.dem_accuracy,
              split_hover=a.split_hover)
    if a.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"DEM: {out['dem']['relief']}, accuracy {a.dem_accuracy} m; field {a.size:g} m square, r = {a.r:g} m, "
          f"clearance {a.clearance:g} m")
    keys = ["algorithm", "mode", "eps_L", "h_design_m", "path_length_m", "path_length_3d_m", "flight_time_s",
            "check_ok", "localized", "worst_error_m", "within_eps", "amsl_export_min_clearance_m", "min_clearance_m",
            "amsl_export_items_unsimplified", "amsl_export_items", "exported_flight_time_s", "exported_localized",
            "exported_worst_error_m"]
    keys += ["hover_files", "hover_items", "hover_split"] if a.split_hover is not None else []
    print(" | ".join(keys))
    for row in out["rows"]:
        if "refused" in row:
            print(f"{row['algorithm']} | {row['mode']} | {row['eps_L']} | REFUSED: {row['refused']}")
        else:
            print(" | ".join(_fmt(row.get(k, "")) for k in keys))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
