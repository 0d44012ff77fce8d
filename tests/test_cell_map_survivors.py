"""CellMap.sight's reach: written for the survivors of a mutation run of mazebot/cell_map.py
(mut21 in docs/testing.md)."""

from __future__ import annotations

import pytest
from test_cell_map import corridor


def test_sight_reaches_three_sides_on_unless_told_otherwise() -> None:
    # A walled corridor four cells long to a wall: by default the map looks three sides on
    # (a sensor reads no farther with any trust), so the wall is past sight: at least as far.
    long_road = corridor(4, True)
    assert long_road.sight((0, 2), 0) == (pytest.approx(3.5 * 30.0 - 0.6), False)
    assert long_road.sight((0, 2), 0, cells=4) == (pytest.approx(4.5 * 30.0 - 0.6), True)
