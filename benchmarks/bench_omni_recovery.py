"""Nodes lost by OMNI: the thesis's protocol versus the default recovery, on many nodes.

    python benchmarks/bench_omni_recovery.py [--nodes 1000000] [--per-mission 500] [--gamma-d 1 --gamma-h 1]
        [--designed --precision 2.0] [--modes thesis,recovery] [--iw 2,5,10] [--first-mission 0]

Flies OMNI missions of ``--per-mission`` nodes (500 x 500 m, one node per 5 m cell, r = 150 m,
eps_s = 0.1 m, Sec. 4.4) until ``--nodes`` nodes were flown, for the configurations of Table 4.1
at eps_L = 0.3 (h = 15 m, I_w = 2, 5, 10), with the drone position errors given: the plan is the
thesis's, designed for gamma = 0, or with ``--designed`` one designed for those errors (Eq. 3.7's
extension of Eq. 4.4; then a coarser ``--precision`` is needed), and prints the nodes not
localized with ``recover=False`` (the thesis's protocol) and with the default recovery, and the
worst error of each.
"""

from __future__ import annotations

import argparse
import time

from skyloc.mission.campaign import campaign_deployment, campaign_noise_key
from skyloc.mission.omni import simulate_omni
from skyloc.planning.omni import plan_omni
from skyloc.reasons import count_reasons
from skyloc.scenario import Area, Drone, Radio, Scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=1_000_000)
    ap.add_argument("--per-mission", type=int, default=500)
    ap.add_argument("--gamma-d", type=float, default=0.0)
    ap.add_argument("--gamma-h", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--designed", action="store_true", help="design the plan for the drone position errors")
    ap.add_argument("--precision", type=float, default=0.3)
    ap.add_argument("--modes", default="thesis,recovery")
    ap.add_argument("--iw", default="2,5,10", help="the I_w values (m), comma-separated")
    ap.add_argument("--first-mission", type=int, default=0,
                    help="start at this mission index (split a campaign over processes: the missions are keyed)")
    a = ap.parse_args()
    missions = max(1, a.nodes // a.per_mission)
    for iw in (float(x) for x in a.iw.split(",")):  # the protocol's losses are measured, on plan_omni's path
        world = Scenario(Area(500, 500), Radio(150, 0.1), Drone(15, a.gamma_d, a.gamma_h))
        plan = plan_omni(world if a.designed else Scenario(Area(500, 500), Radio(150, 0.1), Drone(15)), a.precision, iw)
        modes = a.modes.split(",")
        for recover in [m == "recovery" for m in ("thesis", "recovery") if m in modes]:
            t0 = time.perf_counter()
            # run_campaign's missions (same deployments and noise keys), from --first-mission on
            res = [simulate_omni(plan, campaign_deployment(world, a.per_mission, a.seed, i), world,
                                 campaign_noise_key(a.seed, i), recover=recover)
                   for i in range(a.first_mission, a.first_mission + missions)]
            lost: dict[str, int] = {}
            for r in res:
                for k, v in count_reasons(r.reason).items():
                    lost[k] = lost.get(k, 0) + v
            n = sum(len(r.nodes) for r in res)
            worst = max(r.worst_error for r in res)
            span = f"missions {a.first_mission}..{a.first_mission + missions - 1}: "
            print(span + f"I_w = {iw:g}, eps_L = {a.precision:g}, gamma_d = {a.gamma_d:g}, gamma_h = {a.gamma_h:g}"
                  f"{' (designed for them)' if a.designed else ''}, "
                  f"{'recovery' if recover else 'thesis  '}: {sum(lost.values())} of {n} nodes not localized "
                  f"{lost or ''}; worst error {worst:.3f} m; {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
