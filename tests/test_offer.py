"""The one offer model against hand-worked geometry."""

import math

import pytest

from attn_drake.offer import OfferParams, faces, held_out, hold_out, looks, offers

P = OfferParams()


def test_held_out_is_reach_ahead_of_the_shoulder_at_waist_height():
    shoulder = (1.5, 0.23, 1.43)  # facing -x (yaw pi); pelvis 0.95, head 1.64 (span 0.69):
    # waist = 0.95 + 0.15 * 0.69 = 1.0535
    args = (0.95, 1.64, math.pi, P)
    assert held_out((1.19, 0.23, 1.2), shoulder, *args)  # 0.31 ahead
    assert not held_out((1.21, 0.23, 1.2), shoulder, *args)  # 0.29 ahead
    assert held_out((1.0, 0.23, 1.06), shoulder, *args)  # just above the waist
    assert not held_out((1.0, 0.23, 1.04), shoulder, *args)  # over the table, below the waist
    assert not held_out((1.8, 0.23, 1.2), shoulder, *args)  # behind
    forward, rise = hold_out((1.0, 0.23, 0.9), shoulder, 0.95, 1.64, math.pi)
    assert forward == pytest.approx(0.5) and rise == pytest.approx(-0.05 / 0.69)


def test_faces_the_robot_within_face_deg():
    assert faces((1.5, 0.0), math.pi, (0.0, 0.0), 60.0)
    assert faces((1.5, 0.0), math.pi - math.radians(59.0), (0.0, 0.0), 60.0)
    assert not faces((1.5, 0.0), math.pi - math.radians(61.0), (0.0, 0.0), 60.0)
    assert not faces((1.5, 0.0), 0.0, (0.0, 0.0), 60.0)  # back to the robot


def test_looks_at_some_point_of_the_arm():
    eye, gaze = (1.5, 0.0, 1.6), (-1.0, 0.0, 0.0)
    assert looks(eye, gaze, [(0.0, 0.0, 1.6)], 60.0)
    # (0, 0, 3.2): atan(1.6 / 1.5) = 46.8 deg off the gaze: within 60, not within 45
    assert looks(eye, gaze, [(0.0, 0.0, 3.2)], 60.0)
    assert not looks(eye, gaze, [(0.0, 0.0, 3.2)], 45.0)
    assert not looks(eye, (0.0, 1.0, 0.0), [(0.0, 0.0, 1.6)], 60.0)  # 90 deg aside
    assert not looks(eye, (0.0, 0.0, 0.0), [(0.0, 0.0, 1.6)], 60.0)  # no gaze


@pytest.mark.parametrize(
    "forward, rise, facing, looking, speed, was, expected",
    [
        (0.35, 0.3, True, True, 0.1, False, True),  # a new offer: out, up, still, looked at
        (0.35, 0.3, True, True, 0.2, False, False),  # moving faster than 0.15 m/s
        (0.35, 0.3, True, True, None, False, False),  # unknown speed is not still
        (0.35, 0.3, True, False, 0.0, False, False),  # not looking at the arm
        (0.25, 0.3, True, True, 0.0, False, False),  # not out far enough to start (0.30)
        (0.35, 0.1, True, True, 0.0, False, False),  # below the waist (0.15) to start
        (0.25, 0.05, True, False, 0.8, True, True),  # a started offer lasts: 0.20 out, 0 up
        (0.19, 0.3, True, True, 0.0, True, False),  # withdrawn below 0.30 - 0.10
        (0.35, -0.01, True, True, 0.0, True, False),  # lowered below the pelvis
        (0.35, 0.3, False, True, 0.0, True, False),  # turned away: no offer
    ],
)
def test_offers_starts_still_and_looking_then_lasts(
    forward, rise, facing, looking, speed, was, expected
):
    assert offers(forward, rise, facing, looking, speed, was, P) is expected


def test_params_validate():
    with pytest.raises(ValueError, match="reach"):
        OfferParams(reach=-0.1).validate()
    with pytest.raises(ValueError, match="look_deg"):
        OfferParams(look_deg=0.0).validate()
