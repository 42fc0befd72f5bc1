"""Benchmark: real-time factor of a scenario's whole diagram, headless and with Meshcat.

    python -m attn_drake.sims.bench_diagram [SCENARIO] [--duration S] [--repeat N] [--profile]

Prints sim seconds per wall second (and per CPU second of this process, less sensitive to
other load on the machine) for the same simulated window headless and with a
MeshcatVisualizer (recording off), their ratio; with `--repeat` the best of N runs and the
spread (worst / best); with `--profile` the Python time per 10 ms cycle spent in each
system's update (cProfile cumulative time of `_update` methods).
"""

import argparse
import cProfile
import pstats
import time

from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.scenario import DEFAULT_SCENARIO, load_scenario


def real_time_factor(
    scenario, duration: float, meshcat=None, warmup: float = 0.5
) -> tuple[float, float]:
    """Simulated seconds per wall second and per CPU second of this process."""
    simulator = Simulator(build_diagram(scenario, meshcat=meshcat))
    simulator.AdvanceTo(warmup)
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(warmup + duration)
    return duration / (time.perf_counter() - wall), duration / (time.process_time() - cpu)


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
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args(argv)
    name, scenario = load_scenario(args.scenario)
    meshcat = Meshcat()
    runs = [
        (
            real_time_factor(scenario, args.duration),
            real_time_factor(scenario, args.duration, meshcat),
        )
        for _ in range(max(1, args.repeat))
    ]
    print(f"{name}: {args.duration:.1f} s simulated after 0.5 s, best of {len(runs)}")
    for label, k in (("wall", 0), ("CPU", 1)):
        headless = [r[0][k] for r in runs]
        meshcat_rtf = [r[1][k] for r in runs]
        best, best_m = max(headless), max(meshcat_rtf)
        line = f"  real-time factor ({label:4s}) headless {best:6.2f}   with Meshcat {best_m:6.2f}"
        line += f"   headless / Meshcat {best / best_m:5.2f}"
        if len(runs) > 1:
            line += f"   (spread {best / min(headless):.2f}, {best_m / min(meshcat_rtf):.2f})"
        print(line)
    if args.profile:
        print("  Python time per 10 ms cycle (profiled, so inflated):")
        for function, micros in profile_updates(scenario, args.duration)[:25]:
            print(f"    {micros:9.1f} µs  {function}")


if __name__ == "__main__":
    main()
