"""The thesis's deployment rule: at most one sensor per cell (Sec. 4.4, docs/decisions/ch4.md)."""

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.scenario import DEFAULT_CELL, Area, deploy_cells


@pytest.mark.parametrize("n,cell", [(500, DEFAULT_CELL), (400, 25.0), (50, 25.0), (1000, 5.0)])
def test_at_most_one_sensor_per_cell_and_n_distinct_cells(n, cell):
    area = Area(500, 500)
    p = deploy_cells(area, n, seed=3, cell=cell)
    assert p.shape == (n, 2)
    assert area.contains(p).all()
    cells = np.floor(p / cell).astype(int)
    assert len({tuple(c) for c in cells}) == n


def test_default_cell_reading_allows_the_thesis_n_500():
    assert DEFAULT_CELL == 5.0
    deploy_cells(Area(500, 500), 500, seed=0)
    with pytest.raises(ParameterError, match="cells"):
        deploy_cells(Area(500, 500), 500, seed=0, cell=25.0)  # 25 m x 25 m holds only 400


def test_reproducible():
    a = deploy_cells(Area(500, 500), 100, seed=7)
    b = deploy_cells(Area(500, 500), 100, seed=7)
    np.testing.assert_array_equal(a, b)
