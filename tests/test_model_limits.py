"""Theorem 1's floor and d_max are computed once (skyloc/model/limits.py) and agree for every user."""

import math

import pytest

from skyloc.exceptions import InfeasibleError
from skyloc.model.limits import FLOOR_RTOL, d_max, precision_floor
from skyloc.planning.dir import dir_d_max, dir_d_min
from skyloc.planning.omni import omni_d_max, omni_d_min
from skyloc.scenario import Area, Drone, Radio, Scenario


@pytest.mark.parametrize("gamma_d", [0.0, 0.3])
def test_omni_and_dir_refuse_the_same_precisions_with_the_same_reason(gamma_d):
    floor = precision_floor(0.1, gamma_d)
    for precision in (floor, floor * (1 + FLOOR_RTOL / 2), 0.5 * floor):
        msgs = []
        for d_min, eq in ((omni_d_min, "Eq. (4.4)"), (dir_d_min, "Eq. (7.2)")):
            with pytest.raises(InfeasibleError) as exc:
                d_min(precision, 15.0, 2.0, 0.1, gamma_d)
            assert exc.value.constraint == eq
            msgs.append(str(exc.value).replace(eq, "EQ"))
        assert msgs[0] == msgs[1]
    above = floor * 1.05
    assert omni_d_min(above, 15.0, 2.0, 0.1, gamma_d) > 0 and dir_d_min(above, 15.0, 2.0, 0.1, gamma_d) > 0


def test_one_d_max_for_omni_dir_and_the_scenario():
    sc = Scenario(Area(100, 100), Radio(r=150), Drone(h=15))
    assert d_max(150.0, 15.0) == omni_d_max(150.0, 15.0) == dir_d_max(150.0, 15.0) == sc.d_max
    assert omni_d_max(150.0, 15.0, 0.5, 0.2) == dir_d_max(150.0, 15.0, 0.5, 0.2) == pytest.approx(
        math.sqrt(150.0 ** 2 - 15.2 ** 2) - 0.5)
    with pytest.raises(InfeasibleError, match="not below the range"):
        d_max(100.0, 100.0)
