"""Time-optimal timing of a via-point path under velocity and acceleration bounds (toppra).

The paper (Section 2.3.3) uses the Soft Motion planner (cubic segments, bounded jerk). Here:
the geometric path is a natural cubic spline through the via points, parametrised by
cumulative chord length (a 2-point path stays a straight segment); toppra computes the
time-optimal speed profile under per-joint |q̇| ≤ v_max, |q̈| ≤ a_max, and its spline output
(a C² piecewise cubic in time) becomes a `JointTrajectory`. Toppra has no jerk bound and its
spline fit may overshoot the bounds slightly between grid points, so the result is uniformly
slowed down (q(t/k)) until the exact peaks respect v_max, a_max and, when given, j_max.
The peak jerk is reported by `JointTrajectory.peak_jerk()`.

Jerk. Toppra's profile is bang-bang in s̈ between grid points, so the jerk of the spline fit
grows with the grid density (a 3-via-point LWR path: 2.4 rad/s³ with 10 grid points, 20 with
80, 51 with 200, at nearly the same duration). With `j_max` given, several grid densities
(3, 5, 8, 13 points per via-point segment) are tried, each slowed down to respect the jerk
bound too, and the shortest result is kept. On the 48 paths of the first 24 bench trials
(sims/bench/planning.py) the winners were 3: 21, 5: 14, 8: 11, 13: 2 times; a density of 20
never won (it ends 43 % longer on average) and cost 40 % of the toppra time, so it is not
tried.

Simplification. The spline interpolates every via point it is given, and both its curvature
and the grid (points per segment) grow with their number: a straight 1 rad path along J1 is
timed 2.80 s as 2 points but 4.75 s as 21 collinear ones, and 7.8 s when they zigzag by
±2 mrad. So the via points are first reduced (Douglas–Peucker) to those that keep every
dropped one within `tolerance` (0.01 rad, ≈1 cm at the tool; the spline itself leaves the
polyline by ≈0.1 rad): both of those then take 2.80 s. A zigzag above the tolerance is a
real detour and stays; the planner's `smoothing.prune` removes those it can.

Deviation. The spline through the via points leaves the straight segments the planner checked
(≈0.1 rad on a 3-point path, ≈0.5 rad on a zig-zag); the caller checks the timed trajectory.
If it collides, `stop_at_via_points=True` gives the paper's fallback (Section 2.3.3): every
segment timed on its own, straight and rest-to-rest, so the arm stops at each via point.
"""

from __future__ import annotations

import functools

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint

from attn_drake.planning.trajectory import JointTrajectory

toppra.setup_logging("WARNING")
GRID_DENSITIES = (3, 5, 8, 13)  # toppra grid points per via-point segment, with j_max
TOLERANCE = 0.01  # rad: a via point this close to the simplified polyline is dropped


class TimingError(RuntimeError):
    """Toppra could not parametrise the path."""


def _dedup(path: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > tol])
    return path[keep]


def simplify(path: np.ndarray, tolerance: float) -> np.ndarray:
    """The via points Douglas–Peucker keeps: the ends, and recursively the point farthest from
    the segment between kept ones while that distance exceeds `tolerance`."""
    keep = np.zeros(len(path), dtype=bool)
    keep[[0, -1]] = True
    spans = [(0, len(path) - 1)]
    while spans:
        a, b = spans.pop()
        if b - a < 2:
            continue
        d = _segment_distance(path[a + 1 : b], path[a], path[b])
        m = a + 1 + int(np.argmax(d))
        if d[m - a - 1] > tolerance:
            keep[m] = True
            spans += [(a, m), (m, b)]
    return path[keep]


def _segment_distance(pts: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each point of `pts` (K, n) to the segment a–b."""
    ab = b - a
    length2 = float(ab @ ab)
    u = np.clip((pts - a) @ ab / length2, 0.0, 1.0) if length2 > 0.0 else np.zeros(len(pts))
    return np.linalg.norm(pts - (a + u[:, None] * ab), axis=1)


def slowdown_factor(
    traj: JointTrajectory, v_max: np.ndarray, a_max: np.ndarray, j_max: np.ndarray | None = None
) -> float:
    """Smallest k ≥ 1 such that `traj.time_scaled(k)` respects the bounds exactly."""
    k = max(1.0, np.max(traj.peak(1) / v_max), np.sqrt(np.max(traj.peak(2) / a_max)))
    if j_max is not None:
        k = max(k, np.cbrt(np.max(traj.peak(3) / j_max)))
    return float(k)


@functools.lru_cache(maxsize=32)
def _constraints(v_max: tuple[float, ...], a_max: tuple[float, ...]) -> tuple:
    """Toppra's joint velocity and acceleration constraints, built once per bounds: their
    constructors format the limits into messages eagerly (≈ 0.1 ms each, 9 % of a planning
    benchmark's time when built for every grid of every plan)."""
    v, a = np.asarray(v_max), np.asarray(a_max)
    return (
        toppra.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
        toppra.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1)),
    )


def _solve(pts: np.ndarray, s: np.ndarray, v_max, a_max, n_grid: int) -> JointTrajectory:
    geom = toppra.SplineInterpolator(s, pts, bc_type="natural")
    constraints = list(_constraints(tuple(map(float, v_max)), tuple(map(float, a_max))))
    algo = toppra.algorithm.TOPPRA(
        constraints, geom, gridpoints=np.linspace(0.0, s[-1], n_grid), solver_wrapper="seidel"
    )
    out = algo.compute_trajectory(0.0, 0.0)
    if out is None:
        raise TimingError(f"toppra failed on a {pts.shape[0]}-point path ({n_grid} grid points)")
    cspl = out.cspl
    return JointTrajectory(np.asarray(cspl.x) - cspl.x[0], np.asarray(cspl.c))


def time_parametrize(
    path: np.ndarray,
    v_max: np.ndarray,
    a_max: np.ndarray,
    *,
    j_max: np.ndarray | None = None,
    grid_points: int | None = None,
    stop_at_via_points: bool = False,
    tolerance: float = TOLERANCE,
) -> JointTrajectory:
    """Rest-to-rest trajectory through the via points `path` (K, n), K ≥ 2, those within
    `tolerance` of the polyline of the others dropped (`simplify`; 0: those on it).

    Without `j_max`, `grid_points` defaults to 40 per via-point segment (between 50 and 400);
    with it, the grid densities of the module docstring are tried unless `grid_points` is
    given. Raises `TimingError` when toppra fails and `ValueError` for a malformed input.
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[0] < 2:
        raise ValueError(f"path must be (K, n) with K >= 2, got shape {path.shape}")
    v_max = np.broadcast_to(np.asarray(v_max, dtype=float), path.shape[1:])
    a_max = np.broadcast_to(np.asarray(a_max, dtype=float), path.shape[1:])
    if np.any(v_max <= 0.0) or np.any(a_max <= 0.0):
        raise ValueError(f"bounds must be positive, got v_max={v_max}, a_max={a_max}")
    if j_max is not None:
        j_max = np.broadcast_to(np.asarray(j_max, dtype=float), path.shape[1:])
        if np.any(j_max <= 0.0):
            raise ValueError(f"bounds must be positive, got j_max={j_max}")
    if not tolerance >= 0.0:
        raise ValueError(f"tolerance must be >= 0, got {tolerance}")
    pts = _dedup(path)
    if pts.shape[0] < 2:
        return JointTrajectory.hold(path[0])
    if stop_at_via_points and pts.shape[0] > 2:
        pieces = [
            time_parametrize(pts[i : i + 2], v_max, a_max, j_max=j_max, grid_points=grid_points)
            for i in range(pts.shape[0] - 1)
        ]
        return JointTrajectory.concatenate(pieces)
    pts = simplify(pts, tolerance)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    segments = pts.shape[0] - 1
    if grid_points is not None:
        grids = [grid_points]
    elif j_max is None:
        grids = [int(np.clip(40 * segments, 50, 400))]
    else:
        grids = sorted({int(np.clip(m * segments, 8, 400)) for m in GRID_DENSITIES})
    best = None
    for n_grid in grids:
        traj = _solve(pts, s, v_max, a_max, n_grid)
        k = slowdown_factor(traj, v_max, a_max, j_max)
        traj = traj.time_scaled(k) if k > 1.0 else traj
        if best is None or traj.duration < best.duration:
            best = traj
    return best
