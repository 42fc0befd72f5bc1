"""The executive (paper Section 2.2.3, Algorithm 2, scenario rules of Section 3.2.2).

`Executive.step(state, statuses, assessment, plan_result, progress, t)` is pure: it takes the
behaviours' statuses, the assessment, the planner's latest `PlanResult` and the controller's
progress (tau, duration, alpha_s, done) and returns the new immutable `ExecutiveState` and the
outputs (plan request, alpha, grip).

Decisions (our readings):
- Rules (3.2.2) give the *indicated* task and the behaviour that indicates it: RECEIVE released
  -> PLACE if the robot holds an object, else RECEIVE; GIVE released -> GIVE if holding, else
  PICK (pick one to give) if PICK is released; PLACE released -> PLACE; PICK released -> PICK;
  otherwise none (IDLE, where SEARCH keeps scanning).
- The paper's "repeated indication" filter counts *activations*: from IDLE the indicated task
  starts once the indicating behaviour was activated `repeat_activations` times with the
  indication standing on every cycle between (a status persists between activations, so
  counting 10 ms cycles let one activation pass the filter on its own). During a task's first
  sub-step (approach / reach) the task is interruptible: it is aborted if its dominant
  behaviour is no longer released, and switched to the indicated task only when
  level(old dominant) - level(indicating behaviour) > K_new_old over `repeat_activations`
  activations of the indicating behaviour (levels are phi(f_b), the attentional periods).
  After the first sub-step the robot is committed (grasping, handing over) and the task runs
  to its end or failure.
- A dominant behaviour whose release drops during the first sub-step aborts the task only
  after `release_grace_s` without it (ours): tracker noise flickers a releaser (an offered
  hand's reach cost, its held-out test) for a cycle or two, and every flicker aborted and
  restarted a handover (a campaign RECEIVE restarted 30 times in 60 s); the arm holds
  (alpha_task 0) meanwhile.
- Re-targeting (the paper: "the executive system always enables the target suggested by the
  dominant behavior"): during the first sub-step, a target (human, hand, object, place) the
  rules now suggest for the running task replaces the task's once it stood over
  `repeat_activations` activations, as a task switch would; the sub-step is planned again
  toward it (a new request from the arm's state; the phase record goes on, and so does the
  stall timer: targets flickering between two hands cannot hold the arm forever). After the
  first sub-step the target is fixed: the robot is committed to that hand or object.
- alpha = min(alpha_avoid, alpha_task) (alpha of a behaviour that is not released: 1); AVOID's
  protective stop alpha_avoid = 0 (pelvis within 0.1 m, body too near) wins over everything,
  also over GIVE's / RECEIVE's -1. When AVOID stops only because the human does not see the
  robot (eq. 13's visibility clause) the min holds as printed: eq. (18)'s -1 is the
  handover's own answer to that same cause (the arm backs off along its path, away from the
  human), so a look-away during a handover backs off instead of freezing. alpha = 0 in IDLE
  (an aborted task's trajectory must not run on) and while the gripper opens or closes (the
  arm holds still). alpha = 0 while a motion
  sub-step waits for its plan, which stops the previous motion on a task switch.
- A motion sub-step is done when the plan of the current request is READY and a later cycle
  reports `done`: TimeScaling loads the plan in the cycle the executive first sees it READY,
  so from the next cycle on its progress is the new trajectory's (the READY cycle's own
  progress, possibly a stale `done`, is ignored). The progress duration may exceed the plan's
  (TimeScaling stretches a trajectory that would break the jerk bound) but is never shorter,
  which rejects a stale `done` of a shorter trajectory. FAILED ends the task with the reason.
- The handover waits (GIVE: the human takes; RECEIVE: the object comes between the fingers)
  fail at once with "human withdrew" when the human is lost or stops offering that hand.
- After a successful handover the arm retracts `retreat_offset` (back toward the robot, up)
  from the hand, not home (ours): at the hand GIVE / RECEIVE's eq.-18 alpha is about 0.3, so
  a return home (a wrist flip of ~1.9 rad at the Jido bounds) took 20 s of the phase, and
  RECEIVE's PLACE then planned from home back past the same spot.
  A failed wait does not end the task at the hand: the arm first retracts home (GIVE keeps
  the object closed in the gripper, RECEIVE carries nothing) and the task then ends failed
  with the wait's reason. Left at the transfer point, next to the hand, every later plan
  would start inside the planner's human clearance.
- After a failure the executive stays IDLE for `retry_delay_s` before it starts a task again
  (a planner that keeps failing would otherwise be asked again every few cycles).
- After its reach, RECEIVE closes when the object is "between the fingers": d_go within
  `d_go_held` of the reach plan's grasp offset (`grasp_offset_m` in its info, the
  tool-to-centre distance of the chosen grasp). With d_go ≤ `d_go_held` alone, a grasp the
  planner had to place 6 cm up the bottle (the hand, as tracked with 1 cm noise, blocked the
  central ones) was never closed. During the reach (below) the strict d_go ≤ `d_go_held`
  holds: the tool is still on its way to the grasp.
- A handover can complete before its reach does: when, during GIVE's reach, the target
  human already holds the object, the task goes straight to "open" (the gripper lets go, the
  arm holds); when, during RECEIVE's reach, the object is already between the fingers, it
  goes straight to "close". Without this the reach would run on into the hand, and GIVE's
  releaser (the robot holds an object) would abort the task as a failure.
- A fresh offer (ours; the paper is silent): after a successful GIVE or RECEIVE the hand it
  exchanged with is "spent": GIVE and RECEIVE ignore it until it has not offered (or its
  human has not been tracked) for `fresh_offer_s` (a tracker's noise flickers the offering
  flag for a cycle or two). A hand still held out after handing the robot a bottle is not a
  request to have it back, nor is the hand that just took the cube an offer to return it;
  without this the robot started GIVE back toward the giver's lingering hand.
- Give-up and recovery (ours; DESIGN.md: nothing waits forever). A task whose progress
  (its sub-step changing, or the trajectory's tau advancing `progress_tau_s`, an advance
  dated from when tau was last marked, so an arm creeping at the separation monitor's
  boundary, 0.5 s of tau in 7 s at under 1 cm/s, does not restart the timer at the end of
  each creep: campaign seed 5 episode 344; so a trajectory advancing slower than
  2 x progress_tau_s per stall_timeout_s, alpha_s 0.05 with the defaults, is given up)
  stalls for `stall_timeout_s`
  ends failed with the reason that held the arm for most of the stall's cycles ("blocked by
  <human>" when AVOID or the visibility clause stopped it, the human the last such stop
  named, "(lost)" or "(unseen)" added when only the fail-safe distances knew them; "held
  by the separation monitor" when alpha > 0 but the time scaling's alpha_s was held at 0,
  or below the slowest that progresses (2 x progress_tau_s / stall_timeout_s, 0.05) while
  the executive asked more (the monitor's clamp near a person, each noisy stop followed by
  the comfort-rate ramp, campaign seed 5 episode 126: alpha 0.2, alpha_s 0.001-0.006);
  else "no progress": a noisy limit that lifts now and then no longer turns a monitor hold
  into "no progress"), and so does a task whose plans failed `max_plan_failures`
  times in a row ("no path"). The executive then runs the FALLBACK task: the arm goes home
  (its holding pose near the body) carrying what it holds, and waits there; no other task
  starts for `give_up_retry_s`, after which the 3.2.2 rules try again. The fallback is
  itself bounded by the stall timeout. A task whose last step stalls, the move away after
  its goal action (PICK's lift, PLACE's retreat, GIVE's and RECEIVE's retract), ends
  successful when its success check passes, "done (the retreat given up: <reason>)":
  the box is in the basket whether or not the arm got away from it; the fallback runs.
  Likewise a plan of that last step that fails, "done (the lift not planned: <reason>)":
  the goal is met and the next task plans from where the arm is (campaign seed 5 episodes
  20 and 23, ideal trackers: a hand over the grasped box left the lift no IK; the box was
  then placed, yet the story read as failed).
- Online replanning (issue 13): a motion's plan FAILED with a "replan: " reason (the
  planner saw a person move into the rest of the path, `attn_drake.planning.replan`) asks
  for the same sub-step again, a new request planned from the arm's current state; it is
  not a plan failure, and the stall timer runs on, so replans that never get the arm
  moving still end in the give-up.
- Success checks at the end: PICK and RECEIVE hold the object, PLACE finds it `placed`.
- Outside a task the gripper is closed exactly when the robot holds an object.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from attn_drake.assessment import Assessment
from attn_drake.behaviors import (
    AVOID,
    PICK_B,
    PLACE_B,
    RECEIVE_B,
    Avoid,
    BehaviorStatus,
    Target,
)
from attn_drake.behaviors import GIVE_B as GIVE_BEHAVIOR
from attn_drake.holding import ROBOT
from attn_drake.immutable import Immutable
from attn_drake.params import AttentionParams
from attn_drake.planning.replan import is_replan
from attn_drake.tasks import (
    FAILED,
    FALLBACK,
    GIVE,
    GOAL_CONFIG,
    GOAL_GRASP,
    GOAL_HANDOVER,
    GOAL_OFFSET,
    GOAL_PLACE,
    GOAL_RETREAT,
    IDLE,
    PICK,
    PLACE,
    READY,
    RECEIVE,
    Goal,
    PlanRequest,
    PlanResult,
)

DOMINANT = {PICK: PICK_B, PLACE: PLACE_B, GIVE: GIVE_BEHAVIOR, RECEIVE: RECEIVE_B}
STEPS = {
    PICK: ("approach", "close", "lift"),
    PLACE: ("approach", "open", "retreat"),
    GIVE: ("reach", "wait_take", "open", "retract"),
    RECEIVE: ("reach", "wait_object", "close", "retract"),
    FALLBACK: ("home",),
}
MOTIONS = {"approach", "lift", "retreat", "reach", "retract", "home"}


@dataclass(frozen=True)
class PhaseRecord(Immutable):
    task: str
    human: str | None
    object: str | None
    start_s: float
    end_s: float
    success: bool
    reason: str


def _who(a: Assessment, name: str) -> str:
    """A blocker's name for a give-up, "(lost)" or "(unseen)" added when the poster only
    knows them by the fail-safe distances of a lost track or of the unseen space."""
    h = a.human(name)
    if h is None or h.tracked:
        return name
    return f"{name} ({'unseen' if h.lost_s is None else 'lost'})"


@dataclass(frozen=True)
class ExecutiveState(Immutable):
    task: str = IDLE
    target: Target | None = None
    step: str = ""
    step_start_s: float = 0.0
    task_start_s: float = 0.0
    request: PlanRequest | None = None
    ready_s: float | None = None  # when the current request's plan was first seen READY
    candidate: str = ""  # task indicated for a start / switch
    candidate_target: Target | None = None  # its target
    candidate_count: int = 0  # activations of its indicating behaviour while it stood
    alpha: float = 0.0
    grip: float = 0.0
    idle_until_s: float = 0.0  # after a failure no task starts before this time
    failure: str = ""  # a failed handover wait: retracting, then the task ends with this
    spent_hand: tuple[str, str] | None = None  # (human, hand) of the last handover
    spent_offer_s: float = 0.0  # when the spent hand was last seen offering
    grasp_offset_m: float = 0.0  # tool to object centre at the current plan's grasp
    progress_s: float = 0.0  # when the task last progressed (sub-step change, tau advance)
    tau: float = 0.0  # the trajectory's tau at the last progress (NaN: not running yet)
    tau_s: float = 0.0  # when it was there: the next advance's progress dates from then
    plan_failures: int = 0  # plans failed in a row
    stall: tuple[int, int] = (0, 0)  # cycles since progress: AVOID-stopped, monitor-held
    stall_blocker: str = ""  # the human of the stall's last AVOID stop
    unreleased_s: float | None = None  # since when the first sub-step's dominant is unreleased
    phases: tuple[PhaseRecord, ...] = ()


@dataclass(frozen=True)
class ExecutiveOutputs(Immutable):
    plan_request: PlanRequest | None
    alpha: float
    grip: float


@dataclass(frozen=True)
class _Indication:
    task: str
    behavior: str  # the behaviour whose level is compared
    target: Target


def _offering(a: Assessment, human: str, side: str) -> bool:
    """Whether `human`'s `side` hand is tracked and held out (offering)."""
    h = a.human(human)
    hand = h.hand(side) if h is not None and h.tracked else None
    return hand is not None and hand.offering


def _set(state: ExecutiveState, **changes) -> ExecutiveState:
    """`replace`, but the same object when nothing changes (the common case: no allocation)."""
    if all(getattr(state, k) == v for k, v in changes.items()):
        return state
    return replace(state, **changes)


def phase_log(state: ExecutiveState, t: float) -> tuple[PhaseRecord, ...]:
    """Every phase of the run: the ended ones and the task running at time `t`, recorded as
    not successful with the reason "unfinished (<step>)"."""
    if state.task == IDLE:
        return state.phases
    target = state.target or Target()
    running = PhaseRecord(
        state.task,
        target.human,
        target.object,
        state.task_start_s,
        t,
        False,
        f"unfinished ({state.step})",
    )
    return state.phases + (running,)


def handover_of(state: ExecutiveState) -> tuple[str, str] | None:
    """(human, hand) of the handover task now executing, else None (AVOID's exemption)."""
    if state.task in (GIVE, RECEIVE) and state.target is not None and state.target.hand:
        return (state.target.human, state.target.hand)
    return None


def outputs_of(state: ExecutiveState) -> ExecutiveOutputs:
    return ExecutiveOutputs(state.request, state.alpha, state.grip)


class Executive:
    def __init__(self, params: AttentionParams, home_q: Sequence[float], cycle_s: float = 0.01):
        """`cycle_s`: the period `step` is called at (the stall's cycles are counted in it)."""
        self.params, self.cycle_s = params, cycle_s
        self.ex = params.executive
        self.home_q = tuple(float(q) for q in home_q)
        self._avoid = Avoid(params)

    # --- decision --------------------------------------------------------------------------

    def indication(
        self,
        statuses: Mapping[str, BehaviorStatus],
        a: Assessment,
        spent_hand: tuple[str, str] | None = None,
    ):
        """The task the 3.2.2 rules ask for now, or None; a GIVE or RECEIVE with
        `spent_hand` is not asked for (module docstring)."""

        def released(name):
            s = statuses.get(name)
            return s is not None and s.released and s.target is not None

        def fresh(name):
            target = statuses[name].target
            return (target.human, target.hand) != spent_hand

        place = Target(object=a.holding, place=self.params.place_target)
        if released(RECEIVE_B) and a.holding is not None:
            return _Indication(PLACE, RECEIVE_B, place)
        if released(RECEIVE_B) and fresh(RECEIVE_B):
            return _Indication(RECEIVE, RECEIVE_B, statuses[RECEIVE_B].target)
        if released(GIVE_BEHAVIOR) and fresh(GIVE_BEHAVIOR):
            if a.holding is not None:  # what it gives is what it holds now (the status may
                # be from an activation before the grasp, object None)
                target = replace(statuses[GIVE_BEHAVIOR].target, object=a.holding)
                return _Indication(GIVE, GIVE_BEHAVIOR, target)
            if released(PICK_B):
                return _Indication(PICK, GIVE_BEHAVIOR, statuses[PICK_B].target)
        if released(PLACE_B):
            return _Indication(PLACE, PLACE_B, statuses[PLACE_B].target)
        if released(PICK_B):
            return _Indication(PICK, PICK_B, statuses[PICK_B].target)
        return None

    def _level(self, statuses, name) -> int:
        s = statuses.get(name)
        return s.level if s is not None else self.params.p_max

    def _alpha(self, state: ExecutiveState, statuses) -> float:
        if state.task == IDLE or state.step in ("open", "close"):
            return 0.0
        avoid = statuses.get(AVOID)
        a_avoid = avoid.alpha if avoid is not None and avoid.released else 1.0
        if a_avoid == 0.0 and not self._avoid.blind_only(avoid.sigma):
            return 0.0
        dom = statuses.get(DOMINANT.get(state.task, ""))
        a_task = dom.alpha if dom is not None and dom.released else 1.0
        if state.unreleased_s is not None:
            a_task = 0.0  # the dominant's release flickered off: hold until it returns
        if state.step in MOTIONS and state.ready_s is None:
            return 0.0
        return min(a_avoid, a_task)

    # --- one cycle -------------------------------------------------------------------------

    def step(
        self,
        state: ExecutiveState,
        statuses: Mapping[str, BehaviorStatus],
        a: Assessment,
        plan: PlanResult | None,
        progress: Sequence[float],
        t: float,
    ) -> tuple[ExecutiveState, ExecutiveOutputs]:
        if state.spent_hand is not None:
            if _offering(a, *state.spent_hand):
                state = _set(state, spent_offer_s=t)
            elif t - state.spent_offer_s >= self.ex.fresh_offer_s - 1e-9:
                state = replace(state, spent_hand=None)
        state = self._select(state, statuses, a, t)
        if state.task != IDLE:
            state = self._run_step(state, a, plan, progress, t)
        if state.task != IDLE:
            state = self._watch_progress(state, statuses, a, progress, t)
        state = _set(state, alpha=self._alpha(state, statuses))
        return state, outputs_of(state)

    def _watch_progress(self, state, statuses, a, progress, t) -> ExecutiveState:
        """Give up a task that has not progressed for `stall_timeout_s` (module docstring)."""
        tau = float(progress[0])
        if math.isnan(state.tau) and tau <= self.ex.progress_tau_s:
            # the step's own trajectory runs (it starts at tau 0): its mark. Until then the
            # time scaling may still report the last one's tau for a cycle or two (a replan at
            # tau 1.2: 1.2, then 0), which read as two advances restarted the stall timer at
            # every replan and re-target (campaign seed 5 episode 652 with planner.replan: a
            # PLACE held 33 s, never given up)
            state = replace(state, tau=0.0)
        moved = abs(tau - state.tau) > self.ex.progress_tau_s  # never while unmarked (NaN)
        if state.step in MOTIONS and state.ready_s is not None and moved:  # dated at its start
            since = max(state.progress_s, state.tau_s)
            return replace(
                state, tau=tau, tau_s=t, progress_s=since, stall=(0, 0), stall_blocker=""
            )
        avoid = statuses.get(AVOID)
        stopped = avoid is not None and avoid.released and avoid.alpha <= 0.0
        who = avoid.target.human if stopped and avoid.target is not None else None
        slow = 2.0 * self.ex.progress_tau_s / self.ex.stall_timeout_s  # the least that goes on
        a_s = abs(float(progress[2]))
        held = not who and state.alpha > 0.0 and (a_s < 1e-3 or a_s < slow < state.alpha)
        if who or held:  # a cycle the arm is held (no allocation on the others)
            blocked, monitor = state.stall
            stall = (blocked + 1, monitor) if who else (blocked, monitor + 1)
            state = replace(state, stall=stall, stall_blocker=who or state.stall_blocker)
        if t - state.progress_s < self.ex.stall_timeout_s - 1e-9:
            return state
        n = round((t - state.progress_s) / self.cycle_s)  # the stall's cycles
        blocked, monitor = state.stall
        if blocked >= monitor and 2 * blocked >= n:
            return self._give_up(state, a, t, f"blocked by {_who(a, state.stall_blocker)}")
        if 2 * monitor >= n:
            return self._give_up(state, a, t, "held by the separation monitor")
        return self._give_up(state, a, t, "no progress")

    def _give_up(self, state, a, t, reason) -> ExecutiveState:
        """End the task failed with `reason` (or successful, when only its last move away
        stalled with its goal met), then run the fallback (unless it was the fallback
        itself); no task starts for `give_up_retry_s`."""
        fallback = state.task == FALLBACK
        ok, done = self._goal_met_moving_away(state, a)
        if ok:
            state = self._end(state, a, t, True, f"{done} (the {state.step} given up: {reason})")
        else:
            state = self._end(state, a, t, False, f"given up: {reason}")
        state = replace(state, idle_until_s=t + self.ex.give_up_retry_s, plan_failures=0)
        if fallback:
            return state
        return self._start(state, FALLBACK, Target(object=a.holding), t)

    def _select(self, state, statuses, a, t) -> ExecutiveState:
        ind = self.indication(statuses, a, state.spent_hand)
        if state.task == FALLBACK:
            return state  # runs to its end
        if state.task == IDLE:
            state = _set(state, grip=1.0 if a.holding is not None else 0.0)
            if ind is None or t < state.idle_until_s - 1e-9:
                return _set(state, candidate="", candidate_count=0)
            return self._filtered(state, ind, statuses, a, t, reason="")
        if state.step != STEPS[state.task][0]:
            return state  # committed
        early = self._early_handover(state, a)
        if early:
            return self._enter(state, early, t)
        dom = statuses.get(DOMINANT[state.task])
        if dom is None or not dom.released:
            if state.unreleased_s is None:
                state = replace(state, unreleased_s=t)
            if t - state.unreleased_s < self.ex.release_grace_s - 1e-9:
                return state  # a flicker of the perception (the arm holds meanwhile)
            return self._end(state, a, t, False, "dominant behaviour no longer released")
        if state.unreleased_s is not None:
            state = replace(state, unreleased_s=None)
        if ind is not None and ind.task == state.task and ind.target != state.target:
            return self._filtered(state, ind, statuses, a, t, reason="")  # re-target
        if ind is None or ind.task == state.task:
            return _set(state, candidate="", candidate_count=0)
        gap = self._level(statuses, DOMINANT[state.task]) - self._level(statuses, ind.behavior)
        if gap <= self.ex.k_new_old:
            return _set(state, candidate="", candidate_count=0)
        return self._filtered(state, ind, statuses, a, t, reason=f"switched to {ind.task}")

    def _filtered(self, state, ind, statuses, a, t, reason) -> ExecutiveState:
        """Start, switch to or re-target the indicated task once its behaviour's activations
        while it stood (the same task and target) reach `repeat_activations`."""
        status = statuses.get(ind.behavior)
        fresh = int(status is not None and status.activated)
        same = state.candidate == ind.task and state.candidate_target == ind.target
        count = (state.candidate_count if same else 0) + fresh
        if count < self.ex.repeat_activations:
            return replace(
                state, candidate=ind.task, candidate_target=ind.target, candidate_count=count
            )
        if state.task == ind.task:  # re-target the first sub-step; the stall timer runs on
            # (the new plan's tau is marked once it runs: `_watch_progress`)
            kept = dict(progress_s=state.progress_s, stall=state.stall,
                        stall_blocker=state.stall_blocker)  # fmt: skip
            state = _set(state, target=ind.target, candidate="", candidate_count=0)
            return replace(self._enter(state, state.step, t), **kept)
        if state.task != IDLE:
            state = self._end(state, a, t, False, reason)
        return self._start(state, ind.task, ind.target, t)

    def _start(self, state, task, target, t) -> ExecutiveState:
        state = replace(
            state, task=task, target=target, task_start_s=t, candidate="", candidate_count=0
        )
        return self._enter(state, STEPS[task][0], t)

    def _enter(self, state, step, t) -> ExecutiveState:
        state = replace(
            state,
            step=step,
            step_start_s=t,
            ready_s=None,
            progress_s=t,
            stall=(0, 0),
            stall_blocker="",
            tau=math.nan,  # marked 0 once the step's trajectory runs (`_watch_progress`)
            tau_s=t,
            unreleased_s=None,
        )
        if step in MOTIONS:
            goal, holding = self._goal(state.task, step, state.target, bool(state.failure))
            if state.failure:
                holding = state.target.object if state.task == GIVE else None
            next_id = state.request.request_id + 1 if state.request is not None else 1
            request = PlanRequest(next_id, state.task, step, goal, holding)
            state = replace(state, request=request)
        grip = {"close": 1.0, "open": 0.0, "wait_object": 0.0}.get(step, state.grip)
        if state.failure:
            grip = 1.0 if state.task == GIVE else 0.0
        return replace(state, grip=grip)

    def _goal(self, task, step, target: Target, failed: bool) -> tuple[Goal, str | None]:
        obj = target.object
        if step == "approach" and task == PICK:
            return Goal(GOAL_GRASP, object=obj), None
        if step == "lift":
            return Goal(GOAL_OFFSET, object=obj, offset=tuple(self.ex.lift_offset)), obj
        if step == "approach":
            return Goal(GOAL_PLACE, object=obj, target=target.place), obj
        if step == "reach":
            holding = obj if task == GIVE else None
            goal = Goal(GOAL_HANDOVER, object=obj, human=target.human, hand=target.hand)
            return goal, holding
        if task == FALLBACK:  # home, carrying what the robot holds
            return Goal(GOAL_CONFIG, q=self.home_q), obj
        holding = obj if task == RECEIVE else None  # retreat / retract
        if step == "retract" and not failed:  # back from the hand, not all the way home
            offset = tuple(self.ex.retreat_offset)
            return Goal(GOAL_RETREAT, human=target.human, hand=target.hand, offset=offset), holding
        return Goal(GOAL_CONFIG, q=self.home_q), holding

    def _end(self, state, a, t, success, reason) -> ExecutiveState:
        target = state.target or Target()
        record = PhaseRecord(
            state.task, target.human, target.object, state.task_start_s, t, success, reason
        )
        grip = 1.0 if a.holding is not None else 0.0
        idle_until = state.idle_until_s if success else t + self.ex.retry_delay_s
        spent, seen = state.spent_hand, state.spent_offer_s
        if success and state.task in (GIVE, RECEIVE):
            spent, seen = (target.human, target.hand), t
        return replace(
            state,
            spent_hand=spent,
            spent_offer_s=seen,
            idle_until_s=idle_until,
            task=IDLE,
            target=None,
            step="",
            step_start_s=t,
            ready_s=None,
            candidate="",
            candidate_count=0,
            grip=grip,
            failure="",
            phases=state.phases + (record,),
        )

    def _next(self, state, a, t) -> ExecutiveState:
        steps = STEPS[state.task]
        index = steps.index(state.step)
        if index + 1 < len(steps):
            return self._enter(state, steps[index + 1], t)
        if state.failure:
            return self._end(state, a, t, False, state.failure)
        ok, reason = self._final_check(state, a)
        return self._end(state, a, t, ok, reason)

    def _goal_met_moving_away(self, state, a) -> tuple[bool, str]:
        """`_final_check` in a task's last step, the move away after its goal action (not
        the fallback's, nor a failed handover's retract); (False, "") elsewhere."""
        last = state.task != FALLBACK and state.step == STEPS[state.task][-1]
        return self._final_check(state, a) if last and not state.failure else (False, "")

    def _final_check(self, state, a) -> tuple[bool, str]:
        obj = state.target.object
        if state.task in (PICK, RECEIVE) and a.holding != obj:
            return False, "object dropped"
        if state.task == GIVE:
            o = a.object(obj) if obj is not None else None
            if o is None or o.held_by != f"{state.target.human}/{state.target.hand}":
                return False, "object dropped"  # released, and the human did not keep it
        if state.task == PLACE:
            o = a.object(obj) if obj is not None else None
            if o is None or not o.placed:
                return False, "object not in the place target"
        return True, "done"

    def _run_step(self, state, a, plan, progress, t) -> ExecutiveState:
        if state.step in MOTIONS:
            return self._run_motion(state, a, plan, progress, t)
        waited = t - state.step_start_s + 1e-9  # times are multiples of 10 ms
        obj = a.object(state.target.object) if state.target.object else None
        held_by = obj.held_by if obj is not None else None
        if state.step == "open":
            done, timeout, reason = waited >= self.ex.open_time_s, None, ""
        elif state.step == "close":
            done, timeout, reason = held_by == ROBOT, self.ex.grasp_timeout_s, "grasp failed"
        elif state.step == "wait_take":
            done = held_by is not None and held_by.startswith(f"{state.target.human}/")
            timeout, reason = self.ex.handover_timeout_s, "human did not take the object"
        else:  # wait_object
            done = self._between_fingers(state, obj)
            timeout, reason = self.ex.handover_timeout_s, "object not between the fingers"
        if done:
            return self._next(state, a, t)
        waiting = state.step in ("wait_take", "wait_object")
        if waiting and not _offering(a, state.target.human, state.target.hand):
            return self._retract_failed(state, t, "human withdrew")
        if timeout is not None and waited >= timeout:
            if waiting:
                return self._retract_failed(state, t, reason)
            return self._end(state, a, t, False, reason)
        return state

    def _retract_failed(self, state, t, reason) -> ExecutiveState:
        """A failed handover wait: retract home first, then end the task with `reason`."""
        return self._enter(replace(state, failure=reason), "retract", t)

    def _early_handover(self, state, a) -> str:
        """The step to jump to when the handover happened during the reach, else ""."""
        if state.step != "reach" or state.target.object is None:
            return ""
        obj = a.object(state.target.object)
        if obj is None:
            return ""
        if state.task == GIVE and (obj.held_by or "").startswith(f"{state.target.human}/"):
            return "open"
        if state.task == RECEIVE and obj.d_go is not None and obj.d_go <= self.ex.d_go_held:
            return "close"
        return ""

    def _between_fingers(self, state, obj) -> bool:
        """The object is where the reach's grasp puts it: d_go within `d_go_held` of the
        grasp's own tool-to-centre offset (a grasp above a hand holding the object, say)."""
        if obj is None or obj.d_go is None:
            return False
        return obj.d_go <= self.ex.d_go_held + state.grasp_offset_m

    def _run_motion(self, state, a, plan, progress, t) -> ExecutiveState:
        if plan is None or plan.request_id != state.request.request_id:
            return state
        if plan.status == FAILED and is_replan(plan.reason):  # a person moved into the path
            again = self._enter(state, state.step, t)  # the step planned again from here
            kept = dict(stall=state.stall, stall_blocker=state.stall_blocker)
            return replace(again, progress_s=state.progress_s, **kept)  # the stall timer runs on
        if plan.status == FAILED:
            ok, done = self._goal_met_moving_away(state, a)
            if ok:  # only the move away after the goal action is not planned
                reason = f"{done} (the {state.step} not planned: {plan.reason})"
                return self._end(state, a, t, True, reason)
            failures = state.plan_failures + 1
            if failures >= self.ex.max_plan_failures or state.task == FALLBACK:
                why = f"no path ({failures} plans failed in a row: {plan.reason})"
                return self._give_up(state, a, t, why)
            state = replace(state, plan_failures=failures)
            return self._end(state, a, t, False, f"planning failed: {plan.reason}")
        if plan.status != READY:
            return state
        if state.ready_s is None:
            offset = float(dict(plan.info).get("grasp_offset_m", 0.0))
            state = replace(state, ready_s=t, grasp_offset_m=offset, plan_failures=0)
            if state.progress_s < state.step_start_s - 1e-9:
                return state  # a replan or re-target: the stall timer runs on
            return replace(state, progress_s=t, tau_s=t, stall=(0, 0), stall_blocker="")
        duration = getattr(plan.trajectory, "duration", None)
        same = duration is None or progress[1] >= duration - 1e-6
        if t > state.ready_s and progress[3] >= 0.5 and same:
            return self._next(state, a, t)
        return state
