"""Scenarios from files: `sims/scenarios/NAME.yaml` or a path, plus `--set` overrides.

The scenario's types are `attn_drake.diagrams.scenario` (`Scenario`); this module finds,
loads, overrides and validates one and reports a user's mistakes as `ScenarioError` with
the file and line.
"""

import sys
from pathlib import Path

from attn_drake.diagrams.scenario import FieldError, Scenario
from attn_drake.sims.config_io import (
    ScenarioError,
    apply_override,
    check_finite,
    load_with_source,
    override_path,
    validate_tree,
)

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
DEFAULT_SCENARIO = "handover_demo"


def scenario_path(name_or_path: str) -> tuple[str, Path]:
    """Resolve a shipped scenario's name or a path (any suffix, as given) to (name, path)."""
    shipped = SCENARIO_DIR / f"{name_or_path}.yaml"
    if "/" not in name_or_path and not Path(name_or_path).suffix and shipped.is_file():
        return name_or_path, shipped
    path = Path(name_or_path)
    return path.stem, path


def load_scenario(name_or_path: str, overrides: list[str] = (), warn=None) -> tuple[str, Scenario]:
    """Load, override and validate a scenario; user mistakes raise ScenarioError.

    Relative `csv:` paths in the file resolve against the file's folder (in a `--set`,
    against the current folder). Validation (`check_scenario`) blames an error on the
    override that caused it, else on the file and line. Warnings (e.g. an object that will
    drop onto the table) go to `warn` (default: stderr).
    """
    name, path = scenario_path(name_or_path)
    if not path.exists() and "/" not in name_or_path and not path.suffix:
        known = ", ".join(n for n, _ in list_scenarios())
        raise ScenarioError(
            f"{name_or_path}: no such scenario file or shipped scenario "
            f"(shipped scenarios: {known})"
        )
    scenario, source = load_with_source(Scenario, path)
    _resolve_paths(scenario, source.folder.resolve())
    file_error, culprit = _first_error(scenario), None
    for assignment in overrides:
        scenario = apply_override(scenario, assignment)
        source.overrides.append((override_path(assignment), assignment))
        if file_error is None and culprit is None and _first_error(scenario) is not None:
            culprit = assignment
    error = _first_error(scenario) if overrides else file_error
    if error is not None:
        raise source.error(error, culprit)
    from attn_drake.sims.scenario_geometry import check_files_and_geometry

    try:
        warnings = check_files_and_geometry(scenario)
    except FieldError as error:
        raise source.error(error) from None
    for path_, message in warnings:
        (warn or _warn)(f"attn-drake: warning: {source.where(path_)}: {path_}: {message}")
    return name, scenario


def _first_error(scenario: Scenario) -> FieldError | None:
    """The first finiteness, range or reference error of `scenario`, or None."""
    try:
        check_finite(scenario)
        validate_tree(scenario)
    except FieldError as error:
        return error
    return None


def _resolve_paths(scenario: Scenario, folder: Path) -> None:
    """Relative file paths of a scenario file name files beside it: a mocap driver's `csv`,
    `bvh`, `c3d` and a `.yaml` `joint_map` (the named maps auto | kth | cmu | ... are not paths)."""
    for human in scenario.humans:
        driver = human.driver
        for name in ("csv", "bvh", "c3d", "joint_map"):
            value = getattr(driver, name, "")
            if name == "joint_map" and not str(value).endswith((".yaml", ".yml")):
                continue
            if value and not Path(value).is_absolute():
                setattr(driver, name, str(folder / value))


def _warn(message: str) -> None:
    print(message, file=sys.stderr)


def list_scenarios() -> list[tuple[str, str]]:
    """(name, one-line description) of every shipped scenario."""
    rows = []
    for path in sorted(SCENARIO_DIR.glob("*.yaml")):
        description = ""
        for line in path.read_text().splitlines():
            if line.startswith("description:"):
                description = line.split(":", 1)[1].strip().strip("\"'")
                break
        rows.append((path.stem, description))
    return rows
