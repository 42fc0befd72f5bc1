"""ISO/TS 15066 speed-and-separation monitoring (SSM): the largest safe path speed (pure).

A redundant layer after the executive (DESIGN.md, safety model): it can only lower the speed.
For every human in the poster (tracked or lost, at fail-safe distances), the protective
separation distance of ISO/TS 15066 (5.5.4.2.3)

    S_p = S_h + S_r + S_s + C + Z_d + Z_r,
    S_h = v_h (T_r + T_s),  S_r = v_r T_r,  S_s = v_r T_s / 2,

must stay below the current separation d (the minimal robot–human capsule distance). Our
readings and decisions:
- v_h: ISO 13855's 1.6 m/s, 2.0 m/s when the separation is below 0.5 m (the arm's speed),
  or the fastest perceived hand of the person when faster (ISO/TS 15066: v_h is the
  monitored speed where it is monitored; ISO 13855's values stand in where it is not): a
  hand reaching at the elbow at 3.2 m/s, seen without latency, crosses a 2.0 m/s S_p in
  24 ms (campaign seed 5 episode 116, ideal tracker). A hand perceived without a speed
  leaves ISO's value.
- v_r = α v₁, v₁ the largest speed of any point of the arm chain (joints, flange, tool) at
  path speed α = 1 (from the path derivative q'(τ)): conservative, it does not ask whether the
  point moves toward the person.
- T_r: the robot's reaction, one cycle of the monitor plus the one-cycle lag of the
  perception chain plus the tracker's latency (`reaction_s`, per human).
- Stopping: a protective stop brings the path speed from α to 0 at the arm's deceleration
  limit along the path, rate ᾱ = min_j a_j / |q'_j| (`stop_rate`, a_j = the protective
  `stop_accel`, not the comfort bounds of the time scaling), in α / ᾱ; the arm follows its
  path through the station's PD controller, so it is at rest (no point faster than
  `MOVING_SPEED`) only T_settle after its path (`settle_time`: its speed falls by at least
  `settle_ratio` per cycle, measured on the station, `tests/test_station.py`). So
  T_s = α / ᾱ + T_settle(α v₁) and the point covers S_s = α v₁ (α / (2 ᾱ) + T_settle), at
  most (campaign seed 5 episode 116, ideal tracker: a hand at 3.2 m/s met an arm whose path
  had stopped 40 ms before, still at 1.5 cm/s).
- C = `intrusion` (0: the tracker sees the hands themselves), Z_d = 3 σ of the tracker's
  position noise (per human), Z_r = `robot_uncertainty`.
- Averaging (ours): the separation is the mean of a person's last N perceived ones (the
  current and the N − 1 before it, consecutive cycles they were tracked and not in hand-over
  mode; a lost or unseen person's fail-safe distances are used as they are), so Z_d is
  the mean's, 3 σ / √N, and T_r grows by the mean's lag, (N − 1) / 2 cycles. N per person
  (`averaging_window`) minimises that margin, 3 σ / √N + v_h (N − 1) Δt / 2 at the near
  speed: 4 for a 4.8 cm noise, 1 (no averaging) for 1 cm. Without it the cycles that noise
  took 2-3 σ low each stopped the arm, which then crawled back at the comfort rate: an arm
  whose clamp allowed α 0.25 on average ran at 0.01 (campaign seed 5 episode 122).
S_p(α) ≤ d grows with α; `max_alpha` returns the largest α in [0, 1] that meets it (a
quadratic's root while α v₁ ≤ `MOVING_SPEED`, safeguarded Newton steps above; 0 when even a
robot at rest is too close: v_h T_r + C + Z > d).
- Retreat (ours): the clamp is direction-blind (v₁ above), but ISO's v_r is the robot's
  speed toward the person, and the issue's SSM violation is a cycle with the arm moving
  *toward* them. So where the clamp allows less than half (`RETREAT_BELOW`) of the retreat speed
  cap (every point at most `retreat_speed`), the arm may still move at that cap when along
  its path (the next `RETREAT_LOOKAHEAD_S` of it, in the direction it runs) every arm
  capsule that ends nearer than the S_p of a point approaching at `retreat_speed` moves away
  from the person's perceived body: its distance grows by at least `RETREAT_SLACK` + (C +
  Z_d + Z_r) / separation (the direction error the tracker's noise allows; the separation,
  Z_d and T_r of the body perceived this cycle, not the averaged ones) times the travel
  of its point nearest the body (`retreat_clear`), or that point does not move (the base
  link, which may be the nearest; a link turning about its own near end). It moves the arm
  only once it has passed on each of the person's last N perceived bodies, N their averaging
  window (above; the noise is drawn anew every cycle): passed on one noisy body (4.7 cm), it
  raised the limit to the retreat's cap while the arm, still within the
  direction-blind clamp, approached the true body at 1.3 cm/s (campaign seed 5 episode 417,
  a violation cycle by the logged S_p of the speed granted). A lost person
  (fail-safe distances only) keeps the full stop, and so does a person with a hand moving
  faster than `retreat_hand_speed` (or a hand perceived without its speed): a retreat of at
  most `retreat_speed` cannot outrun a hand lunging at the arm, and moving only turns the
  touch of an arm at rest into a contact with a moving one (campaign seed 5 episode 425: a
  hand at 1.2-1.7 m/s, perceived 80 ms late, met an arm retreating at 2 cm/s). That hand
  rule sees a lunge only T_r after it starts, so the retreat never raises a clamp of 0: no
  retreat inside the at-rest S_p, v_h T_r + C + Z_d + Z_r of the averaged separation (the
  S_p of a point not approaching, without its stop; the clamp's own estimate of where the
  person is): there a lunge starting now meets the arm before the monitor can see it
  (campaign seed 5 episode 525: alice 0.30 m from an arm retreating at 1 cm/s, perceived
  300 ms late, swept her forearm into it 0.23 s into a reach). Outside it a lunge is seen
  before it arrives, with the retreat's stop, T_s = cap / ᾱ, still to run; and a retreat
  just outside it is not held to the near-zero clamp there. The logged
  S_p is the (direction-blind) one of the speed allowed, above the separation in a retreat:
  the safety metrics then count any approach as a violation.
- Hand-over mode (ISO/TS 15066 treats a handover as a collaborative operation of its own,
  not SSM: the person must be within any S_p to take the object). While AVOID's handover
  exemption applies to the target person (`attn_drake.behaviors.avoid_distance`: the final
  approach, the target hand's envelope left out), S_p is not applied to that person;
  instead every arm point is capped at `handover_speed` and the tool's speed toward the hand
  at `hand_speed_cap` within `hand_cap_radius` of it. AVOID keeps its contact stop for the
  rest of their body and for that hand against the arm before the wrist, and its stops for
  that hand grabbing at the tool or moving at any part of the arm near it; every other
  person keeps the full S_p. The logged S_p of that person is NaN (not enforced).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from attn_drake import lwr
from attn_drake.assessment import Assessment
from attn_drake.behaviors import avoid_distance, in_final_approach
from attn_drake.clock import DT
from attn_drake.geometry import lwr_chain_points, stacked_robot_terms, terms_matrix
from attn_drake.params import AvoidParams

# s of path at alpha = 1 looked ahead by the retreat test (a path that turns toward the
# person within them is refused before it turns), and the distance a capsule may lose over
# one look-ahead and still count as not approaching (m)
RETREAT_LOOKAHEAD_S = (0.05, 0.15, 0.3)
STATIC_TRAVEL = 1e-4
# a retreating capsule gains at least this share of its near point's travel, plus the
# perceived body's direction error (C + Z_d + Z_r over the separation, at most 1)
RETREAT_SLACK = 0.05
# the retreat raises only a clamp below this share of its cap: above it the direction-blind
# clamp already moves the arm, and raising it on a noisy perception let it approach the true
# body at 1 cm/s for a cycle (campaign seed 5 episodes 35, 44)
RETREAT_BELOW = 0.5
# Protective-stop deceleration per joint (rad/s²), ours: the LWR-IV datasheet gives none;
# about 5x the comfort bound the paper's group planned with (lwr.PLAN_ACCELERATION).
STOP_ACCEL = [5.0, 5.0, 5.0, 5.0, 8.0, 5.0, 5.0]
# m/s: an arm point faster than this is moving (the safety metrics' contact classes, the
# stop's end in T_s)
MOVING_SPEED = 0.01
# the arm's speed falls by at least this factor per 10 ms cycle after its path stops (the
# station's PD, `StationConfig.arm_kd`: measured 0.25-0.46 from 0.07-1 m/s, tests/test_station.py)
SETTLE_RATIO = 0.5


# the longest running mean of a person's separations (cycles)
AVERAGE_LONGEST = 8


@dataclass
class SafetyConfig:
    """The separation monitor (`ssm: false` leaves it out: the ablation)."""

    ssm: bool = True
    human_speed: float = 1.6  # m/s, ISO 13855 walking
    near_human_speed: float = 2.0  # m/s, ISO 13855, separation below near_distance
    near_distance: float = 0.5  # m
    intrusion: float = 0.0  # C, m
    robot_uncertainty: float = 0.01  # Z_r, m
    stop_accel: list[float] = field(default_factory=lambda: list(STOP_ACCEL))
    hand_speed_cap: float = 0.1  # m/s, tool toward the exempt handover hand ...
    hand_cap_radius: float = 0.15  # ... within this of it, m
    handover_speed: float = 0.25  # m/s, every arm point in a handover's final approach
    retreat_speed: float = 0.25  # m/s, every arm point retreating inside an S_p (0: never)
    retreat_hand_speed: float = 0.25  # m/s, no retreat while a hand of the person is faster
    # the arm's speed decay per cycle after a stop (0: none); the station's gains set it
    settle_ratio: float = SETTLE_RATIO

    def validate(self) -> None:
        names = ("human_speed", "near_human_speed", "near_distance", "hand_cap_radius")
        for name in (*names, "handover_speed"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"safety.{name} must be > 0, got {getattr(self, name)}")
        nonnegative = ("intrusion", "robot_uncertainty", "hand_speed_cap", "retreat_speed")
        for name in (*nonnegative, "retreat_hand_speed"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"safety.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.settle_ratio < 1.0:
            raise ValueError(f"safety.settle_ratio must be in [0, 1), got {self.settle_ratio}")
        a = self.stop_accel
        if len(a) != lwr.NUM_JOINTS or not all(x > 0.0 for x in a):
            raise ValueError(f"safety.stop_accel needs {lwr.NUM_JOINTS} positive values: {a}")


def protective_separation(v_h, t_r, t_s, v_r, s_s, c, z_d, z_r) -> float:
    """ISO/TS 15066 S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r."""
    return v_h * (t_r + t_s) + v_r * t_r + s_s + c + z_d + z_r


def averaging_window(z_d: float, v_h: float, period: float, longest=AVERAGE_LONGEST) -> int:
    """The number N of cycles whose separations the monitor averages for a person (module
    docstring): the N ≤ `longest` that minimises z_d / √N + v_h (N − 1) `period` / 2."""
    return min(range(1, longest + 1), key=lambda n: z_d / math.sqrt(n) + v_h * period * (n - 1) / 2)


def averaged(d: float, past, window: int, z_d: float, t_r: float, period: float):
    """(separation, Z_d, T_r) of the mean of `d` and the last `window` − 1 of `past`
    (earlier separations, oldest first; fewer while the person has not been in the poster
    that long): the mean's 3 σ and its lag (module docstring)."""
    recent = list(past)[len(past) - (window - 1) :] if window > 1 else []
    n = 1 + len(recent)
    return (d + sum(recent)) / n, z_d / math.sqrt(n), t_r + 0.5 * (n - 1) * period


def stop_rate(q_prime, stop_accel) -> float:
    """ᾱ: the path-speed deceleration (1/s) the joints' limits allow, min_j a_j / |q'_j|
    (inf on a path that does not move)."""
    rates = [a / abs(v) for a, v in zip(stop_accel, q_prime) if abs(v) > 1e-12]
    return min(rates) if rates else math.inf


def settle_time(v_r: float, ratio: float, period: float = DT) -> float:
    """T_settle (s): how long after its path stops an arm that moved at `v_r` still moves
    faster than `MOVING_SPEED`, its speed falling by `ratio` per `period` (module
    docstring); 0 at or below that speed or without a settle (`ratio` 0)."""
    if ratio <= 0.0 or v_r <= MOVING_SPEED:
        return 0.0
    return period * math.log(v_r / MOVING_SPEED) / -math.log(ratio)


def stop_terms(alpha: float, v_r: float, rate: float, ratio: float) -> tuple[float, float]:
    """(T_s, S_s) of a protective stop from path speed `alpha`, the point at `v_r` (module
    docstring)."""
    brake = 0.0 if math.isinf(rate) else alpha / rate
    settle = settle_time(v_r, ratio)
    return brake + settle, v_r * (0.5 * brake + settle)


def max_alpha(
    d: float, v1: float, rate: float, v_h: float, t_r: float, margin: float, ratio: float = 0.0
) -> float:
    """Largest α in [0, 1] with S_p(α) ≤ d (module docstring), margin = C + Z_d + Z_r,
    `ratio` the arm's settle (`settle_time`; 0: the arm stops with its path)."""
    c0 = v_h * t_r + margin - d
    if c0 > 0.0:
        return 0.0
    inv = 0.0 if math.isinf(rate) else 1.0 / rate
    a2, b = 0.5 * v1 * inv, v_h * inv + v1 * t_r
    if a2 <= 1e-15:
        alpha = 1.0 if b <= 1e-15 else min(1.0, -c0 / b)
    else:
        alpha = min(1.0, (-b + math.sqrt(b * b - 4.0 * a2 * c0)) / (2.0 * a2))
    if ratio <= 0.0 or alpha * v1 <= MOVING_SPEED:
        return alpha
    return _settled_alpha(MOVING_SPEED / v1, alpha, (d, v1, rate, v_h, t_r, margin), ratio)


def _settled_alpha(lo: float, hi: float, problem, ratio: float) -> float:
    """The root of S_p(α) = d in [lo, hi] with the settle (S_p(lo) ≤ d, no settle there);
    `hi` itself when S_p(hi) ≤ d. Newton steps kept inside the bracket (bisection else)."""
    d, v1, rate, v_h, t_r, margin = problem
    k = DT / -math.log(ratio)  # T_settle = k ln(α v₁ / MOVING_SPEED), its slope k / α
    inv = 0.0 if math.isinf(rate) else 1.0 / rate

    def excess(a: float) -> tuple[float, float]:  # S_p(a) - d (the monitor's) and its slope
        v_r = a * v1
        t_s, s_s = stop_terms(a, v_r, rate, ratio)
        value = protective_separation(v_h, t_r, t_s, v_r, s_s, 0.0, margin, 0.0) - d
        settle = t_s - a * inv
        return value, v_h * (inv + k / a) + v1 * (t_r + a * inv + settle + k)

    f, slope = excess(hi)
    if f <= 0.0:
        return hi
    a = hi
    for _ in range(60):
        step = a - f / slope
        a = step if lo < step < hi else 0.5 * (lo + hi)
        f, slope = excess(a)
        if f > 0.0:
            hi = a
        else:
            lo = a
        if hi - lo < 1e-12 or abs(f) < 1e-12:
            break
    return lo if f > 0.0 else a


def point_speeds(q, q_prime, R_WB, p_WB, eps: float = 1e-4, chain=None) -> tuple[float, np.ndarray]:
    """Largest chain-point speed at α = 1 and the tool's velocity (world), by a forward
    difference of `lwr_chain_points` along q'; `chain`: `lwr_chain_points(q, R_WB, p_WB)` if
    the caller has it already."""
    q = np.asarray(q, float)
    dq = np.asarray(q_prime, float)
    a = np.asarray(lwr_chain_points(q, R_WB, p_WB) if chain is None else chain)
    b = np.asarray(lwr_chain_points(q + eps * dq, R_WB, p_WB))
    v = (b - a) / eps
    return float(np.max(np.linalg.norm(v[1:], axis=1))), v[-1]


def retreat_clear(
    chain, chains_ahead, body_terms, clear_of: float, slack: float = 0.0
) -> bool | None:
    """Whether the arm's motion from `chain` to each of `chains_ahead` (`lwr_chain_points`)
    retreats from a body (`human_terms`): every arm capsule that ends nearer than `clear_of`
    to it gains at least `slack` times the travel of its point nearest the body, less
    `STATIC_TRAVEL` (so a capsule that does not move there, as a link turning about its near
    end, is clear; `slack` covers the perceived body's direction error). None without a
    finite arm or body."""
    arm = stacked_robot_terms(chain, *chains_ahead)
    if arm is None or body_terms is None:
        return None
    matrix = terms_matrix(arm, body_terms)
    rows = np.min(matrix, axis=1).reshape(-1, 5)
    now, ahead = rows[0], rows[1:]
    near = ahead < clear_of
    if not near.any():
        return True
    ends = [np.asarray(c, dtype=float)[_CAPSULE_ENDS] for c in (chain, *chains_ahead)]
    m = body_terms.sq.shape[1]
    for i in np.nonzero(near.any(axis=0))[0]:
        j = int(np.argmin(matrix[i]))  # the body segment nearest capsule i now
        a = body_terms.M[:3, j]
        s = _closest_parameter(ends[0][i], ends[0][i + 1], a, a + body_terms.M[:3, m + j])
        p0 = ends[0][i] + s * (ends[0][i + 1] - ends[0][i])
        for k, e in enumerate(ends[1:]):
            travel = _norm(e[i] + s * (e[i + 1] - e[i]) - p0)
            if near[k, i] and ahead[k, i] - now[i] < slack * travel - STATIC_TRAVEL:
                return False
    return True


_CAPSULE_ENDS = [0, 2, 4, 6, 8, 9]  # `robot_capsules`' segment ends in the chain


def _norm(v: np.ndarray) -> float:
    """`float(np.linalg.norm(v))` of a 1-D float array by numpy's own steps for it (the
    square root of `v.dot(v)`), without its dispatch: the same number."""
    return math.sqrt(float(v.dot(v)))


def _closest_parameter(a0, a1, b0, b1) -> float:
    """The parameter on segment a0-a1 of its point nearest segment b0-b1 (Ericson, Real-Time
    Collision Detection 5.1.9, as `attn_drake.geometry.segment_segment_distance`)."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a, e = max(float(d1 @ d1), 1e-12), max(float(d2 @ d2), 1e-12)
    b, c, f = float(d1 @ d2), float(d1 @ r), float(d2 @ r)
    s = min(1.0, max(0.0, (b * f - c * e) / max(a * e - b * b, 1e-12)))
    t = min(1.0, max(0.0, (b * s + f) / e))
    return min(1.0, max(0.0, (t * b - c) / a))


@dataclass(frozen=True)
class Separation:
    """The monitor's verdict for one cycle."""

    limit: float = 1.0  # the largest |α| allowed
    s_p: float = math.nan  # S_p of the deciding human at the allowed speed
    separation: float = math.nan  # their current separation
    human: str | None = None
    retreats: tuple[str, ...] = ()  # the people whose retreat test passed this cycle


def monitor(
    a: Assessment,
    v1: float,
    tool_velocity,
    rate: float,
    config: SafetyConfig,
    avoid: AvoidParams,
    reaction_s: dict[str, float],
    z_d: dict[str, float],
    retreat=None,
    past: dict | None = None,
    windows: dict[str, int] | None = None,
    period: float = DT,
    passes: dict[str, int] | None = None,
) -> Separation:
    """The speed limit over every human of the poster (module docstring). retreat(h,
    clear_of, slack): `retreat_clear` of the arm's path ahead from human h's perceived body
    (None if unknown), asked only where the clamp allows less than half the retreat cap.
    past, windows: per human, their earlier separations (oldest first) and averaging window
    (`averaged`; none: the current separation alone), `period` s apart; passes: per human,
    how many cycles in a row before this one their retreat test passed (the retreat moves
    the arm once it has passed on each of their last `window` perceived bodies)."""
    best, retreats = Separation(), []
    for h in a.humans:
        if h.c_dist_rp is None:
            continue
        d, _ = avoid_distance(a, h, avoid)
        d = 0.0 if d is None else d
        if in_final_approach(a, h, avoid):  # hand-over mode: speed caps instead of S_p (docstring)
            cap = config.handover_speed / v1 if v1 > config.handover_speed else 1.0
            alpha = min(cap, _hand_cap(a, h, tool_velocity, config))
            if best.human is None or alpha < best.limit:
                best = Separation(alpha, math.nan, d, h.name)
            continue
        t_r, z = reaction_s.get(h.name, 0.02), z_d.get(h.name, 0.0)
        # the retreat test judges the body perceived this cycle: its own error and reaction
        now = (d, t_r, config.intrusion + z + config.robot_uncertainty)
        window = (windows or {}).get(h.name, 1) if h.tracked else 1  # fail-safe: as they are
        if window > 1:
            d, z, t_r = averaged(d, (past or {}).get(h.name, ()), window, z, t_r, period)
        v_h = config.near_human_speed if d < config.near_distance else config.human_speed
        v_h = max(v_h, _fastest_hand(h))  # monitored, when faster than ISO 13855's (docstring)
        margin = config.intrusion + z + config.robot_uncertainty
        alpha, cap = _limit(h, (d, t_r, margin), now, v1, rate, v_h, config, retreat)
        if cap is not None:  # the retreat test passed this cycle
            retreats.append(h.name)
            if (passes or {}).get(h.name, 0) >= window - 1:
                alpha = cap
        if best.human is None or alpha < best.limit:
            v_r = alpha * v1
            t_s, s_s = stop_terms(alpha, v_r, rate, config.settle_ratio)
            s_p = protective_separation(v_h, t_r, t_s, v_r, s_s, 0.0, margin, 0.0)
            best = Separation(alpha, s_p, d, h.name)
    return replace(best, retreats=tuple(retreats))


def _limit(h, clamp, now, v1, rate, v_h, config: SafetyConfig, retreat):
    """(α, cap) for one person: α the ISO/TS 15066 clamp on `clamp` = (separation, T_r,
    margin), averaged; cap the retreat speed cap when the arm's path clearly retreats from
    the body perceived this cycle where the clamp is above 0 (outside the at-rest S_p), that
    body's own (separation, T_r, margin) being `now` (with the mean's smaller margin, a body
    perceived 5 cm nearer than the cycles around it passed the direction test while the arm
    approached the true one: campaign seed 5 episode 33), else None."""
    d, t_r, margin = clamp
    alpha = max_alpha(d, v1, rate, v_h, t_r, margin, config.settle_ratio)
    cap = 1.0 if v1 <= config.retreat_speed else config.retreat_speed / v1
    off = config.retreat_speed <= 0.0 or not h.tracked or retreat is None
    off = off or not _hands_calm(h, config.retreat_hand_speed)
    # alpha 0: inside the (averaged) at-rest S_p, where a lunge starting now arrives unseen
    if off or alpha <= 0.0 or alpha >= RETREAT_BELOW * cap:
        return alpha, None
    d, t_r, margin = now
    v_r = config.retreat_speed
    t_s, s_s = stop_terms(cap, v_r, rate, config.settle_ratio)
    clear_of = protective_separation(v_h, t_r, t_s, v_r, s_s, 0.0, margin, 0.0)
    slack = min(1.0, RETREAT_SLACK + margin / max(d, 1e-3))
    return alpha, cap if retreat(h, clear_of, slack) else None


def _fastest_hand(h) -> float:
    """The largest perceived hand speed of `h` (m/s), 0 when none has a speed."""
    return max((x.speed for x in h.hands if x.speed is not None), default=0.0)


def _hands_calm(h, speed: float) -> bool:
    """Whether every perceived hand of `h` moves at most `speed` (m/s); a hand without a
    position or a speed is not calm (unknown means dangerous)."""
    return all(x.speed is not None and x.speed <= speed for x in h.hands)


def _hand_cap(a: Assessment, h, tool_velocity, config: SafetyConfig) -> float:
    """The α cap that keeps the tool's speed toward the exempt handover hand ≤ the cap."""
    if a.handover is None or a.handover[0] != h.name or a.tool_position is None:
        return 1.0
    hand = h.hand(a.handover[1]) if h.tracked else None
    if hand is None or hand.position is None or hand.c_dist_rt > config.hand_cap_radius:
        return 1.0
    u = np.subtract(hand.position, a.tool_position)
    n = float(np.linalg.norm(u))
    v = np.asarray(tool_velocity, float)
    # either direction of the path (α < 0 runs it backwards): the larger approach speed
    toward = abs(float(v @ u) / n) if n > 0.0 else float(np.linalg.norm(v))
    return 1.0 if toward <= config.hand_speed_cap else config.hand_speed_cap / toward
