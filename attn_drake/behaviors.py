"""The seven attentional behaviours (paper Section 2.2.2, eqs. 11-18) and their cycle update.

Each behaviour has a perceptual schema `sense(assessment) -> (sigma, target) | None`, a
monitoring function `monitor(sigma, last_sigma, elapsed_s)` (f_b), a releaser and an alpha
(the speed modulation it suggests). `step(behavior, clock, status, assessment)` runs one
control cycle (Algorithm 1) and returns the new `BehaviorStatus`, which is also the state.

Readings of the paper (decisions):
- Eqs. (11), (12) are additive: f_tr = beta d + gamma v + delta, f_av = beta d_p + gamma d_hr
  + delta v + lambda, where v = (sigma - sigma') / elapsed_s in m/s, sigma' the previous
  activation's value for the *same* target (0 velocity after a target change or at start).
- Unknown inputs (None) switch the releaser off; a behaviour that senses nothing has the
  relaxed level p_max and alpha 1. AVOID treats an unknown minimal distance as 0 and an unknown
  visibility as "not visible" (both on the safe side).
- alpha is computed from the attention level phi(f_b), which is the period under the
  attentional clock; under a `FixedPeriod` clock alpha and the level keep their meaning.
- Releasers: SEARCH always; TRACK a tracked human in the far workspace (3, 5] m (the nearest);
  AVOID a human with pelvis distance <= 3 m (the one with the smallest beta d_p + gamma d_hr);
  PICK robot holds nothing and a free, not-placed object with d_go <= 3 m and c_reach_ro < K_r
  (the nearest); PLACE robot holds an object and d_gt is known; GIVE a human in the
  interaction space (1, 3] with a hand that offers, holds nothing and has c_reach_ht < K_r
  (the hand of minimal c_reach_ht), visible (c_visib_hr < K_v), and the robot holds an object or
  a pickable object exists; RECEIVE a human with pelvis distance <= 3 m, a hand that offers an
  object with c_reach_ht < K_r, visible.
- GIVE/RECEIVE need visibility to be released, but once released for a target they stay
  released while it looks away, so eq. (18)'s alpha = -1 (move backwards) can act. Whether a
  hand offers (held out, facing, and to start still and looking) is the one offer model
  (`attn_drake.offer`), read from the assessment.
- AVOID's eq. (13) stop uses sigma[1] < 0.1 m as printed (pelvis distance) or not visible.
  Our addition (ISO/TS 15066 speed-and-separation monitoring: a protective stop when the
  separation falls below the protective distance): alpha_avoid = 0 also while
  sigma[2] = c_dist(h, r), the minimal robot-human body distance over *every* body part, is
  below `avoid.stop_distance` and *closing* (shrinking faster than `avoid.closing_speed`
  since the last activation: someone reaches into the arm, or the arm moves into someone;
  with hysteresis, within `avoid.resume_distance` once stopped), and always below
  `avoid.contact_distance`. A person standing still near an arm that moves along them or
  away is not a stop for AVOID: the separation monitor (`attn_drake.ssm`) bounds the speed
  there and stops the arm before its protective separation is crossed. Without the closing
  test a hand held out near the table froze every task (16 cm from the arm at home in
  `pick_give`). A stop for an unseen robot or a near pelvis ends as soon as its cause does.
- The narrow handover exemption (DESIGN.md, safety model): the only pair AVOID's distance stop
  does not see is the target hand of the handover task now executing (`Assessment.handover`)
  against the arm's wrist and gripper, and only in its final approach (that hand within
  `avoid.handover_radius` of the tool): sigma[2] is then `c_dist_hr_exempt` (the rest of the
  body to the whole arm, and that hand's sphere and the last of its forearm to the arm before
  the wrist). The rest of the forearm, the other hand, head and torso, and the hand against
  the arm's upper links keep the contact stop (`avoid.contact_distance`),
  but not the closing stop: in the final approach the arm closes on the person by design, the
  separation monitor caps every arm point at the hand-over speed, and with tracker noise the
  closing test (a difference of noisy distances) stopped the arm on every other activation, a
  crawl of 50 s to take a bottle at 1.3 cm noise (campaign seed 11, episode 5). That hand moving
  toward the tool faster than `avoid.grab_speed` stops the arm (sigma[3], sigma[4] flags the final
  approach), and within `avoid.yield_radius` (0.15 m) of it faster than `avoid.yield_speed` (0.15
  m/s): the arm holds still while the hand comes to it, as a person's final reach for the object
  takes the handover over (with a good tracker the arm is then at rest when they touch). So does
  that hand moving faster than `avoid.yield_speed` at any part of the arm within
  `avoid.yield_radius` of it (`c_dist_hand_arm`, `hand_arm_approach`): a hand that turns from the
  gripper to the forearm (campaign seed 5 episode 445, a lunge at 0.5-1.2 m/s onto the forearm
  7 cm from the gripper, its approach to the tool below `grab_speed`). Any other
  held-out hand is an obstacle like the rest of the body. (The tool's speed toward the exempt hand
  is capped by the separation monitor, `attn_drake.ssm`.)
- Fail-safe perception: AVOID senses every human in the poster with a known pelvis distance,
  the lost ones included (their distances shrink since last seen and their visibility is
  unknown, i.e. "not visible": a lost human within 3 m stops the arm). The other behaviours
  sense tracked humans only.
"""

from __future__ import annotations

from dataclasses import dataclass

from attn_drake.assessment import Assessment, HumanAssessment
from attn_drake.clock import Clock, ClockState, advance, phi, rho
from attn_drake.immutable import Immutable
from attn_drake.params import AttentionParams

SEARCH, TRACK, AVOID = "search", "track", "avoid"
PICK_B, PLACE_B, GIVE_B, RECEIVE_B = "pick", "place", "give", "receive"
BEHAVIORS = (SEARCH, TRACK, AVOID, PICK_B, PLACE_B, GIVE_B, RECEIVE_B)


@dataclass(frozen=True)
class Target(Immutable):
    human: str | None = None
    hand: str | None = None
    object: str | None = None
    place: str | None = None


@dataclass(frozen=True)
class BehaviorStatus(Immutable):
    """One behaviour at one cycle; sigma and target are those of the last activation."""

    name: str
    period: int = 1
    activated: bool = False
    released: bool = False
    alpha: float = 1.0
    target: Target | None = None
    sigma: tuple[float | None, ...] = ()
    level: int = 10  # phi(f_b) at the last activation
    clock: ClockState = ClockState()


def step(behavior, clock: Clock, status: BehaviorStatus, a: Assessment) -> BehaviorStatus:
    """One control cycle of one behaviour (Algorithm 1)."""
    c = status.clock
    if not rho(c.t + 1, c.t_last, c.period):  # fast path: the clock only ticks
        return BehaviorStatus(
            status.name,
            c.period,
            False,
            status.released,
            status.alpha,
            status.target,
            status.sigma,
            status.level,
            ClockState(c.t + 1, c.t_last, c.period),
        )
    out = {}

    def level_of(elapsed_s: float) -> int:
        sensed = behavior.sense(a)
        if sensed is None:
            out.update(sigma=(), target=None, released=False, alpha=1.0)
            return behavior.p_max
        sigma, target = sensed
        same = status.target == target
        last = status.sigma if same and status.sigma else None
        level = phi(behavior.monitor(sigma, last, elapsed_s), behavior.p_min, behavior.p_max)
        released = behavior.releaser(a, sigma, target, same and status.released)
        stopped = status.released and status.alpha == 0.0
        alpha = behavior.alpha(sigma, level, stopped, last, elapsed_s) if released else 1.0
        out.update(sigma=sigma, target=target, released=released, alpha=alpha)
        return level

    state, level = advance(clock, c, level_of)
    return BehaviorStatus(
        status.name,
        state.period,
        True,
        out["released"],
        out["alpha"],
        out["target"],
        out["sigma"],
        level,
        state,
    )


class _Behavior:
    name = ""

    def __init__(self, params: AttentionParams):
        self.params = params
        self.p_min, self.p_max = params.p_min, params.p_max

    def initial_status(self) -> BehaviorStatus:
        return BehaviorStatus(self.name, level=self.p_max)

    def releaser(self, a, sigma, target, was_released) -> bool:
        """SEARCH and TRACK: released whenever the schema senses a target."""
        return True

    def alpha(self, sigma, level, stopped=False, last=None, elapsed_s=0.0) -> float:
        """SEARCH and TRACK do not modulate the arm speed (`stopped`: the last alpha was 0;
        `last`, `elapsed_s`: the previous activation's sigma for this target and the time
        since it)."""
        return 1.0

    def _scale(self, d: float | None, d_max: float) -> float:
        """Eq. (14): a distance mapped linearly onto [p_min, p_max] (unknown: p_max)."""
        if d is None:
            return self.p_max
        return (self.p_max - self.p_min) * d / d_max + self.p_min


def _velocity(sigma, last, elapsed_s) -> float:
    if last is None or sigma[0] is None or last[0] is None:
        return 0.0
    return (sigma[0] - last[0]) / elapsed_s


def _tracked(a: Assessment):
    return (h for h in a.humans if h.tracked and h.c_dist_rp is not None)


def _present(a: Assessment):
    """Tracked humans and lost ones (fail-safe distances): everyone AVOID must respect."""
    return (h for h in a.humans if h.c_dist_rp is not None)


class Search(_Behavior):
    """Always released, constant period p_sr; senses the nearest human's pelvis distance."""

    name = SEARCH

    def sense(self, a):
        human = min(_tracked(a), key=lambda h: h.c_dist_rp, default=None)
        if human is None:
            return (None,), Target()
        return (human.c_dist_rp,), Target(human=human.name)

    def monitor(self, sigma, last, elapsed_s):
        return self.params.search.period


class Track(_Behavior):
    """Eq. (11), additive: the far workspace 3..5 m maps onto periods 2..10."""

    name = TRACK

    def sense(self, a):
        lo, hi = self.params.far
        far = [h for h in _tracked(a) if lo < h.c_dist_rp <= hi]
        if not far:
            return None
        human = min(far, key=lambda h: h.c_dist_rp)
        return (human.c_dist_rp,), Target(human=human.name)

    def monitor(self, sigma, last, elapsed_s):
        p = self.params.track
        return p.beta * sigma[0] + p.gamma * _velocity(sigma, last, elapsed_s) + p.delta


def in_final_approach(a: Assessment, h: HumanAssessment, p) -> bool:
    """Whether `h` is the target of the executing handover with that hand within
    `p.handover_radius` of the tool (the narrow exemption applies). `p`: `AvoidParams`."""
    if not h.tracked or a.handover is None or a.handover[0] != h.name:
        return False
    hand = h.hand(a.handover[1])
    if hand is None or hand.c_dist_rt is None or h.c_dist_hr_exempt is None:
        return False
    return hand.c_dist_rt <= p.handover_radius


def avoid_distance(a: Assessment, h: HumanAssessment, p) -> tuple[float | None, bool]:
    """(sigma[2], grabbing) of human `h` for AVOID (and the separation monitor): the body
    distance, without the exempt pair (the target hand's envelope and the arm's wrist and
    gripper) of the executing handover in its final approach (that hand within
    `p.handover_radius` of the tool), and whether that hand moves at the tool faster than
    `p.grab_speed` (`p.yield_speed` within `p.yield_radius`), or at any part of the arm
    faster than `p.yield_speed` within `p.yield_radius` of it (module docstring).
    `p`: `AvoidParams`."""
    if not in_final_approach(a, h, p):
        return h.c_dist_hr, False
    hand = h.hand(a.handover[1])
    approach = hand.approach_speed
    limit = p.yield_speed if hand.c_dist_rt <= p.yield_radius else p.grab_speed
    grab = approach is not None and approach > limit
    near = h.c_dist_hand_arm is not None and h.c_dist_hand_arm <= p.yield_radius
    onto_arm = near and h.hand_arm_approach is not None and h.hand_arm_approach > p.yield_speed
    return h.c_dist_hr_exempt, grab or onto_arm


class Avoid(_Behavior):
    """Eqs. (12), (13): the most dangerous human within 3 m slows or stops the arm.

    sigma = (c_dist_rp, c_dist_hr (exempt hand left out in a handover's final approach),
    c_visib_hr, 1.0 if the exempt hand moves at the tool faster than `grab_speed` (or
    `yield_speed` near it) else 0.0, 1.0 in a handover's final approach else 0.0).
    """

    name = AVOID

    def _sigma(self, a: Assessment, h: HumanAssessment) -> tuple:
        d_hr, grab = avoid_distance(a, h, self.params.avoid)
        final = in_final_approach(a, h, self.params.avoid)
        return (h.c_dist_rp, d_hr, h.c_visib_hr, 1.0 if grab else 0.0, 1.0 if final else 0.0)

    def sense(self, a):
        near = [h for h in _present(a) if h.c_dist_rp <= self.params.interaction[1]]
        if not near:
            return None
        p = self.params.avoid
        best = None
        for h in near:
            sigma = self._sigma(a, h)
            d_hr = sigma[1] or 0.0
            stopping = sigma[0] < p.pelvis_stop_distance or d_hr < p.resume_distance or sigma[3]
            key = (0, d_hr) if stopping else (1, p.beta * sigma[0] + p.gamma * d_hr)
            if best is None or key < best[0]:
                best = (key, sigma, h.name)
        return best[1], Target(human=best[2])

    def monitor(self, sigma, last, elapsed_s):
        p = self.params.avoid
        d_hr = sigma[1] or 0.0
        v = _velocity(sigma, last, elapsed_s)
        return p.beta * sigma[0] + p.gamma * d_hr + p.delta * v + p.lam

    def blind_only(self, sigma) -> bool:
        """The arm is stopped only because the human looks away (visibility known and above
        K_visibility): no pelvis within `pelvis_stop_distance`, no body within
        `contact_distance`, no grabbing hand (the executive then lets a handover back off
        along its path, away from the person; the separation monitor still bounds that
        motion). A lost human's unknown visibility is a full stop."""
        if len(sigma) < 4 or sigma[0] is None or sigma[2] is None:  # unknown: a full stop
            return False
        p = self.params.avoid
        visible = sigma[2] < self.params.k_visibility
        body = (sigma[1] or 0.0) < p.contact_distance or bool(sigma[3])
        return not visible and sigma[0] >= p.pelvis_stop_distance and not body

    def alpha(self, sigma, level, stopped=False, last=None, elapsed_s=0.0):
        p = self.params.avoid
        visible = sigma[2] is not None and sigma[2] < self.params.k_visibility
        d_hr = sigma[1] or 0.0
        limit = p.resume_distance if stopped else p.stop_distance
        # in a handover's final approach the arm closes on the person by design: the
        # contact stop, the grab/yield stop and the monitor's hand-over caps apply instead
        final = len(sigma) > 4 and sigma[4] == 1.0
        closing = d_hr < limit and not final and self._closing(sigma, last, elapsed_s)
        contact = d_hr < p.contact_distance
        if sigma[0] < p.pelvis_stop_distance or not visible or closing or contact or sigma[3]:
            return 0.0
        return level / self.p_max

    def _closing(self, sigma, last, elapsed_s) -> bool:
        """The body distance shrinks faster than `closing_speed` since the last activation
        (someone moves into the arm, or the arm into someone); unknown: closing."""
        if last is None or elapsed_s <= 0.0:
            return True  # a first sighting within the limit: stop, then judge the motion
        if sigma[1] is None or last[1] is None:
            return True
        return (last[1] - sigma[1]) / elapsed_s > self.params.avoid.closing_speed


def pickable(a: Assessment, params: AttentionParams):
    """The nearest free, not-placed object within d_release whose reach cost is below K."""
    candidates = [
        o
        for o in a.objects
        if o.held_by is None
        and not o.placed
        and o.d_go is not None
        and o.d_go <= params.pick.d_release
        and o.c_reach_ro is not None
        and o.c_reach_ro < params.k_reachability
    ]
    return min(candidates, key=lambda o: o.d_go, default=None)


class Pick(_Behavior):
    """Eqs. (14), (15)."""

    name = PICK_B

    def sense(self, a):
        obj = pickable(a, self.params)
        if obj is None:
            return None
        return (obj.d_go, obj.c_reach_ro), Target(object=obj.name)

    def monitor(self, sigma, last, elapsed_s):
        return self._scale(sigma[0], self.params.pick.d_max)

    def releaser(self, a, sigma, target, was_released):
        return a.holding is None

    def alpha(self, sigma, level, stopped=False, last=None, elapsed_s=0.0):
        return level / self.p_max


class Place(_Behavior):
    """Eq. (14) on d_gt, eq. (15)."""

    name = PLACE_B

    def sense(self, a):
        if a.d_gt is None:
            return None
        target = Target(object=a.holding, place=self.params.place_target)
        return (a.d_gt, a.c_reach_rt), target

    def monitor(self, sigma, last, elapsed_s):
        return self._scale(sigma[0], self.params.place.d_max)

    def releaser(self, a, sigma, target, was_released):
        return a.holding is not None

    def alpha(self, sigma, level, stopped=False, last=None, elapsed_s=0.0):
        return level / self.p_max


class _Handover(_Behavior):
    """Eqs. (16)-(18) with sigma = (c_dist_rp, c_visib_hr, c_dist_rt, c_reach_ht, d_go).

    Subclasses say which humans and hands qualify (`_human_ok`, `_hand_ok`) and which object
    is exchanged (`_object`).
    """

    def _hp(self):
        return getattr(self.params, self.name)

    def sense(self, a):
        best = None
        for h in _tracked(a):
            if not self._human_ok(h):
                continue
            for hand in h.hands:
                if hand.c_reach_ht is None or hand.c_reach_ht >= self.params.k_reachability:
                    continue
                if self._hand_ok(hand) and (best is None or hand.c_reach_ht < best[1].c_reach_ht):
                    best = (h, hand)
        if best is None:
            return None
        h, hand = best
        name = self._object(a, hand)
        obj = a.object(name) if name is not None else None
        sigma = (h.c_dist_rp, h.c_visib_hr, hand.c_dist_rt, hand.c_reach_ht, obj and obj.d_go)
        return sigma, Target(human=h.name, hand=hand.name, object=name)

    def monitor(self, sigma, last, elapsed_s):
        p = self._hp()
        f1 = self._scale(sigma[2], p.d_max)
        v = 0.0
        if last is not None and sigma[2] is not None and last[2] is not None:
            v = p.gamma * abs(sigma[2] - last[2]) / elapsed_s
        f2 = (self.p_max - self.p_min) * (1.0 - v) + self.p_min if v <= 1.0 else self.p_min
        return p.beta * f1 + (1.0 - p.beta) * f2

    def _visible(self, sigma) -> bool:
        return sigma[1] is not None and sigma[1] < self.params.k_visibility

    def _engage(self, a, sigma, target) -> bool:
        """First release: the human sees the robot (the offer model already asked for a
        still hand and a look at the arm when the offer started)."""
        return self._visible(sigma)

    def alpha(self, sigma, level, stopped=False, last=None, elapsed_s=0.0):
        return level / self.p_max if self._visible(sigma) else -1.0


class Give(_Handover):
    name = GIVE_B

    def _human_ok(self, h):
        lo, hi = self.params.interaction
        return lo < h.c_dist_rp <= hi

    def _hand_ok(self, hand):
        return hand.offering and hand.holding is None

    def _object(self, a, hand):
        return a.holding

    def releaser(self, a, sigma, target, was_released):
        has_object = a.holding is not None or pickable(a, self.params) is not None
        return has_object and (was_released or self._engage(a, sigma, target))


class Receive(_Handover):
    name = RECEIVE_B

    def _human_ok(self, h):
        return h.c_dist_rp <= self.params.interaction[1]

    def _hand_ok(self, hand):
        return hand.offering and hand.holding is not None

    def _object(self, a, hand):
        return hand.holding

    def releaser(self, a, sigma, target, was_released):
        return was_released or self._engage(a, sigma, target)


_CLASSES = {c.name: c for c in (Search, Track, Avoid, Pick, Place, Give, Receive)}


def make_behavior(name: str, params: AttentionParams):
    """The behaviour called `name` (one of BEHAVIORS)."""
    if name not in _CLASSES:
        raise ValueError(f"unknown behaviour {name!r}; expected one of {BEHAVIORS}")
    return _CLASSES[name](params)
