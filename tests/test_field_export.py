"""Mission export read back by independent readers: pymavlink (WPL), a JSON Schema of what
QGroundControl's loader requires (.plan), xml.etree (KML), shapely (GeoJSON), csv; round trip to
local metres within 1 cm; both altitude frames; fences; sorties; atomic writes; bad input.

To add a case to the round trip (e.g. a polygon with a hole once polygon planning lands), add an
entry to ``CASES``: a function returning (plan, frame, field polygon or None).
"""

import csv
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import shapely
from pymavlink import mavutil, mavwp
from shapely.geometry import Point, shape

from skyloc.exceptions import InfeasibleError, ParameterError
from skyloc.field import (
    LocalFrame,
    build_route,
    default_hover_s,
    export_plan,
    export_plans,
    render_plan,
)
from skyloc.field.mavlink import ITEM_LIMITS
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.scenario import Area, Drone, Radio, Scenario

ORIGIN_ALT = 182.5
FRAME = LocalFrame(43.0502, 12.4237, ORIGIN_ALT, 90.0)
FRAME_ROTATED = LocalFrame(-33.8688, 151.2093, 20.0, 217.0)
SC = Scenario(Area(300, 200), Radio(r=150), Drone(h=15))
M = mavutil.mavlink

# ---------------------------------------------------------------------------- cases (extend here)
def _field_case(name):
    """A plan over the example field (a polygon with a pond), scanned along its best direction."""
    from skyloc.field import load_field
    from skyloc.planning.registry import get_planner

    field = load_field(Path(__file__).parents[1] / "examples" / "field.geojson", origin_alt_amsl=ORIGIN_ALT)
    plan = get_planner(name).make_plan(Scenario(Area(1, 1), Radio(r=150), Drone(h=15)), precision=0.3, i_w=10.0,
                                       field=field)
    return plan, field.frame, field.polygon


CASES = {
    "omni-rectangle": lambda: (plan_omni(SC, 0.3, 10.0), FRAME, None),
    "dir-rectangle": lambda: (plan_dir(SC, 0.3, 10.0), FRAME, None),
    "dir-rectangle-rotated": lambda: (plan_dir(SC, 0.3, 10.0), FRAME_ROTATED, None),
    "omni-polygon-with-hole": lambda: _field_case("omni"),
    "dir-polygon-with-hole": lambda: _field_case("dir"),
}
_cache = {}


def case(name):
    if name not in _cache:
        _cache[name] = CASES[name]()
    return _cache[name]


def route_of(plan, drone=Drone()):
    return build_route(plan, default_hover_s(plan.algorithm, drone))


# ---------------------------------------------------------------------------- QGC .plan schema
_NUM_OR_NULL = {"type": ["number", "null"]}
QGC_PLAN_SCHEMA = {
    # PlanMasterController::loadFromFile + JsonHelper::validateExternalQGCJsonFile
    "type": "object",
    "required": ["fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"],
    "properties": {
        "fileType": {"const": "Plan"},
        "version": {"const": 1},
        "groundStation": {"type": "string"},
        # MissionController::_loadJsonMissionFileV2
        "mission": {
            "type": "object",
            "required": ["version", "firmwareType", "plannedHomePosition", "items"],
            "properties": {
                "version": {"const": 2},
                "firmwareType": {"enum": [3, 12]},
                "vehicleType": {"const": 2},
                "cruiseSpeed": {"type": "number", "exclusiveMinimum": 0},
                "hoverSpeed": {"type": "number", "exclusiveMinimum": 0},
                "globalPlanAltitudeMode": {"enum": [1, 2]},
                "plannedHomePosition": {
                    "type": "array",
                    "minItems": 3,
                    "maxItems": 3,
                    "items": {"type": "number"},
                },
                "items": {
                    "type": "array",
                    "minItems": 3,
                    # MissionItem::load (V3 format)
                    "items": {
                        "type": "object",
                        "required": ["type", "command", "frame", "params", "autoContinue"],
                        "properties": {
                            "type": {"const": "SimpleItem"},
                            "command": {"type": "integer"},
                            "frame": {"type": "integer"},
                            "params": {
                                "type": "array",
                                "minItems": 7,
                                "maxItems": 7,
                                "items": _NUM_OR_NULL,
                            },
                            "autoContinue": {"type": "boolean"},
                            "doJumpId": {"type": "integer", "minimum": 1},
                        },
                    },
                },
            },
        },
        # GeoFenceController::load (version 2) and QGCFencePolygon::loadFromJson
        "geoFence": {
            "type": "object",
            "required": ["version", "circles", "polygons"],
            "properties": {
                "version": {"const": 2},
                "circles": {"type": "array"},
                "polygons": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "required": ["version", "inclusion", "polygon"],
                        "properties": {
                            "version": {"const": 1},
                            "inclusion": {"type": "boolean"},
                            "polygon": {
                                "type": "array",
                                "minItems": 3,
                                "items": {
                                    "type": "array",
                                    "minItems": 2,
                                    "maxItems": 2,
                                    "items": {"type": "number"},
                                },
                            },
                        },
                    },
                },
            },
        },
        # RallyPointController::load (version 2)
        "rallyPoints": {
            "type": "object",
            "required": ["version", "points"],
            "properties": {"version": {"const": 2}, "points": {"type": "array"}},
        },
    },
}


def _local(frame, lat, lon):
    return frame.from_wgs84(np.asarray(lat, float), np.asarray(lon, float))


def _err(a, b):
    return float(np.max(np.hypot(*(np.asarray(a) - np.asarray(b)).T)))


# ---------------------------------------------------------------------------- constants
def test_mavlink_numbers_are_pymavlink_s():
    from skyloc.field import mavlink as ours

    assert ours.MAV_CMD_NAV_WAYPOINT == M.MAV_CMD_NAV_WAYPOINT
    assert ours.MAV_CMD_NAV_RETURN_TO_LAUNCH == M.MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert ours.MAV_CMD_NAV_TAKEOFF == M.MAV_CMD_NAV_TAKEOFF
    assert ours.MAV_CMD_DO_CHANGE_SPEED == M.MAV_CMD_DO_CHANGE_SPEED
    assert ours.MAV_CMD_CONDITION_YAW == M.MAV_CMD_CONDITION_YAW
    assert ours.MAV_FRAME_GLOBAL == M.MAV_FRAME_GLOBAL
    assert ours.MAV_FRAME_GLOBAL_RELATIVE_ALT == M.MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert ours.MAV_FRAME_MISSION == M.MAV_FRAME_MISSION
    assert ours.FIRMWARES == {
        "px4": M.MAV_AUTOPILOT_PX4,
        "ardupilot": M.MAV_AUTOPILOT_ARDUPILOTMEGA,
    }
    assert ours.MAV_TYPE_QUADROTOR == M.MAV_TYPE_QUADROTOR


# ---------------------------------------------------------------------------- WPL via pymavlink
@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("alt_frame", ["relative", "amsl"])
def test_wpl_read_back_by_pymavlink(tmp_path, name, alt_frame):
    plan, frame, _ = case(name)
    out = tmp_path / "m.waypoints"
    res = export_plan(plan, frame, None, out, firmware="ardupilot", altitude_frame=alt_frame)
    wp = mavwp.MAVWPLoader()
    assert wp.load(str(out)) == res.n_items
    items = [wp.wp(i) for i in range(wp.count())]
    home = items[0]
    assert home.seq == 0 and home.current == 1 and home.frame == M.MAV_FRAME_GLOBAL
    assert home.z == pytest.approx(frame.origin_alt_amsl)
    cmds = [w.command for w in items[1:]]
    assert cmds[0] == M.MAV_CMD_NAV_TAKEOFF and cmds[-1] == M.MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert M.MAV_CMD_DO_CHANGE_SPEED in cmds
    nav = [w for w in items[1:] if w.command == M.MAV_CMD_NAV_WAYPOINT]
    route = route_of(plan)
    assert len(nav) == len(route.points)
    back = _local(frame, [w.x for w in nav], [w.y for w in nav])
    assert _err(back, route.points) < 0.01
    want_frame, want_alt = (
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, plan.altitude)
        if alt_frame == "relative"
        else (M.MAV_FRAME_GLOBAL, frame.origin_alt_amsl)
    )
    if alt_frame == "amsl":
        want_alt += plan.altitude
    for w in [items[1], *nav]:  # take-off and every waypoint
        assert w.frame == want_frame and w.z == pytest.approx(want_alt)
    assert [w.param1 for w in nav] == pytest.approx(route.hold_s.tolist())
    assert [w.seq for w in items] == list(range(len(items)))


#: A DIR drone that emulates the antenna array with one rotating antenna: it hovers 6 x 0.5 s per waypoint.
ROTATING = Drone(antenna_switch_s=0.5)


def test_pymavlink_read_back_omni_and_dir_missions(tmp_path):
    """The read-back the closing note reports: commands, frames, holds, round-trip error."""
    report = {}
    for name in ("omni-rectangle", "dir-rectangle"):
        plan, frame, _ = case(name)
        out = tmp_path / f"{name}.waypoints"
        export_plan(plan, frame, "wpl", out, drone=ROTATING)  # DIR hovers: one rotating antenna
        wp = mavwp.MAVWPLoader()
        n = wp.load(str(out))
        nav = [wp.wp(i) for i in range(n) if wp.wp(i).command == M.MAV_CMD_NAV_WAYPOINT][
            1:
        ]  # [0] is home
        back = _local(frame, [w.x for w in nav], [w.y for w in nav])
        route = route_of(plan, ROTATING)
        report[name] = {
            "items": n,
            "waypoints": len(nav),
            "hovering": sum(w.param1 == 3.0 for w in nav),
            "other_holds": {w.param1 for w in nav if w.param1 != 3.0},
            "err_mm": 1000 * _err(back, route.points),
            "ranging": plan.n_waypoints,
        }
    omni, dir_ = report["omni-rectangle"], report["dir-rectangle"]
    assert omni["hovering"] == 0 and omni["other_holds"] == {0.0}  # OMNI: beacons on the fly
    assert dir_["hovering"] == dir_["ranging"] and dir_["other_holds"] <= {
        0.0
    }  # DIR: every waypoint
    assert all(r["err_mm"] < 10 for r in report.values())


# ---------------------------------------------------------------------------- .plan via JSON Schema
@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("firmware", ["px4", "ardupilot"])
@pytest.mark.parametrize("alt_frame", ["relative", "amsl"])
def test_qgc_plan_validates_and_round_trips(tmp_path, name, firmware, alt_frame):
    plan, frame, field = case(name)
    out = tmp_path / "m.plan"
    res = export_plan(
        plan, frame, None, out, firmware=firmware, altitude_frame=alt_frame, fence=True, field=field
    )
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, QGC_PLAN_SCHEMA)
    m = doc["mission"]
    assert m["firmwareType"] == {"px4": 12, "ardupilot": 3}[firmware] and m["vehicleType"] == 2
    assert [it["doJumpId"] for it in m["items"]] == list(range(1, len(m["items"]) + 1))
    assert m["items"][0]["command"] == 22 and m["items"][-1]["command"] == 20
    nav = [it for it in m["items"] if it["command"] == 16]
    route = route_of(plan)
    back = _local(frame, [it["params"][4] for it in nav], [it["params"][5] for it in nav])
    assert _err(back, route.points) < 0.01
    code = 3 if alt_frame == "relative" else 0
    alt = plan.altitude + (0.0 if alt_frame == "relative" else frame.origin_alt_amsl)
    for it in [m["items"][0], *nav]:
        assert it["frame"] == code and it["params"][6] == pytest.approx(alt)
    assert m["plannedHomePosition"][2] == pytest.approx(frame.origin_alt_amsl)
    assert m["globalPlanAltitudeMode"] == (1 if alt_frame == "relative" else 2)
    assert res.altitude_frame_code == code and res.altitude_m == pytest.approx(alt)
    # the fence contains every position the drone flies to
    fence = shapely.geometry.Polygon(
        [(lon, lat) for lat, lon in doc["geoFence"]["polygons"][0]["polygon"]]
    )
    assert doc["geoFence"]["polygons"][0]["inclusion"] is True
    assert all(fence.contains(Point(it["params"][5], it["params"][4])) for it in nav)
    # DIR holds the nose on the x axis (antenna frame of Table 7.1)
    yaws = {it["params"][3] for it in nav}
    if plan.algorithm == "dir" and firmware == "px4":
        assert yaws == {frame.heading_deg % 360}
    elif plan.algorithm == "dir":
        cy = [it for it in m["items"] if it["command"] == 115]
        assert (
            len(cy) == 1
            and cy[0]["params"][0] == pytest.approx(frame.heading_deg % 360)
            and yaws == {0.0}
        )
    else:
        assert yaws == ({None} if firmware == "px4" else {0.0})


def test_altitude_frames_are_never_mixed_up(tmp_path):
    """Relative = h everywhere, AMSL = ground altitude + h everywhere; the two files differ exactly there."""
    plan, frame, _ = case("dir-rectangle")
    export_plan(plan, frame, "qgc", tmp_path / "r.plan")
    export_plan(plan, frame, "qgc", tmp_path / "a.plan", altitude_frame="amsl")
    rel = json.loads((tmp_path / "r.plan").read_text())
    ams = json.loads((tmp_path / "a.plan").read_text())
    for a, b in zip(rel["mission"]["items"], ams["mission"]["items"]):
        if a["command"] in (16, 22):
            assert (a["frame"], b["frame"]) == (3, 0)
            assert b["params"][6] - a["params"][6] == pytest.approx(ORIGIN_ALT)
            assert a["params"][:6] == b["params"][:6]
        else:
            assert a == b
    # AMSL without the origin's altitude is refused, and nothing is written
    out = tmp_path / "x.plan"
    with pytest.raises(ParameterError, match="ALT_AMSL"):
        export_plan(plan, LocalFrame(43.05, 12.42), "qgc", out, altitude_frame="amsl")
    assert not out.exists()


# ---------------------------------------------------------------------------- KML / GeoJSON / CSV
@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("alt_frame", ["relative", "amsl"])
def test_kml_parses_and_matches(tmp_path, name, alt_frame):
    plan, frame, field = case(name)
    out = tmp_path / "m.kml"
    export_plan(plan, frame, None, out, altitude_frame=alt_frame, fence=True, field=field)
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(out).getroot()

    def coords(el):
        return np.array(
            [[float(v) for v in t.split(",")] for t in el.find("k:coordinates", ns).text.split()]
        )

    ls = root.find(".//k:LineString", ns)
    path = coords(ls)
    assert _err(_local(frame, path[:, 1], path[:, 0]), plan.polyline) < 0.01
    pms = root.findall(".//k:Folder/k:Placemark", ns)
    assert len(pms) == plan.n_waypoints
    pts = np.vstack([coords(pm.find("k:Point", ns)) for pm in pms])
    assert _err(_local(frame, pts[:, 1], pts[:, 0]), plan.waypoints) < 0.01
    mode = {"relative": "relativeToGround", "amsl": "absolute"}[alt_frame]
    assert ls.find("k:altitudeMode", ns).text == mode
    alt = plan.altitude + (frame.origin_alt_amsl if alt_frame == "amsl" else 0.0)
    assert np.allclose(path[:, 2], alt) and np.allclose(pts[:, 2], alt)
    data = {d.get("name"): d.find("k:value", ns).text for d in pms[5].findall(".//k:Data", ns)}
    assert (
        int(data["index"]) == 5
        and int(data["scan"]) == plan.scan[5]
        and int(data["number"]) == plan.number[5]
    )
    assert (
        float(data["hold_s"]) == default_hover_s(plan.algorithm, Drone())
        and data["altitude_frame"] == alt_frame
    )


@pytest.mark.parametrize("name", sorted(CASES))
def test_geojson_loads_with_shapely_and_matches(tmp_path, name):
    plan, frame, field = case(name)
    out = tmp_path / "m.geojson"
    export_plan(plan, frame, None, out, fence=True, field=field)
    doc = json.loads(out.read_text())
    feats = doc["features"]
    path = [f for f in feats if f["properties"]["kind"] == "path"]
    wps = [f for f in feats if f["properties"]["kind"] == "waypoint"]
    fence = [f for f in feats if f["properties"]["kind"] == "fence"]
    assert len(path) == 1 and len(wps) == plan.n_waypoints and len(fence) == 1
    line = shape(path[0]["geometry"])
    assert line.geom_type == "LineString" and not line.has_z  # RFC 7946: no ellipsoidal heights
    c = np.asarray(line.coords)
    assert _err(_local(frame, c[:, 1], c[:, 0]), plan.polyline) < 0.01
    pts = np.array([shape(f["geometry"]).coords[0] for f in wps])
    assert _err(_local(frame, pts[:, 1], pts[:, 0]), plan.waypoints) < 0.01
    assert shape(fence[0]["geometry"]).contains(line)
    assert [f["properties"]["index"] for f in wps] == list(range(plan.n_waypoints))
    assert {f["properties"]["altitude_frame"] for f in wps} == {"relative"}
    assert doc["skyloc"]["frame"] == frame.to_dict()


@pytest.mark.parametrize("alt_frame,column", [("relative", "alt_rel_m"), ("amsl", "alt_amsl_m")])
def test_csv_columns_and_positions(tmp_path, alt_frame, column):
    plan, frame, _ = case("dir-rectangle")
    out = tmp_path / "m.csv"
    export_plan(plan, frame, None, out, altitude_frame=alt_frame)
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0]) == ["index", "lat", "lon", column, "x", "y"]
    route = route_of(plan)
    lat = [float(r["lat"]) for r in rows]
    lon = [float(r["lon"]) for r in rows]
    assert _err(_local(frame, lat, lon), route.points) < 0.01
    assert _err([[float(r["x"]), float(r["y"])] for r in rows], route.points) < 1e-3


def test_round_trip_errors_all_formats_under_1cm(tmp_path):
    """The numbers of the closing note: max error (mm) of every format, OMNI and DIR."""
    worst = {}
    for name in sorted(CASES):
        plan, frame, _ = case(name)
        for fmt in ("qgc", "wpl", "kml", "geojson", "csv"):
            _, res = render_plan(plan, frame, fmt)
            worst[(name, fmt)] = 1000 * res.roundtrip_max_m
    assert max(worst.values()) < 10.0


# ---------------------------------------------------------------------------- fence, sorties, writes
def test_fence_rules(tmp_path):
    plan, frame, _ = case("omni-rectangle")
    with pytest.raises(ParameterError, match="carries no geofence"):
        export_plan(plan, frame, "wpl", tmp_path / "m.waypoints", fence=True)
    tight = shapely.geometry.box(0, 0, 300, 200)  # OMNI's scans leave Q: a breach
    with pytest.raises(InfeasibleError, match="does not contain the route"):
        export_plan(plan, frame, "qgc", tmp_path / "m.plan", fence=tight)
    assert not list(tmp_path.iterdir())


def test_sorties_one_file_each_all_or_nothing(tmp_path):
    omni, frame, _ = case("omni-rectangle")
    small = plan_omni(Scenario(Area(100, 100), Radio(r=150), Drone(h=15)), 0.3, 10.0)
    res = export_plans([small, omni, small], frame, None, tmp_path / "sortie.plan")
    assert [r.path for r in res] == [str(tmp_path / f"sortie_{i}.plan") for i in (1, 2, 3)]
    for r in res:
        jsonschema.validate(json.loads(Path(r.path).read_text()), QGC_PLAN_SCHEMA)
    # one sortie over the battery with --require-battery: none of them is written
    t_small = res[0].estimate.flight_time_s
    drone = Drone(endurance_s=1.1 * t_small / 0.8)  # enough for the small one only
    with pytest.raises(InfeasibleError, match="sortie 2: --require-battery"):
        export_plans(
            [small, omni], frame, "wpl", tmp_path / "b.waypoints", require_battery=True, drone=drone
        )
    assert not any(p.name.startswith("b_") for p in tmp_path.iterdir())


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    plan, frame, _ = case("omni-rectangle")
    out = tmp_path / "m.plan"
    export_plan(plan, frame, None, out)
    before = out.read_text()
    with pytest.raises(InfeasibleError):
        export_plan(plan, frame, None, out, require_battery=True, drone=Drone(endurance_s=60.0))
    assert out.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.plan"]  # no temporary file left
    with pytest.raises(Exception, match="does not exist"):
        export_plan(plan, frame, None, tmp_path / "no" / "m.plan")


def test_item_limit_and_battery_warnings():
    big = plan_dir(Scenario(Area(500, 500), Radio(r=150), Drone(h=15)), 0.3, 2.0)
    _, res = render_plan(big, FRAME, "qgc", drone=ROTATING)
    assert res.n_items > ITEM_LIMITS["px4"] and not res.items_ok  # export_plan refuses it (test_field_items.py)
    assert not res.estimate.battery_ok and any(w.startswith("battery:") for w in res.warnings)
    _, ok = render_plan(big, FRAME, "qgc", max_items=10_000, drone=ROTATING)
    assert ok.items_ok


def test_bad_options_are_one_line(tmp_path):
    plan, frame, _ = case("omni-rectangle")
    for kwargs, word in [
        ({"fmt": "gpx"}, "--format"),
        ({"firmware": "inav"}, "--firmware"),
        ({"altitude_frame": "agl"}, "--altitude-frame"),
    ]:
        with pytest.raises(ParameterError) as exc:
            export_plan(plan, frame, kwargs.pop("fmt", "qgc"), tmp_path / "m.plan", **kwargs)
        assert word in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(ParameterError, match="suffix"):
        export_plan(plan, frame, None, tmp_path / "m.xyz")
    with pytest.raises(ParameterError, match="--origin"):
        export_plan(plan, None, "qgc", tmp_path / "m.plan")
    assert not list(tmp_path.iterdir())
    assert math.isfinite(render_plan(plan, frame, "csv")[1].estimate.flight_time_s)


@pytest.mark.parametrize("name", ["omni-rectangle", "dir-rectangle"])
def test_the_yaw_and_hover_come_from_the_plan_and_old_files_fall_back_by_name(name):
    """``params["yaw"]`` and the hover keys decide the export, not the algorithm name; a plan without
    them (a file written before the planners recorded them) exports exactly as before."""
    from dataclasses import replace

    plan, frame, _ = case(name)
    keys = ("yaw", "antenna_switches", "ranging_hovers", "scan_rule", "scan_overlap")
    old = replace(plan, params={k: v for k, v in plan.params.items() if k not in keys})
    renamed = replace(plan, algorithm="my-planner")
    text, res = render_plan(plan, frame, "wpl", firmware="ardupilot")
    for other in (old, renamed):
        t, r = render_plan(other, frame, "wpl", firmware="ardupilot")
        assert t == text
        assert [w.startswith(("DIR", "MY-PLANNER")) for w in r.warnings] == [w.startswith("DIR") for w in res.warnings]
    assert any("WP_YAW_BEHAVIOR" in w for w in res.warnings) == (plan.params["yaw"] == "x-axis")
