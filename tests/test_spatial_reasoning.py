"""SpatialReasoning: a scripted scene against independently computed values."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator

from attn_drake.costmaps.assess import PlaceTarget, SpatialReasoningParams
from attn_drake.costmaps.maps import CostmapParams, load_costmaps
from attn_drake.costmaps.reach import HumanReachParams
from attn_drake.human import HumanState
from attn_drake.systems.spatial_reasoning import SpatialReasoning

BASE = np.array([0.0, 0.0, 0.75])
OBJECTS = {"tape_box": [0.6, 0.1, 0.80], "cup": [0.55, -0.40, 0.80], "far_box": [3.0, 0, 0.8]}


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    params = CostmapParams(
        spacing=0.1,
        human_box=[-0.2, -0.6, -0.3, 0.8, 0.2, 0.8],
        robot_box=[0.2, -0.6, -0.2, 0.8, 0.4, 0.5],
        distance_box=[-1, -1, -1, 1, 1, 1],
        visibility_box=[-1, -1, -1, 1, 1, 1],
        human=HumanReachParams(iterations=25),
    )
    return load_costmaps(params, tmp_path_factory.mktemp("cache"))


def _plant():
    plant = MultibodyPlant(0.0)
    for name in OBJECTS:
        plant.AddRigidBody(name, SpatialInertia.SolidBoxWithMass(0.2, 0.1, 0.1, 0.1))
    plant.Finalize()
    return plant


def _human(**kw) -> HumanState:
    """Alice at x = 1.5 facing the robot (-x), right hand held out toward it."""
    fields = dict(
        name="alice",
        pelvis=np.array([1.5, 0.0, 0.95]),
        yaw=math.pi,
        head=np.array([1.5, 0.0, 1.64]),
        eye=np.array([1.43, 0.0, 1.64]),
        gaze=np.array([-1.0, 0.0, 0.0]),
        feet=np.array([1.5, 0.0, 0.0]),
        shoulders={"left": np.array([1.5, -0.23, 1.43]), "right": np.array([1.5, 0.23, 1.43])},
        elbows={"left": np.array([1.5, -0.25, 1.10]), "right": np.array([1.2, 0.1, 1.3])},
        wrists={"left": np.array([1.5, -0.25, 0.85]), "right": np.array([0.95, 0.0, 1.3])},
        hands={"left": np.array([1.5, -0.25, 0.80]), "right": np.array([0.40, 0.0, 1.3])},
        hand_velocities={"left": np.zeros(3), "right": np.array([0.3, 0.4, 0.0])},
    )
    fields.update(kw)
    return HumanState(**fields)


def _run(maps, human, poses=OBJECTS, held=None, grip=None, t=0.015, sim=None):
    plant = _plant()
    system = SpatialReasoning(
        plant,
        ["alice"],
        list(OBJECTS),
        PlaceTarget(),
        RigidTransform(BASE),
        maps,
        SpatialReasoningParams(),
    )
    context = system.CreateDefaultContext()
    q = np.zeros(14)
    system.GetInputPort("arm_state").FixValue(context, q)
    X = [RigidTransform()] + [RigidTransform(p) for p in poses.values()]
    system.GetInputPort("body_poses").FixValue(context, X)
    system.GetInputPort("held_by").FixValue(context, AbstractValue.Make(held or {}))
    system.GetInputPort("human_alice").FixValue(context, AbstractValue.Make(human))
    if grip is not None:
        system.GetInputPort("grip").FixValue(context, [grip])
    simulator = Simulator(system, context)
    simulator.AdvanceTo(t)
    return system, simulator


def _assessment(system, simulator):
    return system.GetOutputPort("assessment").Eval(simulator.get_context())


def test_scripted_scene_matches_exact_values(maps):
    held = {"tape_box": "alice/right", "cup": None, "far_box": None}
    a = _assessment(*_run(maps, _human(), held=held))
    tool = np.array([0.0, 0.0, 0.75 + 1.178 + 0.10])  # q = 0: straight up
    h = a.human("alice")
    assert h.tracked and h.space == "interaction"
    assert h.c_dist_rp == pytest.approx(1.5)  # horizontal pelvis-base distance
    # Closest pair: right hand sphere (0.40, 0, 1.3), r = 0.025 H, to the vertical arm.
    assert h.c_dist_hr == pytest.approx(0.40 - 0.07 - 0.025 * 1.75)
    # Tool seen from the eye: d = (-1.43, 0, 0.388); angle to gaze (-1, 0, 0) = atan(0.388/1.43).
    assert h.c_visib_hr == pytest.approx(math.atan2(0.388, 1.43) / math.pi)
    right = h.hand("right")
    assert right.c_dist_rt == pytest.approx(np.linalg.norm(tool - [0.40, 0.0, 1.3]))
    assert right.speed == pytest.approx(0.5)
    assert right.holding == "tape_box" and right.offering  # 1.1 m in front of the shoulder
    left = h.hand("left")
    assert not left.offering and left.holding is None and left.speed == 0.0
    # Reachability of the hand where it is: right arm, pelvis frame (facing -x: x -> -x, y -> -y)
    p_a = np.array([[1.5 - 0.40, 0.0, 1.3 - 0.95]])
    assert right.c_reach_ht == pytest.approx(maps.human_reach_cost(p_a, "right", 1.75)[0])
    assert right.c_reach_ht == 1.0  # 1.1 m from the pelvis: out of the arm's reach
    p_l = np.array([[0.0, 0.25, 0.80 - 0.95]])
    assert left.c_reach_ht == pytest.approx(maps.human_reach_cost(p_l, "left", 1.75)[0])
    assert left.c_reach_ht < 0.5
    box = a.object("tape_box")
    assert box.d_go == pytest.approx(np.linalg.norm(tool - OBJECTS["tape_box"]))
    assert box.held_by == "alice/right" and not box.placed and box.velocity == (0.0, 0.0, 0.0)
    assert box.c_reach_ro == pytest.approx(maps.robot_reach.lookup([[0.6, 0.1, 0.05]])[0])
    assert box.c_reach_ro < 0.5
    assert a.object("cup").placed  # in the basket, below its rim
    assert a.object("far_box").c_reach_ro == 1.0
    target = np.array([0.55, -0.40, 0.75 + 0.12 + 0.10])
    assert a.d_gt == pytest.approx(np.linalg.norm(tool - target))
    assert a.c_reach_rt == pytest.approx(maps.robot_reach.lookup([target - BASE])[0])
    assert a.tool_position == pytest.approx(tuple(tool))
    assert a.holding is None and not a.gripper_closed


def test_robot_holding_grip_and_velocity(maps):
    system, sim = _run(maps, _human(), held={"tape_box": "robot"}, t=0.005)
    moved = dict(OBJECTS, tape_box=[0.6, 0.2, 0.80])
    X = [RigidTransform()] + [RigidTransform(p) for p in moved.values()]
    system.GetInputPort("body_poses").FixValue(sim.get_mutable_context(), X)
    sim.AdvanceTo(0.015)  # updates at 0 and 0.01: 0.1 m in 0.01 s
    a = _assessment(system, sim)
    assert a.holding == "tape_box" and a.gripper_closed
    assert a.object("tape_box").velocity == pytest.approx((0.0, 10.0, 0.0))
    system, sim = _run(maps, _human(), held={"tape_box": "robot"}, grip=0.0)
    assert not _assessment(system, sim).gripper_closed  # the command says open


def test_untracked_or_nan_human_gives_none(maps):
    a = _assessment(*_run(maps, _human(tracked=False)))
    h = a.human("alice")
    assert not h.tracked and h.c_dist_rp is None and h.c_dist_hr is None and h.space is None
    assert h.hands == ()
    a = _assessment(*_run(maps, _human(pelvis=np.array([np.nan, 0.0, 0.95]))))
    assert a.human("alice").c_dist_rp is None and a.human("alice").c_visib_hr is None
    nan_hand = _human(hands={"left": np.array([np.nan] * 3), "right": np.array([0.4, 0, 1.3])})
    nan_eye = dict(eye=np.array([np.nan, 0.0, 1.6]))
    h = _assessment(*_run(maps, _human(**nan_eye, hands=nan_hand.hands))).human("alice")
    assert h.c_visib_hr is None and h.c_dist_rp == pytest.approx(1.5)
    left = h.hand("left")
    assert left.position is None and left.c_dist_rt is None and left.c_reach_ht is None
    assert h.hand("right").c_dist_rt is not None
    far = _human(pelvis=np.array([20.0, 0.0, 0.95]))  # out of the workspace
    assert _assessment(*_run(maps, far)).human("alice").c_dist_rp is None


def test_output_depends_on_state_only(maps):
    system, _ = _run(maps, _human())
    for i in range(system.num_input_ports()):
        assert not system.HasDirectFeedthrough(i, 0)


def test_params_validate():
    with pytest.raises(ValueError, match="period"):
        SpatialReasoningParams(period=0.0).validate()
    with pytest.raises(ValueError, match="workspace_z"):
        SpatialReasoningParams(workspace_z=[1.0, 0.0]).validate()
    with pytest.raises(ValueError, match="half_size"):
        PlaceTarget(half_size=[0.1, -0.1]).validate()
    target = PlaceTarget()
    assert target.point() == pytest.approx([0.55, -0.40, 0.75 + 0.12 + 0.10])
    assert target.contains((0.6, -0.35, 0.80)) and not target.contains((0.6, -0.35, 0.95))
    assert not target.contains((0.75, -0.40, 0.80))  # outside the footprint
