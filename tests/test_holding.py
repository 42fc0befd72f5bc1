"""Pure holding rules and pin wrench (attn_drake.holding), with hand-worked numbers."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from attn_drake.holding import (
    Bounds,
    Hold,
    HolderConfig,
    Pin,
    bounds_of_boxes,
    pin_wrench,
    robot_grasp,
    rotation_vector,
    update_holds,
)

I3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
# Tape box: 0.06 x 0.06 x 0.10 m plus 4 mm support spheres standing 1 mm out of its corners.
TAPE = Bounds((0.0, 0.0, 0.0), (0.031, 0.031, 0.051))
CFG = HolderConfig()


def test_bounds_of_a_box_with_corner_spheres_and_a_turned_plank():
    sphere = (I3, (0.027, 0.027, 0.047), (0.004, 0.004, 0.004))
    box = (I3, (0.0, 0.0, 0.0), (0.03, 0.03, 0.05))
    b = bounds_of_boxes([box, sphere])
    assert b.center == pytest.approx((0.0005, 0.0005, 0.0005))
    assert b.half == pytest.approx((0.0305, 0.0305, 0.0505))
    yaw90 = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    plank = bounds_of_boxes([(yaw90, (0.1, 0.0, 0.0), (0.1, 0.02, 0.01))])
    assert plank.center == pytest.approx((0.1, 0.0, 0.0))
    assert plank.half == pytest.approx((0.02, 0.1, 0.01))  # long side now along y


def test_top_grasp_anywhere_along_the_height_is_between_the_fingers():
    bounds = {"box": TAPE}
    # The failing pick_place grasp: tool 3.2 cm above the centre (box top at 5.1 cm).
    assert robot_grasp({"box": (0.0, 0.0, 0.032)}, bounds, 0.01) == "box"
    assert robot_grasp({"box": (0.004, -0.003, -0.045)}, bounds, 0.01) == "box"
    assert robot_grasp({"box": (0.0, 0.0, 0.065)}, bounds, 0.01) is None  # 1.4 cm above the top


def test_tool_beside_the_box_is_no_grasp():
    bounds = {"box": TAPE}
    assert robot_grasp({"box": (0.0, 0.045, 0.0)}, bounds, 0.01) is None  # 4.5 > 3.1 + 1 cm
    assert robot_grasp({"box": (0.0, 0.040, 0.0)}, bounds, 0.01) == "box"  # within the margin
    assert robot_grasp({"box": (0.035, 0.035, 0.0)}, bounds, 0.01) == "box"
    assert robot_grasp({"box": (0.045, 0.035, 0.0)}, bounds, 0.01) is None


def test_of_two_enclosing_boxes_the_nearest_centre_wins():
    bounds = {"a": TAPE, "b": Bounds((0.0, 0.0, 0.0), (0.2, 0.2, 0.2))}
    assert robot_grasp({"a": (0.0, 0.0, 0.03), "b": (0.0, 0.0, 0.05)}, bounds, 0.01) == "a"
    assert robot_grasp({"a": (0.0, 0.0, 0.07), "b": (0.0, 0.0, 0.15)}, bounds, 0.01) == "b"


P = {"box": (0.5, 0.0, 1.0), "cube": (0.5, 0.3, 0.8)}


def test_robot_holds_while_closed_and_nothing_changes_returns_the_same_holds():
    holds = {"box": Hold(), "cube": Hold()}
    new = update_holds(holds, "box", True, {}, None, 0.08)
    assert new["box"] == Hold(robot=True) and new["cube"] is holds["cube"]
    assert update_holds(new, None, True, {}, None, 0.08) is new  # still closed: kept
    assert update_holds(holds, None, True, {}, None, 0.08) is holds
    assert update_holds(new, None, False, {}, None, 0.08)["box"] == Hold()  # opened


def test_offering_hand_lets_go_when_the_robot_holds():
    pin = Pin((1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0), (0.0, 0.0, 0.0))
    holds = {"box": Hold(hand="h/right", pin=pin), "cube": Hold()}
    hands = {"h/right": (P["box"], "offer")}
    new = update_holds(holds, "box", True, hands, None, 0.08)
    assert new["box"] == Hold(robot=True, hand=None, pin=None)  # robot pin to be captured
    assert new["box"].held_by == "robot"


def test_taking_hand_within_reach():
    pin = Pin((1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0), (0.0, 0.0, 0.0))
    holds = {"box": Hold(robot=True, pin=pin), "cube": Hold()}
    in_reach = {"h/left": ((0.5, 0.079, 1.0), "take")}
    out_of_reach = {"h/left": ((0.5, 0.081, 1.0), "take")}
    new = update_holds(holds, None, True, in_reach, P, 0.08)
    assert new["box"] == Hold(robot=True, hand="h/left", pin=pin)  # robot pin still acts
    assert new["box"].held_by == "h/left"
    assert update_holds(holds, None, True, out_of_reach, P, 0.08) is holds
    opened = update_holds(new, None, False, in_reach, P, 0.08)
    assert opened["box"] == Hold(hand="h/left")  # the hand's pin is to be captured


def test_a_hand_takes_one_object_and_not_one_another_hand_holds():
    holds = {"box": Hold(hand="h/right"), "cube": Hold()}
    hands = {"h/right": (P["box"], "take"), "g/left": ((0.5, 0.05, 1.0), "take")}
    assert update_holds(holds, None, False, hands, P, 0.08) is holds


def test_rotation_vector():
    c, s = math.cos(0.3), math.sin(0.3)
    assert rotation_vector((c, -s, 0, s, c, 0, 0, 0, 1)) == pytest.approx((0, 0, 0.3))
    a = math.pi - 1e-3  # near a half turn about x
    c, s = math.cos(a), math.sin(a)
    assert rotation_vector((1, 0, 0, 0, c, -s, 0, s, c)) == pytest.approx((a, 0, 0))
    assert rotation_vector((1, 0, 0, 0, 1, 0, 0, 0, 1)) == (0.0, 0.0, 0.0)


def test_rotation_vector_matches_scipy_on_random_rotations():
    rng = np.random.default_rng(0)
    for k in range(300):
        angle = math.pi - 1e-4 if k % 10 == 0 else rng.uniform(0.0, math.pi)
        axis = rng.normal(size=3)
        rotvec = angle * axis / np.linalg.norm(axis)
        R = Rotation.from_rotvec(rotvec).as_matrix().ravel().tolist()
        np.testing.assert_allclose(rotation_vector(R), rotvec, atol=1e-9)


IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
ZERO = (0.0, 0.0, 0.0)
G = (0.0, 0.0, -9.81)
I_BOX = (0.00017, 0, 0, 0, 0.00017, 0, 0, 0, 9e-05)


def wrench(p_WC=ZERO, v_C=ZERO, R_WT=IDENTITY, p_WT=ZERO):
    return pin_wrench(IDENTITY, p_WC, ZERO, v_C, R_WT, p_WT, ZERO, ZERO, 0.15, I_BOX, G, CFG)


def test_pin_wrench_at_the_target_carries_the_weight():
    assert wrench() == pytest.approx((0, 0, 0, 0, 0, 0.15 * 9.81))


def test_pin_wrench_pd_terms():
    kp, kd = (2 * math.pi * 5) ** 2, 2 * 2 * math.pi * 5
    # 1 cm short along x, at rest: a = kp 0.01 = 9.87 m/s^2 (below the 30 m/s^2 cap).
    assert wrench(p_WT=(0.01, 0, 0))[3] == pytest.approx(0.15 * kp * 0.01)
    # Moving at 0.1 m/s along x towards a still target at the centre: predicted 1 mm ahead.
    a = kp * (-0.1 * 0.01) + kd * (-0.1)
    assert wrench(v_C=(0.1, 0, 0))[3] == pytest.approx(0.15 * a)
    # Target turned 0.01 rad about z: torque = Izz kp 0.01.
    c, s = math.cos(0.01), math.sin(0.01)
    assert wrench(R_WT=(c, -s, 0, s, c, 0, 0, 0, 1))[2] == pytest.approx(9e-05 * kp * 0.01)
    # 1 m away: the PD acceleration is capped at 30 m/s^2.
    assert wrench(p_WT=(1.0, 0, 0))[3] == pytest.approx(0.15 * 30.0)


@pytest.mark.parametrize(
    "field, value", [("hand_reach", 0.0), ("frequency", 20.0), ("grasp_margin", -0.01)]
)
def test_holder_config_validate_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        HolderConfig(**{field: value}).validate()
