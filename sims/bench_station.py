"""Real-time factor of the station holding its initial configuration for 10 s of sim time.

Runs the default workcell (arm, gripper, three objects resting on the table) headless, the
same with a Meshcat visualizer, and the bare arm without objects, in one process, and prints
the real-time factors and their ratios. Usage: `python -m attn_drake.sims.bench_station`.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, StartMeshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from attn_drake.systems.gripper import GripperCommand
from attn_drake.systems.station import StationConfig, add_station


def real_time_factor(config: StationConfig, sim_time: float, meshcat: Meshcat | None) -> float:
    """Build the station holding `config.initial_q`, simulate `sim_time`, return sim/wall."""
    builder = DiagramBuilder()
    station = add_station(builder, config)
    hold = builder.AddSystem(ConstantVectorSource(np.concatenate([config.initial_q, np.zeros(7)])))
    builder.Connect(hold.get_output_port(), station.arm_desired_state_input())
    gripper = builder.AddSystem(GripperCommand(initial_width=config.initial_gripper_width))
    grip = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(grip.get_output_port(), gripper.GetInputPort("grip"))
    builder.Connect(gripper.GetOutputPort("desired_state"), station.gripper_desired_state_input())
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(builder, station.scene_graph, meshcat)
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(sim_time)
    return sim_time / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=10.0)
    args = parser.parse_args()
    config = StationConfig()
    headless = real_time_factor(config, args.sim_time, None)
    meshcat = StartMeshcat()
    with_meshcat = real_time_factor(config, args.sim_time, meshcat)
    bare = real_time_factor(StationConfig(objects=[]), args.sim_time, None)
    print(
        f"plant step {config.time_step * 1e3:.0f} ms, {len(config.objects)} objects, "
        f"{args.sim_time:.0f} s sim"
    )
    print(f"real-time factor headless      {headless:7.1f}")
    print(f"real-time factor with Meshcat  {with_meshcat:7.1f}")
    print(f"ratio headless / Meshcat       {headless / with_meshcat:7.2f}")
    print(f"real-time factor, no objects   {bare:7.1f}  (objects cost x{bare / headless:.1f})")


if __name__ == "__main__":
    main()
