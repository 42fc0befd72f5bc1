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

from dataclasses import dataclass, field, replace

from pydrake.common import RandomGenerator
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.math import RigidTransform
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from attn_drake.behaviors import make_behavior
from attn_drake.clock import AttentionalClock, FixedPeriod
from attn_drake.costmaps.assess import DistanceMemo, PlaceTarget
from attn_drake.costmaps.maps import load_costmaps
from attn_drake.diagrams.scenario import Scenario
from attn_drake.holding import HoldConfig
from attn_drake.signals import SSM
from attn_drake.sim_config import VisualizationConfig, as_drake
from attn_drake.systems.attention import AttentionalBehavior, Executive
from attn_drake.systems.gripper import GripperCommand
from attn_drake.systems.holder import Holder
from attn_drake.systems.hud import Hud
from attn_drake.systems.human import add_human
from attn_drake.systems.human_geometry import PoseMemo, exclude_human_collisions
from attn_drake.systems.planner import Planner
from attn_drake.systems.probe import (
    ArmMotion,
    ContactProbe,
    FramePosition,
    ObjectProbe,
    ProbeMemo,
)
from attn_drake.systems.spatial_reasoning import SpatialReasoning
from attn_drake.systems.ssm import SeparationMonitor
from attn_drake.systems.station import add_station
from attn_drake.systems.time_scaling import TimeScaling
from attn_drake.systems.views import CostmapView, PlanView

LOG_PREFIX = "log."


@dataclass
class _Loop:
    """The closed loop's systems and shared ports, as the steps of `build_diagram` add them."""

    builder: DiagramBuilder
    scenario: Scenario
    station: object  # `attn_drake.systems.station.Station`
    humans: list
    seeds: tuple = ()  # `run_seeds`
    tool: object = None  # FramePosition of the tool
    holder: object = None
    gripper: object = None
    costmaps: object = None
    spatial: object = None
    behaviors: dict = field(default_factory=dict)
    executive: object = None
    planner: object = None
    scaling: object = None
    # the arm x body distances of a cycle, shared by the spatial reasoning and the probes
    distances: DistanceMemo = field(default_factory=DistanceMemo)

    @property
    def names(self) -> list[str]:
        return [h.config.name for h in self.humans]


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> Diagram:
    """The scenario's Diagram; with `meshcat`, also the visualizer and the HUD. The steps
    follow the paper's Figure 5: the workcell and the humans, physical holding, the
    attentional system (spatial reasoning, behaviours, executive), motion (planner, time
    scaling, separation monitor), then the loggers, probes and views."""
    builder = DiagramBuilder()
    loop = _Loop(builder, scenario, add_station(builder, scenario.station), [], run_seeds(scenario))
    _add_humans(loop, meshcat)
    _add_holding(loop)
    _add_attention(loop)
    _add_motion(loop)
    _connect_humans(loop)
    _connect_loop(loop)
    station, dt = loop.station, scenario.time_step
    arm_state, held_by = station.arm_state_output(), loop.holder.GetOutputPort("held_by")
    if scenario.safety.ssm:
        assessment = loop.spatial.GetOutputPort("assessment")
        _add_monitor(builder, scenario, assessment, arm_state, loop)
    _add_loggers(
        builder, dt, arm_state, loop.behaviors, loop.executive, loop.scaling, loop.spatial,
        loop.names,
    )  # fmt: skip
    _add_probes(builder, dt, station, arm_state, held_by, loop.humans, loop.distances)
    if meshcat is not None:
        _add_views(loop, meshcat)
    diagram = builder.Build()
    diagram.set_name("attn_drake")
    return diagram


def run_seeds(scenario: Scenario) -> tuple[int, list[tuple[int, int]]]:
    """The run's seeds, drawn from its one `RandomGenerator(random_seed)` in a fixed order:
    the planner's, then each human's driver and tracker (so a human added at the end changes
    no one else's)."""
    generator = RandomGenerator(scenario.random_seed)
    planner = generator()
    return planner, [(generator(), generator()) for _ in scenario.humans]


def _add_humans(loop: _Loop, meshcat: Meshcat | None) -> None:
    """Each human's driver, tracker and geometry (seeded by `run_seeds`), no collisions
    between humans and the plant, the tool's position for the drivers, and the objects the
    humans hold at the start placed in their right hands."""
    builder, scenario, station = loop.builder, loop.scenario, loop.station
    plant, scene_graph = station.plant, station.scene_graph
    poses = PoseMemo()
    loop.humans = [
        add_human(builder, scene_graph, config, meshcat, seeds, poses)
        for config, seeds in zip(scenario.humans, loop.seeds[1])
    ]
    exclude_human_collisions(scene_graph, loop.humans)
    loop.tool = builder.AddNamedSystem("tool_position", FramePosition(plant, station.tool_frame))
    builder.Connect(plant.get_body_poses_output_port(), loop.tool.get_input_port())
    for human in loop.humans:
        if human.config.holding:
            _place_in_right_hand(plant, station.object_bodies[human.config.holding], human)


def _add_holding(loop: _Loop) -> None:
    """The Holder (grasps and handovers as forces on the plant) and the gripper command."""
    scenario, station = loop.scenario, loop.station
    initial_holds = [HoldConfig(h.holding, f"{h.name}/right") for h in scenario.humans if h.holding]
    holder_config = replace(scenario.holder, initial=[*scenario.holder.initial, *initial_holds])
    holder = Holder(
        station.plant,
        station.object_bodies,
        station.tool_frame,
        loop.names,
        holder_config,
        inspector=station.scene_graph.model_inspector(),
    )
    loop.holder = loop.builder.AddNamedSystem("holder", holder)
    gripper = GripperCommand(scenario.gripper, scenario.station.initial_gripper_width)
    loop.gripper = loop.builder.AddNamedSystem("gripper", gripper)


def _add_attention(loop: _Loop) -> None:
    """The spatial reasoning (the costmaps' poster), the seven behaviours with their clocks
    (`behaviors.fixed_period`: the ablation) and the executive."""
    builder, scenario, station = loop.builder, loop.scenario, loop.station
    dt = scenario.time_step
    loop.costmaps = load_costmaps()
    spatial = SpatialReasoning(
        station.plant,
        loop.names,
        list(station.object_bodies),
        PlaceTarget(center=list(scenario.station.basket_xyz)),
        RigidTransform(scenario.station.base_xyz),
        loop.costmaps,
        scenario.spatial,
        loop.distances,
        {h.name: h.tracking.sensor for h in scenario.humans},
    )
    loop.spatial = builder.AddNamedSystem("spatial_reasoning", spatial)
    params = scenario.attention
    for name in scenario.behaviors.enabled:
        period = scenario.behaviors.period_of(name)
        clock = AttentionalClock() if period is None else FixedPeriod(period)
        loop.behaviors[name] = builder.AddNamedSystem(
            f"behavior_{name}", AttentionalBehavior(make_behavior(name, params), clock, dt)
        )
    executive = Executive(params, list(loop.behaviors), scenario.station.initial_q, dt)
    loop.executive = builder.AddNamedSystem("executive", executive)


def _add_motion(loop: _Loop) -> None:
    """The human-aware planner and the time-scaling controller."""
    builder, scenario = loop.builder, loop.scenario
    planner = Planner(
        loop.names,
        scenario.station,
        scenario.planner,
        period=scenario.time_step,
        station_plant=loop.station.plant,
        handover_envelope=scenario.spatial.handover_envelope,
        costmaps=loop.costmaps,
        seed=loop.seeds[0],
    )
    loop.planner = builder.AddNamedSystem("planner", planner)
    scaling = TimeScaling(
        config=scenario.time_scaling,
        initial_q=scenario.station.initial_q,
        dt=scenario.time_step,
        stop_accel=scenario.safety.stop_accel if scenario.safety.ssm else None,
    )
    loop.scaling = builder.AddNamedSystem("time_scaling", scaling)


def _connect_humans(loop: _Loop) -> None:
    """Each human's ground truth to the Holder, its perception to the spatial reasoning and
    the planner, and the live points its script aims at (tool, elbow, objects, holdings)."""
    builder, station = loop.builder, loop.station
    plant, connect = station.plant, builder.Connect
    held_by = loop.holder.GetOutputPort("held_by")
    for human in loop.humans:
        name = human.config.name
        connect(human.human_state, loop.holder.GetInputPort(f"human_{name}"))
        connect(human.perceived_human, loop.spatial.GetInputPort(f"human_{name}"))
        connect(human.perceived_human, loop.planner.GetInputPort(f"human_{name}"))
        if human.tool_position is not None:
            connect(loop.tool.get_output_port(), human.tool_position)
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


def _connect_loop(loop: _Loop) -> None:
    """The cycle: plant -> Holder and gripper, the poster -> behaviours -> executive ->
    planner -> time scaling -> arm, with the feedback ports (progress, plan, handover)."""
    station, connect = loop.station, loop.builder.Connect
    plant, holder, spatial = station.plant, loop.holder, loop.spatial
    executive, planner, scaling = loop.executive, loop.planner, loop.scaling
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
    connect(grip, loop.gripper.GetInputPort("grip"))
    connect(loop.gripper.GetOutputPort("desired_state"), station.gripper_desired_state_input())
    connect(arm_state, spatial.GetInputPort("arm_state"))
    connect(body_poses, spatial.GetInputPort("body_poses"))
    connect(held_by, spatial.GetInputPort("held_by"))
    connect(grip, spatial.GetInputPort("grip"))
    connect(executive.GetOutputPort("handover"), spatial.GetInputPort("handover"))
    assessment = spatial.GetOutputPort("assessment")
    for name, behavior in loop.behaviors.items():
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


def _add_views(loop: _Loop, meshcat: Meshcat) -> None:
    """The browser: camera, the plan's trace, the costmap clouds, the HUD (its text only
    while a browser watches) and the Meshcat visualizer."""
    builder, scenario, connect = loop.builder, loop.scenario, loop.builder.Connect
    dt, humans, behaviors = scenario.time_step, loop.humans, loop.behaviors
    camera = scenario.camera
    meshcat.SetCameraPose(camera.camera_in_world, camera.target_in_world)
    X_WB = RigidTransform(scenario.station.base_xyz).GetAsMatrix4()
    plan_view = builder.AddNamedSystem("plan_view", PlanView(meshcat, X_WB, dt))
    connect(loop.planner.GetOutputPort("plan"), plan_view.get_input_port())
    costmap_view = builder.AddNamedSystem(
        "costmap_view", CostmapView(meshcat, loop.costmaps, loop.names, X_WB)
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
    executive = loop.executive
    connect(executive.GetOutputPort("task"), hud.GetInputPort("task"))
    connect(executive.GetOutputPort("alpha"), hud.GetInputPort("alpha"))
    connect(loop.spatial.GetOutputPort("assessment"), hud.GetInputPort("assessment"))
    connect(loop.scaling.GetOutputPort("progress"), hud.GetInputPort("progress"))
    if builder.HasSubsystemNamed("separation_monitor"):
        monitor = builder.GetSubsystemByName("separation_monitor")
        connect(monitor.GetOutputPort("ssm_numbers"), hud.GetInputPort("ssm_numbers"))
    if player is not None:
        connect(player.driver.GetOutputPort("player"), hud.GetInputPort("player"))
    for name, behavior in behaviors.items():
        connect(behavior.GetOutputPort("status"), hud.GetInputPort(f"status_{name}"))
    MeshcatVisualizer.AddToBuilder(
        builder,
        loop.station.scene_graph.get_query_output_port(),
        meshcat,
        meshcat_params(scenario.visualization),
    ).set_name("visualizer")


def meshcat_params(config: VisualizationConfig) -> MeshcatVisualizerParams:
    """The illustration visualiser of Drake's `ApplyVisualizationConfig` (its Meshcat part) for
    `config`, under the project's prefix `visualizer` (`/drake/visualizer/...`)."""
    return MeshcatVisualizerParams(
        publish_period=config.publish_period,
        delete_on_initialization_event=config.delete_on_initialization_event,
        enable_alpha_slider=config.enable_alpha_sliders,
    )


def make_simulator(
    diagram: Diagram, scenario: Scenario, realtime: float | None = None
) -> Simulator:
    """A `Simulator` of `diagram` set up by Drake's `ApplySimulatorConfig` with the scenario's
    `simulator_config`; `realtime`, when given, replaces its `target_realtime_rate`."""
    config = as_drake(scenario.simulator_config, SimulatorConfig)
    if realtime is not None:
        config.target_realtime_rate = realtime
    simulator = Simulator(diagram)
    ApplySimulatorConfig(config, simulator)
    return simulator


def _position(builder, plant, name: str, frame):
    """The output of the `FramePosition` system `name` of `frame`, added at its first use."""
    if not builder.HasSubsystemNamed(name):
        system = builder.AddNamedSystem(name, FramePosition(plant, frame))
        builder.Connect(plant.get_body_poses_output_port(), system.get_input_port())
    return builder.GetSubsystemByName(name).get_output_port()


def _add_monitor(builder, scenario, assessment, arm_state, loop) -> None:
    """The ISO/TS 15066 separation monitor between the executive's alpha and the time
    scaling (`safety.ssm`): T_r = the monitor's cycle, the perception's one-cycle lag and the
    tracker latency; Z_d = 3 sigma of the tracker's position noise; logged as `log.ssm`."""
    scaling, behaviors = loop.scaling, loop.behaviors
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
            dt,
        ),
    )
    builder.Connect(assessment, monitor.GetInputPort("assessment"))
    builder.Connect(arm_state, monitor.GetInputPort("arm_state"))
    builder.Connect(scaling.GetOutputPort("path_velocity"), monitor.GetInputPort("path_velocity"))
    if "avoid" in behaviors:
        builder.Connect(
            behaviors["avoid"].GetOutputPort("status"), monitor.GetInputPort("avoid_status")
        )
    for port in ("progress", "trajectory"):
        builder.Connect(scaling.GetOutputPort(port), monitor.GetInputPort(port))
    builder.Connect(loop.executive.GetOutputPort("alpha"), monitor.GetInputPort("alpha_command"))
    builder.Connect(monitor.GetOutputPort("alpha_limit"), scaling.GetInputPort("alpha_limit"))
    sink = builder.AddNamedSystem(f"{LOG_PREFIX}ssm", VectorLogSink(len(SSM), dt))
    builder.Connect(monitor.GetOutputPort("ssm_numbers"), sink.get_input_port())


def _place_in_right_hand(plant, body, human) -> None:
    """An object a human holds from the start begins in that hand, not where the table has it."""
    initial = human.human_state.Allocate().get_value()
    plant.SetDefaultFloatingBaseBodyPose(body, RigidTransform(initial.hands["right"]))


def _add_probes(builder, dt, station, arm_state, held_by, humans, distances) -> None:
    """Ground-truth probes for the safety figures and their loggers: `log.contact.<human>`
    (ContactProbe), `log.arm_motion` (ArmMotion) and `log.objects` (ObjectProbe, if there are
    objects); the first two share one `ProbeMemo` over the spatial reasoning's `distances`."""
    base_xyz, memo = station.config.base_xyz, ProbeMemo(distances)

    def log(name: str, port) -> None:
        sink = builder.AddNamedSystem(LOG_PREFIX + name, VectorLogSink(port.size(), dt))
        builder.Connect(port, sink.get_input_port())

    for human in humans:
        name = human.config.name
        probe = builder.AddNamedSystem(f"probe.contact.{name}", ContactProbe(name, base_xyz, memo))
        builder.Connect(human.human_state, probe.GetInputPort("human_state"))
        builder.Connect(arm_state, probe.GetInputPort("arm_state"))
        log(f"contact.{name}", probe.get_output_port())
    motion = builder.AddNamedSystem("probe.arm_motion", ArmMotion(base_xyz, memo))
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
