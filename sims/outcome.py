"""What a run produced: logged signals, phases, safety figures and the scenario's criteria."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from attn_drake.costmaps.assess import PlaceTarget
from attn_drake.diagrams.build import LOG_PREFIX
from attn_drake.metrics import separation
from attn_drake.sims.scenario import Scenario


def collect_signals(diagram, context) -> dict[str, np.ndarray]:
    """Every `log.<name>` logger's samples as `name` (T, n), with their common times `t`."""
    signals: dict[str, np.ndarray] = {}
    for system in diagram.GetSystems():
        if not system.get_name().startswith(LOG_PREFIX):
            continue
        log = system.FindLog(context)
        times, data = log.sample_times(), log.data().T
        if "t" not in signals or len(times) > len(signals["t"]):
            signals["t"] = times
        signals[system.get_name()[len(LOG_PREFIX) :]] = data
    n = len(signals.get("t", ()))
    return {k: v[:n] if k != "t" else v for k, v in signals.items()}


def _subsystem(diagram, name: str):
    return diagram.GetSubsystemByName(name) if diagram.HasSubsystemNamed(name) else None


def object_positions(diagram, context, scenario: Scenario) -> dict[str, np.ndarray]:
    plant = diagram.GetSubsystemByName("plant")
    plant_context = plant.GetMyContextFromRoot(context)
    return {
        o.name: plant.GetBodyByName(o.name).EvalPoseInWorld(plant_context).translation()
        for o in scenario.station.objects
    }


def in_basket(position: np.ndarray, scenario: Scenario) -> bool:
    """Inside the basket, as the spatial reasoning judges "placed" (`PlaceTarget.contains`)."""
    return PlaceTarget(center=list(scenario.station.basket_xyz)).contains(position)


def held_by(diagram, context) -> dict[str, str | None]:
    holder = _subsystem(diagram, "holder")
    if holder is None:
        return {}
    port = holder.GetOutputPort("held_by")
    return dict(port.Eval(holder.GetMyContextFromRoot(context)))


def phases(diagram, context) -> list[dict]:
    executive = _subsystem(diagram, "executive")
    if executive is None:
        return []
    state = executive.GetOutputPort("task").Eval(executive.GetMyContextFromRoot(context))
    return [asdict(phase) for phase in state.phases]


def check_criteria(diagram, context, scenario: Scenario) -> dict[str, bool]:
    """Each criterion of the scenario (except the safety ones), met or not, now."""
    c = scenario.criteria
    results: dict[str, bool] = {}
    if c.in_basket:
        positions = object_positions(diagram, context, scenario)
        for name in c.in_basket:
            results[f"{name} in basket"] = bool(in_basket(positions[name], scenario))
    holders = held_by(diagram, context) if (c.in_gripper or c.in_hand) else {}
    for name in c.in_gripper:
        results[f"{name} in gripper"] = holders.get(name) == "robot"
    for name, hand in c.in_hand.items():
        results[f"{name} in {hand}"] = holders.get(name) == hand
    if c.phases:
        done = [p["task"] for p in phases(diagram, context) if p["success"]]
        results[f"phases {' > '.join(c.phases)}"] = done[: len(c.phases)] == list(c.phases)
    return results


def criteria_met(diagram, context, scenario: Scenario) -> bool:
    """True when the scenario has criteria and all of them hold now."""
    results = check_criteria(diagram, context, scenario)
    return bool(results) and all(results.values())


def evaluate(diagram, context, scenario: Scenario, signals: dict) -> dict:
    """The summary's outcome part: success, criteria, phases, contacts, min separation."""
    results = check_criteria(diagram, context, scenario)
    contacts, min_sep, min_hand = 0, float("nan"), float("nan")
    for key, data in signals.items():
        if key.startswith("separation."):  # ground truth; handover hands excluded (column 0)
            n, m = separation(data[:, 0])
            contacts += n
            min_sep = np.fmin(min_sep, m)
            min_hand = np.fmin(min_hand, separation(data[:, 1])[1])
    c = scenario.criteria
    for name in c.released:
        key = f"behavior.{name}"
        results[f"{name} released"] = bool(key in signals and np.any(signals[key][:, 2] > 0.5))
    if c.backed_off:
        alpha = signals.get("executive", np.zeros((1, 2)))[:, 1]
        results["backed off (alpha < 0)"] = bool(np.any(alpha < 0.0))
    if c.avoid_stopped:
        avoid = signals.get("behavior.avoid", np.zeros((1, 4)))
        results["AVOID stopped the arm"] = bool(np.any((avoid[:, 2] > 0.5) & (avoid[:, 3] <= 0.0)))
    results["robot-human contacts"] = contacts <= c.max_contacts
    if c.min_separation_m is not None:
        results["minimum separation"] = bool(min_sep >= c.min_separation_m)
    return {
        "success": all(results.values()),
        "criteria": results,
        "phases": phases(diagram, context),
        "contacts": contacts,
        "min_separation_m": None if np.isnan(min_sep) else round(float(min_sep), 4),
        "min_separation_with_handover_hands_m": (
            None if np.isnan(min_hand) else round(float(min_hand), 4)
        ),
    }
