"""Per-mission tasks rebuild a campaign's statistics exactly: the same numbers, bit for bit, as the
whole-campaign code (run_campaign over every mission) computed before the experiments became grids."""

import math

import numpy as np

from skyloc.experiments import ch4
from skyloc.experiments.missions import campaign_stats, campaign_tasks, fly_mission, scenario_of
from skyloc.experiments.tasks import decode, encode
from skyloc.mission.campaign import run_campaign
from skyloc.planning.registry import get_planner


def _records(tasks):
    return [decode(encode(t.run())) for t in tasks]  # through the store's encoding, as the runner does


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def test_ch4_summary_equals_omni_campaign():
    for h, eps, iw, n, m in [(15, 0.3, 2, 60, 3), (30, 0.6, 10, 40, 2)]:
        ref = ch4.omni_campaign(h, eps, iw, n, m, seed=4)
        tasks = ch4._config_tasks(h, eps, iw, n, m, 4)
        results = dict(zip(tasks, _records(tasks)))
        got = ch4._summary(h, eps, iw, n, m, 4, results)
        assert list(got) == list(ref)
        for k in ref:
            if k == "worst":
                assert all(_same(float(x), float(y)) for x, y in zip(got[k], ref[k])), k
            else:
                assert _same(float(got[k]), float(ref[k])) if isinstance(ref[k], float) else got[k] == ref[k], k


def test_dir_and_omni_statistics_equal_the_pooled_formulas():
    scen = {"qx": 300.0, "qy": 300.0, "r": 150.0, "eps_s": 0.1, "h": 15.0}
    for algo, sim in (("dir", {}), ("omni", {"p_hat_err": 20.0, "final_below_d_min": True, "recover": False})):
        plan_p = {"precision": 0.3, "i_w": 10.0}
        st = campaign_stats(_records(campaign_tasks(algo, scen, plan_p, 50, 3, 9, sim=sim)))
        entry = get_planner(algo)
        sc = scenario_of(**scen)
        plan = entry.make_plan(sc, **plan_p)
        res = run_campaign(entry.simulate, plan, sc, 50, 3, seed=9, **sim)
        assert st["worst"] == [r.worst_error for r in res]
        assert st["localized_fraction_mean"] == float(np.mean([r.localized_fraction for r in res]))
        assert st["trilaterations_per_node"] == float(np.mean(np.concatenate([r.trilaterations for r in res])))
        assert st["measurements_per_node"] == float(np.mean([r.measurements / len(r.nodes) for r in res]))
        if algo == "dir":
            c = np.concatenate([r.extra["collinear_waypoints"] for r in res])
            assert st["collinear_fraction"] == float(np.mean(c))
        else:
            b = np.concatenate([r.extra["bound"] for r in res])
            bm = np.concatenate([r.extra["beta_min"] for r in res])
            assert st["max_bound"] == float(np.nanmax(b))
            assert st["bound_over_precision"] == float(np.mean(np.nan_to_num(b, nan=0.0) > 0.3))
            assert st["min_beta_deg"] == float(np.degrees(np.nanmin(bm)))
            assert st["same_diamond"] == float(np.mean(np.concatenate([r.extra["same_diamond"] for r in res])))


def test_a_mission_is_recomputable_alone_and_in_any_order():
    scen = {"qx": 200.0, "qy": 200.0, "r": 150.0, "eps_s": 0.1, "h": 15.0}
    a = fly_mission("dir", scen, {"precision": 0.3, "i_w": 5.0}, 20, 3, 2)
    fly_mission("dir", scen, {"precision": 0.3, "i_w": 5.0}, 20, 3, 0)
    assert fly_mission("dir", scen, {"precision": 0.3, "i_w": 5.0}, 20, 3, 2) == a
