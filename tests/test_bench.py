"""The benchmark package: the shared timing helper and `attn-drake bench loop`'s figures
(their presence and consistency, never their values: speed is measured by benchmarks only)."""

import json
import math
from pathlib import Path

import pytest

from attn_drake.sims.bench.timing import Best, Timing, best_of, measure, us_per_call


def test_measure_returns_the_value_and_non_negative_times():
    t = measure(lambda: 41 + 1)
    assert t.value == 42 and t.wall_s >= 0.0 and t.cpu_s >= 0.0


def test_best_of_takes_each_minimum_and_keeps_every_run():
    calls = []
    best = best_of(lambda: calls.append(1) or len(calls), repeat=3, warmup=2)
    assert len(calls) == 5 and len(best.runs) == 3
    assert best.value == 5
    assert best.wall_s == min(r.wall_s for r in best.runs)
    assert best.cpu_s == min(r.cpu_s for r in best.runs)
    assert best.spread >= 1.0


def test_spread_and_us_per_call():
    best = Best(1.0, 1.0, (Timing(1.0, 1.0), Timing(1.5, 1.2)))
    assert best.spread == 1.5
    assert Best(0.0, 0.0).spread == 1.0
    calls = []
    assert us_per_call(lambda: calls.append(1), calls=10, repeat=2) >= 0.0
    assert len(calls) == 20


def test_cli_has_bench_loop():
    from attn_drake.sims.cli import make_parser

    args = make_parser().parse_args(["bench", "loop", "--duration", "1", "--json", "x.json"])
    assert args.what == "loop" and args.rest == ["--duration", "1", "--json", "x.json"]


def test_every_bench_is_one_module_of_the_bench_package_reached_from_the_cli(capsys):
    import attn_drake.sims.bench as pkg
    from attn_drake.sims.cli import main, make_parser

    for what in ("loop", "planning", "trrt"):
        assert make_parser().parse_args(["bench", what]).what == what
    names = {p.stem for p in Path(pkg.__file__).parent.glob("*.py")}
    assert {"loop", "planning", "trrt", "timing"} <= names
    assert not list(Path(pkg.__file__).parent.parent.glob("bench_*.py"))  # none left outside
    with pytest.raises(SystemExit) as exit_:
        main(["bench", "trrt", "--help"])
    assert exit_.value.code == 0 and "attn-drake bench trrt" in capsys.readouterr().out


@pytest.mark.slow
def test_bench_loop_writes_every_key(tmp_path):
    from attn_drake.sims.bench import loop

    out = tmp_path / "loop.json"
    assert loop.main(["pick_place", "--duration", "0.1", "--repeat", "1", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    for key in loop.KEYS:
        assert math.isfinite(figures[key]) and figures[key] > 0.0, key
    assert figures["ratio.diagram_over_station"] == pytest.approx(
        figures["diagram.real_time_factor"] / figures["station.real_time_factor"]
    )
    assert figures["attention.activation_rate_fixed1"] == 1.0
    assert figures["attention.activation_rate"] < 1.0


@pytest.mark.slow
def test_bench_loop_charges_the_cpu_to_each_system_class():
    """`--per-system`: every Python system class of the diagram's cycle has its exclusive CPU
    per cycle, and they add up with what ran outside them to the run's CPU (one run of 0.2 s
    of too_close: both a person and the arm). The separation monitor runs every cycle (its
    update and outputs), each of the seven behaviours at least once per cycle; a class patched only
    while the diagram was built is left unpatched."""
    from attn_drake.sims.bench import loop
    from attn_drake.sims.scenario import load_scenario
    from attn_drake.systems.ssm import SeparationMonitor

    before = vars(SeparationMonitor)["_calc_numbers"]
    _, scenario = load_scenario("too_close")
    out = loop.per_system(scenario, 0.1, 0.2)
    assert vars(SeparationMonitor)["_calc_numbers"] is before
    names = {k.split(".")[1] for k in out if k.endswith(".calls_per_cycle")}
    assert {"SeparationMonitor", "SpatialReasoning", "AttentionalBehavior", "Executive",
            "ContactProbe", "TimeScaling"} <= names  # fmt: skip
    assert out["system.AttentionalBehavior.calls_per_cycle"] >= 7.0
    assert out["system.SeparationMonitor.calls_per_cycle"] >= 2.0
    parts = sum(v for k, v in out.items() if k.endswith(".us_per_cycle") and "total" not in k)
    assert parts == pytest.approx(out["system.total.us_per_cycle"])
    assert all(
        v >= 0.0 for k, v in out.items() if k.endswith(".us_per_cycle") and "outside" not in k
    )


def test_the_ssm_bench_compares_a_stateless_monitor_with_an_averaging_one():
    """No noise: window 1 and no state (the monitor before the averaging); 4.8 cm: window 4
    and the history. Both run and log a finite separation, 0.4 m (the fixed input)."""
    from attn_drake.sims.bench import ssm

    for noise, window, groups in ((0.0, 1, 0), (0.048, 4, 1)):
        sim = ssm.simulator(noise)
        diagram = sim.get_system()
        monitor = next(s for s in diagram.GetSystems() if type(s).__name__ == "SeparationMonitor")
        assert monitor._windows == {"bob": window}
        assert monitor.num_discrete_state_groups() == groups
        sim.AdvanceTo(0.05)
        log = next(s for s in diagram.GetSystems() if type(s).__name__ == "VectorLogSink")
        data = log.FindLog(sim.get_context()).data()
        assert data[1, -1] == pytest.approx(0.4)
    assert all(us > 0.0 for us in ssm.us_per_cycle((0.0, 0.048), cycles=5, repeat=1))


def test_framework_floor_adds_each_kind_by_hand():
    from attn_drake.sims.bench.framework import floor_us

    costs = {"unrestricted_0": 2.0, "unrestricted_1": 5.0, "unrestricted_3": 11.0,
             "discrete": 3.0, "output": 4.0, "log_sink": 1.0}  # fmt: skip
    counts = {"abstract_systems": 2, "abstract_states": 3, "discrete": 1, "output": 2,
              "log_sinks": 5}  # fmt: skip
    # 100 + 2 x 2 + 3 x (11 - 5) / 2 + 1 x 3 + 2 x 4 + 5 x 1 = 129 µs
    assert floor_us(costs, counts, 100.0) == 129.0


def test_framework_counts_the_pick_place_diagram_by_hand():
    from attn_drake.sims.bench.framework import diagram_counts
    from attn_drake.sims.scenario import load_scenario

    # pick_place (nobody there): with abstract state the Holder, the spatial reasoning, the 7
    # behaviours, the executive, the planner and the time scaling (one state each); discrete
    # only the gripper command; stateless the tool position, the separation monitor (no
    # person: no history), the arm-motion and object probes; log sinks ssm, arm_state,
    # time_scaling, 7 behaviours, executive, arm_motion, objects
    _, scenario = load_scenario("pick_place")
    assert diagram_counts(scenario) == {
        "abstract_systems": 12, "abstract_states": 12, "discrete": 1, "output": 4,
        "log_sinks": 13,
    }  # fmt: skip
