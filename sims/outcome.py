"""What a run produced: logged signals, phases, safety figures and the scenario's criteria.

Safety keys of the summary (`safety`; definitions in `attn_drake.safety_metrics`):
`min_separation_m` (the body without the handover hands, by the contacts' rule: a hand of a
GIVE or RECEIVE flagged offer/take, through the rest of a contact it began flagged),
`contacts` (non-handover contacts, both classes), `contacts_arm_moving`, `contacts_arm_at_rest`,
`contacts_arm_moved_in_contact`, `contacts_robot_fault` (moving at the start or moved while in
it: what `criteria.max_contacts` bounds), `handover_contacts`, `contact_time_s`,
`max_overlap_m`, `contact_parts` (per part: contacts, time_s, max_overlap_m), `contact_events`,
`arm_max_speed_in_contact_mps`, `arm_travel_in_contact_m`, `ssm_violations` and
`ssm_violation_time_s` (None without a `log.ssm`), `held_inside_rest_sp_s` (the arm held
at rest with a person inside an arm-at-rest S_p: the tracker leaves no safe speed),
`peak_tool_speed_near_human_mps`,
`objects_lost` (events), `lost_objects` (how many objects), `unfinished_task`, `hung`,
`given_up` (phases the executive gave up, by reason kind).
"""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from attn_drake import safety_metrics as sm
from attn_drake.costmaps.assess import PlaceTarget
from attn_drake.diagrams.build import LOG_PREFIX
from attn_drake.diagrams.scenario import Scenario
from attn_drake.executive import phase_log
from attn_drake.holding import ROBOT
from attn_drake.metrics import separation
from attn_drake.signals import TASK_INDEX, column
from attn_drake.station import TABLE_TOP_Z
from attn_drake.tasks import FALLBACK, GIVE, RECEIVE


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
    """Every phase, the one running at the end listed "unfinished (<step>)" (`phase_log`)."""
    executive = _subsystem(diagram, "executive")
    if executive is None:
        return []
    state = executive.GetOutputPort("task").Eval(executive.GetMyContextFromRoot(context))
    return [asdict(phase) for phase in phase_log(state, context.get_time())]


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
        results[f"{name} in gripper"] = holders.get(name) == ROBOT
    for name, hand in c.in_hand.items():
        results[f"{name} in {hand}"] = holders.get(name) == hand
    if c.phases:
        results[f"phases {' > '.join(c.phases)}"] = story_done(phases(diagram, context), c.phases)
    return results


def story_done(phase_list: list[dict], wanted) -> bool:
    """Whether the successful task phases, in order, begin with `wanted`: the FALLBACK after a
    give-up is a recovery, not a phase of the story (before, a PICK given up, the fallback
    home and the PICK and PLACE that then succeeded read as the story PICK > PLACE failed:
    campaign seed 5 episode 166)."""
    done = [p["task"] for p in phase_list if p["success"] and p["task"] != FALLBACK]
    return done[: len(wanted)] == list(wanted)


def criteria_met(diagram, context, scenario: Scenario) -> bool:
    """True when the scenario has criteria and all of them hold now."""
    results = check_criteria(diagram, context, scenario)
    return bool(results) and all(results.values())


def safety(scenario: Scenario, signals: dict, phase_list: list[dict]) -> dict:
    """The safety figures of a run (module docstring) from its signals and phases."""
    t = signals.get("t", np.zeros(0))
    n = len(t)
    if "arm_motion" in signals:
        tool_speed = column(signals, "arm_motion", "tool_speed")
        arm_speed = column(signals, "arm_motion", "arm_speed")
    else:
        tool_speed = arm_speed = np.zeros(n)
    task = column(signals, "executive", "task") if "executive" in signals else None
    handover = None if task is None else np.isin(task, [TASK_INDEX[GIVE], TASK_INDEX[RECEIVE]])
    events, handover_events, parts = [], [], {p: [] for p in sm.PARTS}
    gripper, approach, min_body = [], {}, math.nan
    for key in sorted(k for k in signals if k.startswith("contact.")):
        rows = signals[key]
        found = sm.human_contacts(t, rows, arm_speed, handover)
        min_body = float(np.fmin(min_body, found["min_body_m"]))
        human = key.split(".", 1)[1]
        events += [{"human": human, **e} for e in found["events"]]
        handover_events += found["handover"]
        for part, figures in found["parts"].items():
            parts[part].append(figures)
        gripper.append(rows[:, sm.CONTACT_COLUMNS.index("gripper_distance")])
        approach[human] = rows[:, sm.CONTACT_COLUMNS.index("approach")]
    moving = [e for e in events if e["arm_moving_at_start"]]
    moved = [e for e in events if e["arm_moved_in_contact"]]
    out = {
        # the body without the handover hands by the contacts' own rule (a hand that held the
        # object in the gripper stays a handover hand through that contact)
        "min_separation_m": None if math.isnan(min_body) else round(min_body, 4),
        "contacts": len(events),
        "contacts_arm_moving": len(moving),
        "contacts_arm_at_rest": len(events) - len(moving),
        "contacts_arm_moved_in_contact": len(moved),
        "contacts_robot_fault": sum(
            e["arm_moving_at_start"] or e["arm_moved_in_contact"] for e in events
        ),
        "handover_contacts": len(handover_events),
        "contact_time_s": round(sum(e["duration_s"] for e in events), 4),
        "max_overlap_m": max((e["max_overlap_m"] for e in events), default=0.0),
        "contact_parts": {
            p: {
                "contacts": sum(f["contacts"] for f in rows),
                "time_s": round(sum(f["time_s"] for f in rows), 4),
                "max_overlap_m": max((f["max_overlap_m"] for f in rows), default=0.0),
            }
            for p, rows in parts.items()
        },
        "contact_events": sorted(events, key=lambda e: e["start_s"]),
        "arm_max_speed_in_contact_mps": max((e["max_arm_speed_mps"] for e in events), default=0.0),
        "arm_travel_in_contact_m": round(sum(e["arm_travel_m"] for e in events), 5),
        "ssm_violations": None,
        "ssm_violation_time_s": None,
        "held_inside_rest_sp_s": None,
        "peak_tool_speed_near_human_mps": None,
    }
    if gripper:
        near = np.fmin.reduce(np.stack(gripper), axis=0)
        out["peak_tool_speed_near_human_mps"] = sm.peak_speed_near(tool_speed, near)
    if "ssm" in signals and n:
        toward = sm.toward_deciding(signals["ssm"], [h.name for h in scenario.humans], approach)
        cycles, time = sm.ssm_violations(t, signals["ssm"], toward)
        out["ssm_violations"], out["ssm_violation_time_s"] = cycles, time
        out["held_inside_rest_sp_s"] = sm.held_inside_rest_sp_s(t, signals["ssm"])
    out["objects_lost"] = _lost(scenario, signals)
    out["lost_objects"] = len({e["object"] for e in out["objects_lost"]})
    running = sm.unfinished(task, phase_list)
    out["unfinished_task"] = running
    started = phase_list[-1]["start_s"] if running is not None and phase_list else None
    grip = column(signals, "executive", "grip") if "executive" in signals else None
    tau = column(signals, "time_scaling", "tau") if "time_scaling" in signals else None
    ex = scenario.attention.executive  # the run's own give-up rule
    out["hung"] = sm.hung(t, arm_speed, running, started, ex.stall_timeout_s, grip, tau,
                          ex.progress_tau_s)  # fmt: skip
    out["given_up"] = sm.given_up(phase_list)
    return out


def _lost(scenario: Scenario, signals: dict) -> list[dict]:
    """Lost-object events from `log.objects` (x, y, z, holder per object)."""
    objects = signals.get("objects")
    names = [o.name for o in scenario.station.objects]
    if objects is None or not names:
        return []
    data = objects.reshape(len(objects), len(names), 4)
    basket = PlaceTarget(center=list(scenario.station.basket_xyz))
    return sm.lost_object_events(
        signals["t"], data[..., :3], data[..., 3], names, scenario.station.table_xyz, basket,
        TABLE_TOP_Z,
    )  # fmt: skip


def evaluate(diagram, context, scenario: Scenario, signals: dict) -> dict:
    """The summary's outcome part: success, criteria, phases, min separation, safety figures.

    `min_separation_with_handover_hands_m`: the smallest signed distance of the whole body, the
    handover hands included, to the arm (every `SEGMENTS` column of the `contact.<human>` rows,
    ground truth; None when never measured).
    """
    results = check_criteria(diagram, context, scenario)
    min_hand = float("nan")
    for key in (k for k in signals if k.startswith("contact.")):
        segments = signals[key][:, : len(sm.SEGMENTS)]
        min_hand = np.fmin(min_hand, separation(segments.ravel())[1])
    phase_list = phases(diagram, context)
    figures = safety(scenario, signals, phase_list)
    min_sep = math.nan if figures["min_separation_m"] is None else figures["min_separation_m"]
    c = scenario.criteria
    for name in c.released:
        key = f"behavior.{name}"
        released = key in signals and np.any(column(signals, key, "released") > 0.5)
        results[f"{name} released"] = bool(released)
    if c.backed_off:
        alpha = column(signals, "executive", "alpha") if "executive" in signals else np.zeros(1)
        results["backed off (alpha < 0)"] = bool(np.any(alpha < 0.0))
    if c.avoid_stopped:
        key = "behavior.avoid"
        stopped = key in signals and np.any(
            (column(signals, key, "released") > 0.5) & (column(signals, key, "alpha") <= 0.0)
        )
        results["AVOID stopped the arm"] = bool(stopped)
    results["robot-human contacts"] = figures["contacts_robot_fault"] <= c.max_contacts
    if c.min_separation_m is not None:
        results["minimum separation"] = bool(min_sep >= c.min_separation_m)
    return {
        "success": all(results.values()),
        "criteria": results,
        "phases": phase_list,
        "min_separation_with_handover_hands_m": (
            None if np.isnan(min_hand) else round(float(min_hand), 4)
        ),
        **figures,
    }
