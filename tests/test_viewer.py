"""The viewer without a browser: a self-contained page, the SIM.json payload, the readers, ``skyloc view``."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from skyloc.cli import localize as cli_localize
from skyloc.cli import view as cli_view
from skyloc.exceptions import InputFileError
from skyloc.mission.campaign import campaign_deployment, campaign_noise_key
from skyloc.mission.omni import simulate_omni
from skyloc.planning.omni import plan_omni
from skyloc.planning.plan import Plan
from skyloc.scenario import Area, Drone, Radio, Scenario
from skyloc.viewer import (
    RESULTS_FORMAT,
    mission_results_payload,
    payload_to_view,
    read_results,
    write_mission_html,
    write_result_html,
)

EX = Path(__file__).resolve().parents[1] / "examples"
runner = CliRunner()


@pytest.fixture(scope="module")
def mission():
    sc = Scenario(Area(200, 150), Radio(r=100, eps_s=0.1), Drone(h=15))
    plan = plan_omni(sc, 0.6, 5)
    nodes = campaign_deployment(sc, 30, 1, 0)
    nodes[0] = (5000.0, 5000.0)  # far away: not localized, with its reason
    return plan, simulate_omni(plan, nodes, sc, campaign_noise_key(1, 0))


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    cli_view.register(a, {})
    cli_localize.register(a, {})
    return a


def _data(page: Path) -> dict:
    m = re.search(r'<script type="application/json" id="skyloc-data">(.*?)</script>', page.read_text(), re.S)
    return json.loads(m.group(1).replace("<\\/", "</"))


def test_page_is_self_contained_and_holds_every_item(mission, tmp_path):
    plan, res = mission
    page = write_result_html(tmp_path / "m.html", plan, res)
    html = page.read_text()
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", html) and "http://" not in html.split("skyloc-data")[0]
    d = _data(page)
    assert len(d["waypoints"]) == 2 * plan.n_waypoints and len(d["nodes"]) == 2 * len(res.nodes)
    assert d["reason"][0] == "out of range" and d["estimates"][0] is None
    rows = dict(d["summary_rows"])
    assert rows["algorithm"] == "omni" and rows["path length"] == f"{plan.length / 1000:.3f} km"
    assert rows["localized"].startswith(f"{int(res.localized.sum())} ")


def test_results_payload_round_trip(mission, tmp_path):
    plan, res = mission
    p = mission_results_payload(res)
    assert p["format"] == RESULTS_FORMAT and len(p["nodes"]) == len(res.nodes)
    assert p["localized"] == res.localized.tolist() and p["worst_error_m"] == pytest.approx(res.worst_error)
    f = tmp_path / "sim.json"
    f.write_text(json.dumps({"mission_results": [p, p]}))
    kw = read_results(f, mission=1)
    np.testing.assert_allclose(kw["estimates"], np.asarray(res.estimates), atol=1e-6, equal_nan=True)
    assert kw["reasons"] == p["reason"]
    with pytest.raises(InputFileError, match="--mission must be in 0..1"):
        read_results(f, mission=2)
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(InputFileError, match="holds no mission results"):
        read_results(tmp_path / "x.json")


def test_view_cli_results_and_positions(app, mission, tmp_path):
    plan, res = mission
    plan.save(tmp_path / "plan.json")
    (tmp_path / "sim.json").write_text(json.dumps(mission_results_payload(res)))
    r = runner.invoke(app, ["view", str(tmp_path / "plan.json"), "--results", str(tmp_path / "sim.json"),
                            "-o", str(tmp_path / "a.html"), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["nodes"] == len(res.nodes)
    # a real log's positions with its truth file (node,x,y matched by id)
    ex_plan = tmp_path / "ex_plan.json"
    from skyloc.localize.simlog import EXAMPLE

    c = EXAMPLE
    world = Scenario(Area(*c["area"]), Radio(r=c["r"], eps_s=c["eps_s"]), Drone(c["h"], c["gamma_d"], c["gamma_h"]))
    plan_omni(world, c["precision"], c["i_w"]).save(ex_plan)
    pos = tmp_path / "pos.csv"
    r = runner.invoke(app, ["localize", str(EX / "range_log.csv"), "--gamma-d", "0.3", "--gamma-h", "0.1",
                            "-o", str(pos)])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["view", str(ex_plan), "--positions", str(pos),
                            "--nodes-file", str(EX / "range_log_truth.csv"), "-o", str(tmp_path / "b.html")])
    assert r.exit_code == 0, r.output
    d = _data(tmp_path / "b.html")
    assert d["ids"][0] == "n6" and d["nodes"] is not None and all(b is not None for b in d["bound"])


def test_view_cli_errors(app, tmp_path, mission):
    plan, _ = mission
    plan.save(tmp_path / "plan.json")
    r = runner.invoke(app, ["view", str(tmp_path / "plan.json"), "-o", str(tmp_path / "x.png")])
    assert r.exit_code != 0
    with pytest.raises(InputFileError, match="different lengths"):
        write_mission_html(tmp_path / "y.html", plan, nodes=np.zeros((3, 2)), estimates=np.zeros((2, 2)))


def test_field_polygon_and_hold_time(tmp_path):
    poly = [[0, 0], [100, 0], [80, 60], [10, 50]]
    plan = Plan("omni", [[10, 10], [20, 10]], [0, 0], [0, 1], [[10, 10], [20, 10], [10, 10]], 15.0,
                params={"field_polygon": poly, "hold_s": 2.5, "speed": 5.0})
    d = _data(write_mission_html(tmp_path / "f.html", plan))
    assert d["polygon"] == [poly] and d["hold"] == 2.5
    field = {"exterior": poly + [poly[0]], "holes": [[[40, 10], [50, 10], [45, 20]]]}
    plan2 = Plan("omni", [[10, 10]], [0], [0], [[10, 10]], 15.0, params={"field": field})
    assert _data(write_mission_html(tmp_path / "g.html", plan2))["polygon"] == [poly + [poly[0]], field["holes"][0]]
    from skyloc.field.flight_time import (
        flight_estimate,  # the plan's speed in the flight model (issue 24)
    )

    t = flight_estimate(plan, Drone(h=plan.altitude, cruise_speed=5.0)).flight_time_s
    assert dict(d["summary_rows"])["flight time"] == f"{t / 60:.1f} min ({t:.0f} s; flight model, 5 m/s)"
    assert payload_to_view  # exported
