"""Benchmark: cost of one trajectory evaluation and of the TimeScaling system per 10 ms cycle.

    python -m attn_drake.sims.bench.time_scaling [--cycles N]

Trajectory: µs per call at one time of `value` + `derivative` (what a cycle used to need),
`state` (both in one product), and the vectorised `sample` of one time, which is how `value`
and `derivative` were computed before (the baseline of the ratios).

System: µs per simulated 10 ms cycle of a Simulator running TimeScaling alone on a planned
trajectory with α switching between 1, 0.3, 0 and −1, then with loggers reading both outputs
every cycle (as the diagram's plant and loggers do), each minus the same diagram built around a
no-op system with the same ports and events (Drake's own cost of one Python event and two state
output ports): the figure is what TimeScaling's Python costs. Times are process CPU time: other
jobs share this machine's two cores, and CPU time is far less disturbed by them than wall time.
"""

import argparse

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import VectorLogSink

from attn_drake import lwr
from attn_drake.planning.timing import time_parametrize
from attn_drake.sims.bench.timing import best_of, measure
from attn_drake.systems.time_scaling import TimeScaling
from attn_drake.tasks import PLANNING, READY, PlanResult

DT = 0.01
PATH = np.array(
    [np.zeros(7), np.full(7, 0.5), [1.0, 0.0, 0.3, 0.2, 0.1, 0.0, 0.0], np.full(7, -0.4)]
)


class _NoOp(LeafSystem):
    """TimeScaling's ports and events with nothing computed: the framework's floor."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractInputPort(
            "plan", AbstractValue.Make(PlanResult(request_id=-1, status=PLANNING))
        )
        self.DeclareVectorInputPort("alpha", 1)
        self.DeclareVectorInputPort("arm_state", 14)
        desired = self.DeclareDiscreteState(14)
        progress = self.DeclareDiscreteState(4)
        self.DeclareAbstractState(AbstractValue.Make(None))
        self.DeclarePeriodicUnrestrictedUpdateEvent(DT, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", desired)
        self.DeclareStateOutputPort("progress", progress)

    def _update(self, context, state) -> None:
        pass


def _per_call_us(fn, times: list[float]) -> float:
    def block() -> None:
        for t in times:
            fn(t)

    return 1e6 * best_of(block, 9).cpu_s / len(times)


def bench_eval(traj, n: int = 4000) -> dict[str, float]:
    times = np.random.default_rng(0).uniform(0.0, traj.duration, n).tolist()
    return {
        "sample([t], 0) + sample([t], 1)  (before)": _per_call_us(
            lambda t: (traj.sample([t], 0)[0], traj.sample([t], 1)[0]), times
        ),
        "value(t) + derivative(t, 1)": _per_call_us(
            lambda t: (traj.value(t), traj.derivative(t, 1)), times
        ),
        "state(t, speed)": _per_call_us(lambda t: traj.state(t, 0.7), times),
    }


def _cycle_us(system, traj, cycles: int, log: bool) -> float:
    """CPU µs per cycle of `cycles` cycles, α cycling through 1, 0.3, 0, −1 every 0.5 s."""
    builder = DiagramBuilder()
    builder.AddSystem(system)
    if log:
        for name in ("desired_state", "progress"):
            port = system.GetOutputPort(name)
            sink = builder.AddSystem(VectorLogSink(port.size(), DT))
            builder.Connect(port, sink.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    context = system.GetMyMutableContextFromRoot(root)
    system.GetInputPort("plan").FixValue(context, PlanResult(1, READY, trajectory=traj))
    system.GetInputPort("arm_state").FixValue(context, np.zeros(14))
    alpha = system.GetInputPort("alpha").FixValue(context, [1.0])
    simulator.Initialize()
    elapsed, t = 0.0, 0.0
    for k in range(cycles // 50):
        alpha.GetMutableData().set_value([(1.0, 0.3, 0.0, -1.0)[k % 4]])
        t += 50 * DT
        elapsed += measure(lambda t=t: simulator.AdvanceTo(t)).cpu_s
    return 1e6 * elapsed / (50 * (cycles // 50))


def bench_system(traj, cycles: int, repeats: int = 5) -> dict[str, tuple[float, float]]:
    """(TimeScaling, no-op floor) µs per cycle, each the best of `repeats` interleaved runs."""
    rows = {}
    for log in (False, True):
        runs = [
            (
                _cycle_us(TimeScaling(initial_q=np.zeros(7)), traj, cycles, log),
                _cycle_us(_NoOp(), traj, cycles, log),
            )
            for _ in range(repeats)
        ]
        label = "update + both outputs read" if log else "update only"
        rows[label] = (min(r[0] for r in runs), min(r[1] for r in runs))
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=4000)
    args = parser.parse_args(argv)
    traj = time_parametrize(PATH, lwr.PLAN_VELOCITY, lwr.PLAN_ACCELERATION, j_max=lwr.PLAN_JERK)
    print(f"trajectory: {len(traj.breaks) - 1} segments, {traj.duration:.2f} s, 7 joints")
    evals = bench_eval(traj)
    base = next(iter(evals.values()))
    for label, us in evals.items():
        print(f"  {us:7.2f} µs  ×{base / us:5.1f}  {label}")
    print(f"TimeScaling per 10 ms cycle ({args.cycles} cycles; floor = no-op system, same ports):")
    for label, (total, floor) in bench_system(traj, args.cycles).items():
        print(f"  {total - floor:7.2f} µs  (total {total:6.2f}, floor {floor:6.2f})  {label}")


if __name__ == "__main__":
    main()
