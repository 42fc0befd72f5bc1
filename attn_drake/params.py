"""Parameters of the attentional system and the executive (paper Table 1 and Section 3.1.1).

Pure dataclasses (no pydrake): a scenario's `attention:` (`attn_drake.diagrams.scenario`)
loads them; the defaults here are the paper's values and ours.

Values not given by the paper (our choices, documented here):
- gamma of GIVE/RECEIVE (1/max hand speed: 0.5, i.e. 2 m/s, ISO 13855's arm speed) and their
  d_max = 1.5 m: robot reach (0.79 m) + a human arm's reach (~0.7 m), the hand-tool distance
  within which a handover can happen. (PICK's 0.7 m would leave GIVE at periods 8-10 until
  the hand is within ~0.3 m of the tool, so it could never win a K_new,old = 3 conflict.)
- Table 1's gamma_tr = 0.33 is the 1/v_max velocity scale and delta_tr = -11.5 the offset (the
  text of Section 3.1.1 names gamma_tr twice); with beta_tr = 4.5 this maps the far workspace
  3..5 m onto periods 2..10.
- AVOID's protective stop on the minimal robot-human body distance sigma[2] (not in eq. 13;
  ISO/TS 15066 speed-and-separation monitoring): stop below 0.2 m, resume above 0.3 m. 0.2 m
  is about the separation the arm needs to come to rest from its slowed speed (alpha ~ 0.3 of
  the LWR's 0.475 rad/s near a human) plus a hand's approach in one sensing period; the
  0.1 m band keeps a hand hovering at the threshold from toggling stop and go.
- The executive's repeated-indication filter (3 cycles), the d_go at which an object counts as
  between the fingers (0.03 m, the Holder's grasp tolerance), the timeouts of the gripper
  and handover sub-steps, and the pause after a failed task (1 s).
"""

from dataclasses import dataclass, field


@dataclass
class SearchParams:
    period: int = 10  # p_sr, constant


@dataclass
class TrackParams:
    beta: float = 4.5  # per metre of pelvis distance
    gamma: float = 0.33  # 1/v_max, per m/s
    delta: float = -11.5  # offset


@dataclass
class AvoidParams:
    beta: float = 2.01  # per metre of pelvis distance sigma[1]
    gamma: float = 1.08  # per metre of minimal body distance sigma[2]
    delta: float = 0.33  # 1/v_max, per m/s of pelvis speed
    lam: float = 1.67  # offset (lambda_av)
    pelvis_stop_distance: float = 0.1  # eq. (13): stop when sigma[1] (pelvis) < this
    stop_distance: float = 0.2  # ours (ISO/TS 15066): stop when sigma[2] (body) < this ...
    resume_distance: float = 0.3  # ... and resume only once sigma[2] > this
    closing_speed: float = 0.05  # ours, m/s: a body distance shrinking faster is "closing"
    contact_distance: float = 0.05  # ours, m: below this body distance always stop
    handover_radius: float = 0.5  # ours: the exempt hand counts as in final approach within this
    grab_speed: float = 0.5  # ours: the exempt hand moving at the tool faster than this stops it
    yield_speed: float = 0.15  # ours, m/s: ... and faster than this within yield_radius:
    yield_radius: float = 0.15  # ours, m: the arm holds still while the hand comes to it


@dataclass
class ReachParams:
    """PICK and PLACE (eq. 14): the distance mapped onto [p_min, p_max]."""

    d_max: float = 0.7
    d_release: float = 3.0  # PICK released when d_go <= this


@dataclass
class HandoverParams:
    """GIVE and RECEIVE (eqs. 16-17)."""

    beta: float = 0.8  # weight of the distance term f^1
    gamma: float = 0.5  # 1/max hand speed, per m/s
    d_max: float = 1.5


@dataclass
class ExecutiveParams:
    k_new_old: int = 3  # switch only when p_old - p_new > k_new_old
    repeat_activations: int = 3  # a start / switch indication must stand this many activations
    d_go_held: float = 0.03  # "between the fingers": RECEIVE closes (<= Holder grasp_tolerance)
    grasp_timeout_s: float = 2.0  # close -> held_by == "robot"
    open_time_s: float = 0.5  # time given to the gripper to open
    handover_timeout_s: float = 10.0  # GIVE: human takes; RECEIVE: object between fingers
    retry_delay_s: float = 1.0  # IDLE pause after a failed task
    lift_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.15])
    # after a handover: (back, left, up) metres away from the hand, back = toward the robot
    retreat_offset: list[float] = field(default_factory=lambda: [0.2, 0.0, 0.05])
    fresh_offer_s: float = 0.5  # a spent handover hand counts again after this long withdrawn
    stall_timeout_s: float = 20.0  # a task without progress this long is given up
    release_grace_s: float = 0.3  # the dominant may be unreleased this long in a first sub-step
    progress_tau_s: float = 0.5  # progress: tau advanced this much (s of trajectory)
    max_plan_failures: int = 3  # a task whose plans failed this many times in a row is given up
    give_up_retry_s: float = 10.0  # after a give-up no task starts again before this long


@dataclass
class AttentionParams:
    dt: float = 0.01  # control cycle, seconds
    p_min: int = 1
    p_max: int = 10
    proximity: list[float] = field(default_factory=lambda: [0.1, 1.0])  # metres, pelvis
    interaction: list[float] = field(default_factory=lambda: [1.0, 3.0])
    far: list[float] = field(default_factory=lambda: [3.0, 5.0])
    v_max: float = 3.0  # human pelvis, m/s
    robot_max_speed: float = 2.0  # end effector, m/s
    k_visibility: float = 0.5
    k_reachability: float = 0.5
    place_target: str = "basket"
    search: SearchParams = field(default_factory=SearchParams)
    track: TrackParams = field(default_factory=TrackParams)
    avoid: AvoidParams = field(default_factory=AvoidParams)
    pick: ReachParams = field(default_factory=ReachParams)
    place: ReachParams = field(default_factory=ReachParams)
    give: HandoverParams = field(default_factory=HandoverParams)
    receive: HandoverParams = field(default_factory=lambda: HandoverParams(beta=0.75))
    executive: ExecutiveParams = field(default_factory=ExecutiveParams)

    def validate(self) -> "AttentionParams":
        """Raise ValueError naming the first bad field; return self when all is well."""
        _check(self.dt > 0, "dt", self.dt, "must be > 0")
        _check(1 <= self.p_min, "p_min", self.p_min, "must be >= 1")
        _check(self.p_min <= self.p_max, "p_min", self.p_min, f"exceeds p_max = {self.p_max}")
        _check(
            self.p_min <= self.search.period <= self.p_max,
            "search.period",
            self.search.period,
            f"must lie in [p_min, p_max] = [{self.p_min}, {self.p_max}]",
        )
        for name in ("proximity", "interaction", "far"):
            lo_hi = getattr(self, name)
            ok = len(lo_hi) == 2 and 0 <= lo_hi[0] < lo_hi[1]
            _check(ok, name, lo_hi, "must be [low, high] with 0 <= low < high")
        for name in ("v_max", "robot_max_speed"):
            _check(getattr(self, name) > 0, name, getattr(self, name), "must be > 0")
        for name in ("k_visibility", "k_reachability"):
            value = getattr(self, name)
            _check(0.0 <= value <= 1.0, name, value, "must lie in [0, 1]")
        gains = {
            "track.beta": self.track.beta,
            "track.gamma": self.track.gamma,
            "avoid.beta": self.avoid.beta,
            "avoid.gamma": self.avoid.gamma,
            "avoid.delta": self.avoid.delta,
            "avoid.pelvis_stop_distance": self.avoid.pelvis_stop_distance,
            "avoid.stop_distance": self.avoid.stop_distance,
            "give.gamma": self.give.gamma,
            "receive.gamma": self.receive.gamma,
            "avoid.handover_radius": self.avoid.handover_radius,
            "avoid.closing_speed": self.avoid.closing_speed,
            "avoid.contact_distance": self.avoid.contact_distance,
            "avoid.grab_speed": self.avoid.grab_speed,
            "avoid.yield_speed": self.avoid.yield_speed,
            "avoid.yield_radius": self.avoid.yield_radius,
            "pick.d_release": self.pick.d_release,
            "place.d_release": self.place.d_release,
            "executive.k_new_old": self.executive.k_new_old,
            "executive.d_go_held": self.executive.d_go_held,
            "executive.grasp_timeout_s": self.executive.grasp_timeout_s,
            "executive.open_time_s": self.executive.open_time_s,
            "executive.handover_timeout_s": self.executive.handover_timeout_s,
            "executive.retry_delay_s": self.executive.retry_delay_s,
            "executive.fresh_offer_s": self.executive.fresh_offer_s,
            "executive.give_up_retry_s": self.executive.give_up_retry_s,
            "executive.progress_tau_s": self.executive.progress_tau_s,
            "executive.release_grace_s": self.executive.release_grace_s,
        }
        for name, value in gains.items():
            _check(value >= 0, name, value, "must be >= 0")
        for name in ("pick", "place", "give", "receive"):
            d_max = getattr(self, name).d_max
            _check(d_max > 0, f"{name}.d_max", d_max, "must be > 0")
        for name in ("give", "receive"):
            beta = getattr(self, name).beta
            _check(0.0 <= beta <= 1.0, f"{name}.beta", beta, "must lie in [0, 1]")
        resume = self.avoid.resume_distance
        _check(
            resume > self.avoid.stop_distance,
            "avoid.resume_distance",
            resume,
            f"must exceed avoid.stop_distance = {self.avoid.stop_distance} (hysteresis)",
        )
        repeat = self.executive.repeat_activations
        _check(repeat >= 1, "executive.repeat_activations", repeat, "must be >= 1")
        stall = self.executive.stall_timeout_s
        _check(stall > 0, "executive.stall_timeout_s", stall, "must be > 0")
        failures = self.executive.max_plan_failures
        _check(failures >= 1, "executive.max_plan_failures", failures, "must be >= 1")
        for name in ("lift_offset", "retreat_offset"):
            offset = getattr(self.executive, name)
            _check(len(offset) == 3, f"executive.{name}", offset, "must have 3 elements")
        return self


def _check(ok: bool, name: str, value, why: str):
    if not ok:
        raise ValueError(f"AttentionParams.{name} = {value!r} {why}")
