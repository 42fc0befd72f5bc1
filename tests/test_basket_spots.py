"""Placing in the basket picks a free spot, so a second object does not land on the first."""

import numpy as np
import pytest

from attn_drake.planning.goals import BASKET_SPOTS
from attn_drake.station import ObjectConfig, StationConfig
from attn_drake.systems.planning import HumanAwarePlanner


def _planner(objects):
    return HumanAwarePlanner(StationConfig(objects=objects))


def test_empty_basket_uses_its_centre():
    planner = _planner([ObjectConfig("cube", "cube.sdf", [0.70, 0.30, 0.775])])
    assert planner._free_basket_spot() == pytest.approx(StationConfig().basket_xyz)


def test_an_object_in_the_basket_moves_the_spot_to_a_free_quarter():
    centre = np.array(StationConfig().basket_xyz)
    in_basket = ObjectConfig("tape_box", "tape_box.sdf", list(centre + [0.0, 0.0, 0.05]))
    elsewhere = ObjectConfig("cube", "cube.sdf", [0.70, 0.30, 0.775])
    spot = _planner([in_basket, elsewhere])._free_basket_spot()
    dx, dy = BASKET_SPOTS[1]
    assert spot == pytest.approx(centre + [dx, dy, 0.0])
    assert np.hypot(*(spot[:2] - centre[:2])) >= 0.08
