"""Benchmark: the separation monitor's cost per 10 ms cycle, with and without the averaging.

    python -m attn_drake.sims.bench.ssm [--cycles N] [--repeat R]

A Simulator runs the `SeparationMonitor` alone, a logger reading its numbers every cycle, on a
fixed input: the arm at a bent configuration moving along a path derivative, one person 0.4 m
from it with both hands perceived. Two trackers in the same process: one with no noise (an
averaging window of 1: the monitor has no state, as before the averaging) and one with 4.8 cm
noise (window 4: the history's update every cycle and the mean). Figures: process CPU µs per
cycle (best of `--repeat`), and the noisy tracker's over the noiseless one's.
"""

from __future__ import annotations

import argparse
import functools

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource, VectorLogSink

from attn_drake.assessment import Assessment, HandAssessment, HumanAssessment
from attn_drake.params import AttentionParams
from attn_drake.sims.bench.timing import measure
from attn_drake.ssm import SafetyConfig
from attn_drake.systems.ssm import SeparationMonitor

DT = 0.01
Q = [0.2, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]
Q_PRIME = [0.3, -0.2, 0.1, 0.4, 0.0, 0.2, 0.0]


def _assessment() -> Assessment:
    hands = tuple(
        HandAssessment(side, position=(0.9, y, 1.0), c_dist_rt=0.5, speed=0.05)
        for side, y in (("left", 0.2), ("right", -0.2))
    )
    bob = HumanAssessment(
        name="bob", tracked=True, c_dist_rp=1.2, c_dist_hr=0.4, c_visib_hr=0.1, hands=hands
    )
    return Assessment(humans=(bob,))


def simulator(noise_m: float) -> Simulator:
    """The monitor alone on the fixed input, its tracker's noise `noise_m`."""
    builder = DiagramBuilder()
    monitor = builder.AddSystem(
        SeparationMonitor(
            SafetyConfig(),
            AttentionParams(),
            RigidTransform([0.0, 0.0, 0.75]),
            {"bob": 0.05},
            {"bob": 3.0 * noise_m},
            DT,
        )
    )
    a = builder.AddSystem(ConstantValueSource(AbstractValue.Make(_assessment())))
    arm = builder.AddSystem(ConstantVectorSource(np.concatenate([Q, np.zeros(7)])))
    path = builder.AddSystem(ConstantVectorSource(np.array(Q_PRIME)))
    builder.Connect(a.get_output_port(), monitor.GetInputPort("assessment"))
    builder.Connect(arm.get_output_port(), monitor.GetInputPort("arm_state"))
    builder.Connect(path.get_output_port(), monitor.GetInputPort("path_velocity"))
    log = builder.AddSystem(VectorLogSink(5, DT))
    builder.Connect(monitor.GetOutputPort("ssm_numbers"), log.get_input_port())
    return Simulator(builder.Build())


def us_per_cycle(noise_ms: tuple[float, ...], cycles: int, repeat: int) -> list[float]:
    """Process CPU µs per cycle for each tracker noise of `noise_ms`: runs of `cycles` cycles
    interleaved `repeat` times (other jobs share these cores), each on a simulator built and
    initialised beforehand (only the stepping is timed); the best run of each."""
    best = [float("inf")] * len(noise_ms)
    for _ in range(max(1, repeat)):
        for i, noise in enumerate(noise_ms):
            sim = simulator(noise)
            sim.Initialize()
            cpu = measure(functools.partial(sim.AdvanceTo, cycles * DT)).cpu_s
            best[i] = min(best[i], 1e6 * cpu / cycles)
    return best


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    plain, mean = us_per_cycle((0.0, 0.048), args.cycles, args.repeat)
    print(f"separation monitor, no noise (window 1): {plain:.1f} µs per cycle")
    print(f"separation monitor, 4.8 cm noise (window 4): {mean:.1f} µs per cycle")
    print(f"ratio averaging / none: {mean / plain:.3f}")


if __name__ == "__main__":
    main()
