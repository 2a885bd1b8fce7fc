"""Fingerprints of OMNI (thesis protocol, ``recover=False``) and DIR campaigns: a guard for refactors.

    python tools/protocol_fingerprints.py | diff - tools/protocol_fingerprints.expected

Eight seeded campaigns (250 nodes x 4 missions each; OMNI with and without an injected rough-estimate
error, alias retry and drone position errors; DIR) hash every estimate, reason, waypoint used,
trilateration count and protocol diagnostic. A change that must not alter behaviour (a faster kernel,
a module split) leaves the output identical; a deliberate protocol change updates the expected file
in the same commit, saying why. Used across the merges of issues 9, 10 and 17.
"""

import hashlib

import numpy as np

from skyloc.mission.campaign import run_campaign
from skyloc.mission.dir import simulate_dir
from skyloc.mission.omni import simulate_omni
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.scenario import Area, Drone, Radio, Scenario

#: (h, I_w, eps_L, gamma_d, gamma_h, p_hat_err, alias_retry, final_below_d_min)
CONFIGS = [(15, 2, 0.3, 0, 0, 0, False, False), (30, 10, 0.6, 0, 0, 20, False, True),
           (15, 2, 1.0, 0.3, 0.2, 0, True, False), (15, 2, 1.0, 0.3, 0.2, 0, False, False)]

digest = hashlib.sha256()


def _hash(results, fields):
    for r in results:
        for a in (r.estimates, r.reason, r.waypoints_used, r.trilaterations, *(r.extra[f] for f in fields)):
            digest.update(np.ascontiguousarray(a).tobytes())
        digest.update(str(r.measurements).encode())


def _line(name, h, iw, eps, results):
    print(name, h, iw, eps, sum(r.measurements for r in results), np.nansum([r.worst_error for r in results]),
          [int((~r.localized).sum()) for r in results])


for h, iw, eps, gd, gh, phe, alias, below in CONFIGS:
    sc = Scenario(Area(500, 500), Radio(150, 0.1), Drone(h, gd, gh))
    res = run_campaign(simulate_omni, plan_omni(sc, eps, iw), sc, 250, 4, seed=7, p_hat_err=phe, alias_retry=alias,
                       final_below_d_min=below, recover=False)
    _hash(res, ("p_hat", "bound", "same_diamond"))
    _line("omni", h, iw, eps, res)
    res = run_campaign(simulate_dir, plan_dir(Scenario(Area(500, 500), Radio(150, 0.1), Drone(h)), eps, iw), sc,
                       250, 4, seed=7)
    _hash(res, ("acks", "beacons_heard"))
    _line("dir", h, iw, eps, res)
print(digest.hexdigest())
