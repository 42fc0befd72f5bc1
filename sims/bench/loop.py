"""`attn-drake bench loop`: the closed loop's speed, every figure and ratio from one process.

    attn-drake bench loop [SCENARIO] [--start S] [--duration S] [--repeat N] [--json FILE]
        [--set PATH=VALUE ...]

On the same simulated window of one scenario (default: `handover_demo` from 0.5 s for 10 s),
interleaved `--repeat` times (each figure the best of its runs: other jobs share these cores):

- ``station``: the workcell alone (the scenario's station holding its initial configuration);
- ``diagram``: the whole diagram headless (`build_diagram(scenario)`, no Meshcat);
- ``meshcat``: the whole diagram with Meshcat (visualizer, HUD, plan and costmap views; no
  browser connected, so the HUD, drawn only while watched, stays idle);
- ``fixed1``: the whole diagram headless with every behaviour's clock at fixed period 1
  (`behaviors.fixed_period_all = 1`: every perceptual schema runs every cycle).

The diagrams run under the scenario's `simulator_config` (`make_simulator`), unpaced
(`target_realtime_rate` 0: a bench measures how fast the loop can go). Real-time factors are
simulated seconds per wall second (``real_time_factor``) and per CPU
second of this process (``real_time_factor_cpu``). The attentional part's CPU (the seven
behaviours, the executive and the spatial reasoning: the process CPU time spent inside those
systems' Python callbacks, update and output methods, outermost call only) is measured in the
``diagram`` and ``fixed1`` runs: ``attention.us_per_cycle`` (attentional clocks) and
``attention.us_per_cycle_fixed1``; their ratio is ``ratio.attention_cpu_attentional_over_fixed1``.
Drake's own per-system cost outside the callbacks (event dispatch, state copies) is not in it.
``--json FILE`` writes every figure under flat dotted keys (`KEYS` at least).

``--per-system`` adds one more headless run (not timed for the ratios: the wrappers cost
CPU of their own) that charges the process CPU of every Python callback of the project's
systems (`attn_drake.systems`) to its class, exclusive of the callbacks it reaches through
Eval (the spatial reasoning an executive's Eval runs is the spatial reasoning's):
``system.<Class>.us_per_cycle`` and ``.calls_per_cycle``, and ``system.outside.us_per_cycle``,
what the run spent outside them (the plant, SceneGraph, Drake's dispatch and copies).
"""

from __future__ import annotations

import argparse
import copy
import functools
import inspect
import json
import math
import os
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from attn_drake.diagrams.build import LOG_PREFIX, build_diagram, make_simulator
from attn_drake.sims.bench.station import real_time_factor as station_real_time_factor
from attn_drake.sims.bench.timing import measure
from attn_drake.sims.scenario import DEFAULT_SCENARIO, load_scenario
from attn_drake.systems.attention import AttentionalBehavior, Executive
from attn_drake.systems.spatial_reasoning import SpatialReasoning

KEYS = (
    "ratio.diagram_over_station",
    "ratio.meshcat_over_headless",
    "ratio.attention_cpu_attentional_over_fixed1",
    "attention.us_per_cycle",
    "diagram.real_time_factor",
    "station.real_time_factor",
)
# Issue #14's targets: (key, bound, "min" = at least / "max" = at most).
TARGETS = (
    ("ratio.diagram_over_station", 0.4, "min"),
    ("ratio.meshcat_over_headless", 0.8, "min"),
    ("ratio.attention_cpu_attentional_over_fixed1", 0.4, "max"),
    ("attention.us_per_cycle", 100.0, "max"),
)
ATTENTION_SYSTEMS = (AttentionalBehavior, Executive, SpatialReasoning)


class _Patched:
    """While entered, every private method (`_name`, not dunder) of `classes` is replaced by
    `self._wrap(class name, method)`: the systems built meanwhile declare those timed bound
    methods as their callbacks and keep them after the classes are restored."""

    classes: tuple[type, ...] = ()

    def __enter__(self):
        self._patched = []
        for cls in self.classes:
            for name, fn in list(vars(cls).items()):
                if inspect.isfunction(fn) and name.startswith("_") and not name.startswith("__"):
                    self._patched.append((cls, name, fn))
                    setattr(cls, name, self._wrap(cls.__name__, fn))
        return self

    def __exit__(self, *exc) -> None:
        for cls, name, fn in reversed(self._patched):
            setattr(cls, name, fn)
        self._patched.clear()


class _AttentionClock(_Patched):
    """Process CPU time inside the attentional systems' Python methods (outermost call only:
    an executive's Eval that runs a spatial-reasoning output is counted once)."""

    classes = ATTENTION_SYSTEMS

    def __init__(self):
        self.cpu_s, self._depth = 0.0, 0

    def _wrap(self, key: str, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            if self._depth:
                return fn(*args, **kwargs)
            self._depth += 1
            start = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                self.cpu_s += time.process_time() - start
                self._depth -= 1

        return timed


class _SystemClock(_Patched):
    """Process CPU per system class inside its Python methods, exclusive of nested ones
    (module docstring), over every system class of `attn_drake.systems`."""

    def __init__(self):
        self.classes = tuple(_project_systems())
        self.cpu_s: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._stack: list[list] = []  # [class name, CPU of the nested calls]

    def reset(self) -> None:
        self.cpu_s.clear()
        self.calls.clear()

    def _wrap(self, key: str, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            frame = [key, 0.0]
            self._stack.append(frame)
            start = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent = time.process_time() - start
                self._stack.pop()
                self.cpu_s[key] = self.cpu_s.get(key, 0.0) + spent - frame[1]
                self.calls[key] = self.calls.get(key, 0) + 1
                if self._stack:
                    self._stack[-1][1] += spent

        return timed


def _project_systems() -> list[type]:
    """Every LeafSystem class defined in the `attn_drake.systems` package."""
    import importlib
    import pkgutil

    from pydrake.systems.framework import LeafSystem

    import attn_drake.systems as package

    found = []
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        module = importlib.import_module(info.name)
        for obj in vars(module).values():
            if (
                inspect.isclass(obj)
                and issubclass(obj, LeafSystem)
                and obj.__module__ == module.__name__
            ):
                found.append(obj)
    return found


def per_system(scenario, start: float, duration: float) -> dict[str, float]:
    """``system.*`` of the module docstring: one headless run of the window."""
    with _SystemClock() as clock:
        diagram = build_diagram(scenario)
    simulator = make_simulator(diagram, scenario, realtime=0.0)
    simulator.Initialize()
    simulator.AdvanceTo(start)
    clock.reset()
    timed = measure(lambda: simulator.AdvanceTo(start + duration))
    cycles = duration / scenario.time_step
    out = {}
    for key, cpu in sorted(clock.cpu_s.items(), key=lambda item: -item[1]):
        out[f"system.{key}.us_per_cycle"] = 1e6 * cpu / cycles
        out[f"system.{key}.calls_per_cycle"] = clock.calls[key] / cycles
    out["system.outside.us_per_cycle"] = 1e6 * (timed.cpu_s - sum(clock.cpu_s.values())) / cycles
    out["system.total.us_per_cycle"] = 1e6 * timed.cpu_s / cycles
    return out


def _fixed1(scenario):
    """The scenario with every behaviour's clock at fixed period 1."""
    scenario = copy.deepcopy(scenario)
    scenario.behaviors.fixed_period = {}
    scenario.behaviors.fixed_period_all = 1
    return scenario


def _activation_rate(diagram, context, start: float) -> float:
    """Mean `activated` over the behaviours' logs at t >= start (NaN without behaviours)."""
    rates = []
    for system in diagram.GetSystems():
        if system.get_name().startswith(LOG_PREFIX + "behavior."):
            log = system.FindLog(context)
            rates.append(log.data()[1, log.sample_times() >= start - 1e-9])
    return float(np.mean(np.concatenate(rates))) if rates else math.nan


class _Loop:
    """One diagram, simulated over the window once per `run` (a fresh context each time)."""

    def __init__(self, scenario, start: float, duration: float, meshcat=None, clock=None):
        self.start, self.duration, self.meshcat, self.clock = start, duration, meshcat, clock
        self.scenario, self.diagram = scenario, build_diagram(scenario, meshcat=meshcat)
        self.runs: list[dict] = []

    def run(self) -> dict:
        simulator = make_simulator(self.diagram, self.scenario, realtime=0.0)
        simulator.Initialize()
        simulator.AdvanceTo(self.start)
        if self.clock is not None:
            self.clock.cpu_s = 0.0
        timed = measure(lambda: simulator.AdvanceTo(self.start + self.duration))
        if self.meshcat is not None:
            self.meshcat.Flush()  # its websocket thread's share is not in the window
        row = {
            "real_time_factor": self.duration / timed.wall_s,
            "real_time_factor_cpu": self.duration / timed.cpu_s,
        }
        if self.clock is not None:
            cycles = self.duration / self.diagram_time_step
            row["attention_us_per_cycle"] = 1e6 * self.clock.cpu_s / cycles
            row["activation_rate"] = _activation_rate(
                self.diagram, simulator.get_context(), self.start
            )
        self.runs.append(row)
        return row

    diagram_time_step = 0.01

    def best(self, key: str) -> float:
        values = [r[key] for r in self.runs]
        return (min if key.startswith("attention") else max)(values)


def bench_loop(
    scenario_name: str = DEFAULT_SCENARIO,
    start: float = 0.5,
    duration: float = 10.0,
    repeat: int = 2,
    overrides: list[str] | None = None,
) -> dict[str, float | str | bool]:
    """Every figure of the module docstring, as flat dotted keys."""
    name, scenario = load_scenario(scenario_name, overrides or [])
    meshcat = Meshcat()
    out: dict[str, float | str | bool] = {
        "window.scenario": name,
        "window.start_s": start,
        "window.duration_s": duration,
        "window.repeat": repeat,
        "machine.load_average": os.getloadavg()[0],
        "machine.cores": os.cpu_count() or 0,
    }
    with _AttentionClock() as clock:
        loops = {
            "diagram": _Loop(scenario, start, duration, clock=clock),
            "meshcat": _Loop(scenario, start, duration, meshcat=meshcat),
            "fixed1": _Loop(_fixed1(scenario), start, duration, clock=clock),
        }
        for loop in loops.values():
            loop.diagram_time_step = scenario.time_step
        station = []
        for _ in range(max(1, repeat)):  # interleaved: the machine's load falls on all alike
            station.append(station_real_time_factor(scenario.station, duration, None, 4))
            for loop in loops.values():
                loop.run()
    rtf, us = max(s[0] for s in station), min(s[1] for s in station)
    out["station.real_time_factor"] = rtf
    out["station.us_per_step"] = us
    out["station.real_time_factor_cpu"] = scenario.station.plant_config.time_step / (1e-6 * us)
    for label, loop in loops.items():
        for key in ("real_time_factor", "real_time_factor_cpu"):
            out[f"{label}.{key}"] = loop.best(key)
        walls = [r["real_time_factor"] for r in loop.runs]
        out[f"{label}.spread"] = max(walls) / min(walls)
    for label, suffix in (("diagram", ""), ("fixed1", "_fixed1")):
        out[f"attention.us_per_cycle{suffix}"] = loops[label].best("attention_us_per_cycle")
        out[f"attention.activation_rate{suffix}"] = loops[label].best("activation_rate")
    out["ratio.diagram_over_station"] = out["diagram.real_time_factor"] / rtf
    out["ratio.diagram_over_station_cpu"] = (
        out["diagram.real_time_factor_cpu"] / out["station.real_time_factor_cpu"]
    )
    out["ratio.meshcat_over_headless"] = (
        out["meshcat.real_time_factor"] / out["diagram.real_time_factor"]
    )
    out["ratio.meshcat_over_headless_cpu"] = (
        out["meshcat.real_time_factor_cpu"] / out["diagram.real_time_factor_cpu"]
    )
    out["ratio.attention_cpu_attentional_over_fixed1"] = (
        out["attention.us_per_cycle"] / out["attention.us_per_cycle_fixed1"]
    )
    out["ratio.fixed1_over_diagram"] = (
        out["fixed1.real_time_factor"] / out["diagram.real_time_factor"]
    )
    for key, bound, kind in TARGETS:
        value = out[key]
        out[f"target.{key}"] = bool(value >= bound if kind == "min" else value <= bound)
    return out


def report(out: dict) -> str:
    """The figures and ratios as text."""
    lines = [
        f"{out['window.scenario']}: {out['window.duration_s']:.1f} s simulated from "
        f"{out['window.start_s']:.1f} s, best of {out['window.repeat']} interleaved runs "
        f"(load average {out['machine.load_average']:.1f} on {out['machine.cores']} cores)",
        "  real-time factor              wall      CPU   spread",
    ]
    for label, text in (
        ("station", "station alone"),
        ("diagram", "diagram headless"),
        ("meshcat", "diagram with Meshcat"),
        ("fixed1", "diagram at fixed period 1"),
    ):
        spread = out.get(f"{label}.spread")
        lines.append(
            f"  {text:26s} {out[f'{label}.real_time_factor']:7.2f}  "
            f"{out[f'{label}.real_time_factor_cpu']:7.2f}"
            + (f"   {spread:5.2f}" if spread is not None else "")
        )
    lines.append(f"  station: {out['station.us_per_step']:.0f} us CPU per plant step")
    lines.append(
        "  attentional part (behaviours + executive + spatial reasoning), CPU per cycle: "
        f"{out['attention.us_per_cycle']:.1f} us attentional (activations "
        f"{out['attention.activation_rate']:.3f}), {out['attention.us_per_cycle_fixed1']:.1f} us "
        f"at fixed period 1 (activations {out['attention.activation_rate_fixed1']:.3f})"
    )
    lines.append("  ratios (target):")
    bounds = {key: (bound, kind) for key, bound, kind in TARGETS}
    for key in (
        "ratio.diagram_over_station",
        "ratio.diagram_over_station_cpu",
        "ratio.meshcat_over_headless",
        "ratio.meshcat_over_headless_cpu",
        "ratio.attention_cpu_attentional_over_fixed1",
        "ratio.fixed1_over_diagram",
        "attention.us_per_cycle",
    ):
        target = ""
        if key in bounds:
            bound, kind = bounds[key]
            met = "met" if out[f"target.{key}"] else "NOT met"
            target = f"  ({'>=' if kind == 'min' else '<='} {bound:g}: {met})"
        lines.append(f"    {key:44s} {out[key]:8.3f}{target}")
    if "system.total.us_per_cycle" in out:
        lines.append(
            f"  CPU per cycle by system (one more run, exclusive of nested callbacks; "
            f"total {out['system.total.us_per_cycle']:.0f} us):"
        )
        for key, value in out.items():
            if key.startswith("system.") and key.endswith(".us_per_cycle"):
                name = key.removeprefix("system.").removesuffix(".us_per_cycle")
                if name != "total":
                    calls = out.get(f"system.{name}.calls_per_cycle")
                    per = f"  ({calls:.1f} calls)" if calls is not None else ""
                    lines.append(f"    {name:28s} {value:8.1f} us{per}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="attn-drake bench loop", description=__doc__.split("\n")[0]
    )
    parser.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO)
    parser.add_argument("--start", type=float, default=0.5, help="window start, s (untimed)")
    parser.add_argument("--duration", type=float, default=10.0, help="window, simulated s")
    parser.add_argument("--repeat", type=int, default=2, help="interleaved runs per figure")
    parser.add_argument("--json", type=Path, help="write the figures (flat dotted keys)")
    parser.add_argument(
        "--per-system", action="store_true", help="one more run: CPU per system class"
    )
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE"
    )
    args = parser.parse_args(argv)
    out = bench_loop(args.scenario, args.start, args.duration, args.repeat, args.overrides)
    if args.per_system:
        _, scenario = load_scenario(args.scenario, args.overrides)
        out.update(per_system(scenario, args.start, args.duration))
    print(report(out))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
