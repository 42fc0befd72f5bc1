"""Timed joint trajectories: piecewise cubic polynomials in time (what toppra's spline gives).

A `JointTrajectory` is immutable, picklable and cheap to copy (two small arrays). Before t = 0 it
holds its start and after `duration` its end, at rest: derivatives there are zero. Peaks of the
velocity, acceleration and jerk are exact per segment (a cubic's velocity is a parabola, its
acceleration a line, its jerk a constant), so limit checks need no sampling.

One time is evaluated without vectorised numpy (its fixed cost dominates on 7×4 numbers): the
segment is found by `bisect` on the breaks as a Python list, and the Horner sums of that one
segment become one (rows × 4) @ (4 × n) product with the monomial weights of each row (built
as an explicit array: numpy converts that faster than a tuple operand). `state(t, speed)` gives
q and q'·speed in one such product, ≈2 µs (`sample` of one time costs ≈40 µs).
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """q(t) = Σ_k coeffs[k, i] (t − breaks[i])^(3−k) on [breaks[i], breaks[i+1]].

    `breaks` (M+1,) start at 0 and increase; `coeffs` (4, M, n) are scipy-PPoly ordered
    (highest power first).
    """

    breaks: np.ndarray
    coeffs: np.ndarray

    def __post_init__(self):
        b = np.array(self.breaks, dtype=float)
        c = np.array(self.coeffs, dtype=float)
        if b.ndim != 1 or b.size < 2 or b[0] != 0.0 or np.any(np.diff(b) <= 0.0):
            raise ValueError(f"breaks must start at 0 and increase strictly, got {b}")
        if c.ndim != 3 or c.shape[0] != 4 or c.shape[1] != b.size - 1:
            raise ValueError(f"coeffs must have shape (4, {b.size - 1}, n), got {c.shape}")
        segments = np.ascontiguousarray(c.transpose(1, 0, 2))  # (M, 4, n): one block per segment
        for array in (b, c, segments):
            array.setflags(write=False)
        object.__setattr__(self, "breaks", b)
        object.__setattr__(self, "coeffs", c)
        object.__setattr__(self, "_segments", segments)
        object.__setattr__(self, "_break_list", b.tolist())

    def __reduce__(self):
        return JointTrajectory, (self.breaks, self.coeffs)

    def __copy__(self) -> JointTrajectory:
        return self  # immutable: Drake's deep copies of abstract state cost nothing

    def __deepcopy__(self, memo) -> JointTrajectory:
        return self

    @classmethod
    def hold(cls, q: np.ndarray, duration: float = 1e-9) -> JointTrajectory:
        """A trajectory that stays at `q` (for a path of coincident points)."""
        c = np.zeros((4, 1, len(q)))
        c[3, 0] = q
        return cls(np.array([0.0, duration]), c)

    @classmethod
    def concatenate(cls, pieces: list[JointTrajectory]) -> JointTrajectory:
        """One trajectory running `pieces` one after the other (each must start where the
        previous one ends)."""
        breaks, coeffs, t = [np.zeros(1)], [], 0.0
        for p in pieces:
            breaks.append(p.breaks[1:] + t)
            coeffs.append(p.coeffs)
            t += p.duration
        return cls(np.concatenate(breaks), np.concatenate(coeffs, axis=1))

    @property
    def num_joints(self) -> int:
        return self.coeffs.shape[2]

    @property
    def duration(self) -> float:
        return float(self.breaks[-1])

    @property
    def start(self) -> np.ndarray:
        return self.value(0.0)

    @property
    def end(self) -> np.ndarray:
        return self.value(self.duration)

    def _derivative_coeffs(self, order: int) -> np.ndarray:
        """Coefficients (4 − order, M, n) of the `order`-th derivative, highest power first."""
        c = self.coeffs
        for _ in range(order):
            deg = c.shape[0] - 1
            c = c[:-1] * np.arange(deg, 0, -1)[:, None, None]
        return c

    def _eval(self, ts: np.ndarray, order: int) -> np.ndarray:
        ts = np.asarray(ts, dtype=float)
        if order >= 4:
            return np.zeros((ts.size, self.num_joints))
        c = self._derivative_coeffs(order)
        tc = np.clip(ts, 0.0, self.duration)
        idx = np.clip(np.searchsorted(self.breaks, tc, side="right") - 1, 0, len(self.breaks) - 2)
        dt = (tc - self.breaks[idx])[:, None]
        out = np.zeros((ts.size, self.num_joints))
        for k in range(c.shape[0]):
            out = out * dt + c[k, idx]
        if order > 0:
            out[(ts < 0.0) | (ts > self.duration)] = 0.0
        return out

    def _locate(self, t: float) -> tuple[int, float, bool]:
        """(segment, time into it, whether t lies in [0, duration]) with t clamped to the ends."""
        b = self._break_list
        if t <= 0.0:
            return 0, 0.0, t == 0.0
        if t >= b[-1]:
            return len(b) - 2, b[-1] - b[-2], t == b[-1]
        i = bisect_right(b, t) - 1
        return i, t - b[i], True

    def value(self, t: float) -> np.ndarray:
        """q(t) (n,), held at the ends outside [0, duration]."""
        i, h, _ = self._locate(float(t))
        return np.array((h * h * h, h * h, h, 1.0)) @ self._segments[i]

    def derivative(self, t: float, order: int = 1) -> np.ndarray:
        """The `order`-th time derivative at t (n,); zero outside [0, duration]."""
        if order < 0:
            raise ValueError(f"derivative order must be >= 0, got {order}")
        i, h, inside = self._locate(float(t))
        if order >= 4 or (order > 0 and not inside):
            return np.zeros(self.num_joints)
        return np.array(_monomial_derivative(h, order)) @ self._segments[i]

    def state(self, t: float, speed: float = 1.0) -> np.ndarray:
        """[q(t), q'(t)·speed] (2n,): the arm state when the time τ = t advances at `speed`."""
        i, h, inside = self._locate(float(t))
        hh = h * h
        w1 = (3.0 * hh * speed, 2.0 * h * speed, speed, 0.0) if inside else (0.0, 0.0, 0.0, 0.0)
        return (np.array(((hh * h, hh, h, 1.0), w1)) @ self._segments[i]).ravel()

    def sample(self, ts: np.ndarray, order: int = 0) -> np.ndarray:
        """Values (or `order`-th derivatives) at the times `ts` (T,) -> (T, n)."""
        return self._eval(np.atleast_1d(ts), order)

    def segment_peaks(self, order: int) -> np.ndarray:
        """Exact max over each segment of |d^order q / dt^order| (M, n), for order 1, 2 or 3."""
        if order not in (1, 2, 3):
            raise ValueError(f"peak order must be 1, 2 or 3, got {order}")
        c = self._derivative_coeffs(order)
        h = np.diff(self.breaks)[:, None]
        if order == 3:
            return np.abs(c[0])
        start = c[-1]
        end = c[0] * h + c[1] if order == 2 else (c[0] * h + c[1]) * h + c[2]
        peak = np.maximum(np.abs(start), np.abs(end))
        if order == 1:  # interior vertex of the parabola a t² + b t + c
            a, b = c[0], c[1]
            with np.errstate(divide="ignore", invalid="ignore"):
                tv = np.where(a != 0.0, -b / (2.0 * a), -1.0)
            inside = (tv > 0.0) & (tv < h)
            vertex = np.abs(c[2] - b * b / np.where(a != 0.0, 4.0 * a, 1.0))
            peak = np.maximum(peak, np.where(inside, vertex, 0.0))
        return peak

    def peak(self, order: int) -> np.ndarray:
        """Exact max over t of |d^order q / dt^order| per joint (n,), for order 1, 2 or 3."""
        return np.max(self.segment_peaks(order), axis=0)

    def peak_jerk(self) -> float:
        """Largest |jerk| over all joints and times (rad/s³)."""
        return float(np.max(self.peak(3)))

    def time_scaled(self, k: float) -> JointTrajectory:
        """The same path run k times slower: q_k(t) = q(t / k); velocity /k, accel /k², jerk /k³."""
        if k <= 0.0:
            raise ValueError(f"time scale must be positive, got {k}")
        powers = k ** -np.arange(3, -1, -1, dtype=float)
        return JointTrajectory(self.breaks * k, self.coeffs * powers[:, None, None])


def _monomial_derivative(h: float, order: int) -> tuple[float, ...]:
    """d^order/dh^order of (h³, h², h, 1), the weights of one segment's rows (order 0…3)."""
    if order == 0:
        return (h * h * h, h * h, h, 1.0)
    if order == 1:
        return (3.0 * h * h, 2.0 * h, 1.0, 0.0)
    if order == 2:
        return (6.0 * h, 2.0, 0.0, 0.0)
    return (6.0, 0.0, 0.0, 0.0)
