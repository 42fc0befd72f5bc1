"""Benchmark: the seven behaviours + the executive per 10 ms cycle, pure core and in a diagram.

Scripted input (no physics): a human walks from 5 m to 1.5 m of the robot in 10 s, then offers
a hand; a tape box lies 0.35 m from the tool. Pure core: `behaviors.step` x7 +
`Executive.step` per cycle, with the attentional clocks and, as a baseline in the same process,
with `FixedPeriod(1)` clocks (every schema runs every cycle). Diagram: the same eight systems
as LeafSystems fed by a constant assessment (human at 2 m offering), stepped by a Simulator.
Prints the mean CPU time (process time: robust to other processes on the cores) per cycle,
best of several runs, the activation counts and the ratios.

    python -m attn_drake.sims.bench.attention [--cycles 2000] [--repeats 5]
"""

from __future__ import annotations

import argparse

from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

from attn_drake.assessment import Assessment, HandAssessment, HumanAssessment, ObjectAssessment
from attn_drake.behaviors import BEHAVIORS, make_behavior, step
from attn_drake.clock import AttentionalClock, FixedPeriod
from attn_drake.executive import Executive as ExecutiveCore
from attn_drake.executive import ExecutiveState
from attn_drake.params import AttentionParams
from attn_drake.sims.bench.timing import measure
from attn_drake.systems.attention import AttentionalBehavior, Executive

HOME = (0.0, 0.3, 0.0, -1.2, 0.0, 0.8, 0.0)
PROGRESS = (0.0, 0.0, 0.0, 0.0)


def scene(k: int) -> Assessment:
    """Cycle k of the script."""
    t = k * 0.01
    d = max(1.5, 5.0 - 0.35 * t)
    hand = HandAssessment(
        "right", c_dist_rt=d - 0.8, c_reach_ht=0.3 if d < 3 else 0.9, offering=t > 10.0
    )
    human = HumanAssessment(
        "bob", tracked=True, c_dist_rp=d, c_dist_hr=d - 0.6, c_visib_hr=0.2, hands=(hand,)
    )
    box = ObjectAssessment("tape_box", d_go=0.35, c_reach_ro=0.2)
    return Assessment(time=t, humans=(human,), objects=(box,), d_gt=0.5, c_reach_rt=0.2)


def run_core(params, clock, scenes) -> tuple[float, int]:
    behaviors = [make_behavior(n, params) for n in BEHAVIORS]
    statuses = {b.name: b.initial_status() for b in behaviors}
    executive, state = ExecutiveCore(params, HOME), ExecutiveState()
    activations = 0

    def run() -> None:
        nonlocal state, activations
        for k, a in enumerate(scenes):
            for b in behaviors:
                s = step(b, clock, statuses[b.name], a)
                statuses[b.name] = s
                activations += s.activated
            state, _ = executive.step(state, statuses, a, None, PROGRESS, k * 0.01)

    return measure(run).cpu_s / len(scenes), activations


def run_diagram(params, clock, a, cycles) -> float:
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(a)))
    progress = builder.AddSystem(ConstantVectorSource(list(PROGRESS)))
    executive = builder.AddNamedSystem("executive", Executive(params, BEHAVIORS, HOME))
    builder.Connect(source.get_output_port(0), executive.GetInputPort("assessment"))
    builder.Connect(progress.get_output_port(0), executive.GetInputPort("progress"))
    for name in BEHAVIORS:
        system = builder.AddNamedSystem(
            name, AttentionalBehavior(make_behavior(name, params), clock)
        )
        builder.Connect(source.get_output_port(0), system.GetInputPort("assessment"))
        builder.Connect(system.GetOutputPort("status"), executive.GetInputPort(f"status_{name}"))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    return measure(lambda: simulator.AdvanceTo(cycles * 0.01 - 0.005)).cpu_s / cycles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    params = AttentionParams()
    scenes = [scene(k) for k in range(args.cycles)]
    run_core(params, AttentionalClock(), scenes[:200])  # warm up

    def best(clock):  # best of `repeats`: other processes share this machine's cores
        runs = [run_core(params, clock, scenes) for _ in range(args.repeats)]
        return min(r[0] for r in runs), runs[0][1]

    attn, attn_act = best(AttentionalClock())
    every, every_act = best(FixedPeriod(1))
    total = len(BEHAVIORS) * args.cycles
    print(f"pure core, {args.cycles} cycles, 7 behaviours + executive:")
    print(f"  attentional clocks : {attn * 1e6:7.1f} us/cycle, activations {attn_act / total:.3f}")
    print(
        f"  FixedPeriod(1)     : {every * 1e6:7.1f} us/cycle, activations {every_act / total:.3f}"
    )
    print(f"  ratio attentional / every-cycle: {attn / every:.2f}")
    a = scenes[-1]
    d_attn = min(run_diagram(params, AttentionalClock(), a, args.cycles) for _ in range(3))
    d_every = min(run_diagram(params, FixedPeriod(1), a, args.cycles) for _ in range(3))
    print("Drake diagram (8 LeafSystems + 2 sources, Simulator.AdvanceTo):")
    print(f"  attentional clocks : {d_attn * 1e6:7.1f} us/cycle")
    print(f"  FixedPeriod(1)     : {d_every * 1e6:7.1f} us/cycle")
    print(f"  ratio diagram / pure core (attentional): {d_attn / attn:.1f}")


if __name__ == "__main__":
    main()
