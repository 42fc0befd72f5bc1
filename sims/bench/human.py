"""Benchmark the human drivers: microseconds of CPU per 10 ms cycle (targets: scripted driver +
tracker <= 60 us, mocap driver + tracker <= 40 us).

Run: python -m attn_drake.sims.bench.human
Each figure is the least of 3 runs (a shared machine only adds time) of the mean over `n`
cycles of a Simulator stepping only the driver and its tracker (periodic updates: posture
computed, velocities, tracker buffer), except `HumanModel.state` and `geometry_pose` (the
FramePoseVector of the 10 capsules and spheres), timed as direct calls (the latter as Eval
after a new input, minus the cost of FixValue alone; "still": the same state object each time,
as a still human's driver keeps it).
The baseline is a LeafSystem doing nothing in its periodic update: the framework's own cost.
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import SceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from attn_drake.human import HumanModel
from attn_drake.human_config import HumanConfig, ScriptedDriver
from attn_drake.human_script import Action
from attn_drake.mocap import DEFAULT_CSV, default_data_dir
from attn_drake.mocap_driver import MocapDriver
from attn_drake.sims.bench.timing import best_of, measure
from attn_drake.systems.human import add_human
from attn_drake.tracking import TrackingConfig

# Walks 4 m toward the robot at 0.4 m/s (10 s) holding out the right hand from t = 1 s, looking
# at the robot, then stands with the hand held out: every cycle of the walk moves the arm.
WALK = [
    Action("walk", target=[1.5, 0.0, np.pi], speed=0.4),
    Action("look", at=0.5, toward="robot", duration=0.5),
    Action("take", at=1.0, side="right", duration=1.0),
]


REPEATS = 3


class _Idle(LeafSystem):
    """Baseline: one abstract state and an empty periodic unrestricted update."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractState(AbstractValue.Make(0))
        self.DeclarePeriodicUnrestrictedUpdateEvent(0.01, 0.0, lambda context, state: None)


def _cpu_per_cycle(system_or_diagram, n: int, t_start: float = 0.0) -> float:
    """Least of `REPEATS` runs of n cycles from t_start."""

    def run() -> float:
        simulator = Simulator(system_or_diagram)
        simulator.AdvanceTo(t_start)
        return measure(lambda: simulator.AdvanceTo(t_start + 0.01 * n)).cpu_s

    return 1e6 * min(run() for _ in range(REPEATS)) / n


def _human(config: HumanConfig):
    """Driver, tracker and geometry (`add_human`) with a bare SceneGraph (no plant)."""
    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    human = add_human(builder, scene_graph, config, seeds=(1, 2))
    return builder.Build(), human


def _driver_bench(config: HumanConfig, n: int, t_start: float = 0.0) -> float:
    diagram, _ = _human(config)
    return _cpu_per_cycle(diagram, n, t_start)


def _geometry_bench(n: int, still: bool = False) -> float:
    """A new posture every cycle, or (`still`) the same state object, as a still human's."""
    _, human = _human(HumanConfig(driver=ScriptedDriver(start=[5.5, 0.0, np.pi], actions=WALK)))
    geometry = human.geometry
    context = geometry.CreateDefaultContext()
    state = human.human_state.Allocate().get_value()
    values = [
        AbstractValue.Make(state if still else replace(state, pelvis=state.pelvis + 1e-4 * k))
        for k in range(n)
    ]
    port, output = geometry.get_input_port(), geometry.get_output_port()

    def loop(evaluate: bool) -> float:
        def block() -> None:
            for value in values:
                port.FixValue(context, value)
                if evaluate:
                    output.Eval(context)

        return best_of(block, REPEATS).cpu_s

    return 1e6 * (loop(True) - loop(False)) / n


def _model_bench(n: int) -> float:
    pelvis = np.array([1.6, 0.1, 0.95])
    targets = [{"right": np.array([1.2, 0.1 + 1e-4 * k, 1.1])} for k in range(n)]

    def run() -> float:
        model = HumanModel()  # a new model each time: no arm is memoised

        def block() -> None:
            for k in range(n):
                model.state("h", pelvis, np.pi, 0.1, 0.2, targets[k], {"right": "take"})

        return measure(block).cpu_s

    return 1e6 * min(run() for _ in range(REPEATS)) / n


def main(n: int = 1000) -> dict:
    walk = ScriptedDriver(start=[5.5, 0.0, np.pi], actions=WALK)
    noisy = ScriptedDriver(start=[5.5, 0.0, np.pi], actions=WALK, noise_std=0.01)
    tracking = TrackingConfig(noise_std=0.01, gaze_noise_std=0.02, latency_cycles=2)
    mocap = MocapDriver(person="taker", xyz=[1.4, 0.2, 0.0], yaw=np.pi, time_scale=0.5)
    figures = {"baseline (empty update)": _cpu_per_cycle(_Idle(), n)}
    figures["scripted walk + tracker"] = _driver_bench(HumanConfig(driver=walk), n)
    figures["scripted standing + tracker"] = _driver_bench(HumanConfig(driver=walk), n, 12.0)
    figures["scripted + noise + noisy tracker"] = _driver_bench(
        HumanConfig(driver=noisy, tracking=tracking), n
    )
    if (default_data_dir() / DEFAULT_CSV).exists():
        figures["mocap + tracker"] = _driver_bench(HumanConfig(driver=mocap), n)
    figures["HumanModel.state (one arm IK)"] = _model_bench(n)
    figures["HumanGeometry geometry_pose"] = _geometry_bench(n)
    figures["HumanGeometry geometry_pose, still"] = _geometry_bench(n, still=True)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; CPU time per cycle")
    base = figures["baseline (empty update)"]
    for name, us in figures.items():
        print(f"{name:36s} {us:7.1f} us  ({us / base:5.1f} x baseline)")
    return figures


if __name__ == "__main__":
    main()
