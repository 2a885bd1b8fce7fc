import numpy as np
import pytest

from skyloc.exceptions import InputFileError, ParameterError
from skyloc.scenario import (
    Area,
    Drone,
    Radio,
    Scenario,
    deploy_uniform,
    load_deployment_csv,
    save_deployment_csv,
)


def test_area_parse_and_errors():
    assert Area.parse("500x300") == Area(500, 300)
    with pytest.raises(ParameterError):
        Area.parse("500 by 300")
    with pytest.raises(ParameterError, match="'qx' parameter of Area must be > 0"):
        Area(-1, 10)


def test_altitude_above_range_is_a_clear_error():
    with pytest.raises(ParameterError, match="fly lower"):
        Scenario(Area(10, 10), Radio(r=20), Drone(h=30))
    assert Scenario(Area(10, 10), Radio(r=150), Drone(h=15)).d_max == pytest.approx(np.sqrt(150**2 - 15**2))


def test_csv_roundtrip_and_malformed(tmp_path):
    pts = deploy_uniform(Area(100, 50), 20, seed=0)
    p = save_deployment_csv(pts, tmp_path / "d.csv")
    assert np.allclose(load_deployment_csv(p), pts, atol=1e-6)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\n3,abc\n")
    with pytest.raises(InputFileError, match="bad.csv:3"):
        load_deployment_csv(bad)
    with pytest.raises(InputFileError, match="does not exist"):
        load_deployment_csv(tmp_path / "nope.csv")
