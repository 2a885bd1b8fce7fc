"""The plan file format (docs/plan-format.md): one versioned schema, the docs and a JSON Schema agree with it.

Every registered planner's plan file passes the schema and its JSON Schema twin (checked with the
independent ``jsonschema``); old files (version 0, no ``format``/``version``) still read; a newer
version, a foreign format and each broken field are one line naming the field.
"""

import json
import math
import re
from pathlib import Path

import jsonschema
import pytest

from skyloc._json import to_jsonable
from skyloc.exceptions import InputFileError
from skyloc.planning.plan import Plan
from skyloc.planning.plan_format import (
    FORMAT,
    GUARANTEE,
    PARAMS,
    REQUIRED,
    SCHEMA,
    VERSION,
    json_schema,
)
from skyloc.planning.registry import planners
from skyloc.scenario import Area, Drone, Radio, Scenario

DOC = Path(__file__).resolve().parents[1] / "docs" / "plan-format.md"


@pytest.fixture(scope="module")
def plans():
    sc = Scenario(Area(300, 300), Radio(100, 0.1), Drone(30))
    return {e.name: json.loads(json.dumps(to_jsonable(e.make_plan(sc).to_dict()))) for e in planners()}


def test_every_planner_writes_version_1_and_reads_back(plans, tmp_path):
    for name, d in plans.items():
        assert d["format"] == FORMAT and d["version"] == VERSION
        jsonschema.validate(d, json_schema())
        f = tmp_path / f"{name}.json"
        f.write_text(json.dumps(d))
        assert Plan.load(f).to_dict() == d


def test_every_known_algorithm_is_a_registered_planner(plans):
    assert set(REQUIRED) <= set(plans)


def test_a_version_0_file_still_reads(plans):
    old = {k: v for k, v in plans["omni"].items() if k not in ("format", "version")}
    assert Plan.from_dict(old) == Plan.from_dict(plans["omni"])


def test_a_newer_version_and_a_foreign_format_are_refused(plans):
    with pytest.raises(InputFileError, match="version 2; this skyloc reads versions up to 1: upgrade"):
        Plan.from_dict({**plans["omni"], "version": 2})
    with pytest.raises(InputFileError, match="'format' must be \"skyloc-plan\""):
        Plan.from_dict({**plans["omni"], "format": "qgc"})


def _with(d, path, value):
    d = json.loads(json.dumps(d))
    *head, last = path.split(".")
    node = d
    for k in head:
        node = node[k]
    if value is _DROP:
        del node[last]
    else:
        node[last] = value
    return d


_DROP = object()
BROKEN = [  # (algorithm, field, value, the named field)
    ("omni", "altitude", -15, "'altitude' must be a number > 0"),
    ("omni", "altitude", "high", "'altitude' must be a number > 0"),
    ("omni", "waypoints", [[0, "x"]], "'waypoints' must be a list of points"),
    ("omni", "waypoints", [[0, 1, 2]], "'waypoints' must be a list of points"),
    ("omni", "waypoints", {"x": 1}, "'waypoints' must be a list of points"),
    ("omni", "scan", [0.5], "'scan' must be a list of integers"),
    ("omni", "polyline", [], "'polyline' must be a list of at least one point"),
    ("omni", "params.i_w", _DROP, "'params.i_w' must be present for a omni plan"),
    ("omni", "params.area", [300, -1], "'params.area' must be a point"),
    ("omni", "params.eps_s", True, "'params.eps_s' must be a number > 0"),
    ("dir", "guarantee.precision", 0, "'guarantee.precision' must be a number > 0"),
    ("localizer-bee", "params.r", -5, "'params.r' must be a number > 0"),
    ("localizer-bee", "params.r", 10, "'params.r' must be a range > the altitude"),
    ("localizer-bee", "params.triangles", [[0, 1]], "'params.triangles' must be a list of [i, j, k]"),
    ("localizer-bee", "params.triangles", [[0, 1, 10**6]], "'params.triangles' must be indices of the"),
    ("localizer-bee", "guarantee.l_max", _DROP, "'guarantee.l_max' must be present"),
    ("verifier-bee", "params.priors", "none", "'params.priors' must be a list of points"),
    ("verifier-bee", "guarantee.r_tol", -1, "'guarantee.r_tol' must be a number >= 0"),
    ("precise-verifier-bee", "guarantee.beta_min_deg", 400,
     "'guarantee.beta_min_deg' must be a number >= 0 and <= 180"),
    ("rf", "params.legs", 2.5, "'params.legs' must be an integer >= 1"),
    ("scan", "params.beacon_interval", _DROP, "'params.beacon_interval' must be present"),
    ("dir", "params.antenna_switches", -1, "'params.antenna_switches' must be an integer >= 0"),
    ("verifier-bee", "params.ranging_hovers", 0.5, "'params.ranging_hovers' must be an integer >= 0"),
]


@pytest.mark.parametrize("alg,field,value,needle", BROKEN,
                         ids=[f"{a} {f} {'<missing>' if v is _DROP else repr(v)}"[:60] for a, f, v, _ in BROKEN])
def test_a_broken_field_is_one_line_naming_it(plans, alg, field, value, needle):
    with pytest.raises(InputFileError) as exc:
        Plan.from_dict(_with(plans[alg], field, value))
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_a_file_without_the_hover_keys_still_reads(plans):
    """Plan files written before the planners recorded their hover rule (read by name, field.route)."""
    for alg in ("dir", "verifier-bee"):
        p = Plan.from_dict(_with(_with(plans[alg], "params.antenna_switches", _DROP), "params.ranging_hovers", _DROP))
        assert "antenna_switches" not in p.params and "ranging_hovers" not in p.params


def test_nan_coordinates_are_refused_by_the_schema(plans, tmp_path):
    f = tmp_path / "nan.json"
    f.write_text(json.dumps(_with(plans["omni"], "altitude", math.nan)))  # json writes NaN, Python reads it
    with pytest.raises(InputFileError, match=r"nan.json: Not a skyloc plan: 'altitude'"):
        Plan.load(f)


def test_the_docs_name_every_field_and_rule():
    text = DOC.read_text()
    for name in [*SCHEMA, *GUARANTEE, *PARAMS]:
        assert re.search(rf"`{re.escape(name)}`", text), f"docs/plan-format.md does not describe {name}"
    for alg in REQUIRED:
        assert f"`{alg}`" in text
    assert f'"format": "{FORMAT}"' in text and f'"version": {VERSION}' in text
