"""Reactive time scaling of a planned trajectory, eq. (20) of Section 2.3.4 (Drake-free).

The arm follows TR(τ(t)) with τ(0) = 0 and τ(t) = τ(t − Δt) + α_s(t) Δt. The commanded α
(the executive's min(α_avoid, α_task), clipped to [−1, 1]) is smoothed into α_s by a
rate- and acceleration-limited tracker, |α̇_s| ≤ r (`max_rate`), |α̈_s| ≤ a (`max_accel`):
each step the rate moves by at most aΔt toward the largest rate from which braking at a still
stops on the target (discrete braking: n steps of aΔt cover aΔt² n(n+1)/2). This stands in
for the smoothing of Broquère & Sidobre 2010 [10]. α = −1 runs the trajectory backwards
(eq. 18), α = 0 brings the arm to rest on its path; τ is clamped to [0, duration]. Without a
human α = α_s = 1 and τ(t) = t exactly.

Jerk bound. With q(t) = TR(τ(t)), τ̇ = α_s:
    q̇ = q' α_s,   q̈ = q'' α_s² + q' α̇_s,   q⃛ = q''' α_s³ + 3 q'' α_s α̇_s + q' α̈_s,
so per joint |q̇| ≤ V, |q̈| ≤ A + V r and |q⃛| ≤ J + 3 A r + V a, where V, A, J are the
trajectory's peak |q'|, |q''|, |q'''| (`jerk_bound`). At the ends q' = 0, so the clamp of τ
adds no velocity step; planned (toppra) trajectories start and end with q'' ≠ 0, though (≈1
rad/s² on LWR paths), an acceleration step of the plan itself that no time scaling removes.

Jerk within the LWR's bound (decision). A plan timed with j_max = `lwr.PLAN_JERK` may use all
of it (2.85 rad/s³) where q' ≠ 0, and α_s can only leave 1 with α̈_s ≠ 0, so no r, a > 0 keep
the time-scaled jerk within that bound while α = 1 runs the plan on time: the α terms need a
share of the budget. On planned LWR paths, max_t (|q'''| + 3 r |q''| + a |q'|) / 2.85 is
≈3.1–3.5 with r = 2, a = 8 (the former defaults) and still 1.1–1.3 with r = 0.25, a = 1 (a
4.25 s stop). So `executable` runs each plan slowed down, TR(t / k), with the smallest k ≥ 1
for which, on every segment s and joint, |q'''|_s / k³ + 3 r |q''|_s / k² + a |q'|_s / k ≤
`jerk_limit` (segment peaks are exact, so the bound holds at every time, for every α
sequence). The trade-off, stopping time against slowing every motion (k on the same paths):

    r, a      stop time (τ advance)   k
    2, 8      0.75 s (0.38 s)         1.84–2.02
    1, 4      1.25 s (0.62 s)         1.38–1.48
    1, 2      1.50 s (0.75 s)         1.25–1.35   <- defaults
    0.5, 2    2.25 s (1.12 s)         1.15–1.22

`jerk_limit: None` runs plans unchanged (α = 1 then reproduces the plan's own timing).

Protective stop and resume (ours; DESIGN.md, safety model). A separation monitor may cap
|α_s| by a limit (`advance_protected`). The comfort tracker above runs on its own state α_c,
toward α held within the largest limit of the last `RESUME_WINDOW` cycles (and α_c itself
within it); α_s follows clip(α_c, ±limit) at the path rate the arm's joint limits allow,
ᾱ = min_j a_j / |q'_j| (`attn_drake.ssm.stop_rate`): above the limit |α_s| falls at ᾱ, not
at the comfort rate r (comfort smoothing never delays a protective stop), and after a dip of
the limit it rises back at ᾱ to α_c, unless α_c is slowing down. Without a binding limit
α_s = α_c, the tracker alone. Why: the monitor's clamp near a person flickers (1–2 cycles at
0 between 2–6 cycles at 0.1–0.3, from the tracker's noise); restarting the comfort tracker
from rest after each dip (rate 0, a = 2/s²) ran the arm at 0.003–0.05 where the limit allowed
0.11–0.29, and the executive gave the task up "held by the separation monitor". A hold
longer than the window brings α_c down to the limit, so the arm resumes from a real stop at
the comfort bounds.

Stopping. From α_s = 1 at rest rate, α = 0 is reached after 1/r + r/a when r² ≤ a (the rate
profile is a trapezoid), else after 2/√a; α_s falls symmetrically, so τ advances by half that
time (`stop_advance`), plus at most one step for the discretisation.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from attn_drake import lwr
from attn_drake.immutable import Immutable
from attn_drake.planning.trajectory import JointTrajectory

# cycles of monitor limits whose largest holds the comfort tracker (a dip of the limit shorter
# than this is resumed at the arm's limits; module docstring)
RESUME_WINDOW = 10


@dataclass
class TimeScalingConfig:
    max_rate: float = 1.0  # r, 1/s: α_s from 1 to 0 in ≥ 1 s
    max_accel: float = 2.0  # a, 1/s²
    # Per-joint bound (rad/s³) on the time-scaled jerk; None runs plans unchanged.
    jerk_limit: list[float] | None = field(default_factory=lambda: lwr.PLAN_JERK.tolist())

    def validate(self) -> "TimeScalingConfig":
        for name in ("max_rate", "max_accel"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"TimeScalingConfig.{name} must be > 0, got {value!r}")
        limit = self.jerk_limit
        if limit is not None and not (limit and all(x > 0.0 for x in limit)):
            raise ValueError(
                f"TimeScalingConfig.jerk_limit must be None or positive values, got {limit!r}"
            )
        return self


@dataclass(frozen=True)
class ScalingState(Immutable):
    tau: float = 0.0
    alpha_s: float = 1.0
    alpha_rate: float = 0.0


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _braking_rate(distance: float, dt: float, accel: float) -> float:
    """Largest rate from which n decrements of accel·dt stop within `distance` (≥ 0)."""
    h = accel * dt * dt
    n = (-1.0 + math.sqrt(1.0 + 8.0 * distance / h)) / 2.0
    return accel * dt * n


def smooth_alpha(
    alpha_s: float, rate: float, alpha: float, dt: float, config: TimeScalingConfig
) -> tuple[float, float]:
    """One step of the tracker: the new (α_s, α̇_s) toward the command α ∈ [−1, 1]."""
    alpha = _clip(float(alpha), -1.0, 1.0)
    a, r = config.max_accel, config.max_rate
    err = alpha - alpha_s
    if abs(err) <= 1e-12 and abs(rate) <= a * dt:
        return alpha, 0.0
    speed = min(r, _braking_rate(abs(err), dt, a), abs(err) / dt)
    target_rate = speed if err > 0.0 else -speed if err < 0.0 else 0.0
    new_rate = _clip(rate + _clip(target_rate - rate, -a * dt, a * dt), -r, r)
    return _clip(alpha_s + new_rate * dt, -1.0, 1.0), new_rate


def advance(
    tau: float,
    alpha_s: float,
    rate: float,
    alpha: float,
    dt: float,
    duration: float,
    config: TimeScalingConfig,
) -> tuple[float, float, float]:
    """Eq. (20) on plain floats: smooth α, then τ ← clamp(τ + α_s Δt, 0, duration)."""
    alpha_s, rate = smooth_alpha(alpha_s, rate, alpha, dt, config)
    return _clip(tau + alpha_s * dt, 0.0, duration), alpha_s, rate


def advance_protected(
    tau: float,
    alpha_s: float,
    comfort: float,
    rate: float,
    alpha: float,
    limits,
    stop_rate: float,
    dt: float,
    duration: float,
    config: TimeScalingConfig,
) -> tuple[float, float, float, float]:
    """Eq. (20) under a monitor's limit (module docstring): the new (τ, α_s, α_c, α̇_c) from
    the comfort state (α_c, α̇_c), the command α and `limits`, this cycle's limit last after
    the window's earlier ones; `stop_rate` ᾱ (1/s, may be inf)."""
    limit = max(0.0, limits[-1])
    ceiling = max(0.0, *limits)
    free = alpha_s == comfort  # no limit bound α_s last cycle
    comfort, rate = smooth_alpha(comfort, rate, _clip(alpha, -ceiling, ceiling), dt, config)
    if abs(comfort) > ceiling:  # the window's limits fell: down with them, at ᾱ below
        comfort, rate, free = math.copysign(ceiling, comfort), 0.0, False
    if free and abs(comfort) <= limit:
        alpha_s = comfort  # the tracker alone
    else:
        target = _clip(comfort, -limit, limit)
        gap = target - alpha_s
        rising = abs(target) > abs(alpha_s) and alpha_s * gap >= 0.0
        if rising and comfort * rate < 0.0:
            pass  # α_c slows down: no rise toward it
        elif abs(gap) <= stop_rate * dt + 1e-12:
            alpha_s = target
        else:
            alpha_s += math.copysign(stop_rate * dt, gap)
    return _clip(tau + alpha_s * dt, 0.0, duration), alpha_s, comfort, rate


def step(
    state: ScalingState, alpha: float, dt: float, duration: float, config: TimeScalingConfig
) -> ScalingState:
    """`advance` on a `ScalingState`."""
    return ScalingState(
        *advance(state.tau, state.alpha_s, state.alpha_rate, alpha, dt, duration, config)
    )


def stop_advance(config: TimeScalingConfig, alpha_s: float = 1.0) -> float:
    """Advance of τ while α_s falls from `alpha_s` (rate 0) to 0 (continuous-time value)."""
    r, a, d = config.max_rate, config.max_accel, abs(alpha_s)
    t_stop = d / r + r / a if r * r <= a * d else 2.0 * np.sqrt(d / a)
    return 0.5 * d * t_stop


def jerk_bound(
    v_peak: np.ndarray, a_peak: np.ndarray, j_peak: np.ndarray, config: TimeScalingConfig
) -> np.ndarray:
    """Per-joint bound on |d³q/dt³| of TR(τ(t)): J + 3 A r + V a (see module docstring)."""
    r, a = config.max_rate, config.max_accel
    return np.asarray(j_peak) + 3.0 * np.asarray(a_peak) * r + np.asarray(v_peak) * a


def jerk_stretch(trajectory: JointTrajectory, config: TimeScalingConfig) -> float:
    """Smallest k ≥ 1 for which TR(t / k) keeps the time-scaled jerk within `jerk_limit`
    (segment-wise bound of the module docstring); 1 without a limit."""
    if config.jerk_limit is None:
        return 1.0
    limit = np.asarray(config.jerk_limit, dtype=float)
    if limit.shape != (trajectory.num_joints,):
        raise ValueError(
            f"jerk_limit has {limit.size} values for a {trajectory.num_joints}-joint trajectory"
        )
    p1, p2, p3 = (trajectory.segment_peaks(order) for order in (1, 2, 3))
    c2, c1 = 3.0 * config.max_rate * p2, config.max_accel * p1

    # Per segment and joint, g(x) = ((p3 x + c2) x + c1) x − limit with x = 1/k is convex and
    # increasing for x > 0, so Newton from x = 1 falls monotonically onto its root.
    x = np.ones_like(p1)
    for _ in range(40):
        g = ((p3 * x + c2) * x + c1) * x - limit
        if np.max(g) <= 1e-12 * np.max(limit):
            break
        slope = (3.0 * p3 * x + 2.0 * c2) * x + c1
        x = np.where(g > 0.0, x - g / np.where(slope > 0.0, slope, 1.0), x)
    return 1.0 / float(np.min(x))


def executable(trajectory: JointTrajectory, config: TimeScalingConfig) -> JointTrajectory:
    """The trajectory TimeScaling runs for a plan: slowed by `jerk_stretch` when needed."""
    k = jerk_stretch(trajectory, config)
    return trajectory if k == 1.0 else trajectory.time_scaled(k)
