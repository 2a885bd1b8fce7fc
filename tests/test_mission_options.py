"""export_plan / render_plan take a MissionOptions; the keywords of the earlier signature still work."""

import pytest

from skyloc import Area, Drone, Radio, Scenario, get_planner
from skyloc.field.export import MissionOptions, export_plan, export_plans, render_plan
from skyloc.field.geodesy import LocalFrame

FRAME = LocalFrame(43.0921, 12.3884, 185.0)


@pytest.fixture(scope="module")
def plan():
    return get_planner("omni").make_plan(Scenario(Area(200, 150), Radio(r=150), Drone(h=15)), precision=0.6,
                                         i_w=5.0)


def test_options_object_and_keywords_write_the_same_file(plan, tmp_path):
    a = export_plan(plan, FRAME, None, tmp_path / "a.plan", MissionOptions(firmware="ardupilot", fence=True,
                                                                           fence_margin=12.0))
    b = export_plan(plan, FRAME, None, tmp_path / "b.plan", firmware="ardupilot", fence=True, fence_margin=12.0)
    assert (tmp_path / "a.plan").read_text() == (tmp_path / "b.plan").read_text().replace("b.plan", "a.plan")
    assert a.firmware == b.firmware == "ardupilot" and a.fence and b.fence


def test_keywords_apply_over_the_options(plan):
    text, res = render_plan(plan, FRAME, "qgc", MissionOptions(firmware="ardupilot"), firmware="px4")
    assert res.firmware == "px4"
    assert render_plan(plan, FRAME, "qgc", firmware="px4")[0] == text


def test_a_wrong_keyword_or_a_positional_option_is_a_type_error(plan, tmp_path):
    with pytest.raises(TypeError, match="unexpected keyword argument 'firmwar'"):
        render_plan(plan, FRAME, "qgc", firmwar="px4")
    with pytest.raises(TypeError, match="MissionOptions or as keywords"):
        export_plan(plan, FRAME, "qgc", tmp_path / "x.plan", "ardupilot")


def test_sorties_take_the_same_options(plan, tmp_path):
    out = export_plans([plan, plan], FRAME, "wpl", tmp_path / "s.waypoints", MissionOptions(firmware="ardupilot"))
    assert [r.firmware for r in out] == ["ardupilot", "ardupilot"] and len(out) == 2
