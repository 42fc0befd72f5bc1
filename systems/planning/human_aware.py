"""The human-aware manipulation planner (paper Section 2.3) on a PlanningScene.

It needs pydrake, hence it lives in `systems/`, not `attn_drake/`: goals become arm
configurations by MultibodyPlant IK (`GoalSolver`) and paths are checked by SceneGraph
(`PlanningScene`); the choices that need neither are pure (`attn_drake.planning.goals`,
`attn_drake.planning.human_cost`). `attn_drake.systems.planner.Planner` is its LeafSystem.

`HumanAwarePlanner.plan(request, q_now, humans)` resolves the request's goal (grasp planner,
place above a target, transfer point for a handover, a joint configuration, a tool offset,
a retreat from a hand),
plans with T-RRT on the eq.-(19) cost when a tracked human is in the interaction area
(c_dist(r, p) ≤ `interaction_distance`, from the robot's shoulder) and collision-only
otherwise (or with OMPL RRTConnect, `algorithm: !RRTConnect {}`), smooths (shortcut +
perturbation), times the path (toppra under the Jido bounds of `attn_drake.lwr`) and re-checks
the timed trajectory every `check_dt` seconds. It returns a `PlanResult` and never raises for
a bad request.

Decisions:
- Eq. (19) points of interest: elbow (J4), wrist (J6), tool and the held object's centre.
  Costmaps: distance as a cost, max(0, 1 − c_dist / `distance_range`) (c_dist of eq. 1 is a
  distance in metres), visibility (eq. 3 rescaled to [0, 1]) and, with weight
  `reach_weight` and only for GIVE / RECEIVE, the human's reachability (eq. 7, grid) of the
  target hand. Distance and visibility are equally weighted (Section 3.2.1). Several humans:
  their costs add.
- A grasp plans to the pre-grasp and appends the straight approach to the grasp (checked).
- A free straight start-goal edge skips the search (either algorithm): the edge is the path,
  deformed by the cost-driven perturbation for T-RRT (a shortest path for RRTConnect). With
  eq. (19) integrated along the path (`smoothing_criterion: integral`, default) the free edge
  is within a few % of the local optimum: on sims/bench/planning.py `--optimum` (gradient
  descent of 6 via points, kept collision-free) lowers the free-edge phases by 2-5 % only
  (the cost is nearly a floor times the length: visibility hardly varies along the route,
  any detour adds length), so a search cannot pay. With `smoothing_criterion: work`
  (T-RRT's own criterion, Jaillet 2010 / Mainprice 2011: the cost rises plus 1e-3 · length)
  a free edge is searched with T-RRT
  when its `excess_work` (rises beyond the unavoidable max(0, c_goal − c_start)) exceeds
  `direct_excess_work`; measured on sims/bench/planning.py (53 trials): mechanical work
  0.92 × RRTConnect's, but the integral 1.24 × and execution 1.5 × (the tiny length weight
  lets the path wander), hence not the default.
- The RRTConnect baseline is smoothed by length (it has no cost) with the same smoother.
  After smoothing, the straight start-goal edge replaces the path when it is free and no
  costlier (by length for RRTConnect, by the smoothing criterion for T-RRT).
- Transfer clearance: while holding, the palm and the held object's shapes keep
  `transfer_clearance` from every workcell body (Drake padding, palm to each environment
  body), or, for a body nearer at the start (the support the object is lifted from), the
  start's distance less 1 mm: a box grazing the basket rim in a 0.02 rad region between edge
  checks failed "timed trajectory in collision" on every attempt (docs/planning_benchmark.md).
- Timed trajectory in collision (the spline leaves the checked polyline near a via point):
  the trajectory is split at the via point nearest the collision and comes to rest there
  (the unsmoothed corner), repeated; at worst every via point is a stop, the polyline itself.
- Tight tail. A collision region narrower than the search's edge checks (`edge_step`,
  0.03 rad) can lie on a "free" edge: sims/bench/planning.py's sweep trial 5 places the box
  along a straight 0.73 rad edge whose configurations 0.68-0.71 of the way collide, so the
  timed check failed and every retry, finding the same free edge, failed alike ("timed
  trajectory in collision" on a feasible problem). So the straight start-goal edge and the
  final path (smoothed, with its approach tail) are checked at `fine_edge_step` (0.0075 rad,
  a few ms) before timing; a path that fails that or the timed check is searched again with
  another seed and every edge of the retry at `fine_edge_step`, up to `attempts` times.
- Fallback: a T-RRT search that runs out of its budget (`time_limit_s`, CPU time) is run
  again without the costmap (T-RRT with no cost is RRT-Connect), for the same budget, and
  its path is smoothed by the eq.-(19) cost like any other (info `search_fallback`). Under
  a CPU limit T-RRT still failed 1 of 20 gives of sims/bench/planning.py that RRTConnect
  solved (the transition test refuses the climbs out of a narrow passage); a plan whose
  search ignored the cost is better than none.
- Each request's attempt is seeded with `derive(seed, request_id, attempt)`: runs are
  reproducible unless a time limit (`time_limit_s` of the search, `smoothing_time_s` cap)
  cuts a loop short.
- Handovers at the hand: GIVE (the request holds the object) presents the object's centre a
  few cm before the target hand point (`GoalSolver.at_hand`: pre-pose, then the straight
  approach from the robot's side); RECEIVE (the request holds nothing, the target hand holds
  `goal.object`: `held_by` names "<human>/<side>", or, without `held_by`, the object's centre
  lies within `in_hand_distance` of the hand point) grasps the object where it is, grasps
  away from the hand preferred. The target hand and its forearm are exempt from
  `human_clearance` for that goal (the arm and fingers must still not touch them, the object
  may enter them); so is any hand within `handover_zone` of the tool at the start (the
  retract after a handover starts at the hand), and, when the start is within the human
  clearance of hands only, those hands (nearest first): after the retreat from a handover
  the giver's hand, still held out, is 0.2 m from the tool, and a hand held next to a
  standing arm would otherwise stop every plan until it is withdrawn; a start nearer an
  exempt hand than `hand_clearance` may only move away from it
  (`PlanningScene.relax_hand_clearance`). A hand the object
  cannot be brought to fails "hand out of reach", naming the best transfer point (where the
  human should come), or, with `hand_out_of_reach: transfer_point` (the Table 2 protocol of
  the benchmark), the object is presented there; with nothing to give and nothing in the
  hand the robot goes to the transfer point.
- Start in collision while holding (the object pressed into its support by the grasp): the
  held shapes are shrunk by `HELD_MARGINS` in turn until the start is free. Start in contact
  with an object a human holds (`held_by`): those contacts are allowed for the request
  (`PlanningScene.allow_contacts`).
- Latency `instant`: the result is published at the next 10 ms cycle; `measured`: only once
  the wall time the planning took has elapsed in simulated time (PLANNING until then).
- Online replanning around people (`replan`, with the `progress` input connected): every
  `replan_period_s` the LeafSystem samples the rest of the published READY trajectory (from
  TimeScaling's tau, every `check_dt`) against the people as they are now, with the same
  exemptions as a plan from here (`exempt_hands`). When a sample comes within the human
  clearance while the arm's current configuration is still clear (a person moved into the
  path; a person already at the arm is AVOID's), it publishes that request FAILED with
  reason "replan: path blocked by <name>" (`attn_drake.planning.replan`); the executive
  asks for the sub-step again and the new request is planned from the arm's current state
  on the current costmaps, with the scenario's latency model. Only a person whose pelvis
  and hands are nearly still (≤ `replan_still_speed`, the offer model's still speed) is
  replanned around: in the closed loop a hand reaching into the path (0.8 s) triggered
  three replans in 0.1 s, each blocked again by the moving hand, the third failing; the
  arm runs on meanwhile under AVOID, which slows and stops it near a body. Decision: off
  by default (scenarios turn it on with `planner: {replan: true}`) until the closed-loop
  suites have run with it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex

from attn_drake import lwr
from attn_drake.holding import ROBOT
from attn_drake.human import HumanState
from attn_drake.planning import goals, human_cost
from attn_drake.planning.config import TRRT, PlannerConfig, RRTConnect
from attn_drake.planning.cost import ConfigCost
from attn_drake.planning.replan import moving, remaining_times
from attn_drake.planning.smoothing import excess_work, mechanical_work, path_cost, smooth
from attn_drake.planning.timing import TimingError, time_parametrize
from attn_drake.planning.trajectory import JointTrajectory
from attn_drake.planning.trrt import PlanOutcome, TRRTConfig, plan_trrt
from attn_drake.seeding import derive
from attn_drake.station import StationConfig
from attn_drake.systems.collision import HELD_MARGIN, PlanningScene
from attn_drake.systems.grasping import GoalSolver
from attn_drake.tasks import (
    FAILED,
    GOAL_CONFIG,
    GOAL_GRASP,
    GOAL_HANDOVER,
    GOAL_PLACE,
    GOAL_RETREAT,
    READY,
    PlanRequest,
    PlanResult,
)
from attn_drake.transfer import ranked_transfer_points

IN_COLLISION = "timed trajectory in collision"
SEARCH_FALLBACK = "collision-only fallback"  # PlanOutcome.reason of a T-RRT search that ran out
HELD_MARGINS = (HELD_MARGIN, 0.01, 0.02)  # metres, tried in turn for a start in collision


@dataclass(frozen=True)
class Problem:
    """A resolved request: start, goal, the approach appended after the goal, the cost."""

    start: np.ndarray
    goal: np.ndarray
    tail: np.ndarray | None
    cost: ConfigCost | None
    info: tuple


class PlanFailure(Exception):
    """A request that cannot be planned; the message is the PlanResult reason."""


class HumanAwarePlanner:
    """Goal resolution, T-RRT / RRTConnect, smoothing, timing and checks on a PlanningScene."""

    def __init__(
        self,
        station: StationConfig | None = None,
        config: PlannerConfig | None = None,
        costmaps=None,
        handover_envelope: float | None = None,
        seed: int = 0,
    ):
        """`costmaps`: an `attn_drake.costmaps.maps.Costmaps` to share (default: loaded);
        `handover_envelope`: the exempt part of a handover hand's forearm
        (`PlanningScene`); `seed`: the run's planner seed (`diagrams/build.py` draws it from
        the run's generator), from which each request's searches are seeded."""
        self.seed = seed
        self.config = config or PlannerConfig()
        self.config.validate()
        self.scene = PlanningScene(station, self.config.collision, handover_envelope)
        self.goals = GoalSolver(self.scene, self.config.grasp)
        self.lower, self.upper = -lwr.POSITION_LIMITS, lwr.POSITION_LIMITS
        self.grasps: dict[str, RigidTransform] = {}  # object -> X_tool_object of its grasp
        self._reach = costmaps
        if self.config.reach_weight > 0.0:
            self._human_reach()  # load the grids now, not inside the first GIVE

    # --- costs -----------------------------------------------------------------------------
    def _human_reach(self):
        if self._reach is None:
            from attn_drake.costmaps.maps import load_costmaps

            self._reach = load_costmaps()
        return self._reach

    @property
    def shoulder(self) -> np.ndarray:
        """The robot's shoulder (J2) in the world, where c_dist(r, p) is measured from."""
        return self.scene.X_WB.translation() + lwr.JOINT_ORIGINS[1]

    def points_of_interest(self, qs: np.ndarray) -> np.ndarray:
        """Elbow, wrist, tool (and held object) positions (N, P, 3), world frame."""
        held = None if self.scene.held is None else self.scene.X_tool_held.translation()
        return human_cost.points_of_interest(qs, self.scene.X_WB.translation(), held)

    def cost_function(
        self, humans, target_hand: tuple[HumanState, str] | None
    ) -> ConfigCost | None:
        """Eq. (19) over the humans in the interaction area, None if there is none."""
        return human_cost.eq19_cost(
            humans, target_hand, self.points_of_interest, self.shoulder, self.config,
            self._human_reach,
        )  # fmt: skip

    # --- goals -----------------------------------------------------------------------------
    target_hand = staticmethod(goals.target_hand)

    def exempt_hands(self, request: PlanRequest, q_now: np.ndarray, humans: dict) -> list:
        """(human, side) exempt from the clearance: the handover's target hand, and every
        hand within `handover_zone` of the tool at `q_now`."""
        target = self.target_hand(request, humans)
        out = [(target[0].name, target[1])] if target and request.goal.kind == GOAL_HANDOVER else []
        tool = self.scene.X_W_tool(q_now).translation()
        for h in humans.values():
            for side, p in h.hands.items() if h.tracked else ():
                if np.linalg.norm(np.asarray(p) - tool) <= self.config.handover_zone:
                    out.append((h.name, side))
        return out

    def _exempt_hands_at_start(self, tracked: list, exempt: list, q_now: np.ndarray) -> None:
        """Exempt, nearest the tool first, the hands within the human clearance of the arm
        at `q_now` until the start is clear of the humans; none if that does not clear it
        (a body, not a hand, is too near: the start stays in collision)."""
        scene = self.scene
        tool = scene.X_W_tool(q_now).translation()
        hands = sorted(
            (float(np.linalg.norm(np.asarray(p) - tool)), h.name, side)
            for h in tracked
            for side, p in h.hands.items()
            if (h.name, side) not in exempt
        )
        trial = list(exempt)
        for _, name, side in hands:
            trial.append((name, side))
            scene.set_humans(tracked, trial)
            if scene.human_free(q_now)[0]:
                return
        scene.set_humans(tracked, exempt)

    def in_hand(self, obj: str | None, h: HumanState, side: str, held_by: dict | None) -> bool:
        """Whether `h`'s `side` hand holds object `obj` (module docstring)."""
        if obj not in self.scene.objects or obj == self.scene.held:
            return False
        if held_by is not None:
            return held_by.get(obj) == f"{h.name}/{side}"
        p = self.scene.object_pose(obj).translation()
        return bool(np.linalg.norm(p - h.hands[side]) <= self.config.in_hand_distance)

    def resolve(
        self, request: PlanRequest, q_now: np.ndarray, humans: dict, held_by: dict | None = None
    ) -> Problem:
        goal, scene = request.goal, self.scene
        target_hand = self.target_hand(request, humans)
        tail, info = None, ()
        if goal.kind == GOAL_GRASP:
            if goal.object not in scene.objects:
                raise PlanFailure(f"unknown object {goal.object!r}")
            choice = self.goals.choose_grasp(goal.object, q_now)
            if choice is None:
                raise PlanFailure("no IK for goal")
            self.grasps[goal.object] = choice.X_tool_object
            q_goal, tail = choice.q_pregrasp, choice.q_approach
            info = (("grasp", choice.name),)
        elif goal.kind == GOAL_PLACE:
            xyz, top = self._place_target(goal.target)
            q_goal = self.goals.place(xyz, top, q_now)
        elif goal.kind == GOAL_HANDOVER:
            if target_hand is None:
                raise PlanFailure(f"human {goal.human!r} hand {goal.hand!r} not tracked")
            q_goal, tail, info = self._handover(request, target_hand, q_now, held_by)
        elif goal.kind == GOAL_CONFIG:
            q_goal = np.asarray(goal.q, dtype=float)
        elif goal.kind == GOAL_RETREAT:
            q_goal = self.goals.offset(q_now, self._retreat(goal, q_now, humans))
        else:  # GOAL_OFFSET
            q_goal = self.goals.offset(q_now, np.asarray(goal.offset, dtype=float))
        if q_goal is None:
            raise PlanFailure("no IK for goal")
        return Problem(
            q_now, np.asarray(q_goal), tail, self.cost_function(humans.values(), target_hand), info
        )

    def _no_grasp_reason(self, obj: str, h: HumanState, side: str, reach: float) -> str:
        """Why the object in a hand has no grasp: beyond the tool's reach from the shoulder
        (the person offers it where the robot cannot take it), else no feasible grasp."""
        p = self.scene.object_pose(obj).translation()
        far = float(np.linalg.norm(p - self.goals.shoulder))
        if far > reach:
            return (
                f"the {obj} in {h.name}'s {side} hand is out of reach "
                f"({far:.2f} m from the shoulder, reach {reach:.2f} m)"
            )
        return "no grasp of the object in the hand"

    def _handover(self, request, target_hand, q_now, held_by):
        """(goal q, approach tail, info) of a handover goal (module docstring)."""
        (h, side), obj, scene = target_hand, request.goal.object, self.scene
        hand = np.asarray(h.hands[side], dtype=float)
        reach = self.config.transfer.robot_reach
        if request.holding is None and self.in_hand(obj, h, side, held_by):
            choice = self.goals.choose_grasp(obj, q_now, hand=hand)
            if choice is None:
                raise PlanFailure(self._no_grasp_reason(obj, h, side, reach))
            self.grasps[obj] = choice.X_tool_object
            offset = float(np.linalg.norm(choice.X_tool_object.translation()))
            info = (("grasp", choice.name), ("grasp_offset_m", offset))
            return choice.q_pregrasp, choice.q_approach, info
        if scene.held is not None:
            found = self.goals.at_hand(hand, q_now)
            if found is not None:
                q_pre, q, p = found
                return q_pre, q[None], (("transfer_point", tuple(float(x) for x in p)),)
            near = np.linalg.norm(hand - self.goals.shoulder) - min(self.goals.config.hand_offsets)
            point = None
            if self.config.hand_out_of_reach == "transfer_point" or not near <= reach:
                point = self._transfer_point(h, side, q_now)
            if point is not None and self.config.hand_out_of_reach == "transfer_point":
                info = (("transfer_point", tuple(float(x) for x in point[1])),)
                return point[0], None, info + (("hand_out_of_reach", not near <= reach),)
            if near <= reach:
                raise PlanFailure("no free pose at the hand")
            where = "" if point is None else ", transfer point ({:.2f}, {:.2f}, {:.2f})"
            raise PlanFailure("hand out of reach" + where.format(*(point or [None, ()])[1]))
        found = self._transfer_point(h, side, q_now)
        if found is None:
            raise PlanFailure("no IK for goal")
        return found[0], None, (("transfer_point", tuple(float(x) for x in found[1])),)

    def _retreat(self, goal, q_now: np.ndarray, humans: dict) -> np.ndarray:
        """World offset of a retreat goal, back from the hand (the tool if the hand is not
        tracked) toward the robot's shoulder (`goals.retreat_offset`)."""
        h = humans.get(goal.human)
        tracked = h is not None and h.tracked and goal.hand in h.hands
        start = h.hands[goal.hand] if tracked else self.scene.X_W_tool(q_now).translation()
        return goals.retreat_offset(goal.offset, start, self.goals.shoulder)

    def _transfer_point(self, h: HumanState, side: str, q_now: np.ndarray):
        """(q, point) at the best reachable transfer point for `h`'s `side` hand, or None."""
        c = self.config
        points, _ = ranked_transfer_points(
            h, side,
            human_cost.distance_map(h, c.distance_range, c.distance_power),
            human_cost.visibility_map(h),
            c.transfer, reach=human_cost.hand_reach_map(self._human_reach(), h, side),
        )  # fmt: skip
        return self.goals.handover(points, h.pelvis, q_now, c.handover_tries)

    def _place_target(self, target: str | None) -> tuple[np.ndarray, float]:
        if target == "basket":
            xyz = self._free_basket_spot()
            return xyz, float(xyz[2] + goals.BASKET.rim_height)
        if target in self.scene.objects and target != self.scene.held:
            p = self.scene.object_pose(target).translation()
            return p, float(p[2] + 0.5 * self.scene.object_size(target)[2])
        raise PlanFailure(f"unknown place target {target!r}")

    def _free_basket_spot(self) -> np.ndarray:
        """A basket spot clear of the objects lying there (`goals.free_basket_spot`)."""
        scene = self.scene
        lying = [scene.object_pose(o).translation() for o in scene.objects if o != scene.held]
        return goals.free_basket_spot(scene.station.basket_xyz, lying)

    # --- planning --------------------------------------------------------------------------
    def search(self, problem: Problem, seed: int) -> PlanOutcome:
        c, scene = self.config, self.scene
        if isinstance(c.algorithm, RRTConnect):
            from attn_drake.systems.ompl_baseline import plan_rrtconnect

            return plan_rrtconnect(
                problem.start, problem.goal, self.lower, self.upper, scene.is_free,
                c.time_limit_s, seed, c.step, c.collision.edge_step, scene.edge_free,
            )  # fmt: skip
        trrt = TRRTConfig(
            **{**vars(c.trrt), "time_limit_s": c.time_limit_s, "seed": seed, "step": c.step}
        )
        outcome = plan_trrt(
            problem.start, problem.goal, self.lower, self.upper, scene.is_free,
            problem.cost, trrt, scene.edge_free,
        )  # fmt: skip
        if outcome.success or problem.cost is None or "limit" not in outcome.reason:
            return outcome
        # out of budget on the costmap: the same search without it (RRT-Connect), smoothed by
        # the cost afterwards (module docstring, "Fallback")
        plain = plan_trrt(
            problem.start, problem.goal, self.lower, self.upper, scene.is_free, None, trrt,
            scene.edge_free,
        )  # fmt: skip
        plain.time_s += outcome.time_s
        plain.reason = SEARCH_FALLBACK if plain.success else plain.reason
        return plain

    def _criterion(self, path: np.ndarray, cost: ConfigCost) -> float:
        if self.config.smoothing_criterion == "work":
            return mechanical_work(path, cost)
        return path_cost(path, cost)

    def _direct_if_cheaper(self, path: np.ndarray, cost: ConfigCost | None) -> np.ndarray:
        """The straight start-goal edge instead of `path` when it is free and no costlier
        (by the smoothing criterion)."""
        direct = path[[0, -1]]
        if len(path) == 2 or not self.scene.edge_free(
            *direct, self.config.collision.fine_edge_step
        ):
            return path
        if cost is None:
            return direct
        return direct if self._criterion(direct, cost) <= self._criterion(path, cost) else path

    excess_work = staticmethod(excess_work)

    def timed(self, path: np.ndarray) -> tuple[JointTrajectory, np.ndarray]:
        """Timed trajectory through `path`, stopping at via points where the spline collides,
        and its samples every `check_dt` (all checked free)."""
        stops = {0, len(path) - 1}
        while True:
            cuts = sorted(stops)
            pieces = [
                time_parametrize(
                    path[a : b + 1], lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION, j_max=lwr.PLAN_JERK
                )
                for a, b in zip(cuts[:-1], cuts[1:])
            ]
            traj = JointTrajectory.concatenate(pieces)
            ts = np.arange(0.0, traj.duration + self.config.check_dt, self.config.check_dt)
            qs = traj.sample(np.minimum(ts, traj.duration))
            bad = np.flatnonzero(~self.scene.configs_free(qs))
            interior = [i for i in range(1, len(path) - 1) if i not in stops]
            if len(bad) == 0:
                return traj, qs
            if not interior:  # the polyline itself, sampled between its edge checks
                raise PlanFailure(IN_COLLISION)
            d = np.linalg.norm(path[interior][:, None] - qs[bad][None], axis=2).min(axis=1)
            stops.add(interior[int(np.argmin(d))])

    def _solve(self, problem: Problem, seed: int):
        """Search, smoothing, straight-edge check, approach tail, timing and re-check."""
        c, scene = self.config, self.scene
        direct = np.array([problem.start, problem.goal])
        cost = problem.cost if isinstance(c.algorithm, TRRT) else None
        fine = c.collision.fine_edge_step
        if scene.edge_free(*direct, fine) and (
            cost is None
            or c.smoothing_criterion == "integral"
            or self.excess_work(direct, cost) <= c.direct_excess_work
        ):  # no search needed: smoothed by cost from the edge
            outcome = PlanOutcome(True, direct, "straight edge free", 0, 0.0)
        else:
            outcome = self.search(problem, seed)
        if not outcome.success:
            limit = "limit" in outcome.reason
            raise PlanFailure("no path within time limit" if limit else outcome.reason)
        rng = np.random.default_rng(seed)
        path = smooth(
            outcome.path, scene.is_free, scene.edge_free, cost, rng, self.lower, self.upper,
            c.shortcut_iterations, c.perturb_iterations, c.smoothing_time_s,
            criterion=c.smoothing_criterion,
        )  # fmt: skip
        path = self._direct_if_cheaper(path, cost)
        if problem.tail is not None:
            path = np.vstack([path, problem.tail])
        if not scene.path_free(path, fine):  # grazes between the search's edge checks
            raise PlanFailure(IN_COLLISION)
        traj, samples = self.timed(path)
        return path, traj, samples, outcome

    def observe(
        self, grasps: dict, q_now: np.ndarray, held: str | None, object_poses: dict | None
    ) -> None:
        """Take the diagram's view before a plan: the `grasps` kept so far (object ->
        X_tool_object) and, when given, the objects at `object_poses` (name -> X_WO), the
        grasp of the `held` one as it is at `q_now`, not as it was planned."""
        self.grasps = dict(grasps)
        if object_poses is None:
            return
        scene = self.scene
        scene.hold(None)
        for name, X_WO in object_poses.items():
            scene.set_object_pose(name, X_WO)
        if held is not None:
            self.grasps[held] = scene.X_W_tool(q_now).inverse() @ object_poses[held]

    def plan(
        self,
        request: PlanRequest,
        q_now: np.ndarray,
        humans: dict,
        held: str | None = None,
        held_by: dict | None = None,
    ) -> PlanResult:
        """Plan `request` from arm configuration `q_now` with `humans` (name -> HumanState);
        `held_by` (object -> "robot" or "<human>/<side>") tells which hand holds what."""
        t0 = time.perf_counter()
        scene, c = self.scene, self.config
        holding = request.holding if request.holding is not None else held
        try:
            q_now = np.asarray(q_now, dtype=float)
            tracked = [h for h in humans.values() if h.tracked]
            exempt = self.exempt_hands(request, q_now, humans)
            scene.set_humans(tracked, exempt)
            if holding is not None and holding not in scene.objects:
                raise PlanFailure(f"unknown held object {holding!r}")
            self._hold(holding, q_now)
            self._transfer_clearance(q_now)
            if not scene.human_free(q_now)[0]:
                self._exempt_hands_at_start(tracked, exempt, q_now)
                scene.relax_hand_clearance(q_now)
            scene.allow_contacts(None)
            if not scene.is_free(q_now):
                in_hands = [o for o, who in (held_by or {}).items() if who != ROBOT]
                if not (scene.allow_contacts(q_now, in_hands) and scene.is_free(q_now)):
                    raise PlanFailure("start in collision")
            problem = self.resolve(request, q_now, humans, held_by)
            for attempt in range(c.attempts):
                seed = derive(self.seed, request.request_id, attempt)
                try:
                    path, traj, samples, outcome = self._solve(problem, seed)
                    break
                except PlanFailure as e:
                    if attempt == c.attempts - 1 or str(e) != IN_COLLISION:
                        raise
                    scene.edge_step_override = c.collision.fine_edge_step  # the retries
            info = problem.info + (
                ("path", path),
                ("tail_points", 0 if problem.tail is None else len(problem.tail)),
                ("search_time_s", outcome.time_s),
                ("search_fallback", outcome.reason == SEARCH_FALLBACK),
                ("human_aware", problem.cost is not None),
                (
                    "min_human_clearance",
                    float(np.min(scene.human_clearance(samples, everyone=True))),
                ),
            )
            value = path_cost(path, problem.cost) if problem.cost is not None else 0.0
            if problem.cost is not None:
                info += (("mechanical_work", mechanical_work(path, problem.cost)),)
            return PlanResult(
                request.request_id, READY, "", traj, time.perf_counter() - t0, value, info
            )
        except PlanFailure as e:
            return PlanResult(request.request_id, FAILED, str(e), None, time.perf_counter() - t0)
        except (TimingError, ValueError, RuntimeError) as e:  # never out of the diagram
            return PlanResult(
                request.request_id, FAILED, f"planner error: {e}", None, time.perf_counter() - t0
            )
        finally:
            scene.edge_step_override = None

    def optimized(self, request: PlanRequest, result: PlanResult, humans: dict) -> PlanResult:
        """`result` (READY, from this planner's last `plan`, the planning scene as it left
        it) with its path, approach tail kept, optimised by the cost-optimising peer
        (`attn_drake.systems.path_optimizer`) on the same eq.-(19) cost, then timed and
        checked as `plan` does; plan_time_s is `result`'s plus the optimisation and timing.
        `result` itself (with its time added) when there is no cost or the optimised path
        cannot be timed collision-free."""
        from attn_drake.systems.path_optimizer import optimize_path

        t0 = time.perf_counter()
        info = dict(result.info)
        cost = self.cost_function(
            [h for h in humans.values() if h.tracked], self.target_hand(request, humans)
        )
        path, tail = info["path"], info["tail_points"]
        head = path[: len(path) - tail]
        if cost is None or len(head) < 2:
            return result
        out = optimize_path(head, cost, self.lower, self.upper, self.scene.path_free)
        new = np.vstack([out.path, path[len(path) - tail :]])
        try:
            traj, samples = self.timed(new)
        except PlanFailure:
            new, traj, samples = path, result.trajectory, None
        info.update(
            path=new,
            optimizer_iterations=out.iterations,
            optimizer_accepted=out.accepted,
            mechanical_work=mechanical_work(new, cost),
        )
        if samples is not None:
            clearance = self.scene.human_clearance(samples, everyone=True)
            info["min_human_clearance"] = float(np.min(clearance))
        elapsed = result.plan_time_s + time.perf_counter() - t0
        return PlanResult(
            request.request_id, READY, "", traj, elapsed, path_cost(new, cost), tuple(info.items())
        )

    def blocker(
        self, request: PlanRequest, q_now: np.ndarray, humans: dict, qs: np.ndarray
    ) -> str | None:
        """The first still person (`replan_still_speed`) whom the configurations `qs` (the
        rest of the running trajectory) come within the human clearance of, while `q_now` is
        clear of them, with the exemptions of a plan from `q_now`; else None. An exempt hand
        (a handover's target) is not a blocker: the path ends at it, so a hand perceived a
        few cm nearer (tracker noise) met the grasp at the end and asked for replans in a loop
        (campaign seed 5 episode 663: 7 replans in 0.4 s, then "out of reach"); where it is is
        the handover's business (its re-target, AVOID's yield), not the path's."""
        tracked = [h for h in humans.values() if h.tracked]
        if not tracked:
            return None
        scene, exempt = self.scene, self.exempt_hands(request, q_now, humans)
        qs = np.vstack([q_now, qs])
        for h in tracked:
            if moving(h, self.config.replan_still_speed):
                continue  # wait until the person has moved in (AVOID guards meanwhile)
            scene.set_humans([h], exempt)
            clear = scene.human_clearance(qs) >= scene.config.human_clearance
            if clear[0] and not np.all(clear[1:]):
                return h.name
        return None

    def blocker_ahead(
        self,
        request: PlanRequest,
        q_now: np.ndarray,
        humans: dict,
        trajectory: JointTrajectory,
        tau: float,
        run_duration: float,
    ) -> str | None:
        """`blocker` of the rest of `trajectory` as it runs (TimeScaling's `tau` of
        `run_duration`), sampled every `check_dt`."""
        ts = remaining_times(tau, run_duration, trajectory.duration, self.config.check_dt)
        if len(ts) == 0:
            return None
        return self.blocker(request, q_now, humans, trajectory.sample(ts))

    def _transfer_clearance(self, q_now: np.ndarray) -> None:
        """Palm and held object (its shapes are the palm's) keep `transfer_clearance` from
        each environment body, or their distance at `q_now` less 1 mm when nearer (the box
        lifted off its support may only move away); nothing held: `env_padding`."""
        checker, palm = self.scene.checker, self.scene.palm.index()
        base = self.config.collision.env_padding
        env = self._environment_bodies()
        for body in env:
            checker.SetPaddingBetween(palm, body, 0.0 if self.scene.held else base)
        if self.scene.held is None or self.config.transfer_clearance <= 0.0:
            return
        near = checker.CalcRobotClearance(self.scene.full_q(q_now), self.config.transfer_clearance)
        start = {body: np.inf for body in env}
        for robot, other, d in zip(near.robot_indices(), near.other_indices(), near.distances()):
            if robot == palm and other in start:
                start[other] = min(start[other], float(d))
        for body, d in start.items():
            padding = max(base, min(self.config.transfer_clearance, d - 1e-3))
            checker.SetPaddingBetween(palm, body, padding)

    def _environment_bodies(self) -> list:
        """Body indices of the planning plant outside the robot (world, table, objects …)."""
        plant, checker = self.scene.plant, self.scene.checker
        bodies = (BodyIndex(i) for i in range(plant.num_bodies()))
        return [b for b in bodies if not checker.IsPartOfRobot(b)]

    def _hold(self, holding: str | None, q_now: np.ndarray) -> None:
        """Carry `holding` at its grasp, shrunk by the first of `HELD_MARGINS` with which
        `q_now` is free (the last one if none is)."""
        scene = self.scene
        scene.hold(None)
        if holding is None:
            return
        for margin in HELD_MARGINS:
            scene.hold(holding, self.grasps.get(holding, RigidTransform()), margin)
            if scene.is_free(q_now):
                return
