"""Benchmark: real-time factor of a scenario's whole diagram, headless and with Meshcat.

    python -m attn_drake.sims.bench.diagram [SCENARIO] [--duration S] [--repeat N] [--profile]
        [--live-view]

Prints sim seconds per wall second (and per CPU second of this process, less sensitive to
other load on the machine) for the same simulated window headless and with a
MeshcatVisualizer (recording off), their ratio; with `--repeat` the best of N runs and the
spread (worst / best); with `--profile` the Python time per 10 ms cycle spent in each
system's update (cProfile cumulative time of `_update` methods). With `--live-view` it
compares instead the two ways `attn-drake simulate` runs, both recording the replay:
`--no-meshcat` (poses recorded only) and the live view (poses also sent to the browser):
the CPU cost of one visualizer publish each way, then the real-time factors of both modes
switched every 0.5 s simulated within the same runs, without a browser and with one
connected (a websocket client in another process that reads and drops what Meshcat sends,
standing for a browser on its own cores). The diagrams run under the scenario's
`simulator_config` (`make_simulator`), unpaced (`target_realtime_rate` 0).
"""

import argparse
import cProfile
import pstats
import subprocess
import sys
import time

from pydrake.geometry import Meshcat

from attn_drake.diagrams.build import build_diagram, make_simulator
from attn_drake.sims.run import start_recording
from attn_drake.sims.scenario import DEFAULT_SCENARIO, load_scenario


def real_time_factor(
    scenario, duration: float, meshcat=None, warmup: float = 0.5
) -> tuple[float, float]:
    """Simulated seconds per wall second and per CPU second of this process."""
    simulator = make_simulator(build_diagram(scenario, meshcat=meshcat), scenario, realtime=0.0)
    simulator.AdvanceTo(warmup)
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(warmup + duration)
    return duration / (time.perf_counter() - wall), duration / (time.process_time() - cpu)


# A websocket client that reads and drops everything (stdlib only: it starts in ~50 ms).
_DRAIN = """
import base64, os, socket, sys
from urllib.parse import urlparse
u = urlparse(sys.argv[1])
s = socket.create_connection((u.hostname, u.port))
key = base64.b64encode(os.urandom(16)).decode()
s.sendall((f"GET / HTTP/1.1\\r\\nHost: {u.netloc}\\r\\nUpgrade: websocket\\r\\n"
           f"Connection: Upgrade\\r\\nSec-WebSocket-Key: {key}\\r\\n"
           "Sec-WebSocket-Version: 13\\r\\n\\r\\n").encode())
while s.recv(1 << 16):
    pass
"""


def _connect_client(meshcat: Meshcat, timeout_s: float = 10.0) -> subprocess.Popen:
    """Start the draining websocket client and wait until Meshcat counts it."""
    before = meshcat.GetNumActiveConnections()
    client = subprocess.Popen([sys.executable, "-c", _DRAIN, meshcat.ws_url()])
    deadline = time.monotonic() + timeout_s
    while meshcat.GetNumActiveConnections() <= before:
        if time.monotonic() > deadline or client.poll() is not None:
            client.kill()
            raise RuntimeError("the websocket client did not connect to Meshcat")
        time.sleep(0.02)
    return client


def live_view_cost(
    scenario,
    duration: float,
    repeat: int = 2,
    meshcat=None,
    client: bool = False,
    window: float = 0.5,
) -> dict:
    """Real-time factors of `simulate`'s diagram recording without (`--no-meshcat`) and with
    the live view, and the live view's cost 1 - live / headless (wall and CPU time).

    One diagram in this process runs `duration` simulated seconds 2 x `repeat` times, switching
    the live view on and off every `window` simulated seconds, in opposite phase on alternate
    runs: both modes then cover the same simulated stretches, and the machine's load, which
    varies second by second here, falls on both alike. With `client`, a connected client
    watches throughout (so the HUD, drawn only while watched, redraws in both modes)."""
    meshcat = meshcat or Meshcat()
    diagram = build_diagram(scenario, meshcat=meshcat)
    simulator = make_simulator(diagram, scenario, realtime=0.0)
    visualizer = diagram.GetSubsystemByName("visualizer")
    spent = {False: [0.0, 0.0], True: [0.0, 0.0]}  # mode -> [wall, CPU] seconds
    viewer = _connect_client(meshcat) if client else None
    try:
        for run in range(2 * max(1, repeat)):
            visualizer.DeleteRecording()
            simulator.reset_context(diagram.CreateDefaultContext())
            simulator.Initialize()
            for k in range(int(round(duration / window))):
                live = (k + run) % 2 == 1
                start_recording(visualizer, live)  # a new recording: timing only
                wall, cpu = time.perf_counter(), time.process_time()
                simulator.AdvanceTo((k + 1) * window)
                meshcat.Flush()  # the websocket thread's share counts too
                spent[live][0] += time.perf_counter() - wall
                spent[live][1] += time.process_time() - cpu
    finally:
        if viewer is not None:
            viewer.kill()
            viewer.wait()
    simulated = max(1, repeat) * duration  # per mode
    result = {}
    for label, k in (("wall", 0), ("cpu", 1)):
        headless, live = simulated / spent[False][k], simulated / spent[True][k]
        result[label] = {"headless": headless, "live": live, "cost": 1.0 - live / headless}
    return result


def publish_cost(scenario, meshcat: Meshcat, publishes: int = 300) -> dict[bool, float]:
    """CPU µs of one visualizer publish while recording, without (False) and with (True) the
    live view, in the scenario's initial scene; less noisy than whole-run rates on a busy
    machine. The live view's cost per simulated second is the difference times 1/period."""
    meshcat.Delete()
    diagram = build_diagram(scenario, meshcat=meshcat)
    visualizer = diagram.GetSubsystemByName("visualizer")
    context = diagram.CreateDefaultContext()
    visualizer_context = visualizer.GetMyContextFromRoot(context)
    cost = {}
    for live in (False, True, False, True):  # the second pass of each counts
        visualizer.DeleteRecording()
        start_recording(visualizer, live)
        cpu = time.process_time()
        for i in range(publishes):
            context.SetTime(i * scenario.visualization.publish_period)
            visualizer.ForcedPublish(visualizer_context)
        meshcat.Flush()  # the websocket thread's share counts too
        cost[live] = 1e6 * (time.process_time() - cpu) / publishes
    visualizer.DeleteRecording()
    return cost


def profile_updates(scenario, duration: float) -> list[tuple[str, float]]:
    """(function, µs per cycle) of the update and output methods of our systems."""
    simulator = make_simulator(build_diagram(scenario), scenario, realtime=0.0)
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
    parser.add_argument(
        "--live-view", action="store_true", help="cost of simulate's live view (see above)"
    )
    args = parser.parse_args(argv)
    name, scenario = load_scenario(args.scenario)
    meshcat = Meshcat()
    if args.live_view:
        publish = publish_cost(scenario, meshcat)
        added_ms = 1e-3 * (publish[True] - publish[False]) / scenario.visualization.publish_period
        print(
            f"{name}: one visualizer publish {publish[False]:.0f} µs CPU recording only, "
            f"{publish[True]:.0f} µs with the live view: +{added_ms:.1f} ms per simulated s"
        )
        print(
            f"{name}: {2 * max(1, args.repeat)} x {args.duration:.1f} s simulated, recording the "
            f"replay, the live view switched every 0.5 s"
        )
        for client in (False, True):
            cost = live_view_cost(scenario, args.duration, args.repeat, meshcat, client)
            watched = "watched  " if client else "unwatched"
            for label, r in cost.items():
                print(
                    f"  {watched} real-time factor ({label:4s}) --no-meshcat "
                    f"{r['headless']:6.2f}   live view {r['live']:6.2f}   "
                    f"cost {100 * r['cost']:5.1f} %"
                )
        return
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
