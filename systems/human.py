"""The kinematic human in the diagram: `add_human` and the handle it returns.

A scenario picks one driver per human with a YAML tag (the configs: `HumanConfig` and the
drivers in `attn_drake/human_config.py`, `attn_drake/mocap_driver.py`,
`attn_drake/participants.py`); `add_human` adds its driver (`systems/human_drivers.py`,
`systems/participant.py`), tracker (`systems/tracker.py`, the model in
`attn_drake/tracking.py`) and geometry (`systems/human_geometry.py`) and returns the ports.
"""

from dataclasses import dataclass

from attn_drake.human import HumanModel
from attn_drake.human_config import HumanConfig, ScriptedDriver
from attn_drake.human_script import live_keys
from attn_drake.mocap_driver import MocapDriver
from attn_drake.participants import ParticipantDriver
from attn_drake.systems.human_drivers import (
    InteractiveHuman,
    MocapHuman,
    ScriptedHuman,
    _HumanDriver,
    live_port_name,
)
from attn_drake.systems.human_geometry import HumanGeometry
from attn_drake.systems.tracker import Tracker


@dataclass
class HumanHandle:
    """What `add_human` added: systems and the ports to wire."""

    config: HumanConfig
    driver: _HumanDriver
    tracker: Tracker
    geometry: HumanGeometry

    @property
    def human_state(self):
        return self.driver.GetOutputPort("human_state")

    @property
    def perceived_human(self):
        return self.tracker.GetOutputPort("perceived_human")

    @property
    def tool_position(self):
        """The scripted driver's optional `tool_position` input (None for other drivers)."""
        return self._input("tool_position")

    @property
    def elbow_position(self):
        """The scripted driver's `elbow_position` input (None unless an action aims there)."""
        return self._input("elbow_position")

    @property
    def object_positions(self) -> dict:
        """Object name -> the scripted driver's `object_position_<object>` input, for the
        objects its actions aim at (empty for other drivers)."""
        if not isinstance(self.config.driver, ScriptedDriver):
            return {}
        keys = live_keys(self.config.driver.actions)
        names = [k.removeprefix("object:") for k in keys if k.startswith("object:")]
        return {n: self.driver.GetInputPort(live_port_name(f"object:{n}")) for n in names}

    @property
    def held_by(self):
        """The scripted driver's `held_by` input (None unless its script waits for events)."""
        return self._input("held_by")

    def _input(self, name: str):
        return self.driver.GetInputPort(name) if self.driver.HasInputPort(name) else None


def add_human(builder, scene_graph, config: HumanConfig, meshcat=None, seeds=(0, 1), poses=None):
    """Adds driver `<name>_driver`, tracker `<name>_tracker`, geometry `<name>_geometry`;
    `seeds`: the driver's and the tracker's (`diagrams/build.py: run_seeds`); `poses`: the
    diagram's `PoseMemo` for the geometry (default: its own)."""
    driver_seed, tracker_seed = seeds
    config.validate()
    name, model = config.name, HumanModel(config.height, config.body_mass)
    d = config.driver
    if isinstance(d, ScriptedDriver):
        driver = ScriptedHuman(name, model, d, driver_seed)
    elif isinstance(d, MocapDriver):
        driver = MocapHuman(name, config.height, d)
    elif isinstance(d, ParticipantDriver):  # a simulated participant (systems/participant.py)
        from attn_drake.systems.participant import ParticipantHuman

        driver = ParticipantHuman(name, model, d, driver_seed)
    else:
        driver = InteractiveHuman(name, model, d, meshcat)
    builder.AddNamedSystem(f"{name}_driver", driver)
    initial = driver.GetOutputPort("human_state").Allocate().get_value()
    tracker = builder.AddNamedSystem(
        f"{name}_tracker", Tracker(config.tracking, initial, tracker_seed)
    )
    geometry = builder.AddNamedSystem(
        f"{name}_geometry", HumanGeometry(scene_graph, initial, config.shirt_rgba, poses)
    )
    builder.Connect(driver.GetOutputPort("human_state"), tracker.get_input_port())
    builder.Connect(driver.GetOutputPort("human_state"), geometry.get_input_port())
    builder.Connect(
        geometry.get_output_port(), scene_graph.get_source_pose_port(geometry.source_id)
    )
    return HumanHandle(config, driver, tracker, geometry)
