"""Run a scenario: simulate the diagram, record Meshcat, write the replay, signals and summary."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.diagram_view import diagram_dot, render
from attn_drake.sims.outcome import collect_signals, criteria_met, evaluate
from attn_drake.sims.report import write_report
from attn_drake.sims.scenario import Scenario

CHUNK_S = 0.1  # simulated seconds between progress updates


def write_diagram(scenario: Scenario, out: Path, view: str = "paper") -> Path:
    """Draw the scenario's diagram as built by `simulate` (with Meshcat, so the views and an
    interactive human exist): `view` "paper" (Figure 5, folded) or "full". SVG through
    Graphviz's `dot`, else the .dot source; returns the path written."""
    return _write_graph(build_diagram(scenario, meshcat=Meshcat()), Path(out), view)


def _write_graph(diagram, out: Path, view: str = "paper") -> Path:
    return render(diagram_dot(diagram, view), Path(out))


def start_recording(visualizer, live: bool) -> None:
    """Record the poses for `replay.html`; with `live` also send them to the browser now.
    (Meshcat starts a new recording on each call: call it once per run.)"""
    visualizer.StartRecording(set_transforms_while_recording=live)


def simulate(
    scenario: Scenario,
    name: str,
    out_dir: Path,
    live_meshcat: bool = True,
    realtime: float | None = None,
    progress: bool | None = None,
    keep_open: bool = False,
) -> dict:
    """Simulate `scenario` for its duration and write everything into `out_dir`.

    Always records the Meshcat scene (for `replay.html`), even without a live view; with
    `live_meshcat` it prints the address and the live view moves while it runs. With
    `keep_open` it keeps serving the replay afterwards until Ctrl-C.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    meshcat = Meshcat()
    if live_meshcat:
        print(f"attn-drake: Meshcat is live at {meshcat.web_url()}", flush=True)
    diagram = build_diagram(scenario, meshcat=meshcat)
    _write_graph(diagram, out_dir / "diagram.svg")
    visualizer = diagram.GetSubsystemByName("visualizer")

    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime or 0.0)
    simulator.Initialize()
    start_recording(visualizer, live_meshcat)
    context = simulator.get_context()

    if progress is None:
        progress = not live_meshcat and sys.stderr.isatty()
    bar = _progress_bar(scenario.duration, progress)
    start = time.perf_counter()
    t, interrupted = 0.0, False
    try:
        while t < scenario.duration - 1e-9:
            t = min(t + CHUNK_S, scenario.duration)
            simulator.AdvanceTo(t)
            bar(t)
            if scenario.stop_when_done and criteria_met(diagram, context, scenario):
                break
    except KeyboardInterrupt:  # keep what was simulated: the outputs are written below
        interrupted = True
        print("\nattn-drake: interrupted; writing what was simulated", file=sys.stderr)
    wall = time.perf_counter() - start
    bar(None)
    sim_time = context.get_time()

    visualizer.StopRecording()
    hud = diagram.GetSubsystemByName("hud")  # draws only while watched: the last text
    hud.draw(hud.GetMyContextFromRoot(context))
    visualizer.PublishRecording()
    (out_dir / "replay.html").write_text(meshcat.StaticHtml())

    signals = collect_signals(diagram, context)
    np.savez_compressed(out_dir / "signals.npz", **signals)
    summary = {
        "scenario": name,
        "description": scenario.description,
        "sim_time_s": round(sim_time, 6),
        "wall_time_s": round(wall, 4),
        "real_time_factor": round(sim_time / wall, 3) if wall > 0 else None,
        "interrupted": interrupted,
    }
    summary.update(evaluate(diagram, context, scenario, signals))
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_report(out_dir, summary, signals)
    print(
        f"attn-drake: {name}: {sim_time:.2f} s simulated in {wall:.2f} s "
        f"(x{summary['real_time_factor']}), success {summary['success']}; wrote {out_dir}/",
        flush=True,
    )
    if keep_open:
        serve_until_interrupted(meshcat)
    return summary


def serve_until_interrupted(meshcat: Meshcat, poll_s: float = 0.2) -> None:
    """Keep the Meshcat server (and the published replay) up until Ctrl-C."""
    print(f"attn-drake: replay served at {meshcat.web_url()}; Ctrl-C to exit", flush=True)
    try:
        while True:
            time.sleep(poll_s)
    except KeyboardInterrupt:
        print("", flush=True)


def _progress_bar(total: float, enabled: bool):
    """A tqdm bar over simulated seconds, or a no-op."""
    if not enabled:
        return lambda t: None
    from tqdm import tqdm

    bar = tqdm(total=round(total, 2), unit="sim s", file=sys.stderr, leave=False, mininterval=0.5)

    def update(t):
        if t is None:
            bar.close()
        else:
            bar.n = round(t, 2)
            bar.refresh()

    return update
