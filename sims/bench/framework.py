"""Drake's own cost per cycle of each kind of LeafSystem the diagram uses, and the floor that
puts under `bench loop`'s diagram / station ratio.

Each kind is timed as `COPIES` do-nothing Python systems (or C++ log sinks) beside one active
system, so that every cycle applies unrestricted updates as the diagram's cycles do; CPU µs
per system per cycle, net of the same diagram without them, the best of `--repeat` runs:
- `unrestricted_<k>`: a periodic unrestricted update over k abstract states (k = 0, 1, 3),
  values that copy as themselves, as `attn_drake.immutable.Immutable` does;
- `discrete`: a periodic discrete update; `output`: a Python vector output read every cycle by
  a VectorLogSink (the probes); `log_sink`: a C++ VectorLogSink on a held vector.
Then the default scenario's diagram is counted by kind (the project's systems by their state,
the log sinks), and the floor these costs put under one cycle, with the station alone's plant
step, is printed beside the whole cycle the 0.4 target allows (station / 0.4): what is left
of it for every Python callback's own work. Inputs read with Eval and the discrete groups
of the systems with abstract state are not in the floor: it is a lower bound.
Usage: `python -m attn_drake.sims.bench.framework [--seconds 10] [--repeat 3]`.
"""

from __future__ import annotations

import argparse

from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink, ZeroOrderHold

from attn_drake.sims.bench.timing import best_of

PERIOD = 0.01
COPIES = 17
TARGET_RATIO = 0.4  # issue 14: diagram headless / station alone


class _Same:
    """A state value that copies as itself (as `Immutable` values do)."""

    def __deepcopy__(self, memo):
        return self


class _Idle(LeafSystem):
    """A do-nothing system of one kind (module docstring); `active` writes its state."""

    def __init__(self, kind: str, states: int = 0, active: bool = False):
        super().__init__()
        self._active = active
        if kind == "unrestricted":
            self._states = [
                self.DeclareAbstractState(AbstractValue.Make(_Same())) for _ in range(states)
            ]
            self.DeclarePeriodicUnrestrictedUpdateEvent(PERIOD, 0.0, self._unrestricted)
        elif kind == "discrete":
            self.DeclareDiscreteState(4)
            self.DeclarePeriodicDiscreteUpdateEvent(PERIOD, 0.0, self._discrete)
        elif kind == "output":
            self.DeclareVectorOutputPort("y", 4, self._output)

    def _unrestricted(self, context, state) -> None:
        if self._active:
            state.get_mutable_abstract_state(self._states[0]).set_value(_Same())

    def _discrete(self, context, discrete_state) -> None:
        pass

    def _output(self, context, output) -> None:
        output.SetFromVector([0.0, 0.0, 0.0, 0.0])


def _cycle_us(kind: str, states: int, copies: int, seconds: float, repeat: int) -> float:
    """CPU µs per cycle of a diagram with one active system and `copies` idle ones."""
    builder = DiagramBuilder()
    builder.AddSystem(_Idle("unrestricted", 1, active=True))
    held = builder.AddSystem(ZeroOrderHold(PERIOD, 4))
    builder.Connect(builder.AddSystem(ConstantVectorSource([1.0] * 4)).get_output_port(),
                    held.get_input_port())  # fmt: skip
    for _ in range(copies):
        if kind == "log_sink":
            sink = builder.AddSystem(VectorLogSink(4, PERIOD))
            builder.Connect(held.get_output_port(), sink.get_input_port())
        elif kind == "output":
            source, sink = (
                builder.AddSystem(_Idle("output")),
                builder.AddSystem(VectorLogSink(4, PERIOD)),
            )
            builder.Connect(source.get_output_port(), sink.get_input_port())
        else:
            builder.AddSystem(_Idle(kind, states))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    end = [0.0]

    def advance() -> None:
        end[0] += seconds
        simulator.AdvanceTo(end[0])

    return 1e6 * best_of(advance, repeat).cpu_s / (seconds / PERIOD)


def kind_costs(seconds: float = 10.0, repeat: int = 3) -> dict[str, float]:
    """CPU µs per system per cycle of each kind (module docstring)."""
    kinds = {"unrestricted_0": ("unrestricted", 0), "unrestricted_1": ("unrestricted", 1),
             "unrestricted_3": ("unrestricted", 3), "discrete": ("discrete", 0),
             "output": ("output", 0), "log_sink": ("log_sink", 0)}  # fmt: skip
    out = {}
    for name, (kind, states) in kinds.items():
        base = _cycle_us(kind, states, 0, seconds, repeat)
        out[name] = (_cycle_us(kind, states, COPIES, seconds, repeat) - base) / COPIES
    return out


def diagram_counts(scenario) -> dict[str, int]:
    """The diagram of `scenario` by kind: the project's systems with abstract state (and
    their abstract states), with discrete state only, with neither, and the log sinks."""
    from attn_drake.diagrams.build import build_diagram

    counts = dict.fromkeys(
        ("abstract_systems", "abstract_states", "discrete", "output", "log_sinks"), 0
    )
    for system in build_diagram(scenario).GetSystems():
        if isinstance(system, VectorLogSink):
            counts["log_sinks"] += 1
        elif type(system).__module__.startswith("attn_drake."):
            if system.num_abstract_states():
                counts["abstract_systems"] += 1
                counts["abstract_states"] += system.num_abstract_states()
            elif system.num_discrete_state_groups():
                counts["discrete"] += 1
            else:
                counts["output"] += 1
    return counts


def floor_us(costs: dict[str, float], counts: dict[str, int], station_us: float) -> float:
    """One cycle's floor: the plant step and Drake's share of every system (module docstring);
    an abstract state costs the slope between the 1- and 3-state unrestricted updates."""
    per_state = (costs["unrestricted_3"] - costs["unrestricted_1"]) / 2.0
    return (
        station_us
        + counts["abstract_systems"] * costs["unrestricted_0"]
        + counts["abstract_states"] * per_state
        + counts["discrete"] * costs["discrete"]
        + counts["output"] * costs["output"]
        + counts["log_sinks"] * costs["log_sink"]
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m attn_drake.sims.bench.framework",
                                     description=__doc__.splitlines()[0])  # fmt: skip
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated s per run")
    parser.add_argument("--repeat", type=int, default=3, help="runs per figure (the best)")
    args = parser.parse_args(argv)
    from attn_drake.sims.bench.station import real_time_factor
    from attn_drake.sims.scenario import DEFAULT_SCENARIO, load_scenario

    costs = kind_costs(args.seconds, args.repeat)
    print(f"Drake's CPU per system per cycle ({COPIES} idle copies beside one active system):")
    for name, us in costs.items():
        print(f"  {name:18s} {us:7.2f} us")
    _, scenario = load_scenario(DEFAULT_SCENARIO)
    counts = diagram_counts(scenario)
    _, station_us = real_time_factor(scenario.station, args.seconds, None)
    floor = floor_us(costs, counts, station_us)
    budget = station_us / TARGET_RATIO
    print(f"{DEFAULT_SCENARIO}'s diagram: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    print(f"  station alone {station_us:.0f} us per cycle; the floor under the diagram's cycle "
          f"{floor:.0f} us (ratio at best {station_us / floor:.2f})")  # fmt: skip
    print(f"  the {TARGET_RATIO} target's whole cycle {budget:.0f} us: {budget - floor:.0f} us "
          f"left for every Python callback's own work and its Evals")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
