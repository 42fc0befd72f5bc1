"""Benchmark: real-time factor of a scenario's whole diagram, headless and with Meshcat.

    python -m attn_drake.sims.bench_diagram [SCENARIO] [--duration S] [--profile]

Prints sim seconds per wall second for the same simulated window headless and with a
MeshcatVisualizer (recording off), their ratio, and with `--profile` the Python time per
10 ms cycle spent in each system's update (cProfile cumulative time of `_update` methods).
"""

import argparse
import cProfile
import pstats
import time

from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.scenario import DEFAULT_SCENARIO, load_scenario


def real_time_factor(scenario, duration: float, meshcat=None, warmup: float = 0.5) -> float:
    simulator = Simulator(build_diagram(scenario, meshcat=meshcat))
    simulator.AdvanceTo(warmup)
    start = time.perf_counter()
    simulator.AdvanceTo(warmup + duration)
    return duration / (time.perf_counter() - start)


def profile_updates(scenario, duration: float) -> list[tuple[str, float]]:
    """(function, µs per cycle) of the update and output methods of our systems."""
    simulator = Simulator(build_diagram(scenario))
    simulator.AdvanceTo(0.5)
    profiler = cProfile.Profile()
    profiler.enable()
    simulator.AdvanceTo(0.5 + duration)
    profiler.disable()
    cycles = duration / scenario.time_step
    rows = []
    for (path, _, name), (_, _, _, cumulative, _) in pstats.Stats(profiler).stats.items():
        if "/systems/" in path and name.startswith("_") and not name.startswith("__"):
            rows.append((f"{path.rsplit('/', 1)[-1]}:{name}", 1e6 * cumulative / cycles))
    return sorted(rows, key=lambda r: -r[1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args(argv)
    name, scenario = load_scenario(args.scenario)
    headless = real_time_factor(scenario, args.duration)
    with_meshcat = real_time_factor(scenario, args.duration, meshcat=Meshcat())
    print(f"{name}: {args.duration:.1f} s simulated after 0.5 s")
    print(f"  real-time factor headless     {headless:7.2f}")
    print(f"  real-time factor with Meshcat {with_meshcat:7.2f}")
    print(f"  headless / Meshcat            {headless / with_meshcat:7.2f}")
    if args.profile:
        print("  Python time per 10 ms cycle (profiled, so inflated):")
        for function, micros in profile_updates(scenario, args.duration)[:25]:
            print(f"    {micros:9.1f} µs  {function}")


if __name__ == "__main__":
    main()
