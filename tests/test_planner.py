"""Human-aware planner: limits, collisions, human-awareness, failures, latency model."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from attn_drake import lwr
from attn_drake.human import HumanModel, HumanState
from attn_drake.planning.config import TRRT, PlannerConfig, RRTConnect
from attn_drake.planning.smoothing import mechanical_work
from attn_drake.station import StationConfig
from attn_drake.systems.planner import Planner
from attn_drake.systems.planning import HumanAwarePlanner
from attn_drake.systems.station import add_station, object_pose
from attn_drake.tasks import (
    FAILED,
    GIVE,
    GOAL_CONFIG,
    GOAL_GRASP,
    GOAL_HANDOVER,
    GOAL_OFFSET,
    GOAL_PLACE,
    GOAL_RETREAT,
    PICK,
    PLACE,
    PLANNING,
    READY,
    RECEIVE,
    Goal,
    PlanRequest,
    PlanResult,
)

MODEL = HumanModel()
Q0 = np.array([0.0, -0.5, 0.0, 1.3, 0.0, -1.3, 0.0])  # StationConfig.initial_q
# A sweep of the arm across the table, J1 from +0.7 to -0.7 rad.
QA = np.array([0.7, -1.1, 0.0, 0.8, 0.0, -0.9, 0.0])
QB = QA * [-1, 1, 1, 1, 1, 1, 1]
Q_HOME = np.array([1.4, -0.2, 0.0, 1.9, 0.0, -0.8, 0.0])  # sims/bench/planning.py HOME


def _human(hand=None, x=1.5):
    targets = {"right": np.asarray(hand)} if hand is not None else None
    pelvis = [x, 0.05, MODEL.standing_pelvis_height]
    return MODEL.state("alice", pelvis, yaw=np.pi, hand_targets=targets)


@pytest.fixture(scope="module")
def planner():
    return HumanAwarePlanner()


def _check_trajectory(planner, traj):
    """Limits (exact peaks and 5 ms samples) and collisions (5 ms samples)."""
    ts = np.arange(0.0, traj.duration, 0.005)
    q, qd, qdd = (traj.sample(ts, k) for k in range(3))
    assert np.all(np.abs(q) <= lwr.POSITION_LIMITS)
    tol = 1 + 1e-6
    assert np.all(traj.peak(1) <= lwr.PLAN_VELOCITY * tol)
    assert np.all(traj.peak(2) <= lwr.PLAN_ACCELERATION * tol)
    assert np.all(np.abs(qd) <= lwr.PLAN_VELOCITY * tol)
    assert np.all(np.abs(qdd) <= lwr.PLAN_ACCELERATION * tol)
    assert np.all(planner.scene.configs_free(q))


def test_pick_then_give_respect_limits_and_are_collision_free(planner):
    humans = {"alice": _human(hand=[1.05, 0.15, 1.1])}
    pick = planner.plan(PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, "tape_box")), Q0, humans)
    assert pick.status == READY, pick.reason
    np.testing.assert_allclose(pick.trajectory.start, Q0, atol=1e-9)
    _check_trajectory(planner, pick.trajectory)
    # the tool ends at the grasp: the box centre (0.6, 0.1, 0.8) + the grasp's height offset
    tool = planner.scene.X_W_tool(pick.trajectory.end).translation()
    assert np.linalg.norm(tool[:2] - [0.6, 0.1]) < 0.005 and 0.79 < tool[2] < 0.84
    give = planner.plan(
        PlanRequest(2, GIVE, "give", Goal(GOAL_HANDOVER, human="alice", hand="right"), "tape_box"),
        pick.trajectory.end,
        humans,
    )
    assert give.status == READY, give.reason
    _check_trajectory(planner, give.trajectory)  # with the box carried at its grasp
    # the hand is 1.06 m from the shoulder, at the arm's reach: the farthest offset (7 cm)
    p = np.array(dict(give.info)["transfer_point"])
    np.testing.assert_allclose(np.linalg.norm(p - humans["alice"].hands["right"]), 0.07, atol=1e-6)
    assert dict(give.info)["min_human_clearance"] >= planner.config.collision.human_clearance


def test_trrt_cost_below_rrtconnect_with_human_beside_the_straight_route():
    # The human's hand reaches into the sweep: the straight route is blocked and both planners
    # go round. With the distance cost dominant (squared, weight 4) and the same smoothing
    # budget (100 shortcuts + 100 perturbations; by cost for T-RRT, by length for RRTConnect,
    # which has no cost), T-RRT keeps away from the human, RRTConnect hugs the clearance.
    # Iteration-bound (30 s time limits never hit): deterministic.
    humans = {"alice": _human(hand=[0.75, 0.0, 1.0], x=1.2)}
    costs, clearance = {}, {}
    for algorithm, tag in (("trrt", TRRT()), ("rrtconnect", RRTConnect())):
        config = PlannerConfig(
            algorithm=tag,
            weights=[4.0, 1.0],
            distance_power=2.0,
            reach_weight=0.0,
            time_limit_s=30.0,
            smoothing_time_s=30.0,
            shortcut_iterations=100,
            perturb_iterations=100,
        )
        p = HumanAwarePlanner(config=config)
        results = [
            p.plan(PlanRequest(i, PICK, "x", Goal(GOAL_CONFIG, q=tuple(QB))), QA, humans)
            for i in range(1, 5)
        ]
        assert all(r.status == READY for r in results), [r.reason for r in results]
        costs[algorithm] = np.mean([r.cost for r in results])
        clearance[algorithm] = np.mean([dict(r.info)["min_human_clearance"] for r in results])
    assert costs["trrt"] < costs["rrtconnect"]
    assert clearance["trrt"] > 2.0 * clearance["rrtconnect"]


def test_unreachable_target_fails_with_a_reason(planner):
    far = PlanRequest(3, PICK, "x", Goal("offset", offset=(1.5, 0.0, 0.0)))
    r = planner.plan(far, Q0, {})
    assert r.status == FAILED and r.reason == "no IK for goal" and r.trajectory is None
    r = planner.plan(PlanRequest(4, PICK, "x", Goal(GOAL_GRASP, "no_such_box")), Q0, {})
    assert r.status == FAILED and "unknown object" in r.reason
    # a goal in collision: the elbow folded down into the table
    r = planner.plan(
        PlanRequest(5, PICK, "x", Goal(GOAL_CONFIG, q=(0, -1.9, 0, 0, 0, 0, 0))), Q0, {}
    )
    assert r.status == FAILED and r.reason == "goal in collision"


def test_no_path_within_time_limit():
    humans = {"alice": _human(hand=[0.75, 0.0, 1.0], x=1.2)}  # blocks the straight sweep
    p = HumanAwarePlanner(config=PlannerConfig(time_limit_s=1e-6))
    r = p.plan(PlanRequest(1, PICK, "x", Goal(GOAL_CONFIG, q=tuple(QB))), QA, humans)
    assert r.status == FAILED and r.reason == "no path within time limit"


def test_same_seed_same_plan():
    humans = {"alice": _human(hand=[0.75, 0.0, 1.0], x=1.2)}
    request = PlanRequest(7, PICK, "x", Goal(GOAL_CONFIG, q=tuple(QB)))
    config = PlannerConfig(time_limit_s=30.0, smoothing_time_s=30.0)  # iteration-bound
    paths = [
        dict(HumanAwarePlanner(config=config).plan(request, QA, humans).info)["path"]
        for _ in range(2)
    ]
    np.testing.assert_array_equal(paths[0], paths[1])


def _run(latency: str):
    system = Planner(["alice"], config=PlannerConfig(latency=latency))
    context = system.CreateDefaultContext()
    request = PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, "tape_box"))
    system.GetInputPort("plan_request").FixValue(context, request)
    system.GetInputPort("arm_state").FixValue(context, np.concatenate([Q0, np.zeros(7)]))
    system.GetInputPort("human_alice").FixValue(context, _human())
    system.GetInputPort("held_by").FixValue(context, {})
    simulator = Simulator(system, context)
    log = []
    for k in range(1, 200):
        simulator.AdvanceTo(0.01 * k)
        result = system.GetOutputPort("plan").Eval(context)
        log.append((context.get_time(), result))
        if result.status == READY:
            return log
    return log


def test_leaf_system_instant_latency():
    log = _run("instant")
    t, result = log[0]
    assert result.request_id == 1 and result.status == READY  # after the first update


def test_leaf_system_measured_latency():
    log = _run("measured")
    t_ready, result = log[-1]
    assert result.status == READY
    assert all(r.status == PLANNING and r.request_id == 1 for _, r in log[:-1])
    # published at the first 10 ms update at or after the planning's wall time
    assert result.plan_time_s <= t_ready + 1e-9 < result.plan_time_s + 0.02


def test_leaf_system_takes_object_poses_from_the_plant():
    builder = DiagramBuilder()
    station = add_station(builder, StationConfig())
    planner = builder.AddSystem(Planner(["alice"], station_plant=station.plant))
    builder.Connect(station.plant.get_body_poses_output_port(), planner.GetInputPort("body_poses"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = station.plant.GetMyMutableContextFromRoot(context)
    moved = RigidTransform([0.65, 0.20, 0.80])  # the tape box 5 cm further and 10 cm left
    station.plant.SetFreeBodyPose(plant_context, station.object_bodies["tape_box"], moved)
    pc = planner.GetMyMutableContextFromRoot(context)
    request = PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, "tape_box"))
    planner.GetInputPort("plan_request").FixValue(pc, request)
    planner.GetInputPort("arm_state").FixValue(pc, np.concatenate([Q0, np.zeros(7)]))
    planner.GetInputPort("human_alice").FixValue(pc, _human())
    planner.GetInputPort("held_by").FixValue(pc, {})
    Simulator(diagram, context).AdvanceTo(0.005)  # the t = 0 update only
    state = pc.get_abstract_state(0).get_value()
    result = state.published
    assert result.status == READY, result.reason
    tool = planner.core.scene.X_W_tool(result.trajectory.end).translation()
    assert np.linalg.norm(tool[:2] - [0.65, 0.20]) < 0.005
    assert dict(state.grasps)["tape_box"] is not None  # remembered for carrying it


def test_planner_config_validate_names_field():
    with pytest.raises(ValueError, match=r"algorithm must be !TRRT \{\} or !RRTConnect \{\}"):
        PlannerConfig(algorithm="rrtconnect").validate()  # the old string form
    with pytest.raises(ValueError, match="hand_out_of_reach"):
        PlannerConfig(hand_out_of_reach="wait").validate()
    with pytest.raises(ValueError, match="smoothing_criterion"):
        PlannerConfig(smoothing_criterion="length").validate()
    with pytest.raises(ValueError, match="direct_excess_work"):
        PlannerConfig(direct_excess_work=-0.1).validate()


def test_excess_work_by_hand():
    # cost = q0 along 0 → 1 → 0.5: rises 1, unavoidable rise 0.5, excess 0.5; downhill 1 → 0
    # has none.
    def cost(q):
        return np.atleast_2d(q)[:, 0].copy()

    path = np.array([[0.0], [1.0], [0.5]])
    assert HumanAwarePlanner.excess_work(path, cost) == pytest.approx(0.5)
    assert HumanAwarePlanner.excess_work(np.array([[1.0], [0.0]]), cost) == pytest.approx(0.0)


def test_work_criterion_searches_a_free_edge_that_climbs_and_does_no_worse():
    # Alice across the table, facing the middle of the sweep QA -> QB (free straight edge,
    # cost up then down): by the integral the edge is kept unsearched; by work its rise above
    # the unavoidable one triggers T-RRT, and the result's mechanical work is at most the
    # straight edge's (the edge is the fallback).
    humans = {"alice": _human(x=1.3)}
    request = PlanRequest(1, PICK, "x", Goal(GOAL_CONFIG, q=tuple(QB)))
    runs = {}
    for criterion in ("integral", "work"):
        p = HumanAwarePlanner(config=PlannerConfig(smoothing_criterion=criterion), seed=3)
        runs[criterion] = p.plan(request, QA, humans)
        assert runs[criterion].status == READY, runs[criterion].reason
    straight = np.array([QA, QB])
    cost = p.cost_function(humans.values(), None)
    assert p.excess_work(straight, cost) > p.config.direct_excess_work
    assert dict(runs["integral"].info)["search_time_s"] == 0.0
    assert dict(runs["work"].info)["search_time_s"] > 0.0
    assert dict(runs["work"].info)["mechanical_work"] <= mechanical_work(straight, cost) + 1e-9


def _held_centre(planner, q):
    X = planner.scene.X_W_tool(q)
    return X.translation() + X.rotation().matrix() @ planner.scene.X_tool_held.translation()


def _give(planner, humans, request_id=20):
    pick = planner.plan(
        PlanRequest(request_id, PICK, "approach", Goal(GOAL_GRASP, "tape_box")), Q0, humans
    )
    goal = Goal(GOAL_HANDOVER, object="tape_box", human="alice", hand="right")
    request = PlanRequest(request_id + 1, GIVE, "reach", goal, "tape_box")
    return planner.plan(request, pick.trajectory.end, humans)


def test_give_brings_the_object_into_the_hand(planner):
    # hand at (0.95, 0.15, 1.1): u (shoulder to hand, horizontal) = (0.95, 0.15)/0.962; the
    # first offset, 5 cm, puts the object centre at hand - 0.05 u = (0.901, 0.142, 1.1)
    humans = {"alice": _human(hand=[0.95, 0.15, 1.1])}
    hand = humans["alice"].hands["right"]
    give = _give(planner, humans)
    assert give.status == READY, give.reason
    _check_trajectory(planner, give.trajectory)
    centre = _held_centre(planner, give.trajectory.end)
    u = np.array([0.95, 0.15, 0.0]) / np.hypot(0.95, 0.15)
    np.testing.assert_allclose(centre, hand - 0.05 * u, atol=0.004)  # 2 mm IK tolerance
    assert 0.03 <= np.linalg.norm(centre - hand) <= 0.055 <= planner.config.in_hand_distance
    # approached from the robot's side: the last 10 cm straight along u
    path = dict(give.info)["path"]
    step = _held_centre(planner, path[-1]) - _held_centre(planner, path[-2])
    np.testing.assert_allclose(step, 0.10 * u, atol=0.01)
    # the fingers do not touch the hand; every other body part keeps the 0.10 m clearance
    qs = give.trajectory.sample(np.linspace(0.0, give.trajectory.duration, 50))
    assert np.all(planner.scene.hand_clearance(qs) >= 0.0)
    assert dict(give.info)["min_human_clearance"] >= 0.10
    # the retract starts at the hand (exempt: within handover_zone of the tool)
    retract = planner.plan(
        PlanRequest(22, GIVE, "retract", Goal(GOAL_CONFIG, q=tuple(Q0))),
        give.trajectory.end,
        humans,
    )
    assert retract.status == READY, retract.reason


def test_give_to_a_hand_out_of_reach_fails_naming_the_transfer_point(planner):
    # hand at (1.63, 0.11, 1.12): 1.63 m from the shoulder, twice the reach
    humans = {"alice": _human(hand=[1.6, 0.1, 1.1], x=2.2)}
    give = _give(planner, humans, 30)
    assert give.status == FAILED and give.reason.startswith("hand out of reach, transfer point")
    # the Table 2 protocol: the object is presented at that transfer point instead
    config = PlannerConfig(hand_out_of_reach="transfer_point")
    give = _give(HumanAwarePlanner(config=config, costmaps=planner._reach), humans, 30)
    assert give.status == READY and dict(give.info)["hand_out_of_reach"]
    p = np.array(dict(give.info)["transfer_point"])
    assert np.linalg.norm(p - [0.0, 0.0, 1.06]) <= config.transfer.robot_reach


def test_receive_grasps_the_object_in_the_hand(planner):
    # the tape box (0.06 x 0.06 x 0.10) stands on the palm of the hand at (0.8, 0.1, 1.05):
    # hand below the object (v = (0, 0, -1)): a top grasp (a.v = 1) or the side grasp from
    # the robot (a.v = 0); never from below
    h = MODEL.state("alice", [1.3, 0.05, MODEL.standing_pelvis_height], yaw=np.pi,
                    hand_targets={"right": np.array([0.8, 0.1, 1.05])})  # fmt: skip
    hand = h.hands["right"]
    centre = hand + [0.0, 0.0, 0.08]
    planner.scene.hold(None)  # as the Planner system does before taking the plant's poses
    planner.scene.set_object_pose("tape_box", RigidTransform(centre))
    try:
        goal = Goal(GOAL_HANDOVER, object="tape_box", human="alice", hand="right")
        request = PlanRequest(40, RECEIVE, "reach", goal, None)
        r = planner.plan(request, Q0, {"alice": h}, held_by={"tape_box": "alice/right"})
        assert r.status == READY, r.reason
        assert dict(r.info)["grasp"].startswith(("top", "side180"))
        X = planner.scene.X_W_tool(r.trajectory.end)
        dz = 0.03 if dict(r.info)["grasp"].endswith("dz3") else 0.0
        np.testing.assert_allclose(X.translation(), centre + [0, 0, dz], atol=0.004)
        assert X.rotation().col(2) @ [0.0, 0.0, -1.0] >= -0.03
        qs = r.trajectory.sample(np.linspace(0.0, r.trajectory.duration, 50))
        assert np.all(planner.scene.hand_clearance(qs) >= 0.0)
        # not in the hand (held_by says so): the robot goes to a transfer point instead
        r = planner.plan(
            PlanRequest(41, RECEIVE, "reach", goal, None), Q0, {"alice": h}, held_by={}
        )
        assert r.status == READY and "grasp" not in dict(r.info)
    finally:
        planner.scene.set_object_pose("tape_box", object_pose(StationConfig().objects[0]))


def test_receive_of_an_object_offered_out_of_reach_fails_naming_it(planner):
    # campaign seed 5 episode 133: the bottle held at (0.87, 0.41, 1.03), 0.96 m from the
    # shoulder (0, 0, 1.06) beyond the tool's 0.80 m reach: a failure that says so
    h = MODEL.state("alice", [1.35, 0.35, MODEL.standing_pelvis_height], yaw=np.pi,
                    hand_targets={"right": np.array([0.87, 0.41, 0.95])})  # fmt: skip
    planner.scene.hold(None)
    planner.scene.set_object_pose("tape_box", RigidTransform([0.87, 0.41, 1.03]))
    try:
        goal = Goal(GOAL_HANDOVER, object="tape_box", human="alice", hand="right")
        r = planner.plan(PlanRequest(42, RECEIVE, "reach", goal, None), Q0, {"alice": h},
                         held_by={"tape_box": "alice/right"})  # fmt: skip
        assert r.status == FAILED
        assert r.reason == (
            "the tape_box in alice's right hand is out of reach (0.96 m from the shoulder, "
            "reach 0.80 m)"
        )
    finally:
        planner.scene.set_object_pose("tape_box", object_pose(StationConfig().objects[0]))


def test_lift_of_an_object_pressed_into_the_table(planner):
    # the tape box rests on the table (centre 0.80, box bottom 0.75, its support spheres
    # 1 mm lower); grasped where it rests (the Planner measures the grasp from the plant), its
    # 5 mm-shrunk box is 5 mm clear and the spheres (r 4 mm < 5 mm) are left out: free.
    # Pressed 8 mm into the table, the 5 mm shrink leaves the bottom 3 mm in it, "start in
    # collision"; the planner shrinks it by 10 mm (2 mm clear) and lifts.
    pick = planner.plan(PlanRequest(50, PICK, "approach", Goal(GOAL_GRASP, "tape_box")), Q0, {})
    q = pick.trajectory.end
    X_W_tool = planner.scene.X_W_tool(q)
    lift = PlanRequest(51, PICK, "lift", Goal(GOAL_OFFSET, offset=(0.0, 0.0, 0.15)), "tape_box")
    for dz in (0.0, 0.008):
        planner.grasps["tape_box"] = X_W_tool.inverse() @ RigidTransform([0.6, 0.1, 0.8 - dz])
        planner.scene.hold("tape_box", planner.grasps["tape_box"])
        assert planner.scene.is_free(q) == (dz == 0.0)  # the 5 mm shrink alone
        r = planner.plan(lift, q, {})
        assert r.status == READY, r.reason
        tool = planner.scene.X_W_tool(r.trajectory.end).translation()
        np.testing.assert_allclose(tool - X_W_tool.translation(), [0, 0, 0.15], atol=0.004)
    planner.scene.hold(None)


def test_a_held_box_keeps_the_transfer_clearance_except_from_where_it_starts():
    # The cube is put 5 mm under the held tape box at Q0: with the default transfer clearance
    # (1 cm) Q0 is a goal in collision, with 0 it is planned. Lifted from the table (the
    # 5 mm-shrunk box 5 mm above it), the table's clearance is that distance less 1 mm
    # (0.004 m: the box may only move away), the basket's stays 0.01 m.
    def cube_gap(p):
        clearance = p.scene.checker.CalcRobotClearance(p.scene.full_q(Q0), 1.0)
        rows = zip(clearance.robot_indices(), clearance.other_indices(), clearance.distances())
        cube, palm = p.scene.objects["cube"].index(), p.scene.palm.index()
        return min(d for r, o, d in rows if r == palm and o == cube)

    goal = PlanRequest(1, PLACE, "x", Goal(GOAL_CONFIG, q=tuple(Q0)), "tape_box")
    for clearance, status in ((0.01, FAILED), (0.0, READY)):
        p = HumanAwarePlanner(config=PlannerConfig(transfer_clearance=clearance))
        below = p.scene.X_W_tool(Q0).translation() - [0.0, 0.0, 0.3]
        p.scene.set_object_pose("cube", RigidTransform(below))
        p.scene.hold("tape_box")
        gap = cube_gap(p)
        p.scene.hold(None)
        p.scene.set_object_pose("cube", RigidTransform(below + [0.0, 0.0, gap - 0.005]))
        p.scene.hold("tape_box")
        assert cube_gap(p) == pytest.approx(0.005, abs=1e-4)
        r = p.plan(goal, QA, {})
        assert r.status == status, r.reason
    p = HumanAwarePlanner()
    q = p.plan(
        PlanRequest(2, PICK, "approach", Goal(GOAL_GRASP, "tape_box")), Q0, {}
    ).trajectory.end
    p.grasps["tape_box"] = p.scene.X_W_tool(q).inverse() @ RigidTransform([0.6, 0.1, 0.8])
    lift = PlanRequest(3, PICK, "lift", Goal(GOAL_OFFSET, offset=(0.0, 0.0, 0.15)), "tape_box")
    assert p.plan(lift, q, {}).status == READY
    padding = p.scene.checker.GetPaddingBetween
    palm, bodies = p.scene.palm, p.scene.plant.GetBodyByName
    assert padding(palm, bodies("table")) == pytest.approx(0.004, abs=5e-4)
    assert padding(palm, bodies("basket")) == 0.01


def test_exempt_hand_keeps_only_the_no_touch_check(planner):
    # a hand sphere (r 0.025 x 1.75 = 0.04375) on the tool axis 6 cm beyond the tool, the
    # wrist 15 cm and the elbow 40 cm beyond: nearest robot part is a finger pad's end
    # (tool frame y 0.045 + 0.006, z 0.02, r 0.0117):
    # sqrt(0.051^2 + 0.04^2) - 0.0117 - 0.04375 = 0.00937 m; the gripper capsule (r 0.05 to
    # the tool) would overlap it: 0.06 - 0.05 - 0.04375 = -0.03375
    scene = planner.scene
    X = scene.X_W_tool(Q0)
    z = X.rotation().col(2)
    far = X.translation() + 2.0 * z + [0.0, 0.0, 0.5]
    h = HumanState(
        "alice", pelvis=far, head=far, eye=far, feet=far, shoulders={"right": far},
        elbows={"right": X.translation() + 0.40 * z},
        wrists={"right": X.translation() + 0.15 * z},
        hands={"right": X.translation() + 0.06 * z},
    )  # fmt: skip
    scene.set_humans([h])
    np.testing.assert_allclose(scene.human_clearance(Q0, everyone=True), -0.03375, atol=1e-4)
    assert scene.hand_clearance(Q0)[0] == np.inf
    scene.set_humans([h], exempt=[("alice", "right")])
    np.testing.assert_allclose(scene.hand_clearance(Q0), 0.00937, atol=1e-4)
    assert scene.human_clearance(Q0, everyone=True)[0] > 0.10  # the upper arm, far
    assert scene.human_free(Q0)[0]
    scene.set_humans([])


def test_start_touching_an_object_in_a_hand_is_allowed(planner):
    # the tape box (half width 0.03) 4.5 cm along the tool y from the tool: it overlaps the
    # open left pad (inner face at 0.045): a start in contact. Held by a hand (the human
    # brought it there), the contact is allowed; lying there on its own it is not.
    scene = planner.scene
    scene.hold(None)
    X = scene.X_W_tool(Q0)
    scene.set_object_pose("tape_box", RigidTransform(X.translation() + 0.045 * X.rotation().col(1)))
    try:
        request = PlanRequest(60, PICK, "retract", Goal(GOAL_CONFIG, q=tuple(QA)))
        r = planner.plan(request, Q0, {}, held_by={"tape_box": "alice/right"})
        assert r.status == READY, r.reason
        r = planner.plan(request, Q0, {}, held_by={})
        assert r.status == FAILED and r.reason == "start in collision"
    finally:
        scene.allow_contacts(None)
        scene.set_object_pose("tape_box", object_pose(StationConfig().objects[0]))


def test_retreat_backs_the_tool_away_from_the_hand(planner):
    # Alice's right hand held out in front of the tool (which is at (0.58, 0, 1.14)); the
    # retreat (0.2 back, 0 left, 0.05 up) moves the tool 0.2 m along the horizontal direction
    # from the hand to the shoulder (0, 0, 1.06) and 0.05 m up.
    alice = _human(hand=[0.95, 0.0, 1.1], x=1.45)
    hand = np.asarray(alice.hands["right"])
    back = -hand[:2] / np.hypot(*hand[:2])
    goal = Goal(GOAL_RETREAT, human="alice", hand="right", offset=(0.2, 0.0, 0.05))
    before = planner.scene.X_W_tool(Q0).translation()
    for humans in ({"alice": alice}, {}):  # without the hand: back from the tool (-x here)
        r = planner.plan(PlanRequest(7, GIVE, "retract", goal), Q0, humans)
        assert r.status == READY, r.reason
        after = planner.scene.X_W_tool(r.trajectory.end).translation()
        u = back if humans else np.array([-1.0, 0.0])
        np.testing.assert_allclose(after - before, [*(0.2 * u), 0.05], atol=0.005)


def test_a_hand_next_to_the_standing_arm_is_exempt_at_the_start_a_body_is_not(planner):
    # Alice beside the arm holds her right hand 0.08 m from the upper arm (clearance 0.1 m),
    # 0.30 m from the tool (beyond the handover zone): the arm may still move (the hand is
    # exempt for the request, not to be touched). Standing with her body that near, no.
    goal = Goal(GOAL_CONFIG, q=(0.3, -0.5, 0.0, 1.3, 0.0, -1.3, 0.0))
    pelvis = [0.5, -0.75, MODEL.standing_pelvis_height]
    hand = MODEL.state("alice", pelvis, yaw=np.pi / 2, hand_targets={"right": [0.25, -0.2, 1.3]})
    planner.scene.set_humans([hand])
    assert 0.05 < planner.scene.human_clearance(Q0[None])[0] < 0.1
    r = planner.plan(PlanRequest(9, PICK, "x", goal), Q0, {"alice": hand})
    assert r.status == READY, r.reason
    qs = r.trajectory.sample(np.linspace(0.0, r.trajectory.duration, 50))
    assert np.all(planner.scene.hand_clearance(qs) >= 0.0)
    body = MODEL.state("alice", [0.45, -0.28, MODEL.standing_pelvis_height], yaw=np.pi / 2)
    planner.scene.set_humans([body])
    assert planner.scene.human_clearance(Q0[None])[0] < 0.1
    r = planner.plan(PlanRequest(10, PICK, "x", goal), Q0, {"alice": body})
    assert (r.status, r.reason) == (FAILED, "start in collision")


def test_a_start_touching_the_handover_hand_may_only_move_away(planner):
    # Alice's hand (a 4.4 cm sphere) right at the tool, as after a handover seen with noise:
    # the fingers are inside it at the start (hand clearance < 0, the exempt hands' bound
    # is 0). The retreat is still planned, and no sample of it comes nearer the hand than
    # the start.
    alice = _human(hand=[0.6, 0.03, 1.2], x=1.0)
    planner.scene.set_humans([alice], [("alice", "right")])
    start = planner.scene.hand_clearance(Q0[None])[0]
    assert start < 0.0
    goal = Goal(GOAL_RETREAT, human="alice", hand="right", offset=(0.2, 0.0, 0.05))
    r = planner.plan(PlanRequest(11, RECEIVE, "retract", goal), Q0, {"alice": alice})
    assert r.status == READY, r.reason
    qs = r.trajectory.sample(np.linspace(0.0, r.trajectory.duration, 50))
    assert np.min(planner.scene.hand_clearance(qs)) >= start - 1e-3
    assert planner.scene.hand_clearance(qs[-1:])[0] > start + 0.1


@pytest.mark.parametrize("clearance", [0.0, 0.01])
def test_a_collision_thinner_than_the_edge_checks_is_found_and_planned_round(clearance):
    # Seen in a sims/bench/planning.py sweep trial (nobody near the arm): after the pick of
    # the tape box at (0.577, 0.118) from HOME, the straight edge from the grasp to the place
    # above the basket is free at the search's 0.03 rad checks, but its configurations about
    # 0.68-0.71 of the way (0.02 of 0.73 rad) collide. Before the fine checks every attempt
    # returned that edge and failed the timed check ("timed trajectory in collision" on a
    # feasible problem). Now the edge is found blocked at 0.0075 rad and the place plans
    # round it, collision-free on 5 ms samples. With the transfer clearance (1 cm, the
    # default) the region widens to 0.66-0.77 of the way (0.075 rad): the 0.03 rad checks
    # find it.
    station = StationConfig()
    station.objects[0].xyz = [0.5769664756175776, 0.11750286559552019, 0.8]
    config = PlannerConfig(algorithm=RRTConnect(), transfer_clearance=clearance)
    p = HumanAwarePlanner(station, config)
    humans = {}
    pick = p.plan(PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, "tape_box")), Q_HOME, humans)
    assert pick.status == READY, pick.reason
    request = PlanRequest(2, PLACE, "place", Goal(GOAL_PLACE, target="basket"), "tape_box")
    place = p.plan(request, pick.trajectory.end, humans)
    assert place.status == READY, place.reason
    problem = p.resolve(request, pick.trajectory.end, humans)
    edge = np.array([problem.start, problem.goal])
    assert p.scene.edge_free(*edge, 0.03) == (clearance == 0.0)
    assert not p.scene.edge_free(*edge, p.config.collision.fine_edge_step)
    u = np.linspace(0.0, 1.0, 365)  # 0.002 rad apart
    bad = u[~p.scene.configs_free(edge[0] + u[:, None] * (edge[1] - edge[0]))]
    low, high = (0.66, 0.72) if clearance == 0.0 else (0.64, 0.78)
    assert low < bad.min() and bad.max() < high and bad.max() - bad.min() > 4 * clearance
    _check_trajectory(p, place.trajectory)
    assert p.scene.edge_step_override is None  # reset after the request


# --- online replanning around people (PlannerConfig.replan, attn_drake/planning/replan.py) ---


def test_remaining_times_map_a_stretched_run_onto_the_plan():
    from attn_drake.planning.replan import remaining_times

    # A 2 s plan run stretched to 4 s: tau 3 s of the run is 1.5 s of the plan.
    np.testing.assert_allclose(remaining_times(3.0, 4.0, 2.0, 0.2), [1.5, 1.7, 1.9, 2.0])
    assert len(remaining_times(0.0, 0.0, 2.0, 0.2)) == 0


def _replanning(replan=True):
    """The Planner with the sweep QA -> QB published READY (nobody near at plan time)."""
    system = Planner(["alice"], config=PlannerConfig(replan=replan))
    context = system.CreateDefaultContext()
    request = PlanRequest(1, PICK, "x", Goal(GOAL_CONFIG, q=tuple(QB)))
    system.GetInputPort("plan_request").FixValue(context, request)
    system.GetInputPort("arm_state").FixValue(context, np.concatenate([QA, np.zeros(7)]))
    system.GetInputPort("human_alice").FixValue(context, _human(x=2.5))
    system.GetInputPort("held_by").FixValue(context, {})
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.005)
    plan = system.GetOutputPort("plan").Eval(context)
    assert plan.status == READY, plan.reason
    return system, context, simulator, plan


def test_a_hand_moved_into_the_rest_of_the_path_asks_for_a_replan():
    # The sweep swings the tool from (0.60, 0.51) to (0.60, -0.51) at 0.95 m, through
    # (0.79, 0, 0.95) half-way; at tau = 0 the arm is at QA. alice standing across the table
    # at x = 1.2 with her hands down keeps 0.23 m from the whole trajectory: nothing happens.
    # Her hand held at the tool's half-way point (clearance -0.08 m there, 0.41 m from the arm
    # now) is in the rest of the path: at the next check (every 0.05 s) the plan turns FAILED
    # "replan: path blocked by alice". With replan off the same hand changes nothing.
    system, context, simulator, plan = _replanning()
    traj = plan.trajectory
    mid = system.core.scene.X_W_tool(traj.sample(np.array([traj.duration / 2]))[0]).translation()
    # the tool half-way is at (0.79, 0.00, 0.95), 0.54 m from where it is now (QA)
    start = system.core.scene.X_W_tool(QA).translation()
    assert np.linalg.norm(mid - start) > 0.5
    progress = system.GetInputPort("progress")
    progress.FixValue(context, [0.0, traj.duration, 1.0, 0.0])
    system.GetInputPort("human_alice").FixValue(context, _human(x=1.2))
    simulator.AdvanceTo(0.105)
    assert system.GetOutputPort("plan").Eval(context).status == READY
    system.GetInputPort("human_alice").FixValue(context, _human(hand=mid, x=1.2))
    simulator.AdvanceTo(0.205)
    result = system.GetOutputPort("plan").Eval(context)
    assert (result.request_id, result.status) == (1, FAILED)
    assert result.reason == "replan: path blocked by alice"

    system, context, simulator, plan = _replanning(replan=False)
    system.GetInputPort("progress").FixValue(context, [0.0, plan.trajectory.duration, 1.0, 0.0])
    system.GetInputPort("human_alice").FixValue(context, _human(hand=mid, x=1.2))
    simulator.AdvanceTo(0.205)
    assert system.GetOutputPort("plan").Eval(context).status == READY


def test_a_handover_hand_that_shifts_under_the_grasp_is_not_a_blocker(planner):
    # The give of test_give_brings_the_object_into_the_hand (alice's right hand at (0.95,
    # 0.15, 1.1), the box's centre ending 5 cm before it). Her hand perceived 5 cm nearer
    # the robot along u (1.6 sigma of episode 663's 3.2 cm tracker) overlaps the fingers by
    # 1.1 mm at the path's end: that hand is the handover's target (exempt), so the path is
    # not blocked (the old check, any exempt hand's clearance, asked for a replan at every
    # check); her body keeps 0.26 m. Her left hand held half-way along the path is not
    # exempt: a blocker.
    humans = {"alice": _human(hand=[0.95, 0.15, 1.1])}
    give = _give(planner, humans)
    assert give.status == READY, give.reason
    traj = give.trajectory
    qs = traj.sample(np.linspace(0.0, traj.duration, 60))
    goal = Goal(GOAL_HANDOVER, object="tape_box", human="alice", hand="right")
    request = PlanRequest(21, GIVE, "reach", goal, "tape_box")
    u = np.array([0.95, 0.15, 0.0]) / np.hypot(0.95, 0.15)
    shifted = {"alice": _human(hand=np.array([0.95, 0.15, 1.1]) - 0.05 * u)}
    planner.scene.set_humans(list(shifted.values()), planner.exempt_hands(request, qs[0], shifted))
    assert planner.scene.hand_clearance(qs[-1:])[0] == pytest.approx(-0.0011, abs=5e-4)
    free = planner.scene.human_free(qs)
    assert free[0] and not free[-1]  # the old rule's "blocked"
    assert planner.blocker(request, qs[0], shifted, qs[1:]) is None
    mid = planner.scene.X_W_tool(qs[30]).translation()
    both = MODEL.state(
        "alice", [1.5, 0.05, MODEL.standing_pelvis_height], yaw=np.pi,
        hand_targets={"right": np.array([0.95, 0.15, 1.1]), "left": mid},
    )  # fmt: skip
    start = planner.scene.X_W_tool(qs[0]).translation()  # 0.29 m away: beyond handover_zone
    assert np.linalg.norm(mid - start) > planner.config.handover_zone
    assert planner.blocker(request, qs[0], {"alice": both}, qs[1:]) == "alice"


def test_the_executive_plans_the_step_again_on_a_replan():
    from attn_drake.assessment import Assessment, ObjectAssessment
    from attn_drake.behaviors import BehaviorStatus, Target
    from attn_drake.executive import Executive, ExecutiveState
    from attn_drake.params import AttentionParams

    ex = Executive(AttentionParams(), tuple(Q0))
    target = Target(object="tape_box", place="basket")
    place = {  # activated every cycle, so three cycles pass the repeat filter
        "place": BehaviorStatus(
            "place", activated=True, released=True, level=8, alpha=0.8, target=target
        )
    }
    a = Assessment(
        objects=(ObjectAssessment("tape_box", d_go=0.3, c_reach_ro=0.2, held_by="robot"),),
        holding="tape_box",
    )
    state, t = ExecutiveState(), 0.0
    for _ in range(3):
        t += 0.01
        state, out = ex.step(state, place, a, None, (0.0, 0.0, 0.0, 0.0), t)
    assert (state.task, state.step, state.request.request_id) == (PLACE, "approach", 1)

    class Traj:
        duration = 2.0

    running = (0.5, 2.0, 1.0, 0.0)
    state, out = ex.step(state, place, a, PlanResult(1, READY, trajectory=Traj()), running, t)
    state, out = ex.step(state, place, a, PlanResult(1, READY, trajectory=Traj()), running, t)
    replan = PlanResult(1, FAILED, "replan: path blocked by fay")
    state, out = ex.step(state, place, a, replan, running, t + 0.01)
    # the same step asked again (request 2, same goal), no plan failure counted, the arm held
    assert (state.task, state.step, state.request.request_id) == (PLACE, "approach", 2)
    assert out.plan_request.goal == Goal(GOAL_PLACE, object="tape_box", target="basket")
    assert state.plan_failures == 0 and out.alpha == 0.0 and not state.phases
    # any other failure ends the task
    state, out = ex.step(state, place, a, PlanResult(2, FAILED, "no IK for goal"), running, t)
    assert state.phases[-1].reason == "planning failed: no IK for goal"


def test_trrt_keeps_the_torso_further_and_costs_less_than_rrtconnect_in_a_sweep_layout():
    # sims/bench/planning.py's human-in-the-sweep trial 6: the person stands at the table's
    # left side 0.50 m (eq. 1) from the straight HOME-to-box route, looking at it, the right
    # hand held out over the table's left edge into that route (it stops at (0.39, 0.47,
    # 0.94)): the straight edge is blocked and both planners search. Measured over requests
    # 1-12 (seeds derive(0, request, 0)), iteration-bound (30 s limits never hit), default
    # eq.-(19) weights:
    #   eq.-19 integral  T-RRT mean 3.503 (3.08-4.18), RRTConnect 4.003 (3.16-5.46): 0.875;
    #   torso distance (smallest eq.-1 c_dist of elbow, wrist and tool to the head-feet axis
    #   along the trajectory) T-RRT mean 0.313 m, RRTConnect 0.257 m: ratio 1.22;
    #   minimum clearance to the body (any part) 0.101-0.117 m for T-RRT, 0.101-0.122 m for
    #   RRTConnect: both pass the held-out hand at the 0.10 m human clearance, because the
    #   distance costmap measures to the torso axis and does not see the hand. So the test
    #   asserts cost ≤ 0.97 × and torso distance ≥ 1.15 ×, not more minimum clearance. Four
    #   requests were too few: with the seeds of the sixth session they gave 0.951 and 1.26,
    #   with today's 0.91 and 1.05.
    from attn_drake.costmaps.exact import distance_cost
    from attn_drake.sims.bench.planning import sweep_layout

    station, human, kind = sweep_layout(6, 0)
    assert (kind["place"], kind["away"], kind["hand"]) == ("pick_left", False, True)
    assert kind["route_distance"] == pytest.approx(0.504, abs=1e-3)
    humans = {"human": human}
    cost, torso, clearance = {}, {}, {}
    for algorithm, tag in (("trrt", TRRT()), ("rrtconnect", RRTConnect())):
        config = PlannerConfig(algorithm=tag, time_limit_s=30.0, smoothing_time_s=30.0)
        p = HumanAwarePlanner(station, config)
        runs = []
        for i in range(1, 13):
            request = PlanRequest(i, PICK, "approach", Goal(GOAL_GRASP, "tape_box"))
            r = p.plan(request, Q_HOME, humans)
            assert r.status == READY and dict(r.info)["search_time_s"] > 0.0, r.reason
            qs = r.trajectory.sample(np.linspace(0.0, r.trajectory.duration, 300))
            poi = p.points_of_interest(qs).reshape(-1, 3)
            d = float(np.min(distance_cost(poi, human.head, human.feet)))
            runs.append((r.cost, d, dict(r.info)["min_human_clearance"]))
        cost[algorithm], torso[algorithm], clearance[algorithm] = np.mean(runs, axis=0)
    assert cost["trrt"] <= 0.97 * cost["rrtconnect"]
    assert torso["trrt"] >= 1.15 * torso["rrtconnect"]
    assert clearance["trrt"] >= 0.10 and clearance["rrtconnect"] >= 0.10


STEP_IN = """
description: "fay reaches over the table into the arm's path while it carries the box"
duration: 70.0
planner: {replan: true, time_limit_s: 10.0}
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: fay
  driver: !ScriptedDriver
    start: [1.20, -0.25, 3.1416]
    actions:
    - {kind: look, toward: tool, duration: 0.5}
    - {kind: reach, at: 17.8, side: right, toward: point, target: [0.68, -0.22, 0.90],
       duration: 0.8}
criteria:
  in_basket: [tape_box]
  phases: [PICK, PLACE]
"""


@pytest.mark.slow
def test_a_person_reaching_into_the_path_mid_place_the_arm_replans_and_places(tmp_path):
    """PICK ends at 17.3 s and PLACE's first approach (2.7 s long at full speed, run slower
    under AVOID) carries the box from above its spot (0.60, 0.10) toward the basket (0.55,
    -0.40), the tool at 0.98-1.0 m. fay, across the table, reaches from 17.8 s and holds her
    hand still from 18.6 s where it stops short, at about (0.74, -0.20, 0.97): 0.17 m from the
    arm then, but the rest of the approach passes 0.01 m from it. The planner sees the rest
    blocked, the executive plans the approach again from where the arm is: a second approach
    trajectory starts while the first is still running, goes round the hand (never within
    0.1 m of her, no contact) and PLACE completes, the box in the basket. Measured with
    replanning off: the arm, held by AVOID at 0.05 m from her hand, gives PLACE up ("given
    up: blocked by fay") after the 20 s stall."""
    from attn_drake.sims.run import simulate
    from attn_drake.sims.scenario import load_scenario

    path = tmp_path / "step_in.yaml"
    path.write_text(STEP_IN)
    scenario = load_scenario(str(path))[1]
    summary = simulate(scenario, "step_in", tmp_path / "out", live_meshcat=False, progress=False)
    with np.load(tmp_path / "out" / "signals.npz") as data:
        t, progress = data["t"], data["time_scaling"]
    phases = summary["phases"]
    assert [(p["task"], p["success"]) for p in phases] == [("PICK", True), ("PLACE", True)]
    assert summary["success"] and summary["contacts"] == 0
    assert summary["min_separation_m"] >= 0.1 - 0.005
    place = phases[1]
    during = (t >= place["start_s"]) & (t <= place["end_s"])
    starts = np.flatnonzero(np.abs(np.diff(progress[:, 1])) > 1e-9) + 1
    starts = [i for i in starts if during[i]]
    # approach, the replanned approach, the retreat (three trajectories, not two), and the
    # first approach was cut short: tau below its duration when the second started
    assert len(starts) == 3
    first, second = starts[0], starts[1]
    assert progress[second - 1, 0] < progress[first, 1] - 0.5
    # the reach (17.8-18.6 s) slows below the 0.15 m/s still speed in its last cycles
    assert 18.4 <= t[second] <= 19.5


def test_a_trrt_search_out_of_budget_falls_back_to_a_collision_only_search():
    # The hand in the sweep blocks the straight edge. With a budget of 40 iterations T-RRT on
    # the costmap does not get round it (seed 1, the planner's seed for request 1: measured
    # "iteration limit"), RRT-Connect (T-RRT without a cost) does in 19: the planner returns
    # that path, smoothed by the cost and checked, instead of "no path".
    from attn_drake.planning.trrt import TRRTConfig, plan_trrt

    humans = {"alice": _human(hand=[0.75, 0.0, 1.0], x=1.2)}
    config = PlannerConfig(trrt=TRRTConfig(max_iterations=40), time_limit_s=30.0)
    p = HumanAwarePlanner(config=config)
    request = PlanRequest(1, PICK, "x", Goal(GOAL_CONFIG, q=tuple(QB)))
    r = p.plan(request, QA, humans)
    assert r.status == READY, r.reason
    assert dict(r.info)["search_fallback"]
    _check_trajectory(p, r.trajectory)
    problem = p.resolve(request, QA, humans)
    budget = TRRTConfig(max_iterations=40, seed=1, time_limit_s=30.0)
    alone = plan_trrt(
        problem.start, problem.goal, p.lower, p.upper, p.scene.is_free, problem.cost, budget,
        p.scene.edge_free,
    )  # fmt: skip
    assert not alone.success and alone.reason == "iteration limit"
