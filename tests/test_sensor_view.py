"""The tracker's field of view (`attn_drake.sensor_view`), with hand-worked angles."""

import math

import pytest

from attn_drake.sensor_view import SensorView, at_range_edge, in_view

# A Kinect-like view on the robot at 1.1 m, facing +x: ±60° across, ±45° up/down, 5 m.
KINECT = SensorView(
    xyz=[0.0, 0.0, 1.1],
    horizontal_half_angle_deg=60.0,
    vertical_half_angle_deg=45.0,
    max_range=5.0,
)


def test_range_edge_within_the_exit_margin():
    # Sensor at (0, 0, 1.1), range 5 m, margin 0.3 m: 4.75 m out is at the edge (>= 4.7),
    # 4.6 m is not, 5.5 m (beyond the range) is; an unlimited range has no edge.
    view = SensorView(max_range=5.0)
    assert at_range_edge([4.75, 0.0, 1.1], view) and at_range_edge([5.5, 0.0, 1.1], view)
    assert not at_range_edge([4.6, 0.0, 1.1], view)
    assert not at_range_edge([40.0, 0.0, 1.1], SensorView())


def test_default_view_sees_everything():
    view = SensorView()
    assert view.unlimited
    for point in ([-3.0, 0.0, 1.0], [0.0, 0.0, 50.0], [1e3, -1e3, -5.0]):
        assert in_view(point, view)


def test_horizontal_half_angle_and_behind():
    assert in_view([2.0, 0.0, 1.1], KINECT)
    assert not in_view([-1.0, 0.0, 1.1], KINECT)  # behind the robot: azimuth 180°
    # atan2(1.7, 1) = 59.5° is in, atan2(1.8, 1) = 60.9° is out; on either side.
    assert in_view([1.0, 1.7, 1.1], KINECT) and in_view([1.0, -1.7, 1.1], KINECT)
    assert not in_view([1.0, 1.8, 1.1], KINECT) and not in_view([1.0, -1.8, 1.1], KINECT)


def test_vertical_half_angle_and_range():
    # 0.9 m above the sensor at 1 m: atan(0.9) = 42.0°, in; 1.1 m: atan(1.1) = 47.7°, out.
    assert in_view([1.0, 0.0, 2.0], KINECT) and not in_view([1.0, 0.0, 2.2], KINECT)
    assert in_view([1.0, 0.0, 0.2], KINECT) and not in_view([1.0, 0.0, 0.0], KINECT)
    assert in_view([4.9, 0.0, 1.1], KINECT) and not in_view([5.1, 0.0, 1.1], KINECT)
    # The range is 3-D: 3 m along x and 4 m up is 5 m away (but 53° up: widen the view).
    wide = SensorView(xyz=[0.0, 0.0, 0.0], max_range=5.0)
    assert in_view([3.0, 0.0, 3.99], wide) and not in_view([3.0, 0.0, 4.01], wide)


def test_heading_and_pitch():
    # Facing +y (yaw 90°): a point on +y is ahead, one on +x is 90° to the right.
    left = SensorView(xyz=[0.0, 0.0, 1.1], yaw_deg=90.0, horizontal_half_angle_deg=60.0)
    assert in_view([0.0, 2.0, 1.1], left) and not in_view([2.0, 0.0, 1.1], left)
    # Pitched 30° down with ±20° vertically: 1 m ahead, tan(30°) = 0.577 m lower is on the
    # axis; the sensor's own height at 2 m is 30° above the axis.
    down = SensorView(xyz=[0.0, 0.0, 1.1], pitch_deg=30.0, vertical_half_angle_deg=20.0)
    assert in_view([1.0, 0.0, 1.1 - math.tan(math.radians(30.0))], down)
    assert not in_view([2.0, 0.0, 1.1], down)
    # 15° above the axis (elevation -30° + 15° = -15° in the world) is in, 25° (-5°) is out.
    for elevation, seen in ((-15.0, True), (-5.0, False)):
        point = [2.0, 0.0, 1.1 + 2.0 * math.tan(math.radians(elevation))]
        assert in_view(point, down) is seen


@pytest.mark.parametrize(
    "field, value",
    [
        ("xyz", [0.0, 0.0]),
        ("pitch_deg", 95.0),
        ("horizontal_half_angle_deg", 0.0),
        ("horizontal_half_angle_deg", 190.0),
        ("vertical_half_angle_deg", 91.0),
        ("max_range", 0.0),
    ],
)
def test_invalid_fields_are_named(field, value):
    with pytest.raises(ValueError, match=f"TrackingConfig.sensor.{field}"):
        SensorView(**{field: value}).validate("TrackingConfig.sensor")
