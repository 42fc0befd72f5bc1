"""The SDFormat models agree with attn_drake.lwr and load through package://attn_drake/."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex

from attn_drake import lwr
from attn_drake.systems.station import make_parser

BASE = RigidTransform([0.0, 0.0, 0.75])


@pytest.fixture(scope="module")
def arm():
    plant = MultibodyPlant(0.0)
    parser = make_parser(plant)
    (arm,) = parser.AddModels(url="package://attn_drake/lwr4.sdf")
    (gripper,) = parser.AddModels(url="package://attn_drake/gripper.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("lwr_link_0", arm), BASE)
    plant.WeldFrames(
        plant.GetFrameByName("lwr_flange", arm), plant.GetFrameByName("gripper_palm", gripper)
    )
    plant.Finalize()
    return plant, arm, gripper


def test_every_model_loads():
    plant = MultibodyPlant(0.001)
    parser = make_parser(plant)
    for name in ("lwr4", "gripper", "table", "basket", "pedestal", "tape_box", "cube", "bottle"):
        assert parser.AddModels(url=f"package://attn_drake/{name}.sdf")


def test_joint_spacing_at_zero(arm):
    plant, instance, _ = arm
    context = plant.CreateDefaultContext()
    z = {
        i: plant.GetFrameByName(f"lwr_link_{i}").CalcPoseInWorld(context).translation()
        for i in (2, 4, 6)
    }
    assert np.linalg.norm(z[4] - z[2]) == pytest.approx(0.40, abs=1e-12)
    assert np.linalg.norm(z[6] - z[4]) == pytest.approx(0.39, abs=1e-12)
    flange = plant.GetFrameByName("lwr_flange").CalcPoseInWorld(context).translation()
    assert flange[2] - 0.75 == pytest.approx(1.178, abs=1e-12)


def test_limits_match_lwr(arm):
    plant, instance, _ = arm
    for i in range(lwr.NUM_JOINTS):
        joint = plant.GetJointByName(f"lwr_joint_{i + 1}", instance)
        np.testing.assert_allclose(joint.position_upper_limits(), [lwr.POSITION_LIMITS[i]])
        np.testing.assert_allclose(joint.position_lower_limits(), [-lwr.POSITION_LIMITS[i]])
        np.testing.assert_allclose(joint.velocity_upper_limits(), [lwr.VELOCITY_LIMITS[i]])
        actuator = plant.GetJointActuatorByName(f"lwr_joint_{i + 1}", instance)
        assert actuator.effort_limit() == pytest.approx(lwr.EFFORT_LIMITS[i])
        body = plant.GetBodyByName(f"lwr_link_{i + 1}", instance)
        assert body.default_mass() == pytest.approx(lwr.LINK_MASSES[i])
    revolute = [
        plant.get_joint(JointIndex(j))
        for j in range(plant.num_joints())
        if plant.get_joint(JointIndex(j)).type_name() == "revolute"
    ]
    assert len(revolute) == 7


def test_tool_between_fingers(arm):
    plant, instance, gripper = arm
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, gripper, [0.03, 0.03])
    X_WF = plant.GetFrameByName("lwr_flange").CalcPoseInWorld(context)
    X_WT = plant.GetFrameByName("tool", gripper).CalcPoseInWorld(context)
    np.testing.assert_allclose(
        X_WF.inverse().multiply(X_WT).translation(), [0, 0, lwr.FLANGE_TO_TOOL], atol=1e-12
    )
    left = plant.GetBodyByName("finger_left").EvalPoseInWorld(context).translation()
    right = plant.GetBodyByName("finger_right").EvalPoseInWorld(context).translation()
    np.testing.assert_allclose((left + right) / 2, X_WF.translation(), atol=1e-12)
    assert np.linalg.norm(left - right) == pytest.approx(0.06)  # width = q_left + q_right
    finger = plant.GetJointByName("finger_left_joint")
    assert finger.position_upper_limits()[0] * 2 == pytest.approx(0.10)


def test_drake_fk_matches_lwr_fk(arm):
    plant, instance, gripper = arm
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    tool = plant.GetFrameByName("tool", gripper)
    for q in rng.uniform(-lwr.POSITION_LIMITS, lwr.POSITION_LIMITS, size=(20, lwr.NUM_JOINTS)):
        plant.SetPositions(context, instance, q)
        points, R = lwr.fk(q)
        X_WT = tool.CalcPoseInWorld(context)
        np.testing.assert_allclose(X_WT.translation(), BASE.multiply(points[lwr.TOOL]), atol=1e-9)
        np.testing.assert_allclose(X_WT.rotation().matrix(), R, atol=1e-9)
        for i in range(1, 8):
            p = plant.GetFrameByName(f"lwr_link_{i}").CalcPoseInWorld(context).translation()
            np.testing.assert_allclose(p, BASE.multiply(points[i - 1]), atol=1e-9)
