"""The station holds a configuration still, objects rest on the table, the gripper command."""

import math

import numpy as np
import pytest
from pydrake.multibody.plant import DiscreteContactApproximation
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from attn_drake.gripper import GripperConfig, step_opening
from attn_drake.sim_config import MultibodyPlantConfig
from attn_drake.ssm import MOVING_SPEED, SETTLE_RATIO, settle_time
from attn_drake.station import ObjectConfig, ObstacleConfig, StationConfig
from attn_drake.systems.collision import PlanningScene
from attn_drake.systems.gripper import GripperCommand
from attn_drake.systems.station import add_station


def build_hold(config: StationConfig):
    builder = DiagramBuilder()
    station = add_station(builder, config)
    hold = np.concatenate([config.initial_q, np.zeros(7)])
    arm = builder.AddSystem(ConstantVectorSource(hold))
    builder.Connect(arm.get_output_port(), station.arm_desired_state_input())
    gripper = builder.AddSystem(GripperCommand(initial_width=config.initial_gripper_width))
    grip = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(grip.get_output_port(), gripper.GetInputPort("grip"))
    builder.Connect(gripper.GetOutputPort("desired_state"), station.gripper_desired_state_input())
    return station, builder.Build()


@pytest.fixture(scope="module")
def held():
    config = StationConfig(
        obstacles=[ObstacleConfig("block", [0.1, 0.1, 0.2], [0.8, -0.1, 0.85])],
    )
    station, diagram = build_hold(config)
    simulator = Simulator(diagram)
    plant_context = station.plant.GetMyContextFromRoot(simulator.get_mutable_context())
    start = {"tool": station.X_WTool(plant_context).translation()}
    start |= {n: station.X_WO(plant_context, n).translation() for n in station.object_bodies}
    simulator.AdvanceTo(10.0)
    end = {"tool": station.X_WTool(plant_context).translation()}
    end |= {n: station.X_WO(plant_context, n).translation() for n in station.object_bodies}
    return station, start, end


def test_tool_holds_still_for_10_s(held):
    _, start, end = held
    assert np.linalg.norm(end["tool"] - start["tool"]) < 1e-3


def test_objects_rest_on_the_table(held):
    station, start, end = held
    assert set(station.object_bodies) == {"tape_box", "cube", "bottle"}
    for name in station.object_bodies:
        assert np.linalg.norm(end[name] - start[name]) < 1e-3, name
    # Tape box centre: half its 0.10 m height plus the 1 mm support spheres above the table.
    assert end["tape_box"][2] == pytest.approx(0.801, abs=5e-4)


def test_tool_at_lwr_fk_of_initial_q(held):
    from attn_drake import lwr

    station, start, _ = held
    points, _ = lwr.fk(np.array(station.config.initial_q))
    np.testing.assert_allclose(start["tool"], points[lwr.TOOL] + [0, 0, 0.75], atol=1e-9)


def test_object_yaw_and_obstacle_on_the_plant():
    config = StationConfig(
        objects=[ObjectConfig("box2", "tape_box.sdf", [0.6, 0.0, 0.8], 0.5)],
        obstacles=[ObstacleConfig("wall", [0.02, 0.4, 0.3], [0.9, 0.0, 0.9])],
    )
    builder = DiagramBuilder()
    station = add_station(builder, config)
    context = station.plant.CreateDefaultContext()
    X = station.X_WO(context, "box2")
    assert X.rotation().ToRollPitchYaw().yaw_angle() == pytest.approx(0.5)
    inspector = station.scene_graph.model_inspector()
    world = station.plant.GetCollisionGeometriesForBody(station.plant.world_body())
    assert [inspector.GetName(g) for g in world] == ["wall"]


def _workcell(plant, scene_graph_inspector, context) -> list[tuple]:
    """Every body as (model instance, body, world pose, collision shapes with their poses)."""
    out = []
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        shapes = [
            (
                type(scene_graph_inspector.GetShape(g)).__name__,
                scene_graph_inspector.GetName(g).split("::")[-1],
                scene_graph_inspector.GetPoseInFrame(g).GetAsMatrix4().round(12).tolist(),
            )
            for g in plant.GetCollisionGeometriesForBody(body)
        ]
        pose = body.EvalPoseInWorld(context).GetAsMatrix4().round(12).tolist()
        out.append((plant.GetModelInstanceName(body.model_instance()), body.name(), pose, shapes))
    return out


def test_planning_scene_is_the_station_workcell():
    """The planner's collision scene and the station build one workcell: the same bodies in
    the same order at the same poses with the same collision shapes (arm at one q, fingers at
    one opening), also for a moved base and basket, a turned object and an obstacle."""
    config = StationConfig(
        base_xyz=[0.05, -0.02, 0.75],
        basket_xyz=[0.5, -0.45, 0.75],
        basket_yaw=0.3,
        objects=[ObjectConfig("box2", "tape_box.sdf", [0.6, 0.0, 0.8], 0.5)],
        obstacles=[ObstacleConfig("wall", [0.02, 0.4, 0.3], [0.9, 0.0, 0.9], 0.2)],
        initial_gripper_width=0.09,
    )
    station = add_station(DiagramBuilder(), config)
    scene = PlanningScene(config)
    assert scene.config.finger_opening == config.initial_gripper_width / 2
    station_context = station.plant.CreateDefaultContext()
    scene_context = scene.plant.CreateDefaultContext()
    scene.plant.SetPositions(scene_context, scene.arm, config.initial_q)
    station_bodies = _workcell(
        station.plant, station.scene_graph.model_inspector(), station_context
    )
    scene_bodies = _workcell(
        scene.plant, scene.diagram.scene_graph().model_inspector(), scene_context
    )
    assert len(station_bodies) == 16  # world, pedestal, 8 arm links, palm + 2 fingers, table,
    # basket, box2
    assert scene_bodies == station_bodies
    assert ("WorldModelInstance", "world") == station_bodies[0][:2]
    assert [s[1] for s in station_bodies[0][3]] == ["wall"]


@pytest.mark.parametrize(
    "config, field",
    [
        (StationConfig(initial_q=[0.0] * 6), "initial_q"),
        (StationConfig(plant_config=MultibodyPlantConfig(time_step=0.0)), "time_step"),
        (StationConfig(plant_config=MultibodyPlantConfig(contact_model="soft")), "contact_model"),
    ],
)
def test_validate_names_the_field(config, field):
    with pytest.raises(ValueError, match=field):
        config.validate()


def test_plant_config_takes_effect():
    """`plant_config` is Drake's `MultibodyPlantConfig`, applied by `AddMultibodyPlant`: the
    default is a 10 ms SAP plant, and another step and approximation reach the plant."""
    builder = DiagramBuilder()
    plant = add_station(builder, StationConfig(objects=[])).plant
    assert plant.time_step() == 0.01
    assert plant.get_discrete_contact_approximation() == DiscreteContactApproximation.kSap
    changed = MultibodyPlantConfig(time_step=0.005, discrete_contact_approximation="lagged")
    plant = add_station(DiagramBuilder(), StationConfig(objects=[], plant_config=changed)).plant
    assert plant.time_step() == 0.005
    assert plant.get_discrete_contact_approximation() == DiscreteContactApproximation.kLagged


def test_step_opening_is_rate_limited():
    config = GripperConfig(open_width=0.10, speed=0.10, period=0.01)
    q, v = step_opening(0.05, 1.0, config)
    assert q == pytest.approx(0.049) and v == pytest.approx(-0.1)
    assert step_opening(0.0005, 1.0, config)[0] == 0.0
    assert step_opening(0.0495, 0.0, config)[0] == pytest.approx(0.05)


def test_gripper_command_closes_in_half_a_second():
    system = GripperCommand(GripperConfig(speed=0.10))
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("grip").FixValue(context, [1.0])
    simulator.AdvanceTo(0.25)  # 25 steps of 1 mm per finger
    assert system.GetOutputPort("width").Eval(context)[0] == pytest.approx(0.05, abs=1e-9)
    desired = system.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(desired, [0.025, 0.025, -0.1, -0.1], atol=1e-9)
    simulator.AdvanceTo(1.0)
    assert system.GetOutputPort("width").Eval(context)[0] == pytest.approx(0.0, abs=1e-12)


class _RampThenStop(LeafSystem):
    """The arm's desired state: q0 + q̇ t with velocity q̇ until `stop_s`, then at rest there
    (a path stopped within one cycle, as the time scaling's protective stop of a slow path)."""

    def __init__(self, q0, qdot, stop_s):
        super().__init__()
        self._q0, self._qdot, self._stop = np.asarray(q0), np.asarray(qdot), stop_s
        self.DeclareVectorOutputPort("desired_state", 14, self._calc)

    def _calc(self, context, output):
        t = context.get_time()
        moving = t < self._stop
        q = self._q0 + self._qdot * min(t, self._stop)
        output.SetFromVector(np.concatenate([q, self._qdot if moving else 0.0 * self._qdot]))


@pytest.mark.parametrize("scale", [0.2, 1.0, 3.0])
def test_a_stopped_path_stops_the_arm_within_the_monitors_settle(scale):
    """The separation monitor's T_s holds the arm's settle after its path stops
    (`attn_drake.ssm.settle_time`): from the tool's speed v0 at the stop, every cycle after
    it the speed is at most v0 SETTLE_RATIO^k or MOVING_SPEED, and once below MOVING_SPEED it
    stays there (no rebound of the PD). Tool speeds 0.07, 0.35 and 1.04 m/s."""
    config = StationConfig(objects=[])
    qdot = np.array([0.3, 0.2, 0.1, -0.3, 0.2, 0.3, 0.2]) * scale
    builder = DiagramBuilder()
    station = add_station(builder, config)
    command = builder.AddSystem(_RampThenStop(config.initial_q, qdot, 1.0))
    builder.Connect(command.get_output_port(), station.arm_desired_state_input())
    gripper = builder.AddSystem(GripperCommand(initial_width=config.initial_gripper_width))
    grip = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(grip.get_output_port(), gripper.GetInputPort("grip"))
    builder.Connect(gripper.GetOutputPort("desired_state"), station.gripper_desired_state_input())
    simulator = Simulator(builder.Build())
    plant = station.plant
    context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    body = station.tool_frame.body()

    def tool_speed(t):
        simulator.AdvanceTo(t)
        return float(
            np.linalg.norm(plant.EvalBodySpatialVelocityInWorld(context, body).translational())
        )

    v0 = tool_speed(1.0)
    assert v0 == pytest.approx(0.347 * scale, rel=0.05)
    speeds = [tool_speed(1.0 + 0.01 * k) for k in range(1, 61)]
    settled = math.ceil(settle_time(v0, SETTLE_RATIO) / 0.01 - 1e-9)
    for k, v in enumerate(speeds, start=1):
        assert v <= max(MOVING_SPEED, v0 * SETTLE_RATIO**k), (k, v)
        if k >= settled:
            assert v <= MOVING_SPEED, (k, v)
