"""Human drivers, the tracker and the human geometry in a Drake diagram."""

import dataclasses
import struct

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import Box, Meshcat, MeshcatVisualizer
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from attn_drake.human import HumanModel, HumanState
from attn_drake.human_config import HumanConfig, InteractiveDriver, ScriptedDriver
from attn_drake.human_script import LEAVE_DISTANCE, Action, Timeline
from attn_drake.mocap_driver import MocapDriver
from attn_drake.sensor_view import SensorView
from attn_drake.systems.human import add_human
from attn_drake.systems.human_drivers import button_name
from attn_drake.systems.human_geometry import PoseMemo, exclude_human_collisions
from attn_drake.systems.tracker import Tracker
from attn_drake.tracking import TrackingConfig, TrackingModel

MODEL = HumanModel()


def _walk_script(**kw):
    return ScriptedDriver(
        start=[4.0, 0.0, np.pi],
        actions=[Action("walk", target=[2.0, 0.0, np.pi], speed=1.0), Action("offer")],
        **kw,
    )


def _build(config, meshcat=None, seed=0, with_box=False, exclude=True):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.01)
    if with_box:
        body = plant.AddRigidBody("box", SpatialInertia.SolidBoxWithMass(1, 0.1, 0.1, 0.1))
        box = Box(0.1, 0.1, 0.1)
        plant.RegisterCollisionGeometry(body, RigidTransform(), box, "box", CoulombFriction())
    plant.Finalize()
    human = add_human(builder, scene_graph, config, meshcat, seeds=(seed, seed + 1))
    if exclude:
        exclude_human_collisions(scene_graph, [human])
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    return diagram, human, scene_graph


def _truth(sim, human):
    return human.human_state.Eval(human.driver.GetMyContextFromRoot(sim.get_context()))


def _perceived(sim, human):
    return human.perceived_human.Eval(human.tracker.GetMyContextFromRoot(sim.get_context()))


# --- scripts (pure) ---------------------------------------------------------------------


def test_unknown_action_kind_is_named():
    with pytest.raises(ValueError, match="'dance'"):
        Action("dance").validate()
    with pytest.raises(ValueError, match="Action.target"):
        Action("walk", target=[1.0]).validate()


def test_yaml_loads_every_driver():
    text = """
name: alice
driver: !ScriptedDriver
  start: [2.0, 0.5, 3.14]
  actions:
  - {kind: walk, target: [1.8, 0.0, 3.14], speed: 0.5}
  - {kind: look, toward: robot}
  - {kind: take, toward: tool, side: right, duration: 0.5}
tracking: {latency_cycles: 3, dropout_intervals: [1.0, 2.0]}
holding: tape_box
"""
    config = yaml_load_typed(schema=HumanConfig, data=text)
    assert config.driver.actions[2].toward == "tool" and config.holding == "tape_box"
    config.validate()
    mocap = yaml_load_typed(schema=HumanConfig, data="driver: !MocapDriver {person: taker}")
    assert isinstance(mocap.driver, MocapDriver) and mocap.driver.person == "taker"
    inter = yaml_load_typed(schema=HumanConfig, data="driver: !InteractiveDriver {step: 0.1}")
    assert isinstance(inter.driver, InteractiveDriver)
    with pytest.raises(ValueError, match="latency_cycles"):
        TrackingConfig(latency_cycles=-1).validate()
    with pytest.raises(ValueError, match="dropout_intervals"):
        TrackingConfig(dropout_intervals=[2.0, 1.0]).validate()


def test_timeline_sequence_and_overlap():
    actions = [
        Action("walk", target=[2.0, 0.0, np.pi], speed=0.5),  # 4 m... 2 m at 0.5 m/s: 4 s
        Action("stand", duration=1.0),  # 4..5
        Action("reach", at=1.0, target=[1.5, 0.3, 1.1], duration=1.0),  # while walking
        Action("leave", speed=1.0),  # from (2, 0): out to 5.5 m along +x, 3.5 s
    ]
    tl = Timeline(actions, MODEL, [4.0, 0.0, np.pi])
    np.testing.assert_allclose(tl.posture(2.0).pelvis[:2], [3.0, 0.0])
    np.testing.assert_allclose(tl.posture(4.5).pelvis[:2], [2.0, 0.0])
    # The reach started at 1 s while walking and is done at 2 s.
    np.testing.assert_allclose(tl.posture(2.0).hand_targets["right"], [1.5, 0.3, 1.1])
    assert tl.posture(0.5).hand_targets["right"] is None
    np.testing.assert_allclose(tl.posture(5.0 + 1.75).pelvis[:2], [3.75, 0.0])
    np.testing.assert_allclose(tl.posture(20.0).pelvis[:2], [LEAVE_DISTANCE, 0.0])
    assert tl.end_time == pytest.approx(8.5)


def test_look_toward_and_away_from_robot():
    robot = np.array([0.0, 0.0, 1.1])
    tl = Timeline(
        [Action("stand", duration=1.0), Action("look", toward="away", duration=0.5)],
        MODEL,
        [2.0, 0.0, np.pi],
        robot,
    )
    for t, toward in ((0.5, True), (2.0, False)):
        p = tl.posture(t)
        s = MODEL.state("h", p.pelvis, p.yaw, p.head_yaw, p.head_pitch)
        d = (robot - s.eye) / np.linalg.norm(robot - s.eye)
        angle = np.degrees(np.arccos(s.gaze @ d))
        if toward:
            assert angle < 2.0  # the eye is 7 cm ahead of the head centre the gaze aims from
        else:
            # Head yaw stops at 120 deg; pitch up 16.7 deg: angle = acos(-0.54) ~ 123 deg.
            assert angle == pytest.approx(123.0, abs=2.0)


def test_take_toward_tool_and_withdraw():
    actions = [Action("take", toward="tool", duration=0.5), Action("withdraw", duration=0.5)]
    tl = Timeline(actions, MODEL, [1.6, 0.0, np.pi])
    tool = np.array([1.1, 0.0, 1.1])
    live = {"tool": tool}
    p = tl.posture(0.25, live)  # halfway in time: minimum jerk is at half the way too
    rest = MODEL.arm(p.pelvis, np.pi, "right").hand
    np.testing.assert_allclose(p.hand_targets["right"], 0.5 * (rest + tool), atol=1e-12)
    assert p.intents["right"] == "take"
    np.testing.assert_allclose(tl.posture(0.5, live).hand_targets["right"], tool)
    assert tl.posture(1.0, live).hand_targets["right"] is None
    assert tl.posture(1.0, live).intents["right"] == "none"


def test_a_stand_until_handover_holds_everything_after_it_until_the_event():
    actions = [
        Action("offer", duration=1.0),
        Action("stand", until="handover"),
        Action("stand", duration=0.5),
        Action("withdraw", duration=1.0),
    ]
    waiting = Timeline(actions, MODEL, [1.6, 0.0, np.pi])
    assert waiting.waiting_since == 1.0 and waiting.end_time == np.inf
    assert waiting.posture(100.0).intents["right"] == "offer"  # still held out
    # The handover at 7.3 s: the stand ends there, the withdraw runs 7.8-8.8 s.
    done = Timeline(actions, MODEL, [1.6, 0.0, np.pi], events=(7.3,))
    assert done.waiting_since is None and done.end_time == pytest.approx(8.8)
    assert done.posture(7.7).intents["right"] == "offer"
    assert done.posture(8.9).hand_targets["right"] is None
    with pytest.raises(ValueError, match="until"):
        Action("walk", target=[1, 0, 0], until="handover").validate()
    with pytest.raises(ValueError, match="until"):
        Action("stand", until="lunch").validate()


# --- scripted driver in a diagram -------------------------------------------------------


def test_scripted_walk_moves_pelvis_two_metres_in_two_seconds():
    diagram, human, _ = _build(HumanConfig(driver=_walk_script()))
    sim = Simulator(diagram)
    sim.AdvanceTo(2.0)
    s = _truth(sim, human)
    np.testing.assert_allclose(s.pelvis[:2], [2.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(s.velocity, [-1.0, 0.0, 0.0], atol=1e-9)
    sim.AdvanceTo(3.5)  # the offer took 1 s: hand held out, still
    s = _truth(sim, human)
    assert s.intents["right"] == "offer"
    np.testing.assert_allclose(s.hand_velocities["right"], 0.0, atol=1e-9)
    # Held out 0.25 H forward, 0.08 H outward (right of a human facing -x is +y), 0.66 H up.
    np.testing.assert_allclose(s.hands["right"], [2.0 - 0.4375, 0.14, 1.155], atol=1e-9)


def test_reach_to_tool_follows_the_tool_input():
    actions = [Action("reach", toward="tool", duration=0.5)]
    config = HumanConfig(driver=ScriptedDriver(start=[1.6, 0.0, np.pi], actions=actions))
    diagram, human, _ = _build(config)
    sim = Simulator(diagram)
    tool = np.array([1.2, 0.1, 1.2])
    human.tool_position.FixValue(
        human.driver.GetMyMutableContextFromRoot(sim.get_mutable_context()), tool
    )
    sim.AdvanceTo(1.0)
    np.testing.assert_allclose(_truth(sim, human).hands["right"], tool, atol=1e-9)


def _run_noisy(seed):
    diagram, human, _ = _build(HumanConfig(driver=_walk_script(noise_std=0.01)), seed=seed)
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    return _truth(sim, human)


def test_script_noise_is_seeded():
    a, b, c = _run_noisy(3), _run_noisy(3), _run_noisy(4)
    np.testing.assert_array_equal(a.pelvis, b.pelvis)
    assert not np.allclose(a.pelvis, c.pelvis)
    assert 0.0 < np.linalg.norm(a.pelvis[:2] - [3.0, 0.0]) < 0.05
    np.testing.assert_allclose(a.velocity, [-1.0, 0.0, 0.0], atol=1e-9)  # noise-free


# --- tracker ----------------------------------------------------------------------------


def _step_tracker(config, n, seed=0):
    """Feeds pelvis (k, 0, 1), head (k, 0, 1.6) at cycle k; returns the perceived states after
    each update."""
    tracker = Tracker(config, HumanState("h", pelvis=np.array([-1.0, 0, 0])), seed)
    sim = Simulator(tracker)
    ctx = sim.get_mutable_context()
    out = []
    for k in range(n):
        truth = HumanState("h", pelvis=np.array([k, 0.0, 1.0]), head=np.array([k, 0.0, 1.6]))
        tracker.get_input_port().FixValue(ctx, AbstractValue.Make(truth))
        sim.AdvanceTo(k * 0.01 + 0.005)
        out.append(tracker.get_output_port().Eval(ctx))
    return out


@pytest.mark.parametrize("latency", [0, 3])
def test_tracker_latency_is_exact(latency):
    out = _step_tracker(TrackingConfig(latency_cycles=latency), 10)
    xs = [s.pelvis[0] for s in out]
    assert xs[latency:] == [float(k) for k in range(10 - latency)]
    assert xs[:latency] == [-1.0] * latency  # the initial state until the buffer fills


def test_tracker_dropout():
    out = _step_tracker(TrackingConfig(dropout_intervals=[0.03, 0.05]), 8)
    assert [s.tracked for s in out] == [True] * 3 + [False] * 2 + [True] * 3
    out = _step_tracker(TrackingConfig(dropout_probability=0.3), 400)
    assert 0.22 < np.mean([not s.tracked for s in out]) < 0.38


def test_tracker_loses_a_human_out_of_range():
    # Pelvis (k, 0, 1) at cycle k, sensor at (0.5, 0, 1): x = 3 is 2.5 m away (head 2.57 m),
    # x = 4 is 3.5 m (head 3.55 m).
    view = SensorView(xyz=[0.5, 0.0, 1.0], max_range=3.0)
    out = _step_tracker(TrackingConfig(sensor=view), 6)
    assert [s.tracked for s in out] == [True] * 4 + [False] * 2


def test_tracker_marks_a_track_lost_at_the_far_edge_of_its_range_exited():
    # Sensor at (0.5, 0, 1), range 3 m, exit margin 0.3 m. Pelvis (x, 0, 1), head 0.6 m up:
    # x = 3.2 -> 2.70 m (head 2.77 m): tracked, at the edge; x = 3.6 -> 3.10 m: lost, exited,
    # and so at x = 4.0; back at x = 3.2: tracked, not exited; x = 1.5 (1 m) in a dropout
    # interval: lost, not exited (a dropout near the sensor, not a walk out of its range).
    view = SensorView(xyz=[0.5, 0.0, 1.0], max_range=3.0)
    tracker = Tracker(TrackingConfig(sensor=view, dropout_intervals=[0.045, 0.055]),
                      HumanState("h", pelvis=np.array([1.0, 0.0, 1.0])))  # fmt: skip
    context = tracker.CreateDefaultContext()
    sim = Simulator(tracker, context)
    got = []
    for k, x in enumerate((3.2, 3.6, 4.0, 3.2, 2.0, 1.5)):
        truth = HumanState("h", pelvis=np.array([x, 0.0, 1.0]), head=np.array([x, 0.0, 1.6]))
        tracker.get_input_port().FixValue(context, AbstractValue.Make(truth))
        sim.AdvanceTo(0.01 * k + 0.005)
        s = tracker.get_output_port().Eval(context)
        got.append((s.tracked, s.exited))
    assert got == [(True, False), (False, True), (False, True), (True, False), (True, False),
                   (False, False)]  # fmt: skip


def test_tracker_noise_is_seeded():
    cfg = TrackingConfig(noise_std=0.02)
    a, b, c = (_step_tracker(cfg, 200, seed) for seed in (1, 1, 2))
    err = np.array([s.pelvis - [k, 0, 1] for k, s in enumerate(a)])
    assert np.all(err == np.array([s.pelvis - [k, 0, 1] for k, s in enumerate(b)]))
    assert not np.allclose(err, [s.pelvis - [k, 0, 1] for k, s in enumerate(c)])
    assert np.std(err) == pytest.approx(0.02, rel=0.15)


# --- interactive driver -----------------------------------------------------------------


def _msgpack(**fields):
    """Minimal msgpack map of str/float values: Meshcat's websocket message format."""

    def s(x):
        b = x.encode()
        return (bytes([0xA0 | len(b)]) if len(b) < 32 else bytes([0xD9, len(b)])) + b

    out = bytes([0x80 | len(fields)])
    for k, v in fields.items():
        out += s(k) + (s(v) if isinstance(v, str) else b"\xcb" + struct.pack(">d", v))
    return out


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


def test_interactive_keys_move_the_human(meshcat):
    meshcat.DeleteAddedControls()
    config = HumanConfig(name="p", driver=InteractiveDriver(start=[2.0, 0.0, np.pi], step=0.25))
    diagram, human, _ = _build(config, meshcat)
    sim = Simulator(diagram)
    sim.AdvanceTo(0.1)
    for _ in range(2):  # two presses of W: walk 0.5 m forward (toward -x)
        meshcat._InjectWebsocketMessage(_msgpack(type="button", name="p: forward (W)"))
    meshcat._InjectWebsocketMessage(_msgpack(type="button", name=button_name("p", "KeyH")))
    sim.AdvanceTo(1.0)
    s = _truth(sim, human)
    np.testing.assert_allclose(s.pelvis[:2], [1.5, 0.0], atol=1e-9)
    assert s.intents["right"] == "take"  # an empty hand held out asks for the object
    meshcat._InjectWebsocketMessage(_msgpack(type="slider", name="p: hand height", value=0.8))
    sim.AdvanceTo(1.5)  # the hand moves there at most 0.8 m/s
    s = _truth(sim, human)
    assert s.hands["right"][2] == pytest.approx(0.8 * 1.75)
    assert s.gaze[0] < -0.9  # looking at the robot, at -x
    meshcat._InjectWebsocketMessage(_msgpack(type="button", name="p: gaze toward/away (G)"))
    meshcat._InjectWebsocketMessage(_msgpack(type="button", name="p: turn left (Q)"))
    sim.AdvanceTo(2.0)
    s = _truth(sim, human)
    assert s.gaze[0] > 0.0  # looking away
    assert s.yaw == pytest.approx(np.pi + np.radians(15.0) - 2 * np.pi)  # turned 15 deg left
    # A new simulation of the same diagram ignores the clicks made before it started.
    sim = Simulator(diagram)
    sim.AdvanceTo(0.5)
    np.testing.assert_allclose(_truth(sim, human).pelvis[:2], [2.0, 0.0], atol=1e-9)
    meshcat.DeleteAddedControls()


# --- geometry ---------------------------------------------------------------------------


def test_geometry_in_meshcat_and_filtered(meshcat):
    config = HumanConfig(name="bob", driver=_walk_script())
    diagram, human, scene_graph = _build(config, meshcat, with_box=True)
    sim = Simulator(diagram)
    sim.AdvanceTo(0.2)
    for segment in ("trunk", "head", "left_leg", "right_upper_arm", "left_forearm", "right_hand"):
        assert meshcat.HasPath(f"/drake/visualizer/bob/{segment}")
    ctx = scene_graph.GetMyContextFromRoot(sim.get_context())
    inspector = scene_graph.get_query_output_port().Eval(ctx).inspector()
    own = set(human.geometry.geometry_ids)
    assert len(own) == 10  # trunk, head, and per side leg, upper arm, forearm, hand
    assert not [p for p in inspector.GetCollisionCandidates() if own & set(p)]
    # Without the filter the human's capsules are candidates (with each other, the box).
    _, human, scene_graph = _build(config, with_box=True, exclude=False)
    own = set(human.geometry.geometry_ids)
    pairs = scene_graph.model_inspector().GetCollisionCandidates()
    assert len([p for p in pairs if own & set(p)]) == 45 + 10  # C(10, 2) + 10 with the box


def test_geometry_poses_follow_the_segments():
    diagram, human, scene_graph = _build(HumanConfig(name="bob", driver=_walk_script()))
    sim = Simulator(diagram)
    sim.AdvanceTo(2.5)  # walking done, right hand held out
    state = _truth(sim, human)
    context = human.geometry.GetMyContextFromRoot(sim.get_context())
    poses = human.geometry.get_output_port().Eval(context)
    inspector = scene_graph.model_inspector()
    frames = {inspector.GetName(f): f for f in poses.ids()}
    # The right forearm capsule: z along elbow -> wrist, origin at the middle.
    X = poses.value(frames["bob/right_forearm"])
    elbow, wrist = state.elbows["right"], state.wrists["right"]
    np.testing.assert_allclose(X.translation(), 0.5 * (elbow + wrist), atol=1e-12)
    axis = (wrist - elbow) / np.linalg.norm(wrist - elbow)
    np.testing.assert_allclose(X.rotation().matrix()[:, 2], axis, atol=1e-12)
    hand = poses.value(frames["bob/right_hand"])
    np.testing.assert_allclose(hand.translation(), state.hands["right"])
    np.testing.assert_allclose(hand.rotation().matrix(), np.eye(3))


def test_still_human_keeps_its_state_object():
    """Once at rest with an unchanged posture the driver keeps its state object (what
    `HumanModel.state` would make is equal), the ideal tracker passes that object on and the
    geometry poses stay those of the posture."""
    diagram, human, _ = _build(HumanConfig(name="bob", driver=_walk_script()))
    sim = Simulator(diagram)
    sim.AdvanceTo(3.5)  # walked (2 s), held the hand out (1 s): still since 3.0 s
    still = _truth(sim, human)
    sim.AdvanceTo(3.6)
    assert _truth(sim, human) is still and _perceived(sim, human) is still
    # Walk [0, 2] s, offer [2, 3] s: afterwards nothing starts or runs.
    plan = human.driver._plan(())
    assert human.driver._quiet(*plan, 3.01, 9.0) and not human.driver._quiet(*plan, 2.99, 3.5)
    p = Timeline(_walk_script().actions, MODEL, [4.0, 0.0, np.pi], [0.0, 0.0, 1.1]).posture(3.6)
    fresh = MODEL.state("bob", p.pelvis, p.yaw, p.head_yaw, p.head_pitch, p.hand_targets,
                        p.intents, previous=still, dt=0.01)  # fmt: skip
    for name in ("pelvis", "velocity", "head", "eye", "gaze", "feet"):
        np.testing.assert_array_equal(getattr(fresh, name), getattr(still, name))
    for name in ("shoulders", "elbows", "wrists", "hands", "hand_velocities"):
        for side in ("left", "right"):
            np.testing.assert_array_equal(getattr(fresh, name)[side], getattr(still, name)[side])
    assert fresh.intents == still.intents
    context = human.geometry.GetMyContextFromRoot(sim.get_context())
    poses = human.geometry.get_output_port().Eval(context)
    hands = [poses.value(f).translation() for f in poses.ids()]
    assert any(np.array_equal(x, still.hands["right"]) for x in hands)
    diagram, human, _ = _build(HumanConfig(name="bob", driver=_walk_script()))
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)  # walking: a new state every cycle
    walking = _truth(sim, human)
    sim.AdvanceTo(1.01)
    assert _truth(sim, human) is not walking
    np.testing.assert_allclose(_truth(sim, human).pelvis[0] - walking.pelvis[0], -0.01, atol=1e-9)


def _waiting(actions, name, held_by):
    """A scripted human at (1.6, 0) facing the robot, in a simulator, `held_by` fixed."""
    config = HumanConfig(name=name, driver=ScriptedDriver(start=[1.6, 0.0, np.pi], actions=actions))
    diagram, human, _ = _build(config)
    sim = Simulator(diagram)
    context = human.driver.GetMyMutableContextFromRoot(sim.get_mutable_context())
    human.held_by.FixValue(context, held_by)
    return sim, human, context


def test_the_driver_ends_a_wait_when_an_object_changes_hands():
    # Bob offers the bottle, waits for the handover, withdraws 0.5 s after it. The robot
    # takes the bottle at 3.0 s (held_by "bob/right" -> "robot"): the hand is back at rest
    # by 3.0 + 0.5 + 1.0 s; without the event it would wait for ever.
    actions = [
        Action("offer", duration=1.0),
        Action("stand", until="handover"),
        Action("stand", duration=0.5),
        Action("withdraw", duration=1.0),
    ]
    sim, human, context = _waiting(actions, "bob", {"bottle": "bob/right"})
    sim.AdvanceTo(3.0)
    assert _truth(sim, human).intents["right"] == "offer"
    human.held_by.FixValue(context, {"bottle": "robot"})
    sim.AdvanceTo(4.4)
    assert _truth(sim, human).intents["right"] == "none"  # withdrawing
    sim.AdvanceTo(4.6)
    s = _truth(sim, human)
    np.testing.assert_allclose(s.hands["right"], MODEL.arm(s.pelvis, np.pi, "right").hand)


def test_a_taker_asks_once_the_robot_holds_an_object():
    # Alice waits (hand at rest) until the robot holds an object, then holds out a "take"
    # hand (1 s blend). The robot picks the box at 2.0 s: the hand is out, intent "take",
    # from 2.0 + 1.0 s; the script records the wait as `waiting_for`.
    actions = [
        Action("stand", until="robot_holds"),
        Action("take", duration=1.0),
        Action("stand", until="handover"),
    ]
    waiting = Timeline(actions, MODEL, [1.6, 0.0, np.pi])
    assert waiting.waiting_since == 0.0 and waiting.waiting_for == "robot_holds"
    sim, human, context = _waiting(actions, "alice", {"tape_box": None})
    sim.AdvanceTo(2.0)
    assert _truth(sim, human).intents["right"] == "none"
    human.held_by.FixValue(context, {"tape_box": "robot"})
    sim.AdvanceTo(3.1)
    s = _truth(sim, human)
    assert s.intents["right"] == "take"
    rest = MODEL.arm(s.pelvis, np.pi, "right").hand
    assert np.linalg.norm(np.asarray(s.hands["right"]) - rest) > 0.2  # held out


# --- humans as an outside tester moves them ---------------------------------------------


def _gaze_angle(posture, point):
    """Degrees between the gaze of a compact posture and the direction from its eye to point."""
    s = MODEL.state("h", posture.pelvis, posture.yaw, posture.head_yaw, posture.head_pitch)
    d = (np.asarray(point) - s.eye) / np.linalg.norm(np.asarray(point) - s.eye)
    return np.degrees(np.arccos(np.clip(s.gaze @ d, -1.0, 1.0)))


def test_acceleration_limited_walk_takes_d_over_v_plus_v_over_a():
    # 2 m at 1 m/s with 1 m/s^2: 1 s speeding up (0.5 m), 1 s at 1 m/s, 1 s braking: 3 s.
    walk = Action("walk", target=[2.0, 0.0, np.pi], speed=1.0, accel=1.0)
    tl = Timeline([walk], MODEL, [4.0, 0.0, np.pi])
    assert tl.end_time == pytest.approx(3.0)
    for t, x in ((0.5, 3.875), (1.0, 3.5), (2.0, 2.5), (2.5, 2.125), (3.0, 2.0), (9.0, 2.0)):
        assert tl.posture(t).pelvis[0] == pytest.approx(x), t
    # Too short to reach 1 m/s: 0.5 m at 1 m/s^2 peaks at sqrt(0.5) m/s after sqrt(0.5) s.
    short = Action("walk", target=[3.5, 0.0, np.pi], speed=1.0, accel=1.0)
    short_tl = Timeline([short], MODEL, [4.0, 0.0, np.pi])
    assert short_tl.end_time == pytest.approx(2 * np.sqrt(0.5))
    assert short_tl.posture(np.sqrt(0.5)).pelvis[0] == pytest.approx(3.75)
    # Without accel (the default, as in the shipped scenarios) the walk takes d / v = 2 s.
    plain = Action("walk", target=[2.0, 0.0, np.pi], speed=1.0)
    assert Timeline([plain], MODEL, [4.0, 0.0, np.pi]).end_time == pytest.approx(2.0)
    with pytest.raises(ValueError, match="Action.accel"):
        Action("walk", target=[2.0, 0.0, 0.0], accel=0.0).validate()


def test_acceleration_limited_walk_in_the_driver():
    """The driver's finite-difference velocity never jumps by more than accel x 10 ms."""
    walk = Action("walk", target=[2.0, 0.0, np.pi], speed=1.0, accel=1.0)
    config = HumanConfig(driver=ScriptedDriver(start=[4.0, 0.0, np.pi], actions=[walk]))
    diagram, human, _ = _build(config)
    sim = Simulator(diagram)
    speeds = []
    for k in range(1, 351):
        sim.AdvanceTo(0.01 * k)
        speeds.append(-_truth(sim, human).velocity[0])
    # At 0.5 s: (0.5 * 0.5^2 - 0.5 * 0.49^2) / 0.01 = 0.495 m/s; cruising at 1 m/s at 1.5 s.
    assert speeds[49] == pytest.approx(0.495) and speeds[149] == pytest.approx(1.0)
    assert max(speeds) == pytest.approx(1.0) and speeds[-1] == 0.0
    assert np.max(np.abs(np.diff([0.0, *speeds]))) <= 1.0 * 0.01 + 1e-9
    np.testing.assert_allclose(_truth(sim, human).pelvis[:2], [2.0, 0.0], atol=1e-12)


def test_running_at_three_metres_per_second():
    # 6 m at 3 m/s takes 2 s; with 3 m/s^2 it takes 6/3 + 3/3 = 3 s.
    run = Action("walk", target=[-2.0, -1.0, np.pi], speed=3.0)
    assert Timeline([run], MODEL, [4.0, -1.0, np.pi]).end_time == pytest.approx(2.0)
    braked = Action("walk", target=[-2.0, -1.0, np.pi], speed=3.0, accel=3.0)
    assert Timeline([braked], MODEL, [4.0, -1.0, np.pi]).end_time == pytest.approx(3.0)
    config = HumanConfig(driver=ScriptedDriver(start=[4.0, -1.0, np.pi], actions=[run]))
    diagram, human, _ = _build(config)
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    s = _truth(sim, human)
    np.testing.assert_allclose(s.pelvis[:2], [1.0, -1.0], atol=1e-9)
    np.testing.assert_allclose(s.velocity, [-3.0, 0.0, 0.0], atol=1e-9)
    # The body keeps its shape at a run: every point is that of the same posture standing.
    p = Timeline([run], MODEL, [4.0, -1.0, np.pi]).posture(1.0)
    still = MODEL.state("h", p.pelvis, p.yaw, p.head_yaw, p.head_pitch, p.hand_targets)
    np.testing.assert_allclose(s.feet, [1.0, -1.0, 0.0], atol=1e-9)
    for name in ("pelvis", "head", "eye", "gaze"):
        np.testing.assert_allclose(getattr(s, name), getattr(still, name), atol=1e-9)
    for side in ("left", "right"):
        np.testing.assert_allclose(s.hands[side], still.hands[side], atol=1e-9)
    with pytest.raises(ValueError, match="Action.speed"):
        Action("walk", target=[1.0, 0.0, 0.0], speed=3.5).validate()


def test_reach_at_a_named_object_and_look_at_the_elbow():
    actions = [
        Action("reach", toward="object", object="tape_box", duration=0.5),
        Action("look", toward="elbow", duration=0.5),
    ]
    config = HumanConfig(driver=ScriptedDriver(start=[1.6, 0.0, np.pi], actions=actions))
    diagram, human, _ = _build(config)
    assert list(human.object_positions) == ["tape_box"] and human.elbow_position is not None
    sim = Simulator(diagram)
    context = human.driver.GetMyMutableContextFromRoot(sim.get_mutable_context())
    box, elbow = np.array([1.2, 0.15, 1.0]), np.array([0.3, -0.2, 1.4])
    human.object_positions["tape_box"].FixValue(context, box)
    human.elbow_position.FixValue(context, elbow)
    sim.AdvanceTo(1.0)
    s = _truth(sim, human)
    np.testing.assert_allclose(s.hands["right"], box, atol=1e-9)
    gaze = (elbow - s.eye) / np.linalg.norm(elbow - s.eye)
    assert np.degrees(np.arccos(s.gaze @ gaze)) < 2.0  # aimed from the head centre (7 cm)
    box = np.array([1.25, 0.3, 1.1])  # the object moves: the hand follows it
    human.object_positions["tape_box"].FixValue(context, box)
    sim.AdvanceTo(1.1)
    np.testing.assert_allclose(_truth(sim, human).hands["right"], box, atol=1e-9)
    # Other scripts get no such ports.
    _, plain, _ = _build(HumanConfig(driver=_walk_script()))
    assert plain.object_positions == {} and plain.elbow_position is None
    for bad, field_name in (
        (Action("reach", toward="object"), "Action.object"),
        (Action("offer", object="tape_box"), "Action.object"),
        (Action("walk", target=[1.0, 0.0, 0.0], toward="tool"), "Action.toward"),
        (Action("reach", toward="away"), "Action.toward"),
    ):
        with pytest.raises(ValueError, match=field_name):
            bad.validate()


def test_build_diagram_wires_object_and_elbow_positions():
    from attn_drake import lwr
    from attn_drake.diagrams.build import build_diagram
    from attn_drake.diagrams.scenario import Scenario

    text = """
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: tester
  driver: !ScriptedDriver
    start: [1.3, 0.0, 3.14159]
    actions:
    - {kind: reach, toward: object, object: tape_box, duration: 0.5}
    - {kind: look, toward: elbow, duration: 0.5}
"""
    scenario = yaml_load_typed(schema=Scenario, data=text)
    scenario.validate()
    diagram = build_diagram(scenario)
    driver = diagram.GetSubsystemByName("tester_driver")
    context = driver.GetMyContextFromRoot(diagram.CreateDefaultContext())
    box = driver.GetInputPort("object_position_tape_box").Eval(context)
    np.testing.assert_allclose(box, [0.60, 0.10, 0.80], atol=1e-9)  # its body origin
    elbow = driver.GetInputPort("elbow_position").Eval(context)
    points, _ = lwr.fk(np.array(scenario.station.initial_q))
    np.testing.assert_allclose(elbow, points[lwr.ELBOW] + scenario.station.base_xyz, atol=1e-9)
    scenario.humans[0].driver.actions[0].object = "bottle"
    with pytest.raises(ValueError, match="Action.object: 'bottle'"):
        build_diagram(scenario)


def test_a_fake_offer_is_withdrawn_before_the_robot_arrives():
    # Offer (held out by 1 s), withdraw at 2 s over 0.5 s: the hand is an offer only in
    # [0, 2) s, then withdrawing (intent "none": the hand's real action), at rest from 2.5 s.
    actions = [Action("offer", duration=1.0), Action("withdraw", at=2.0, duration=0.5)]
    tl = Timeline(actions, MODEL, [1.6, 0.0, np.pi])
    held = [1.6 - 0.4375, 0.14, 1.155]  # as in test_scripted_walk_moves_pelvis_...
    np.testing.assert_allclose(tl.posture(1.5).hand_targets["right"], held, atol=1e-12)
    assert tl.posture(1.99).intents["right"] == "offer"
    p = tl.posture(2.25)  # halfway in time and in the way (minimum jerk)
    rest = MODEL.arm(p.pelvis, np.pi, "right").hand
    np.testing.assert_allclose(p.hand_targets["right"], 0.5 * (rest + held), atol=1e-12)
    assert p.intents["right"] == "none"
    assert tl.posture(2.5).hand_targets["right"] is None and tl.end_time == pytest.approx(2.5)
    config = HumanConfig(driver=ScriptedDriver(start=[1.6, 0.0, np.pi], actions=actions))
    diagram, human, _ = _build(config)
    sim = Simulator(diagram)
    sim.AdvanceTo(1.9)
    assert _truth(sim, human).intents["right"] == "offer"
    sim.AdvanceTo(2.1)
    assert _truth(sim, human).intents["right"] == "none"
    sim.AdvanceTo(2.6)
    s = _truth(sim, human)
    np.testing.assert_allclose(s.hands["right"], MODEL.arm(s.pelvis, np.pi, "right").hand)


def test_repeated_look_aways():
    # Away at 0, 2, 4 s and back at 1, 3, 5 s, each turn over 0.3 s.
    actions = []
    for k in range(3):
        actions.append(Action("look", at=2.0 * k, toward="away", duration=0.3))
        actions.append(Action("look", at=2.0 * k + 1.0, toward="robot", duration=0.3))
    robot = [0.0, 0.0, 1.1]
    tl = Timeline(actions, MODEL, [2.0, 0.0, np.pi], robot)
    for k in range(3):
        assert _gaze_angle(tl.posture(2.0 * k + 0.5), robot) == pytest.approx(123.0, abs=2.0)
        assert _gaze_angle(tl.posture(2.0 * k + 1.5), robot) < 2.0
    assert tl.end_time == pytest.approx(5.3)


# --- tracker field of view --------------------------------------------------------------

VIEW = SensorView(
    xyz=[0.0, 0.0, 1.1],
    horizontal_half_angle_deg=60.0,
    vertical_half_angle_deg=45.0,
    max_range=5.0,
)


def _standing(x, y, yaw=np.pi):
    return MODEL.state("h", [x, y, MODEL.standing_pelvis_height], yaw)


def test_tracker_sees_only_inside_its_field_of_view():
    behind = _standing(-1.5, 0.5, 0.0)
    tracker = Tracker(TrackingConfig(sensor=VIEW), behind)
    context = tracker.CreateDefaultContext()
    sim = Simulator(tracker, context)
    # before any update too: the first output obeys the view (it was the raw initial state,
    # so a human behind the robot was seen for one cycle and then "lost" for good)
    assert tracker.get_output_port().Eval(context).tracked is False
    cases = [
        (behind, False),  # behind the robot
        (_standing(0.5, 1.2), False),  # atan2(1.2, 0.5) = 67.4 deg to the side
        (_standing(1.0, 1.2), True),  # atan2(1.2, 1.0) = 50.2 deg: in the view
        (_standing(1.5, 0.0), True),
        (_standing(5.5, 0.0), False),  # pelvis 5.50 m, head 5.52 m away: out of range
    ]
    for k, (truth, tracked) in enumerate(cases):
        tracker.get_input_port().FixValue(context, AbstractValue.Make(truth))
        sim.AdvanceTo(0.01 * k + 0.005)
        perceived = tracker.get_output_port().Eval(context)
        assert perceived.tracked is tracked, k
        if tracked:
            assert perceived is truth  # no noise: the state passes unchanged


def test_tracker_sees_a_person_by_any_point_of_the_skeleton():
    # A human at 1.5 m: pelvis at 0.950 m, head centre at 1.636 m, shoulders at 1.4315 m,
    # 0.2266 m either side.
    human = _standing(1.5, 0.0)
    for z, seen in ((1.6, True), (0.95, True), (1.3, True), (2.5, False)):
        # Sensor at z, +-10 deg vertically: at 1.6 m the head is 1.4 deg up; at 0.95 m the
        # pelvis is level; at 1.3 m the pelvis is 13.4 deg down and the head 12.8 deg up,
        # both out, but the shoulders are atan(0.1315 / 1.517) = 5.0 deg up: seen (a person
        # was lost there while only the pelvis and head counted); at 2.5 m the head, the
        # highest point, is atan(0.864 / 1.5) = 29.9 deg down: lost.
        view = SensorView(xyz=[0.0, 0.0, z], vertical_half_angle_deg=10.0)
        perceived = TrackingModel(TrackingConfig(sensor=view)).perceive(human, 0.0, 0)
        assert perceived.tracked is seen, z
    # Behind a +-45 deg view, the whole body at azimuth 180 deg: lost; a hand reaching into
    # the view (0.5, 0, 1.0), azimuth 0: seen, with the whole skeleton.
    behind = _standing(-1.0, 0.0, 0.0)
    view = TrackingConfig(sensor=SensorView(xyz=[0.0, 0.0, 1.1], horizontal_half_angle_deg=45.0))
    assert TrackingModel(view).perceive(behind, 0.0, 0).tracked is False
    reaching = dataclasses.replace(
        behind, hands={**behind.hands, "right": np.array([0.5, 0.0, 1.0])}
    )
    perceived = TrackingModel(view).perceive(reaching, 0.0, 0)
    assert perceived.tracked is True and perceived.pelvis[0] == -1.0


def test_a_human_arriving_from_behind_is_tracked_once_in_view():
    # Walks along y = 2 from x = -1 at 1 m/s, facing +x; the view is +-45 deg about +x. The
    # first skeleton point to enter it is the right hand, 0.0906 m ahead of the pelvis and
    # 0.3190 m to its right (y = 1.6810): at x + 0.0906 = 1.6810, x = 1.5904 m, t = 2.59 s
    # (the pelvis and head only at x = 2 m, t = 3 s).
    walk = Action("walk", target=[3.0, 2.0, 0.0], speed=1.0)
    view = SensorView(xyz=[0.0, 0.0, 1.1], horizontal_half_angle_deg=45.0)
    config = HumanConfig(
        driver=ScriptedDriver(start=[-1.0, 2.0, 0.0], actions=[walk]),
        tracking=TrackingConfig(sensor=view),
    )
    diagram, human, _ = _build(config)
    sim = Simulator(diagram)
    for t, tracked in ((0.5, False), (2.55, False), (2.65, True), (4.0, True)):
        sim.AdvanceTo(t)
        assert _perceived(sim, human).tracked is tracked, t
    with pytest.raises(ValueError, match="TrackingConfig.sensor.horizontal_half_angle_deg"):
        TrackingConfig(sensor=SensorView(horizontal_half_angle_deg=-1.0)).validate()


def test_yaml_loads_the_new_fields():
    text = """
name: tester
driver: !ScriptedDriver
  start: [-1.0, 2.0, 0.0]
  actions:
  - {kind: walk, target: [1.5, 0.3, 3.14159], speed: 3.0, accel: 2.0}
  - {kind: reach, toward: object, object: tape_box, duration: 0.8}
  - {kind: look, toward: elbow, duration: 0.3}
tracking:
  sensor: {xyz: [0.0, 0.0, 1.1], yaw_deg: 0.0, pitch_deg: 10.0,
           horizontal_half_angle_deg: 60.0, vertical_half_angle_deg: 45.0, max_range: 5.0}
"""
    config = yaml_load_typed(schema=HumanConfig, data=text)
    config.validate()
    walk, reach, _ = config.driver.actions
    assert walk.accel == 2.0 and reach.object == "tape_box"
    assert config.tracking.sensor.max_range == 5.0 and not config.tracking.sensor.unlimited


def test_pose_memo_computes_each_state_objects_poses_once_per_human():
    memo, calls = PoseMemo(), []

    def calc(state):
        calls.append(state.name)
        return object()

    a, b = HumanState("a"), HumanState("b")
    first = memo.poses(a, calc)
    assert memo.poses(a, calc) is first and memo.poses(b, calc) is not first
    assert memo.poses(HumanState("a"), calc) is not first  # an equal state, another object
    assert calls == ["a", "b", "a"]


def test_the_scripted_state_carries_the_script_compiled_with_its_events():
    """The timeline of the events so far lives in the driver's state, not in the system: a
    wait ended by a handover recompiles it once, with the event time."""
    actions = [Action("offer", duration=1.0), Action("stand", until="handover")]
    sim, human, context = _waiting(actions, "bob", {"bottle": "bob/right"})
    sim.AdvanceTo(2.0)
    extra = context.get_abstract_state(0).get_value().extra
    assert extra.events == () and extra.compiled[0].waiting_since == 1.0
    waiting = extra.compiled
    sim.AdvanceTo(2.5)
    assert context.get_abstract_state(0).get_value().extra.compiled is waiting
    human.held_by.FixValue(context, {"bottle": "robot"})
    sim.AdvanceTo(2.6)
    extra = context.get_abstract_state(0).get_value().extra
    assert extra.events == pytest.approx((2.51,)) and extra.compiled[0].waiting_since is None
    assert extra.compiled[1] == human.driver._plan(extra.events)[1]
