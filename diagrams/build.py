"""`build_diagram(scenario, meshcat=None)`: the one factory that wires a scenario into a Diagram.

The closed loop of the paper's Figure 1, one 10 ms cycle per system:

    human drivers -> trackers -> spatial reasoning -> 7 behaviours -> executive -> planner
    -> time scaling -> station (arm PD); executive grip -> gripper + holder -> plant forces.

Every component is added with `AddNamedSystem` so runners and tests find it by name: `plant`,
`scene_graph`, `<human>_driver`, `<human>_tracker`, `spatial_reasoning`, `behavior_<name>`,
`executive`, `planner`, `time_scaling`, `gripper`, `holder`, `hud`, `visualizer`, and loggers
`log.<signal>` sampled every cycle on one time base.
"""

from __future__ import annotations

from dataclasses import replace

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.math import RigidTransform
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from attn_drake.behaviors import make_behavior
from attn_drake.clock import AttentionalClock, FixedPeriod
from attn_drake.costmaps.assess import PlaceTarget
from attn_drake.costmaps.maps import load_costmaps
from attn_drake.diagrams.scenario import Scenario
from attn_drake.systems.attention import AttentionalBehavior, Executive
from attn_drake.systems.gripper import GripperCommand
from attn_drake.systems.holder import HoldConfig, Holder
from attn_drake.systems.hud import Hud
from attn_drake.systems.human import add_human, exclude_human_collisions
from attn_drake.systems.planner import Planner
from attn_drake.systems.probe import (
    ArmMotion,
    ContactProbe,
    FramePosition,
    ObjectProbe,
    SeparationProbe,
)
from attn_drake.systems.spatial_reasoning import SpatialReasoning
from attn_drake.systems.ssm import SeparationMonitor
from attn_drake.systems.station import add_station
from attn_drake.systems.time_scaling import TimeScaling
from attn_drake.systems.views import CostmapView, PlanView

LOG_PREFIX = "log."
VISUALIZER_PERIOD_S = 1.0 / 32.0
# The view: from the robot's right (-y) across the table (the HUD hangs under the camera).
CAMERA = ([0.9, -2.2, 1.7], [0.6, 0.0, 1.05])


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> Diagram:
    """The scenario's Diagram; with `meshcat`, also the visualizer and the HUD."""
    builder = DiagramBuilder()
    dt = scenario.time_step
    station = add_station(builder, scenario.station)
    plant, scene_graph = station.plant, station.scene_graph
    humans = [
        add_human(builder, scene_graph, config, meshcat, scenario.random_seed + 10 * i)
        for i, config in enumerate(scenario.humans)
    ]
    exclude_human_collisions(scene_graph, humans)
    names = [h.config.name for h in humans]
    tool = builder.AddNamedSystem("tool_position", FramePosition(plant, station.tool_frame))
    builder.Connect(plant.get_body_poses_output_port(), tool.get_input_port())

    for human in humans:
        if human.config.holding:
            _place_in_right_hand(plant, station.object_bodies[human.config.holding], human)
    initial_holds = [HoldConfig(h.holding, f"{h.name}/right") for h in scenario.humans if h.holding]
    holder_config = replace(scenario.holder, initial=[*scenario.holder.initial, *initial_holds])
    holder = builder.AddNamedSystem(
        "holder",
        Holder(
            plant,
            station.object_bodies,
            station.tool_frame,
            names,
            holder_config,
            inspector=scene_graph.model_inspector(),
        ),
    )
    gripper = builder.AddNamedSystem(
        "gripper", GripperCommand(scenario.gripper, scenario.station.initial_gripper_width)
    )
    costmaps = load_costmaps()
    spatial = builder.AddNamedSystem(
        "spatial_reasoning",
        SpatialReasoning(
            plant,
            names,
            list(station.object_bodies),
            PlaceTarget(center=list(scenario.station.basket_xyz)),
            RigidTransform(scenario.station.base_xyz),
            costmaps,
            scenario.spatial,
        ),
    )
    params = scenario.attention
    behaviors = {}
    for name in scenario.behaviors.enabled:
        period = scenario.behaviors.period_of(name)
        clock = AttentionalClock() if period is None else FixedPeriod(period)
        behaviors[name] = builder.AddNamedSystem(
            f"behavior_{name}", AttentionalBehavior(make_behavior(name, params), clock, dt)
        )
    executive = builder.AddNamedSystem(
        "executive", Executive(params, list(behaviors), scenario.station.initial_q, dt)
    )
    planner = builder.AddNamedSystem(
        "planner",
        Planner(
            names,
            scenario.station,
            scenario.planner,
            period=dt,
            station_plant=plant,
            handover_envelope=scenario.spatial.handover_envelope,
        ),
    )
    scaling = builder.AddNamedSystem(
        "time_scaling",
        TimeScaling(
            config=scenario.time_scaling,
            initial_q=scenario.station.initial_q,
            dt=dt,
            stop_accel=scenario.safety.stop_accel if scenario.safety.ssm else None,
        ),
    )

    connect = builder.Connect
    body_poses = plant.get_body_poses_output_port()
    arm_state = station.arm_state_output()
    grip = executive.GetOutputPort("grip")
    held_by = holder.GetOutputPort("held_by")
    connect(body_poses, holder.GetInputPort("body_poses"))
    connect(
        plant.get_body_spatial_velocities_output_port(),
        holder.GetInputPort("body_spatial_velocities"),
    )
    connect(grip, holder.GetInputPort("grip"))
    connect(holder.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    connect(grip, gripper.GetInputPort("grip"))
    connect(gripper.GetOutputPort("desired_state"), station.gripper_desired_state_input())
    for human in humans:
        name = human.config.name
        connect(human.human_state, holder.GetInputPort(f"human_{name}"))
        connect(human.perceived_human, spatial.GetInputPort(f"human_{name}"))
        connect(human.perceived_human, planner.GetInputPort(f"human_{name}"))
        if human.tool_position is not None:
            connect(tool.get_output_port(), human.tool_position)
        if human.elbow_position is not None:
            elbow = plant.GetFrameByName("lwr_link_4", station.arm)  # its origin: joint 4
            connect(_position(builder, plant, "elbow_position", elbow), human.elbow_position)
        for obj, port in human.object_positions.items():
            if obj not in station.object_bodies:
                known = sorted(station.object_bodies)
                raise ValueError(f"Action.object: {obj!r} is not a station object ({known})")
            frame = station.object_bodies[obj].body_frame()
            connect(_position(builder, plant, f"object_position.{obj}", frame), port)
        if human.held_by is not None:
            connect(held_by, human.held_by)
    connect(arm_state, spatial.GetInputPort("arm_state"))
    connect(body_poses, spatial.GetInputPort("body_poses"))
    connect(held_by, spatial.GetInputPort("held_by"))
    connect(grip, spatial.GetInputPort("grip"))
    connect(executive.GetOutputPort("handover"), spatial.GetInputPort("handover"))
    assessment = spatial.GetOutputPort("assessment")
    for name, behavior in behaviors.items():
        connect(assessment, behavior.GetInputPort("assessment"))
        connect(behavior.GetOutputPort("status"), executive.GetInputPort(f"status_{name}"))
    connect(assessment, executive.GetInputPort("assessment"))
    connect(planner.GetOutputPort("plan"), executive.GetInputPort("plan"))
    connect(scaling.GetOutputPort("progress"), executive.GetInputPort("progress"))
    connect(scaling.GetOutputPort("progress"), planner.GetInputPort("progress"))
    connect(executive.GetOutputPort("plan_request"), planner.GetInputPort("plan_request"))
    connect(arm_state, planner.GetInputPort("arm_state"))
    connect(held_by, planner.GetInputPort("held_by"))
    connect(body_poses, planner.GetInputPort("body_poses"))
    connect(planner.GetOutputPort("plan"), scaling.GetInputPort("plan"))
    connect(executive.GetOutputPort("alpha"), scaling.GetInputPort("alpha"))
    connect(arm_state, scaling.GetInputPort("arm_state"))
    connect(scaling.GetOutputPort("desired_state"), station.arm_desired_state_input())
    if scenario.safety.ssm:
        _add_monitor(builder, scenario, assessment, arm_state, scaling, behaviors)

    _add_loggers(builder, dt, arm_state, behaviors, executive, scaling, spatial, names)
    _add_probes(builder, dt, scenario.station.base_xyz, station, arm_state, held_by, humans)
    if meshcat is not None:
        meshcat.SetCameraPose(camera_in_world=CAMERA[0], target_in_world=CAMERA[1])
        X_WB = RigidTransform(scenario.station.base_xyz).GetAsMatrix4()
        plan_view = builder.AddNamedSystem("plan_view", PlanView(meshcat, X_WB, dt))
        connect(planner.GetOutputPort("plan"), plan_view.get_input_port())
        costmap_view = builder.AddNamedSystem(
            "costmap_view", CostmapView(meshcat, costmaps, names, X_WB)
        )
        for human in humans:
            connect(human.perceived_human, costmap_view.GetInputPort(f"human_{human.config.name}"))
        player = next((h for h in humans if h.driver.HasOutputPort("player")), None)
        hud = builder.AddNamedSystem(
            "hud",
            Hud(
                meshcat,
                list(behaviors),
                only_when_watched=True,
                dt=dt,
                player=player and player.config.name,
                keys=player and player.driver.key_help,
            ),
        )
        connect(executive.GetOutputPort("task"), hud.GetInputPort("task"))
        connect(executive.GetOutputPort("alpha"), hud.GetInputPort("alpha"))
        connect(assessment, hud.GetInputPort("assessment"))
        connect(scaling.GetOutputPort("progress"), hud.GetInputPort("progress"))
        if builder.HasSubsystemNamed("separation_monitor"):
            monitor = builder.GetSubsystemByName("separation_monitor")
            connect(monitor.GetOutputPort("ssm_numbers"), hud.GetInputPort("ssm_numbers"))
        if player is not None:
            connect(player.driver.GetOutputPort("player"), hud.GetInputPort("player"))
        for name, behavior in behaviors.items():
            connect(behavior.GetOutputPort("status"), hud.GetInputPort(f"status_{name}"))
        MeshcatVisualizer.AddToBuilder(
            builder,
            scene_graph.get_query_output_port(),
            meshcat,
            MeshcatVisualizerParams(publish_period=VISUALIZER_PERIOD_S),
        ).set_name("visualizer")
    diagram = builder.Build()
    diagram.set_name("attn_drake")
    return diagram


def _position(builder, plant, name: str, frame):
    """The output of the `FramePosition` system `name` of `frame`, added at its first use."""
    if not builder.HasSubsystemNamed(name):
        system = builder.AddNamedSystem(name, FramePosition(plant, frame))
        builder.Connect(plant.get_body_poses_output_port(), system.get_input_port())
    return builder.GetSubsystemByName(name).get_output_port()


def _add_monitor(builder, scenario, assessment, arm_state, scaling, behaviors) -> None:
    """The ISO/TS 15066 separation monitor between the executive's alpha and the time
    scaling (`safety.ssm`): T_r = the monitor's cycle, the perception's one-cycle lag and the
    tracker latency; Z_d = 3 sigma of the tracker's position noise; logged as `log.ssm`."""
    dt = scenario.time_step
    reaction = {h.name: dt * (2 + h.tracking.latency_cycles) for h in scenario.humans}
    z_d = {h.name: 3.0 * h.tracking.noise_std for h in scenario.humans}
    monitor = builder.AddNamedSystem(
        "separation_monitor",
        SeparationMonitor(
            scenario.safety,
            scenario.attention,
            RigidTransform(scenario.station.base_xyz),
            reaction,
            z_d,
        ),
    )
    builder.Connect(assessment, monitor.GetInputPort("assessment"))
    builder.Connect(arm_state, monitor.GetInputPort("arm_state"))
    builder.Connect(scaling.GetOutputPort("path_velocity"), monitor.GetInputPort("path_velocity"))
    if "avoid" in behaviors:
        builder.Connect(
            behaviors["avoid"].GetOutputPort("status"), monitor.GetInputPort("avoid_status")
        )
    builder.Connect(monitor.GetOutputPort("alpha_limit"), scaling.GetInputPort("alpha_limit"))
    sink = builder.AddNamedSystem(f"{LOG_PREFIX}ssm", VectorLogSink(4, dt))
    builder.Connect(monitor.GetOutputPort("ssm_numbers"), sink.get_input_port())


def _place_in_right_hand(plant, body, human) -> None:
    """An object a human holds from the start begins in that hand, not where the table has it."""
    initial = human.human_state.Allocate().get_value()
    plant.SetDefaultFloatingBaseBodyPose(body, RigidTransform(initial.hands["right"]))


def _add_probes(builder, dt, base_xyz, station, arm_state, held_by, humans) -> None:
    """Ground-truth probes for the safety figures and their loggers: `log.separation.<human>`
    (SeparationProbe), `log.contact.<human>` (ContactProbe), `log.arm_motion` (ArmMotion) and
    `log.objects` (ObjectProbe, if there are objects)."""

    def log(name: str, port) -> None:
        sink = builder.AddNamedSystem(LOG_PREFIX + name, VectorLogSink(port.size(), dt))
        builder.Connect(port, sink.get_input_port())

    for human in humans:
        name = human.config.name
        for kind, probe in (
            ("separation", SeparationProbe(name, base_xyz)),
            ("contact", ContactProbe(name, base_xyz)),
        ):
            builder.AddNamedSystem(f"probe.{kind}.{name}", probe)
            builder.Connect(human.human_state, probe.GetInputPort("human_state"))
            builder.Connect(arm_state, probe.GetInputPort("arm_state"))
            log(f"{kind}.{name}", probe.get_output_port())
    motion = builder.AddNamedSystem("probe.arm_motion", ArmMotion(base_xyz))
    builder.Connect(arm_state, motion.get_input_port())
    log("arm_motion", motion.get_output_port())
    if station.object_bodies:
        objects = builder.AddNamedSystem(
            "probe.objects", ObjectProbe(station.plant, station.object_bodies)
        )
        builder.Connect(
            station.plant.get_body_poses_output_port(), objects.GetInputPort("body_poses")
        )
        builder.Connect(held_by, objects.GetInputPort("held_by"))
        log("objects", objects.get_output_port())


def _add_loggers(builder, dt, arm_state, behaviors, executive, scaling, spatial, names) -> None:
    """One `VectorLogSink` per signal, each on a vector (state) output port: no Python runs to
    log (the behaviours, the executive and the spatial reasoning keep their numbers in state)."""

    def log(name: str, port) -> None:
        sink = builder.AddNamedSystem(LOG_PREFIX + name, VectorLogSink(port.size(), dt))
        builder.Connect(port, sink.get_input_port())

    log("arm_state", arm_state)
    log("time_scaling", scaling.GetOutputPort("progress"))
    for name, behavior in behaviors.items():
        log(f"behavior.{name}", behavior.GetOutputPort("status_numbers"))
    log("executive", executive.GetOutputPort("task_numbers"))
    for human in names:
        log(f"human.{human}", spatial.GetOutputPort(f"human_numbers_{human}"))
