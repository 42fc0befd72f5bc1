"""The human tracker's field of view: which points the robot's body sensor can see.

The sensor sits at `xyz` (world frame) and looks along heading `yaw_deg` (about z, 0 = +x,
the way the robot faces its humans), tilted by `pitch_deg` (+ down, like the human head).
A point is seen when, in the sensor frame (x forward, y left, z up), its azimuth
atan2(y, x) is within ±`horizontal_half_angle_deg`, its elevation atan2(z, hypot(x, y))
within ±`vertical_half_angle_deg`, and its distance from the sensor (3-D, as a depth camera
measures it) at most `max_range`. The defaults (180°, 90°, no range) see everything: the
behaviour of a tracker without a field of view. A Kinect v1 is about 28.5° / 21.5° / 4 m;
the paper tracks humans up to 5 m.

Angles are in degrees because they are the numbers a tester reads off a sensor's data
sheet; the azimuth/elevation box (not a pinhole frustum) also covers wide sensors such as
a 360° lidar.
"""

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class SensorView:
    """Where the human tracker sees (YAML `tracking: {sensor: {...}}`).

    xyz: sensor position, world frame (m). yaw_deg: heading about z (0 = +x). pitch_deg:
    tilt, + down, in [-90, 90]. horizontal_half_angle_deg in (0, 180] (180: all round);
    vertical_half_angle_deg in (0, 90] (90: no vertical limit). max_range (m, > 0; None:
    unlimited): 3-D distance from `xyz`.
    """

    xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.1])
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    horizontal_half_angle_deg: float = 180.0
    vertical_half_angle_deg: float = 90.0
    max_range: float | None = None

    def validate(self, prefix: str = "SensorView") -> None:
        if len(self.xyz) != 3:
            raise ValueError(f"{prefix}.xyz: expected 3 numbers, got {self.xyz}")
        if not all(math.isfinite(v) for v in (*self.xyz, self.yaw_deg, self.pitch_deg)):
            raise ValueError(f"{prefix}: xyz, yaw_deg and pitch_deg must be finite")
        if not -90.0 <= self.pitch_deg <= 90.0:
            raise ValueError(f"{prefix}.pitch_deg: must be in [-90, 90], got {self.pitch_deg}")
        h, v = self.horizontal_half_angle_deg, self.vertical_half_angle_deg
        if not 0.0 < h <= 180.0:
            raise ValueError(f"{prefix}.horizontal_half_angle_deg: must be in (0, 180], got {h}")
        if not 0.0 < v <= 90.0:
            raise ValueError(f"{prefix}.vertical_half_angle_deg: must be in (0, 90], got {v}")
        if self.max_range is not None and not self.max_range > 0.0:
            raise ValueError(f"{prefix}.max_range: must be > 0, got {self.max_range}")

    @property
    def unlimited(self) -> bool:
        """Whether every point is seen (no angle or range limit)."""
        return (
            self.horizontal_half_angle_deg >= 180.0
            and self.vertical_half_angle_deg >= 90.0
            and self.max_range is None
        )


EXIT_MARGIN = 0.3  # m: a track lost this near the far edge of the range left through it


def at_range_edge(point, view: SensorView, margin: float = EXIT_MARGIN) -> bool:
    """Whether `point` lies within `margin` of the sensor's range or beyond it (False for an
    unlimited range): a track lost there walked out of the range, it did not drop out."""
    if view.max_range is None:
        return False
    d2 = sum((float(point[i]) - float(view.xyz[i])) ** 2 for i in range(3))
    return d2 >= (view.max_range - margin) ** 2


def in_view(point, view: SensorView) -> bool:
    """Whether `point` (x, y, z world) lies in the sensor's field of view and range."""
    dx, dy, dz = (float(point[i]) - float(view.xyz[i]) for i in range(3))
    if view.max_range is not None and dx * dx + dy * dy + dz * dz > view.max_range**2:
        return False
    yaw, pitch = math.radians(view.yaw_deg), math.radians(view.pitch_deg)
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    # Sensor axes in the world: forward (cy cp, sy cp, -sp), left (-sy, cy, 0),
    # up (cy sp, sy sp, cp).
    horizontal = dx * cy + dy * sy
    x = horizontal * cp - dz * sp
    y = -dx * sy + dy * cy
    z = horizontal * sp + dz * cp
    if view.horizontal_half_angle_deg < 180.0:
        if abs(math.degrees(math.atan2(y, x))) > view.horizontal_half_angle_deg:
            return False
    if view.vertical_half_angle_deg < 90.0:
        if abs(math.degrees(math.atan2(z, math.hypot(x, y)))) > view.vertical_half_angle_deg:
            return False
    return True


def _sensor_frame(points: np.ndarray, view: SensorView) -> np.ndarray:
    """Points (N, 3) world in the sensor frame (x forward, y left, z up): `in_view`'s axes."""
    d = np.asarray(points, dtype=float) - np.asarray(view.xyz, dtype=float)
    yaw, pitch = math.radians(view.yaw_deg), math.radians(view.pitch_deg)
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    horizontal = d[:, 0] * cy + d[:, 1] * sy
    return np.stack(
        [
            horizontal * cp - d[:, 2] * sp,
            -d[:, 0] * sy + d[:, 1] * cy,
            horizontal * sp + d[:, 2] * cp,
        ],
        axis=1,
    )


def _to_rays(radius: np.ndarray, angle: np.ndarray, limit: float) -> np.ndarray:
    """In a plane, the distance from points at polar (radius, angle), |angle| <= limit, to the
    two rays at +-limit from the origin: radius sin(gap) for a gap up to 90 degrees, else the
    distance to the origin."""
    out = np.full(radius.shape, np.inf)
    for ray in (limit, -limit):
        gap = np.abs(angle - ray)
        out = np.minimum(out, np.where(gap < math.pi / 2, radius * np.sin(gap), radius))
    return out


def unseen_distance(points, view: SensorView) -> np.ndarray:
    """The distance (m) from each point (N, 3, world) to the space the sensor does not see
    (0 for a point outside the view, as `in_view` decides; inf for an unlimited view): the
    least of its distances to the outside of the azimuth wedge (the two half-planes at
    +-horizontal_half_angle about the sensor's up axis), of the elevation band (the two cones
    at +-vertical_half_angle, nearest in the point's meridian plane) and of the range ball;
    exact, as the unseen space is the union of those three outsides."""
    p = _sensor_frame(np.atleast_2d(points), view)
    out = np.full(len(p), np.inf)
    unseen = np.zeros(len(p), dtype=bool)
    rho, r3 = np.hypot(p[:, 0], p[:, 1]), np.linalg.norm(p, axis=1)
    if view.horizontal_half_angle_deg < 180.0:
        h, azimuth = math.radians(view.horizontal_half_angle_deg), np.arctan2(p[:, 1], p[:, 0])
        out = np.minimum(out, _to_rays(rho, azimuth, h))
        unseen |= np.abs(azimuth) > h
    if view.vertical_half_angle_deg < 90.0:
        v, elevation = math.radians(view.vertical_half_angle_deg), np.arctan2(p[:, 2], rho)
        out = np.minimum(out, _to_rays(r3, elevation, v))
        unseen |= np.abs(elevation) > v
    if view.max_range is not None:
        out = np.minimum(out, np.maximum(0.0, view.max_range - r3))
        unseen |= r3 > view.max_range
    return np.where(unseen, 0.0, out)
