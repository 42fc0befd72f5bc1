"""Every user mistake is one message naming the file (or the `--set`) and the field, exit 2,
no traceback, nothing written; every run's outputs are whole (issue 11, one test per row)."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from attn_drake.diagrams.scenario import Scenario
from attn_drake.mocap import DEFAULT_CSV, default_data_dir
from attn_drake.sims.cli import main
from attn_drake.sims.config_io import RunFailed, ScenarioError
from attn_drake.sims.run import simulate
from attn_drake.sims.scenario import SCENARIO_DIR, list_scenarios, load_scenario

BASE = """\
description: a test scenario
duration: 0.5
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
  - {name: cube, model: cube.sdf, xyz: [0.70, 0.30, 0.775]}
humans:
- name: ann
  driver: !ScriptedDriver
    start: [2.5, 0.0, 3.14159]
    actions:
    - {kind: walk, target: [2.0, 0.0, 3.14159]}
"""
MOCAP = """\
duration: 0.5
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: taker
  driver: !MocapDriver {person: taker, csv: CSV, xyz: [0.6, 0.16, 0.0], yaw: 0.0}
"""


def run_cli(args, capsys):
    """(exit code, stderr) of an in-process `attn-drake` run."""
    code = main(args)
    return code, capsys.readouterr().err


def simulate_file(tmp_path, text, capsys, *extra, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    out = tmp_path / "out"
    code, err = run_cli(["simulate", str(path), "--no-meshcat", "--out", str(out), *extra], capsys)
    return code, err, path, out


def assert_user_error(code, err, *words, out=None):
    assert code == 2, err
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    for word in words:
        assert word in err, (word, err)
    if out is not None:
        assert not out.exists() or not any(out.iterdir()), "nothing written"


# --- the table of issue 11, row by row ---------------------------------------------------


@pytest.mark.parametrize(
    "make_csv, words",
    [
        (lambda d: d / "missing.csv", ["no such file"]),
        (lambda d: _write(d / "walk.bvh", "HIERARCHY\nROOT Hips\n{\n"), ["not a KTH handover"]),
        (lambda d: _write(d / "other.csv", "t,x,y\n0,1,2\n0.1,1,2\n"), ["columns missing"]),
        (lambda d: _write(d / "bin.csv", b"\xff\xfe\x00binary"), ["not a text"]),
    ],
)
def test_bad_mocap_csv(tmp_path, capsys, make_csv, words):
    csv = make_csv(tmp_path)
    code, err, path, out = simulate_file(tmp_path, MOCAP.replace("CSV", str(csv)), capsys)
    assert_user_error(code, err, str(path), "humans.0.driver.csv", *words, out=out)


def _write(path: Path, content) -> Path:
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


def test_missing_model_file(tmp_path, capsys):
    code, err, path, out = simulate_file(tmp_path, BASE.replace("cube.sdf", "piano.sdf"), capsys)
    assert_user_error(code, err, f"{path}:6", "station.objects.1.model", "piano.sdf", out=out)


def test_holding_an_unknown_object(tmp_path, capsys):
    text = BASE.replace("- name: ann\n", "- name: ann\n  holding: piano\n")
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, f"{path}:9", "humans.0.holding", "piano", "tape_box", out=out)


def test_script_at_times_out_of_order(tmp_path, capsys):
    text = BASE.replace(
        "    - {kind: walk, target: [2.0, 0.0, 3.14159]}\n",
        "    - {kind: walk, at: 5.0, target: [2.0, 0.0, 3.14159]}\n"
        "    - {kind: look, at: 2.0, toward: robot}\n",
    )
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, str(path), "humans.0.driver.actions.1.at", out=out)


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("[0.60, 0.10, 0.80]", "[0.60, 0.10, .nan]", "station.objects.0.xyz.2"),
        ("[0.60, 0.10, 0.80]", "[.inf, 0.10, 0.80]", "station.objects.0.xyz.0"),
        ("start: [2.5, 0.0", "start: [.nan, 0.0", "humans.0.driver.start.0"),
        ("target: [2.0, 0.0", "target: [2.0, -.inf", "humans.0.driver.actions.0.target.1"),
        ("target: [2.0, 0.0", "target: [2.0, nan", "humans.0.driver.actions.0.target.1"),
    ],
)
def test_nan_and_inf_name_the_field(tmp_path, capsys, old, new, field):
    code, err, path, out = simulate_file(tmp_path, BASE.replace(old, new), capsys)
    assert_user_error(code, err, str(path), field, "finite", out=out)


@pytest.mark.parametrize(
    "old, new, field, line",
    [
        ("duration: 0.5", 'duration: "sixty"', "duration", 2),
        ("target: [2.0, 0.0, 3.14159]}", "target: [2.0, 0.0, 3.14159], speed: fast}", "speed", 12),
        ("name: ann", "name: [ann]", "humans.0.name", 8),
        ("duration: 0.5", "duration: 0.5\nrandom_seed: 1.5", "random_seed", 3),
        ("duration: 0.5", "duration: 0.5\nstop_when_done: maybe", "stop_when_done", 3),
    ],
)
def test_wrong_type_names_the_field(tmp_path, capsys, old, new, field, line):
    code, err, path, out = simulate_file(tmp_path, BASE.replace(old, new), capsys)
    assert_user_error(code, err, f"{path}:{line}", field, "expected", out=out)


@pytest.mark.parametrize(
    "text, words",
    [
        ("", ["empty"]),
        ("   \n# only a comment\n", ["empty"]),
        ("just some words\n", [":1", "mapping"]),
        ("duration: [1\n", [":2:1", "not valid YAML", "1:11"]),
        ("duration: 1\n\tstation: {}\n", [":2:1", "not valid YAML"]),
        ("- 1\n- 2\n", [":1", "mapping"]),
    ],
)
def test_empty_or_non_yaml_file_keeps_line_and_column(tmp_path, capsys, text, words):
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, str(path), *words, out=out)


@pytest.mark.parametrize(
    "assignment, field",
    [
        ("humans.0.height=3", "humans.0.height"),
        ("humans.0.tracking.noise_std=-1", "humans.0.tracking.noise_std"),
        ("duration=.inf", "duration"),
        ("station.objects.0.xyz=[0.6, 0.1, .nan]", "station.objects.0.xyz.2"),
        ("humans.0.holding=piano", "humans.0.holding"),
        ("behaviors.fixed_period_all=99", "behaviors.fixed_period_all"),
        ("humans.0.driver.actions.0.speed=fast", "speed"),
    ],
)
def test_out_of_range_override_blames_the_override(tmp_path, capsys, assignment, field):
    code, err, path, out = simulate_file(tmp_path, BASE, capsys, "--set", assignment)
    assert_user_error(code, err, f"--set {assignment}", field, out=out)
    assert err.index("--set") < err.index(field)


def test_override_of_a_shipped_scenario(capsys):
    code, err = run_cli(["simulate", "hold", "--set", "time_step=-1", "--no-meshcat"], capsys)
    assert_user_error(code, err, "--set time_step=-1", "time_step")


@pytest.mark.parametrize(
    "xyz, words",
    [
        ("[0.60, 0.10, -9934.0]", ["station.objects.0.xyz", "nothing under it"]),
        ("[3.0, 3.0, 0.80]", ["station.objects.0.xyz", "nothing under it"]),
        ("[0.70, 0.30, 0.775]", ["station.objects.0.xyz", "overlaps", "cube"]),
        ("[0.60, 0.10, 0.70]", ["station.objects.0.xyz", "overlaps", "table"]),
        ("[0.0, 0.0, 0.40]", ["station.objects.0.xyz", "overlaps", "pedestal"]),
    ],
)
def test_objects_off_the_table_or_overlapping(tmp_path, capsys, xyz, words):
    code, err, path, out = simulate_file(tmp_path, BASE.replace("[0.60, 0.10, 0.80]", xyz), capsys)
    assert_user_error(code, err, f"{path}:5", *words, out=out)


def test_object_in_the_air_is_a_warning(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(BASE.replace("[0.60, 0.10, 0.80]", "[0.60, 0.10, 1.10]"))
    warnings = []
    _, scenario = load_scenario(str(path), warn=warnings.append)
    assert len(warnings) == 1
    assert "station.objects.0.xyz" in warnings[0] and "0.30 m in the air" in warnings[0]
    assert "table" in warnings[0] and f"{path}:5" in warnings[0]


@pytest.mark.parametrize(
    "start, what",
    [("[0.70, 0.0, 3.14]", "table"), ("[0.0, 0.05, 0.0]", "pedestal"), ("[1.05, 0.5, 0]", "table")],
)
def test_human_starting_inside_the_table_or_the_robot(tmp_path, capsys, start, what):
    text = BASE.replace("start: [2.5, 0.0, 3.14159]", f"start: {start}")
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, f"{path}:10", "humans.0.driver.start", what, out=out)


def test_mocap_human_starting_inside_the_table(tmp_path, capsys):
    text = MOCAP.replace("csv: CSV, ", "").replace("[0.6, 0.16, 0.0]", "[0.0, 0.16, 0.0]")
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, "humans.0.driver.xyz", "table", out=out)


@pytest.mark.parametrize(
    "criteria, words",
    [
        ("{in_hand: {tape_box: nobody/middle}}", ["criteria.in_hand.tape_box", "nobody/middle"]),
        ("{in_hand: {tape_box: ann/middle}}", ["criteria.in_hand.tape_box", "side"]),
        ("{in_hand: {piano: ann/right}}", ["criteria.in_hand.piano", "piano"]),
        ("{in_basket: [cube, piano]}", ["criteria.in_basket.1", "piano"]),
        ("{phases: [PICK, DANCE]}", ["criteria.phases.1", "DANCE"]),
        ("{released: [dance]}", ["criteria.released", "dance"]),
    ],
)
def test_unknown_references_in_criteria(tmp_path, capsys, criteria, words):
    code, err, path, out = simulate_file(tmp_path, BASE + f"criteria: {criteria}\n", capsys)
    assert_user_error(code, err, str(path), *words, out=out)


@pytest.mark.parametrize(
    "text, field, line",
    [
        (BASE + "duration: 2\n", "duration", 13),
        (BASE.replace("name: ann\n", "name: ann\n  height: 1.8\n  height: 1.6\n"), "height", 10),
        (BASE.replace("{name: cube,", "{name: cube, name: box,"), "station.objects.1.name", 6),
    ],
)
def test_duplicate_yaml_keys(tmp_path, capsys, text, field, line):
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, f"{path}:{line}", field, "twice", out=out)


@pytest.mark.parametrize(
    "extra, text, words",
    [
        (["--duration", "inf"], BASE, ["--duration", "finite"]),
        (["--duration", "nan"], BASE, ["--duration", "finite"]),
        (["--duration", "-2"], BASE, ["--duration", "positive"]),
        (["--set", "duration=.inf"], BASE, ["--set duration=.inf", "duration", "finite"]),
        ([], BASE.replace("duration: 0.5", "duration: 1e9"), ["duration", "3600", "--duration"]),
        ([], BASE.replace("duration: 0.5", "duration: .inf"), ["duration", "finite"]),
    ],
)
def test_runs_without_an_end_are_rejected(tmp_path, capsys, extra, text, words):
    code, err, path, out = simulate_file(tmp_path, text, capsys, *extra)
    assert code == 2 and "Traceback" not in err, err
    for word in words:
        assert word in err, (word, err)
    assert not out.exists()


def test_duration_text_is_a_plain_message(tmp_path, capsys):
    code, err, path, out = simulate_file(tmp_path, BASE, capsys, "--duration", "soon")
    assert code == 2 and "Traceback" not in err
    assert "--duration" in err and "'soon'" in err and "_positive" not in err


def test_out_pointing_at_a_file(tmp_path, capsys):
    (tmp_path / "taken").write_text("mine")
    args = ["simulate", "hold", "--no-meshcat", "--out", str(tmp_path / "taken")]
    code, err = run_cli(args, capsys)
    assert_user_error(code, err, f"--out {tmp_path / 'taken'}", "is a file")
    assert (tmp_path / "taken").read_text() == "mine"
    code, err = run_cli([*args[:-1], str(tmp_path / "taken" / "sub")], capsys)
    assert_user_error(code, err, "--out", "taken")
    code, err = run_cli(["diagram", "hold", "--out", str(tmp_path)], capsys)
    assert_user_error(code, err, "--out", "is a folder")


def test_relative_csv_resolves_against_the_scenario_folder(tmp_path, monkeypatch):
    folder = tmp_path / "study"
    (folder / "motion").mkdir(parents=True)
    shutil.copy(default_data_dir() / DEFAULT_CSV, folder / "motion" / "take.csv")
    (folder / "s.yaml").write_text(MOCAP.replace("CSV", "motion/take.csv"))
    monkeypatch.chdir(tmp_path)  # elsewhere: the path is not relative to the current folder
    _, scenario = load_scenario("study/s.yaml")
    assert Path(scenario.humans[0].driver.csv) == folder / "motion" / "take.csv"


def test_paths_are_shown_as_given(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("folder").mkdir()
    code, err = run_cli(["simulate", "folder", "--no-meshcat"], capsys)
    assert_user_error(code, err, "folder: is a folder")
    assert ".yaml" not in err
    Path("notes.txt").write_text("duration: -1\n")
    code, err = run_cli(["simulate", "notes.txt", "--no-meshcat"], capsys)
    assert_user_error(code, err, "notes.txt:1: duration")
    assert "notes.txt.yaml" not in err
    code, err = run_cli(["simulate", "sub/none.yaml", "--no-meshcat"], capsys)
    assert_user_error(code, err, "sub/none.yaml: no such scenario file")
    code, err = run_cli(["simulate", "nonesuch", "--no-meshcat"], capsys)
    assert_user_error(code, err, "nonesuch: no such scenario file", "hold")


def test_unknown_field_suggests_the_right_one(tmp_path, capsys):
    text = BASE.replace("model: tape_box.sdf", "modle: tape_box.sdf")
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, f"{path}:5", "station.objects.0.modle", "'model'", out=out)


@pytest.mark.parametrize(
    "text, line, field, hint",
    [
        (
            BASE.replace("station:\n", "station:\n  plant_config: {time_stp: 0.005}\n"),
            4,
            "station.plant_config.time_stp",
            "'time_step'",
        ),
        (
            BASE + "simulator_config: {target_realtime: 1}\n",
            13,
            "simulator_config.target_realtime",
            "'target_realtime_rate'",
        ),
        (
            BASE + "visualization: {publish_perod: 0.1}\n",
            13,
            "visualization.publish_perod",
            "'publish_period'",
        ),
        (
            BASE + "camera: {target_in_wrld: [0, 0, 1]}\n",
            13,
            "camera.target_in_wrld",
            "'target_in_world'",
        ),
    ],
    ids=["plant_config", "simulator_config", "visualization", "camera"],
)
def test_typo_in_the_drake_config_blocks(tmp_path, capsys, text, line, field, hint):
    """`station.plant_config`, `simulator_config`, `visualization` (Drake's configs) and
    `camera`: a misspelt field is the one-line error with its line and the right name."""
    code, err, path, out = simulate_file(tmp_path, text, capsys)
    assert_user_error(code, err, f"{path}:{line}", field, hint, out=out)


# --- outputs ----------------------------------------------------------------------------


def test_failing_graphviz_writes_the_dot_and_runs(tmp_path, capsys, monkeypatch):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "dot"
    fake.write_text("#!/bin/sh\necho 'dot: cannot load plugin' >&2\nexit 3\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    out = tmp_path / "run"
    code, err = run_cli(
        ["simulate", "hold", "--duration", "0.3", "--no-meshcat", "--out", str(out)], capsys
    )
    assert code == 0, err
    assert "Traceback" not in err and "dot" in err
    assert (out / "diagram.dot").is_file() and not (out / "diagram.svg").exists()
    assert json.loads((out / "summary.json").read_text())["sim_time_s"] == pytest.approx(0.3)


def test_failed_build_replaces_an_earlier_run(tmp_path):
    """A run into a folder used before: the old success never stays beside the new failure;
    files that are not a run's stay."""
    out = tmp_path / "run"
    _, good = load_scenario("hold")
    good.duration = 0.2
    simulate(good, "hold", out, live_meshcat=False, progress=False)
    assert json.loads((out / "summary.json").read_text())["success"] is True
    (out / "notes.txt").write_text("mine")
    broken = Scenario(duration=0.2)
    broken.humans = load_scenario("pick_give")[1].humans
    broken.humans[0].holding = "piano"  # past validation: the build itself fails
    with pytest.raises(RunFailed, match="building the diagram") as info:
        simulate(broken, "broken", out, live_meshcat=False, progress=False)
    assert "error.txt" in str(info.value)
    names = {p.name for p in out.iterdir()}
    assert names == {"error.txt", "notes.txt"}, names
    assert "piano" in (out / "error.txt").read_text()


def _ctrl_c_live() -> None:
    """In the child: SIGINT at its default, as in a terminal (a background job, `nohup` or
    `cmd &`, starts with it ignored, and the child would inherit that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "attn_drake.sims.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_ctrl_c_live,
        **kwargs,
    )


def _wait_for_pydrake(process, timeout_s: float = 60.0) -> None:
    """Until the CLI is importing pydrake (its libraries are mapped): inside `_load_modules`,
    whatever the machine's load (a fixed sleep could fall before the CLI's module runs)."""
    deadline, maps = time.time() + timeout_s, Path(f"/proc/{process.pid}/maps")
    while time.time() < deadline and process.poll() is None:
        if "pydrake" in maps.read_text():
            return
        time.sleep(0.01)


def _wait_for_run(out: Path, timeout_s: float = 60.0) -> None:
    """Until `simulate` has started (its staging folder exists)."""
    deadline = time.time() + timeout_s
    while not list(out.glob(".partial-*")) and time.time() < deadline:
        time.sleep(0.05)


@pytest.mark.slow
@pytest.mark.parametrize("moment", ["loading", "building", "simulating"])
def test_ctrl_c_at_any_moment_writes_what_was_simulated(tmp_path, moment):
    """Interrupted while loading (nothing written), building the diagram or simulating:
    exit 130, no traceback, and then the summary (interrupted), signals, report and replay
    of what was simulated, no staging folder left."""
    out = tmp_path / "run"
    args = ["simulate", "hold", "--duration", "60", "--no-meshcat", "--out", str(out)]
    process = _start(args)
    if moment == "loading":
        _wait_for_pydrake(process)
    else:
        _wait_for_run(out)
        time.sleep(0.0 if moment == "building" else 3.0)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert "Traceback" not in err, err
    # 130, or killed by the SIGINT itself (-2: a shell reports both as 130); seen once in CI
    # for a Ctrl-C while pydrake loads, after "interrupted" was printed
    assert process.returncode in (130, -signal.SIGINT), err
    assert "interrupted" in err, err
    if moment == "loading":
        assert not out.exists()
        return
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["sim_time_s"] < 60
    if moment == "simulating":
        assert summary["sim_time_s"] > 0
    for name in ("signals.npz", "report.md", "replay.html", "diagram.svg"):
        assert (out / name).is_file(), name
    assert not list(out.glob(".partial-*"))


@pytest.mark.slow
def test_three_ctrl_c_abort_with_an_error_file(tmp_path):
    """Ctrl-C three times: abort at once; the folder holds error.txt, no summary."""
    out = tmp_path / "run"
    process = _start(["simulate", "hold", "--duration", "60", "--no-meshcat", "--out", str(out)])
    _wait_for_run(out)
    time.sleep(3.0)
    for _ in range(3):
        process.send_signal(signal.SIGINT)
        time.sleep(0.02)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "Traceback" not in err, err
    if (out / "summary.json").exists():  # the run finished writing between the presses
        assert json.loads((out / "summary.json").read_text())["interrupted"] is True
    else:
        assert "KeyboardInterrupt" in (out / "error.txt").read_text()
    assert not list(out.glob(".partial-*"))


# --- property: mutated shipped scenarios --------------------------------------------------

SHIPPED = [name for name, _ in list_scenarios()]
SCALARS = [".nan", ".inf", "-1e9", "1e12", "-3", "0", "piano", "[1, 2]", "{a: 1}", "null", "''"]
MESSAGE = re.compile(r"^(--set \S+: |\S+?(:\d+){0,2}: )[\w.]+: \S")


def _nodes(node, out):
    out.append(node)
    if isinstance(node, yaml.MappingNode):
        for _key, value in node.value:
            _nodes(value, out)
    elif isinstance(node, yaml.SequenceNode):
        for item in node.value:
            _nodes(item, out)
    return out


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    name=st.sampled_from(SHIPPED),
    pick=st.integers(min_value=0, max_value=10_000),
    value=st.sampled_from(SCALARS),
    drop=st.booleans(),
)
def test_mutated_shipped_scenarios_fail_cleanly_or_load(tmp_path, name, pick, value, drop):
    """Drop a key / list item or replace a value (NaN, huge, negative, wrong type, unknown
    name): loading either succeeds (a valid scenario) or raises one ScenarioError line of
    the form `<file>[:line]: <field.path>: ...`."""
    root = yaml.compose((SCENARIO_DIR / f"{name}.yaml").read_text())
    node = _nodes(root, [])[pick % len(_nodes(root, []))]
    if drop and isinstance(node, yaml.MappingNode | yaml.SequenceNode) and node.value:
        node.value.pop(pick % len(node.value))
    elif isinstance(node, yaml.ScalarNode) and node is not root:
        replacement = yaml.compose(f"x: {value}").value[0][1]
        node.tag, node.value = replacement.tag, replacement.value
        if isinstance(replacement, yaml.CollectionNode):  # swap the node in its parent
            _replace(root, node, replacement)
    path = tmp_path / f"{name}_mutated.yaml"
    path.write_text(yaml.serialize(root))
    try:
        load_scenario(str(path), warn=lambda message: None)
    except ScenarioError as error:
        message = str(error)
        assert "\n" not in message and "Traceback" not in message
        assert MESSAGE.match(message), message


def _replace(parent, old, new) -> None:
    if isinstance(parent, yaml.MappingNode):
        parent.value = [(k, new if v is old else v) for k, v in parent.value]
        for _, v in parent.value:
            _replace(v, old, new)
    elif isinstance(parent, yaml.SequenceNode):
        parent.value = [new if v is old else v for v in parent.value]
        for v in parent.value:
            _replace(v, old, new)
