"""The tracker's field of view (`attn_drake.sensor_view`), with hand-worked angles."""

import math

import pytest

from attn_drake.geometry import arm_unseen_distance, lwr_chain_points
from attn_drake.sensor_view import SensorView, at_range_edge, in_view, unseen_distance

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


def test_unseen_distance_by_hand():
    # +-45 deg about +x from the origin: (1, 0, 0) is sin 45 = 0.7071 from either edge; for
    # (1, 0.2, 5) the nearer edge is the +45 deg half-plane, (x - y) sin 45 = 0.5657 (the
    # height does not count); (0, 1, 0) is outside: 0.
    view = SensorView(xyz=[0.0, 0.0, 0.0], horizontal_half_angle_deg=45.0)
    d = unseen_distance([[1.0, 0.0, 0.0], [1.0, 0.2, 5.0], [0.0, 1.0, 0.0]], view)
    assert d == pytest.approx([0.70711, 0.56569, 0.0], abs=1e-5)
    # +-120 deg: from (1, 0, 0) both edges are more than 90 deg away, the nearest unseen point
    # is the apex, 1 m; (0, 1, 0) is 30 deg from the +120 deg edge: sin 30 = 0.5.
    wide = SensorView(xyz=[0.0, 0.0, 0.0], horizontal_half_angle_deg=120.0)
    assert unseen_distance([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], wide) == pytest.approx([1.0, 0.5])
    # +-30 deg up/down and 2 m: (1, 0, 0) is sin 30 = 0.5 from the cones, (1.9, 0, 0) 0.1
    # from the range, (0, 0, 0.5) (straight up) and (3, 0, 0) unseen.
    band = SensorView(xyz=[0.0, 0.0, 0.0], vertical_half_angle_deg=30.0, max_range=2.0)
    points = [[1.0, 0.0, 0.0], [1.9, 0.0, 0.0], [0.0, 0.0, 0.5], [3.0, 0.0, 0.0]]
    assert unseen_distance(points, band) == pytest.approx([0.5, 0.1, 0.0, 0.0])
    assert unseen_distance([[1.0, 2.0, 3.0]], SensorView()) == [math.inf]


def test_arm_unseen_distance_takes_off_the_radius_and_half_a_spacing():
    # The arm upright at the origin (q = 0: every capsule on the z axis); a view from
    # (-1, 0, 1) looking +x, +-45 deg: each axis point is sin 45 = 0.7071 from the edges, the
    # links' capsules 0.07 thick, half a sampling spacing (0.01) off: 0.6271.
    chain = lwr_chain_points([0.0] * 7)
    view = SensorView(xyz=[-1.0, 0.0, 1.0], horizontal_half_angle_deg=45.0)
    assert arm_unseen_distance(chain, view) == pytest.approx(0.70711 - 0.07 - 0.01, abs=1e-5)
    assert arm_unseen_distance(chain, SensorView()) == math.inf
    # from (0.1, 0, 1) looking +x, the arm is behind the sensor: 0
    assert (
        arm_unseen_distance(chain, SensorView(xyz=[0.1, 0.0, 1.0], horizontal_half_angle_deg=45.0))
        == 0.0
    )
