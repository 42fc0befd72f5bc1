"""The `attn-drake` command line: simulate, diagram, scenarios, costmaps, plan, bench, mocap."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

# pydrake and the project load inside `main`, so a Ctrl-C while they load is one message too.


def _add_scenario_args(parser: argparse.ArgumentParser) -> None:
    from attn_drake.sims.scenario import DEFAULT_SCENARIO

    parser.add_argument(
        "scenario",
        nargs="?",
        default=DEFAULT_SCENARIO,
        help=f"scenario name (see `attn-drake scenarios`) or YAML path; default {DEFAULT_SCENARIO}",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="override a scenario field, e.g. --set duration=5 (repeatable)",
    )


def _positive(text: str) -> float:
    """A finite positive number (argparse type): `--duration inf` or text is an error."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (value > 0.0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite positive number, got {text!r}")
    return value


def _non_negative(text: str) -> float:
    """A finite number >= 0 (argparse type), e.g. `plan --at 0`."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (value >= 0.0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def _add_runner_args(parser: argparse.ArgumentParser, what: str) -> None:
    """--jobs / --scheduler of the Dask trial runner (`attn_drake.sims.runner`)."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--jobs",
        type=int,
        default=None,
        help=f"{what} in parallel: a local Dask cluster of J workers (default: one per core; "
        "1: in this process)",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="run on an existing Dask cluster, e.g. tcp://host:8786 (workers need attn-drake "
        "and the output folder)",
    )


# `mocap preview` options: (flag, MocapDriver field, type, help); the driver's defaults apply.
MOCAP_OPTIONS = (
    ("--map", "joint_map", str, "joint map: auto, kth, cmu, asf, plugingait or a .yaml map"),
    ("--person", "person", str, "CSV column prefix or C3D subject of a file of several people"),
    ("--role", "role", str, "giver, taker or passerby (default passerby)"),
    ("--units", "units", str, "m, cm, mm, in, cmu (default auto)"),
    ("--up", "up", str, "the file's up axis (default z for CSV and C3D, y for BVH)"),
    ("--fps", "fps", float, "frames per second, overriding the file's"),
    ("--start", "start_s", float, "clip start (recording s)"),
    ("--end", "end_s", float, "clip end (recording s)"),
    ("--placement", "placement", str, "recording or root (docs/mocap.md)"),
    ("--yaw", "yaw", float, "placement yaw (rad)"),
)


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="attn-drake",
        description="Attentional human-robot interactive manipulation in Drake (Broquere 2014).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="run a scenario (live in Meshcat unless --no-meshcat)")
    _add_scenario_args(sim)
    sim.add_argument(
        "--duration",
        type=_positive,
        help="simulated seconds (default: the scenario's, at most 3600; this may exceed it)",
    )
    sim.add_argument("--out", type=Path, help="output folder (default out/<scenario>/)")
    sim.add_argument("--no-meshcat", action="store_true", help="no live browser view")
    sim.add_argument(
        "--realtime", type=_positive, default=None, help="target real-time rate (e.g. 1)"
    )
    sim.add_argument(
        "--keep-open",
        action="store_true",
        help="after the run, keep serving Meshcat with the replay loaded until Ctrl-C",
    )

    dia = sub.add_parser("diagram", help="draw the scenario's diagram (SVG)")
    _add_scenario_args(dia)
    dia.add_argument("--out", type=Path, help="output file (default out/<scenario>/diagram.svg)")
    dia.add_argument(
        "--view",
        choices=["paper", "full"],
        default="paper",
        help="paper: the Figure-5 architecture, loggers/probes/views folded (default); "
        "full: every system and port",
    )

    sub.add_parser("scenarios", help="list the shipped scenarios")

    cost = sub.add_parser("costmaps", help="prebuild or plot the costmap grids")
    cost.add_argument("action", choices=["build", "plot"])
    cost.add_argument("--out", type=Path, default=Path("out/costmaps"), help="PNG folder")

    plan = sub.add_parser(
        "plan", help="plan one request from a scenario's state at time T and show it"
    )
    _add_scenario_args(plan)
    plan.add_argument(
        "--goal",
        default="grasp",
        choices=["grasp", "handover", "place"],
        help="grasp a free object, hand over to/from an offered hand, place the held object",
    )
    plan.add_argument(
        "--at",
        type=_non_negative,
        default=None,
        metavar="T",
        help="simulate to T s first and plan from the state there (default: the first time "
        "the goal is possible, e.g. a hand held out for a handover)",
    )
    plan.add_argument("--no-meshcat", action="store_true", help="print the plan only")
    plan.add_argument(
        "--no-wait", action="store_true", help="exit after showing the plan (no Ctrl-C wait)"
    )

    batch = sub.add_parser("batch", help="seeded runs of a scenario, Tables 3 and 4 as means ± std")
    _add_scenario_args(batch)
    batch.add_argument("--trials", type=int, default=20, help="runs (default 20, the paper's)")
    batch.add_argument("--seed", type=int, default=0, help="seed of the first run")
    _add_runner_args(batch, "runs")
    batch.add_argument("--out", type=Path, help="output folder (default out/<scenario>/batch/)")

    from attn_drake.episodes import EPISODE_DURATION_S

    camp = sub.add_parser("campaign", help="seeded random episodes, the safety table by class")
    camp.add_argument("--episodes", type=int, default=10, help="episodes (default 10)")
    camp.add_argument(
        "--first",
        type=int,
        default=0,
        help="first episode to run (default 0): split a campaign over sessions or machines",
    )
    camp.add_argument("--seed", type=int, default=0, help="campaign seed (default 0)")
    camp.add_argument("--jobs", type=int, default=1, help="episodes in parallel processes")
    camp.add_argument("--scheduler", metavar="ADDR", help="run on an existing Dask cluster")
    camp.add_argument("--out", type=Path, default=Path("out/campaign"), help="output folder")
    camp.add_argument(
        "--tracker",
        choices=["drawn", "ideal"],
        default="drawn",
        help="drawn: the trackers' noise and latency as drawn (default); ideal: the same "
        "episodes with neither (what a noisy, late tracker's S_p costs)",
    )
    camp.add_argument(
        "--duration",
        type=_positive,
        default=EPISODE_DURATION_S,
        help="simulated seconds per episode (default %(default)s)",
    )
    camp.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="override a field of every episode's scenario, e.g. --set planner.replan=true",
    )

    exp = sub.add_parser(
        "experiment", help="the paper's evaluation with simulated participants, the ablation"
    )
    exp.add_argument(
        "which",
        choices=["paper", "ablation"],
        help="paper: Tables 2-4 and Figure "
        "6 beside the paper; ablation: the conditions and the claim's verdict",
    )
    exp.add_argument("--participants", type=int, default=5, help="participants (default 5)")
    exp.add_argument("--trials", type=int, default=4, help="trials per participant (default 4)")
    exp.add_argument("--seed", type=int, default=0, help="experiment seed (default 0)")
    exp.add_argument("--conditions", help="ablation: comma-separated (default: all)")
    exp.add_argument(
        "--duration",
        type=_positive,
        default=200.0,
        help="simulated seconds per trial at most (default 200)",
    )
    _add_runner_args(exp, "trials")
    exp.add_argument(
        "--tables-only",
        action="store_true",
        help="run nothing: the tables of the trials finished so far",
    )
    exp.add_argument("--out", type=Path, default=Path("out/experiment"), help="output folder")

    mocap = sub.add_parser("mocap", help="look at a motion-capture recording (docs/mocap.md)")
    mocap_sub = mocap.add_subparsers(dest="mocap_command", required=True)
    prev = mocap_sub.add_parser(
        "preview",
        help="the skeleton over time (Meshcat HTML replay) and its trajectory beside the table "
        "(PNG), with the frames where the offer model fires",
    )
    prev.add_argument("file", type=Path, help="a .bvh, .c3d or joint-position .csv recording")
    for flag, field_name, kind, text in MOCAP_OPTIONS:
        prev.add_argument(flag, dest=field_name, type=kind, help=text)
    prev.add_argument("--xyz", type=float, nargs=3, metavar=("X", "Y", "Z"), help="placement")
    prev.add_argument("--out", type=Path, help="output folder (default out/mocap/<file stem>/)")

    bench = sub.add_parser("bench", help="benchmarks")
    bench.add_argument(
        "what",
        choices=["loop", "planning", "trrt"],
        help="loop: the closed loop's ratios; planning: the planners on the workcell; "
        "trrt: T-RRT against RRT-Connect on a 7-D toy problem",
    )
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="arguments of the benchmark")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run a command; returns its exit status (2: a user mistake, one message on stderr)."""
    try:
        if _load_modules():
            raise KeyboardInterrupt
        return _main(argv)
    except KeyboardInterrupt:
        print("attn-drake: interrupted", file=sys.stderr)
        return 130


def _load_modules() -> bool:
    """Import pydrake and the project with Ctrl-C held back (a KeyboardInterrupt inside a
    C++ module's initialisation surfaces as an ImportError); True if Ctrl-C was pressed."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        import attn_drake.sims.scenario_geometry  # noqa: F401  (pydrake: the scenario types no longer import it)

        return False
    pressed = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pressed.append(signum))
    try:
        import attn_drake.sims.scenario_geometry  # noqa: F401  (pydrake and the scenario)
    finally:
        signal.signal(signal.SIGINT, previous)
    return bool(pressed)


def _main(argv: list[str] | None) -> int:
    from attn_drake.sims.config_io import RunFailed, ScenarioError

    try:
        args = make_parser().parse_args(argv)
    except SystemExit as exit_:  # argparse printed its usage line and message
        return exit_.code if isinstance(exit_.code, int) else 2
    try:
        return _dispatch(args)
    except ScenarioError as error:
        print(f"attn-drake: error: {error}", file=sys.stderr)
        return 2
    except RunFailed as error:
        print(f"attn-drake: error: {error}", file=sys.stderr)
        return 1


def _output_folder(option: str, out: Path) -> Path:
    """Create `out` (a folder) or raise a ScenarioError naming `option` and the path as given."""
    from attn_drake.sims.config_io import ScenarioError

    if out.exists() and not out.is_dir():
        raise ScenarioError(f"{option} {out}: is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        why = error.strerror or error
        raise ScenarioError(f"{option} {out}: cannot create the folder ({why})") from None
    return out


def _output_file(option: str, out: Path) -> Path:
    """Check that file `out` can be written (its folder created); ScenarioError if not."""
    from attn_drake.sims.config_io import ScenarioError

    if out.is_dir():
        raise ScenarioError(f"{option} {out}: is a folder; give a file such as diagram.svg")
    _output_folder(option, out.parent)
    return out


def _mocap_preview(args) -> int:
    """`mocap preview`: the driver of the options validated (a mistake names the option, exit
    2), then `attn_drake.sims.mocap_preview.preview`."""
    import dataclasses

    from attn_drake.mocap_driver import MocapDriver
    from attn_drake.sims.config_io import ScenarioError

    kind = {".bvh": "bvh", ".c3d": "c3d"}.get(args.file.suffix.lower(), "csv")
    fields = {f: getattr(args, f) for _, f, _, _ in MOCAP_OPTIONS if getattr(args, f) is not None}
    if args.xyz is not None:
        fields["xyz"] = list(args.xyz)
    driver = dataclasses.replace(MocapDriver(), **{kind: str(args.file)}, **fields)
    options = {f: flag for flag, f, _, _ in MOCAP_OPTIONS} | {kind: "FILE", "xyz": "--xyz"}
    try:
        driver.validate()
    except ValueError as error:
        field_name, _, message = str(error).removeprefix("MocapDriver.").partition(": ")
        option = options.get(field_name, field_name)
        raise ScenarioError(f"mocap preview {option}: {message}") from None
    from attn_drake.sims.mocap_preview import preview

    out = _output_folder("--out", args.out or Path("out") / "mocap" / args.file.stem)
    result = preview(driver, out)
    spans = ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in result["offer_spans"]) or "never"
    print(f"{result['html']}\n{result['png']}")
    print(f"offer model fires ({result['hand']} hand): {spans}")
    return 0


def _dispatch(args) -> int:
    from attn_drake.sims.scenario import list_scenarios, load_scenario

    if args.command == "scenarios":
        for name, description in list_scenarios():
            print(f"{name:24s} {description}")
        return 0
    if args.command == "costmaps":
        from attn_drake.sims import costmaps_cli

        if args.action == "build":
            costmaps_cli.build_costmaps()  # prints one line per grid
        else:
            for path in costmaps_cli.plot_costmaps(args.out):
                print(path)
        return 0
    if args.command == "bench":
        from attn_drake.sims.bench import loop, planning, trrt

        return {"loop": loop, "planning": planning, "trrt": trrt}[args.what].main(args.rest)

    if args.command == "experiment":
        from attn_drake.sims import experiment

        _output_folder("--out", args.out)
        common = dict(participants=args.participants, per=args.trials, seed=args.seed,
                      jobs=args.jobs, scheduler=args.scheduler, out_dir=args.out,
                      duration=args.duration, run=not args.tables_only)  # fmt: skip
        if args.which == "paper":
            experiment.run_paper(**common)
            print((args.out / "paper" / "report.md").read_text(), end="")
        else:
            names = args.conditions.split(",") if args.conditions else list(experiment.CONDITIONS)
            experiment.run_ablation(conditions=names, **common)
            print((args.out / "ablation" / "ablation.md").read_text(), end="")
        return 0
    if args.command == "campaign":
        from attn_drake.sims.campaign import run_campaign

        _output_folder("--out", args.out)
        run_campaign(
            args.episodes, args.seed, args.jobs, args.out, args.duration,
            scheduler=args.scheduler, tracker=args.tracker, first=args.first,
            overrides=tuple(args.overrides),
        )  # fmt: skip
        print((args.out / "campaign.md").read_text(), end="")
        return 0

    if args.command == "mocap":
        return _mocap_preview(args)

    name, scenario = load_scenario(args.scenario, args.overrides)
    if args.command == "batch":
        from attn_drake.sims.batch import run_batch

        out = args.out or Path("out") / name / "batch"
        _output_folder("--out", out)
        run_batch(
            args.scenario, args.overrides, args.trials, args.seed, args.jobs, out, args.scheduler
        )
        print((out / "batch.md").read_text(), end="")
        return 0
    if args.command == "diagram":
        from attn_drake.sims.run import write_diagram

        out = _output_file("--out", args.out or Path("out") / name / "diagram.svg")
        print(write_diagram(scenario, out, args.view))
        return 0
    if args.command == "plan":
        from attn_drake.sims.plan_once import plan_once

        return plan_once(
            scenario,
            name,
            args.goal,
            not args.no_meshcat,
            Path("out"),
            at=args.at,
            wait=not args.no_wait,
        )
    from attn_drake.sims.run import simulate

    if args.duration is not None:
        scenario.duration = args.duration
    out = _output_folder("--out", args.out or Path("out") / name)
    summary = simulate(
        scenario,
        name,
        out_dir=out,
        live_meshcat=not args.no_meshcat,
        realtime=args.realtime,
        keep_open=args.keep_open,
    )
    if summary.get("interrupted"):
        return 130
    return 0 if summary.get("success", True) else 1


if __name__ == "__main__":
    sys.exit(main())
