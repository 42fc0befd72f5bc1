"""`build_diagram(scenario, meshcat=None)`: the one factory that wires a scenario into a Diagram.

Every component is added with `AddNamedSystem`, so runners and tests find them by name:
`plant`, `scene_graph`, `command` (the arm's desired-state source), and the loggers named
`log.<signal>` (all sampled every cycle on one time base).
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from attn_drake import lwr
from attn_drake.sims.scenario import Scenario
from attn_drake.systems.station import Station, add_station

LOG_PREFIX = "log."
VISUALIZER_PERIOD_S = 1.0 / 32.0


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None) -> Diagram:
    """The scenario's Diagram; with `meshcat`, also a MeshcatVisualizer named `visualizer`."""
    builder = DiagramBuilder()
    station = add_station(builder, scenario.station)
    _add_arm_hold(builder, station)
    _log(builder, "arm_state", station.arm_state_output(), scenario.time_step)
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder,
            station.scene_graph.get_query_output_port(),
            meshcat,
            MeshcatVisualizerParams(publish_period=VISUALIZER_PERIOD_S),
        ).set_name("visualizer")
    diagram = builder.Build()
    diagram.set_name("attn_drake")
    return diagram


def _add_arm_hold(builder: DiagramBuilder, station: Station) -> None:
    """The arm and gripper hold their initial configuration."""
    config = station.config
    hold = np.concatenate([config.initial_q, np.zeros(lwr.NUM_JOINTS)])
    command = builder.AddNamedSystem("command", ConstantVectorSource(hold))
    builder.Connect(command.get_output_port(), station.arm_desired_state_input())
    half = config.initial_gripper_width / 2.0
    fingers = builder.AddNamedSystem("grip_hold", ConstantVectorSource([half, half, 0.0, 0.0]))
    builder.Connect(fingers.get_output_port(), station.gripper_desired_state_input())


def _log(builder: DiagramBuilder, name: str, port, period: float) -> VectorLogSink:
    logger = builder.AddNamedSystem(
        LOG_PREFIX + name, VectorLogSink(port.size(), publish_period=period)
    )
    builder.Connect(port, logger.get_input_port())
    return logger
