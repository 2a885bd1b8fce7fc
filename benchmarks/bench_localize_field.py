"""Issue 24's campaigns for ``skyloc localize``: bounds that hold for real nodes and drones, secure positions.

1. **Honest nodes** (antennas 0-2 m on stakes, the drone within gamma_d / gamma_h of its logged
   position, every error drawn within the model, half of the rows at its boundary): nodes outside
   their certified bound (must be 0) and nodes localized, *before* (the former defaults: ground
   antennas, an exact drone) and *after* (the field defaults), in three worlds.
2. **Optimizing liars** against ``localize --secure`` (LocalizerBee flight, the field threat model,
   the optimizing adversary of skyloc.secure.optimizer): accepted nodes printed outside their secure
   bound (must be 0), beside the same count for the least-squares point that was printed before.

Usage (the numbers of docs/decisions/localize.md, Sec. 7)::

    python benchmarks/bench_localize_field.py                 # 150 nodes x 3 worlds x 3 seeds, 120 liars
    python benchmarks/bench_localize_field.py --nodes 60 --seeds 1 --liars 30 --json   # quick

Exit code 1 if any bound is broken (a node outside its certified bound with the field defaults,
or an accepted node printed outside its secure bound).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from skyloc import Area, plan_localizer_bee
from skyloc.localize import LocalizeOptions, localize_log, localize_records, write_range_log
from skyloc.localize.fieldsim import (
    FieldWorld,
    bound_report,
    honest_arrays,
    lawnmower,
    liar_arrays,
    records,
    secure_report,
)

BEFORE = LocalizeOptions(gamma_d=0.0, gamma_h=0.0, node_height_max=0.0)  # the defaults before issue 24
AFTER = LocalizeOptions()                                               # the field defaults

WORLDS = {
    "antennas 0-2 m, exact drone": (FieldWorld(gamma_d=0.0, gamma_h=0.0), None),
    "antennas 0-2 m, GPS errors up to 1 m / 1 m": (FieldWorld(), None),
    "antennas 0-2 m, per-row accuracy 0.05-1 m in the log": (FieldWorld(), (0.05, 1.0)),
}


def honest_campaign(nodes: int, seeds: int, side: float = 300.0) -> dict:
    """Campaign 1 (module docstring): per world and option set, counts summed over the seeds."""
    way = lawnmower(side, side, 10.0, 10.0)
    out = {}
    for name, (world, per_row) in WORLDS.items():
        runs = {"before": BEFORE, "after": AFTER}
        if world.gamma_d == 0.0:  # the user who knows the drone is exact says so: only the antenna term
            runs["after, --gamma-d 0 --gamma-h 0"] = LocalizeOptions(gamma_d=0.0, gamma_h=0.0)
        rows = {k: {"nodes": 0, "localized": 0, "outside_bound": 0, "worst_excess_m": -np.inf, "bounds": []}
                for k in runs}
        below = 0
        for seed in range(seeds):
            rng = np.random.default_rng(seed)
            arr = honest_arrays(way, rng.random((nodes, 2)) * side, world, seed=1000 + seed, per_row_gamma=per_row)
            below += arr["below_altitude"]
            rec, names = records(arr)
            for label, opts in runs.items():
                res = localize_records(rec, opts, names)
                r = bound_report(res, arr["truth"])
                t = rows[label]
                t["nodes"] += r["nodes"]
                t["localized"] += r["localized"]
                t["outside_bound"] += r["outside_bound"]
                if r["worst_excess_m"] is not None:
                    t["worst_excess_m"] = max(t["worst_excess_m"], r["worst_excess_m"])
                t["bounds"] += [d["bound_m"] for d in res if d["bound_m"] is not None]
        for t in rows.values():
            b = t.pop("bounds")
            t["median_bound_m"] = float(np.median(b)) if b else None
            t["worst_excess_m"] = None if t["worst_excess_m"] == -np.inf else float(t["worst_excess_m"])
        out[name] = {"rows_below_altitude": below, **rows}
    return out


def liar_campaign(liars: int, honest: int, seed: int = 3) -> dict:
    """Campaign 2 (module docstring) on a 300 x 300 m LocalizerBee flight at h = 30 m, r = 100 m."""
    plan = plan_localizer_bee(Area(300.0, 300.0), r=100.0, h=30.0)  # the flight; localize is measured
    arr = liar_arrays(plan, liars=liars, honest=honest, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:  # through the file, as `skyloc localize LOG --secure` reads it
        log = Path(tmp) / "liars.csv"
        write_range_log(log, arr["time"], arr["node"], arr["x"], arr["y"], arr["z"], arr["range_"])
        res = localize_log(log, LocalizeOptions(secure=True))
    return {"liars": liars, "honest": honest, "bounds_rechecked": res.checked,
            **secure_report(res.nodes, arr["truth"], arr["liar"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=150)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--liars", type=int, default=120)
    ap.add_argument("--honest", type=int, default=60)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    doc = {"honest_campaign": honest_campaign(a.nodes, a.seeds),
           "liar_campaign": liar_campaign(a.liars, a.honest), "seconds": None}
    doc["seconds"] = time.perf_counter() - t0
    broken = sum(v["after"]["outside_bound"] for v in doc["honest_campaign"].values())
    broken += doc["liar_campaign"]["printed_outside_secure_bound"]
    if a.json:
        print(json.dumps(doc, indent=1))
    else:
        for world, rows in doc["honest_campaign"].items():
            print(f"{world} ({rows['rows_below_altitude']} ranges below the altitude):")
            for label, t in rows.items():
                if isinstance(t, dict):
                    med = "-" if t["median_bound_m"] is None else f"{t['median_bound_m']:.2f} m"
                    print(f"  {label:32s} localized {t['localized']:4d}/{t['nodes']}, outside their bound "
                          f"{t['outside_bound']:3d}, median bound {med}")
        lc = doc["liar_campaign"]
        print(f"localize --secure, {lc['liars']} optimizing liars + {lc['honest']} honest: accepted {lc['accepted']} "
              f"({lc['accepted_liars']} liars); printed outside the secure bound {lc['printed_outside_secure_bound']} "
              f"(least-squares point: {lc['least_squares_outside_secure_bound']})")
        print(f"{doc['seconds']:.1f} s")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
