"""The LWR-IV workcell: plant, scene graph, arm + gripper under PD, table, basket, objects.

`add_station(builder, config)` adds a `MultibodyPlant` (Drake's `AddMultibodyPlant` with
`config.plant_config`; by default SAP, hydroelastic with point-contact fallback) and its
`SceneGraph` and returns a `Station` with the handles the rest of the diagram
needs. Decisions (measured with `sims/bench_station.py` and `tests/test_station.py`):

- Holding a configuration: each arm joint has the plant's implicit PD (desired-state input
  port of the `lwr` instance) *plus* gravity compensation of arm and gripper fed into the
  plant's actuation input (Drake `InverseDynamics` in gravity-compensation mode, rows picked
  by the transposed actuation matrix). The PD then only fights dynamics, so moderate gains
  hold the tool still to well under 1 mm. The station owns the plant's actuation input.
  Shoulder and elbow (J1-J4) are overdamped (`StationConfig.arm_kd`: damping ratios 7-10 by
  the mass matrix's diagonal at the initial configuration): when its path stops the arm's
  speed at least halves every cycle, with no rebound, so the separation monitor's stopping
  time holds it (`attn_drake.ssm.settle_time`; with a tenth of these gains the arm rang at
  15-23 % of its speed for 0.15 s). Other gains need their own `safety.settle_ratio`.
- Contact: SAP at the 10 ms step of the rest of the diagram; hydroelastic with point-contact
  fallback. Table top, basket and finger pads are rigid hydroelastic; arm links and objects
  use point contact, each object carried by small spheres standing 1 mm out of its corners
  (rims), so it rests on 4+ points. Measured (10 s at rest, 0.35 m drop): a bare box with
  point contact sinks 2-28 mm (a single contact point rocks); compliant-hydroelastic objects
  hold within 0.2 mm but cost 3-4x more and, without a 1 cm hydroelastic margin, a dropped
  object is launched; 1-5 ms steps also work but cost 5-20x more. Support spheres: within
  0.3 mm, drops land. Object-object and arm-object contacts use the full shapes.
- Finger squeeze: closing on an object the finger PD (kp 50 N/m) presses ~1.5 N per finger;
  stiffer fingers make friction fight the holder's pin and the object creeps in the grasp.
- Cost (`sims/bench_station.py`, best of 5 chunks): ≈210 µs CPU per 10 ms step with three
  resting objects (real-time factor ≈48 headless), ×0.66 with one object, ×0.56 with none:
  each free object adds its SAP contact problem (halving the bottle's support spheres gains
  nothing measurable). Geometry queries take ≈30 µs (11 µs without objects); gravity
  compensation ≈8 % (InverseDynamics on the whole plant ≈21 µs; on an arm + gripper plant
  ≈14 µs, not worth a second plant); point contact or the lagged approximation gain nothing.
  The rest is the SAP solve in C++.
- The configuration (`StationConfig`, its objects and obstacles) is `attn_drake/station.py`.
"""

from dataclasses import dataclass

from pydrake.geometry import Box, SceneGraph
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import Body, Frame, ModelInstanceIndex, PdControllerGains
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from attn_drake.sim_config import as_drake
from attn_drake.station import ObjectConfig, ObstacleConfig, StationConfig, models_dir


def make_parser(plant: MultibodyPlant) -> Parser:
    """A parser that resolves `package://attn_drake/<file>` to `models/`."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(f"{models_dir()}/package.xml")
    return parser


def object_pose(obj: ObjectConfig) -> RigidTransform:
    """World pose of graspable object `obj` at its start: centre `xyz`, rotated `yaw` about z."""
    return RigidTransform(RollPitchYaw(0.0, 0.0, obj.yaw), obj.xyz)


@dataclass
class Station:
    """Handles into the workcell added by `add_station`."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    arm: ModelInstanceIndex
    gripper: ModelInstanceIndex
    object_bodies: dict[str, Body]
    tool_frame: Frame
    config: StationConfig

    def arm_desired_state_input(self):
        """Plant input port (14: q, v) of the arm's PD controllers."""
        return self.plant.get_desired_state_input_port(self.arm)

    def gripper_desired_state_input(self):
        """Plant input port (4: q_left, q_right, v_left, v_right) of the finger PD controllers."""
        return self.plant.get_desired_state_input_port(self.gripper)

    def arm_state_output(self):
        """Plant output port (14: q, v) of the arm."""
        return self.plant.get_state_output_port(self.arm)

    def X_WTool(self, plant_context) -> RigidTransform:
        """World pose of the tool frame (between the fingers)."""
        return self.tool_frame.CalcPoseInWorld(plant_context)

    def X_WO(self, plant_context, name: str) -> RigidTransform:
        """World pose of graspable object `name`."""
        return self.object_bodies[name].EvalPoseInWorld(plant_context)


def _add_obstacle(plant: MultibodyPlant, obstacle: ObstacleConfig) -> None:
    X = RigidTransform(RotationMatrix.MakeZRotation(obstacle.yaw), obstacle.xyz)
    shape = Box(*obstacle.size)
    world = plant.world_body()
    plant.RegisterCollisionGeometry(world, X, shape, obstacle.name, CoulombFriction(0.8, 0.8))
    plant.RegisterVisualGeometry(world, X, shape, obstacle.name, [0.5, 0.5, 0.5, 1.0])


def _weld(plant: MultibodyPlant, parser: Parser, model: str, X_WM: RigidTransform, body: str):
    (instance,) = parser.AddModels(url=f"package://attn_drake/{model}")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(body, instance), X_WM)
    return instance


@dataclass
class Workcell:
    """What `add_workcell` added: the arm's base pose, model instances and object bodies."""

    X_WB: RigidTransform
    arm: ModelInstanceIndex
    gripper: ModelInstanceIndex
    object_bodies: dict[str, Body]


def add_arm(
    plant: MultibodyPlant, parser: Parser, X_WB: RigidTransform
) -> tuple[ModelInstanceIndex, ModelInstanceIndex]:
    """The LWR with its base at X_WB and the gripper welded to its flange: (arm, gripper)."""
    arm = _weld(plant, parser, "lwr4.sdf", X_WB, "lwr_link_0")
    (gripper,) = parser.AddModels(url="package://attn_drake/gripper.sdf")
    plant.WeldFrames(
        plant.GetFrameByName("lwr_flange", arm), plant.GetFrameByName("gripper_palm", gripper)
    )
    return arm, gripper


def add_workcell(plant: MultibodyPlant, config: StationConfig) -> Workcell:
    """The workcell of `config` into `plant` (not finalized): pedestal, arm + gripper, table,
    basket, graspable objects as free bodies at their poses, obstacle boxes. The one
    description of the workcell: the station (`add_station`) and the planner's collision
    scene (`collision.PlanningScene`) both build from it, in this order of models and bodies."""
    parser = make_parser(plant)
    X_WB = RigidTransform(config.base_xyz)
    _weld(plant, parser, "pedestal.sdf", RigidTransform([*config.base_xyz[:2], 0.0]), "pedestal")
    arm, gripper = add_arm(plant, parser, X_WB)
    _weld(plant, parser, "table.sdf", RigidTransform(config.table_xyz), "table")
    X_WBasket = RigidTransform(RotationMatrix.MakeZRotation(config.basket_yaw), config.basket_xyz)
    _weld(plant, parser, "basket.sdf", X_WBasket, "basket")
    object_bodies = {}
    for obj in config.objects:
        (instance,) = parser.AddModels(url=f"package://attn_drake/{obj.model}")
        plant.RenameModelInstance(instance, obj.name)
        (index,) = plant.GetBodyIndices(instance)
        body = plant.get_body(index)
        plant.SetDefaultFloatingBaseBodyPose(body, object_pose(obj))
        object_bodies[obj.name] = body
    for obstacle in config.obstacles:
        _add_obstacle(plant, obstacle)
    return Workcell(X_WB, arm, gripper, object_bodies)


def add_station(builder: DiagramBuilder, config: StationConfig | None = None) -> Station:
    """Add the workcell to `builder` (finalizes the plant) and return its handles."""
    config = config or StationConfig()
    config.validate()
    plant, scene_graph = AddMultibodyPlant(
        as_drake(config.plant_config, MultibodyPlantConfig), builder
    )
    workcell = add_workcell(plant, config)
    arm, gripper = workcell.arm, workcell.gripper
    plant.Finalize()

    for instance, kp, kd in (
        (arm, config.arm_kp, config.arm_kd),
        (gripper, [config.gripper_kp] * 2, [config.gripper_kd] * 2),
    ):
        for i, index in enumerate(plant.GetJointActuatorIndices(instance)):
            gains = PdControllerGains(p=kp[i], d=kd[i])
            plant.get_mutable_joint_actuator(index).set_controller_gains(gains)
    plant.SetDefaultPositions(arm, config.initial_q)
    half = config.initial_gripper_width / 2.0
    plant.SetDefaultPositions(gripper, [half, half])

    if config.gravity_compensation:
        gravity = builder.AddNamedSystem(
            "gravity_compensation",
            InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation),
        )
        select = builder.AddNamedSystem(
            "gravity_to_actuation", MatrixGain(plant.MakeActuationMatrix().T)
        )
        builder.Connect(plant.get_state_output_port(), gravity.get_input_port_estimated_state())
        builder.Connect(gravity.get_output_port_generalized_force(), select.get_input_port())
        builder.Connect(select.get_output_port(), plant.get_actuation_input_port())

    return Station(
        plant=plant,
        scene_graph=scene_graph,
        arm=arm,
        gripper=gripper,
        object_bodies=workcell.object_bodies,
        tool_frame=plant.GetFrameByName("tool", gripper),
        config=config,
    )
