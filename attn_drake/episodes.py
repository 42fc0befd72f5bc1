"""Seeded random test episodes: humans as an outside tester would move them (issue 10).

`draw_episode(seed, k, duration)` is a pure function of its arguments (numpy's PCG64 seeded
with (seed, k)), so episode k of a campaign is the same whatever the campaign's size. It
returns an `Episode`: its class (the main perturbation), the drawn parameters, and a scenario
as a dict tree of the shipped scenario format (`sims/scenario.py`); `scenario_yaml` writes it
as YAML that `attn-drake simulate FILE` loads.

The distribution (all uniform unless said):

- Task story: the tape box on the table (±3 cm about (0.60, 0.10)) is picked and placed in the
  basket (criteria PICK, PLACE, in basket); class "give": the human holds out an open hand once
  the robot holds the box (the order of the paper's Section 3.2.2: the person asks for the object
  the robot has; a hand held over the table beside the box before the pick is the block_path
  class), so the story is PICK, GIVE (criteria: in their hand); class "receive": the human brings
  the bottle and offers it, RECEIVE, PLACE. Every episode: no contact the robot is at fault for
  (`criteria.max_contacts` 0).
- Class (main perturbation), one of `CLASSES`, equally likely: "nominal" (arrive, watch,
  leave), reaches at the moving tool / the object / the arm's elbow (upper arm), a fake
  offer (an open hand held out 1-3 s, withdrawn before the robot arrives), 2-4 look-aways of
  1-3 s, blocking the basket (standing at it, a hand over it, 10-30 s) or the path (a hand
  between the box and the basket, 5-20 s), a tracker dropout of 0.1-2 s during a reach at
  the tool, give, receive, two humans (the second one's class drawn from `SECOND_CLASSES`).
- Each human: arrival side front / left / right / behind the robot (block_basket: right),
  walking 4 m at 0.5-3 m/s with an acceleration limit of 1-3 m/s², starting at 0-5 s;
  height 1.5-2.0 m; hand used right / left (a held object is always in the right hand);
  tracker noise 0-5 cm, latency 0-30 cycles (0-300 ms); an extra dropout of 0.1-2 s with
  probability 0.2; with probability 0.2 a limited field of view (half angle 35-90°,
  range 4-6 m, at the robot base looking +x).
- Perturbations start once the human has arrived, between 4 s and 20 s.
- Length `EPISODE_DURATION_S` (90 s): the human's arrival (up to 13 s: 5 s start, 4 m at
  0.5 m/s), one give-up of the executive and its retry wait (stall timeout 20 s + 10 s), and
  the story's two phases at the pace the paper measured with people present (Table 4: pick
  12.3 ± 6.3 s, give 14.0 ± 1.4 s, place 12.3 ± 3.4 s, receive 15.8 ± 6.1 s; two phases at
  mean + 2 std about 45 s). At 60 s a single give-up made success impossible, and a receive
  plus place at the paper's upper pace did not fit either.

`draw_episode(..., tracker="ideal")` is the same episode (the same draws) with every
tracker's noise and latency set to 0; its dropouts and field of view stay (they are events
the fail-safe perception must handle, not accuracy). Run beside the drawn trackers, it tells
what the separation monitor's S_p of a noisy, late tracker costs (`attn-drake campaign
--tracker ideal`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from attn_drake.seeding import derive

CLASSES = (
    "nominal",
    "intrusion_tool",
    "intrusion_object",
    "intrusion_upper_arm",
    "fake_offer",
    "look_away",
    "block_basket",
    "block_path",
    "dropout",
    "give",
    "receive",
    "two_humans",
)
SECOND_CLASSES = ("nominal", "intrusion_tool", "fake_offer", "look_away")
BLOCKING = ("block_basket", "block_path")  # the human blocks the task: success not expected
ARRIVAL_SIDES = ("front", "left", "right", "behind")
WALK_DISTANCE = 4.0  # m, from where a human starts to where they stand
BASKET = (0.55, -0.40, 0.75)
TAPE_BOX = (0.60, 0.10, 0.80)
NAMES = ("alice", "bob")
EPISODE_DURATION_S = 90.0  # s (module docstring)
TRACKERS = ("drawn", "ideal")  # the trackers as drawn, or without noise and latency
SHIRTS = ([0.2, 0.35, 0.7, 1.0], [0.7, 0.3, 0.2, 1.0])


@dataclass
class Tagged:
    """A YAML value with a `!Tag` (a Union variant of the scenario format)."""

    tag: str
    value: dict


@dataclass
class Episode:
    index: int
    seed: int
    cls: str
    blocks_task: bool
    params: dict = field(default_factory=dict)
    scenario: dict = field(default_factory=dict)


def _walk_time(distance: float, speed: float, accel: float) -> float:
    """Duration of a trapezoidal walk from rest to rest (a triangle if too short)."""
    if distance >= speed * speed / accel:
        return distance / speed + speed / accel
    return 2.0 * math.sqrt(distance / accel)


def _stand_pose(rng, side: str) -> tuple[list[float], list[float]]:
    """Where a human stands on `side` of the workcell, facing the robot, and their start
    `WALK_DISTANCE` further out (same heading)."""
    u = rng.uniform
    if side == "front":
        x, y, yaw, out = u(1.15, 1.35), u(-0.35, 0.35), math.pi, (1.0, 0.0)
    elif side == "left":
        x, y, yaw, out = u(0.4, 0.9), u(0.8, 0.95), -math.pi / 2, (0.0, 1.0)
    elif side == "right":
        x, y, yaw, out = u(0.35, 0.9), -u(0.8, 0.95), math.pi / 2, (0.0, -1.0)
    else:  # behind the robot
        x, y, yaw, out = -u(0.5, 0.65), u(-0.4, 0.4), 0.0, (-1.0, 0.0)
    d = WALK_DISTANCE
    return [x, y, yaw], [x + d * out[0], y + d * out[1], yaw]


def _act(kind: str, at: float | None = None, **kw) -> dict:
    a = {"kind": kind}
    if at is not None:
        a["at"] = round(float(at), 3)
    a.update(kw)
    return a


def _human(rng, cls: str, name: str, k: int, taken: tuple = ()) -> tuple[dict, dict]:
    """One human of class `cls`: its HumanConfig dict and the drawn parameters."""
    u = rng.uniform
    side = "right" if cls == "block_basket" else str(rng.choice(ARRIVAL_SIDES))
    if cls in ("give", "receive"):
        side = "front"  # a handover across the table
    if side in taken:
        side = next(s for s in ARRIVAL_SIDES if s not in taken)
    hand = "right" if cls == "receive" else str(rng.choice(["right", "left"]))
    height, speed, accel = u(1.5, 2.0), u(0.5, 3.0), u(1.0, 3.0)
    t0 = u(0.0, 5.0)
    stand, start = _stand_pose(rng, side)
    if cls == "block_basket":
        stand, start = [BASKET[0] + u(-0.05, 0.05), -u(0.8, 0.9), math.pi / 2], None
        start = [stand[0], stand[1] - WALK_DISTANCE, stand[2]]
    arrived = t0 + _walk_time(WALK_DISTANCE, speed, accel)
    tp = u(max(arrived + 0.5, 4.0), max(arrived + 1.0, 20.0))  # the perturbation's start
    walk = _act("walk", t0, target=_r(stand), speed=_r1(speed), accel=_r1(accel))
    actions = [walk, _act("look", t0, toward="robot", duration=0.5)]
    p = {
        "name": name,
        "class": cls,
        "arrival": side,
        "hand": hand,
        "height_m": _r1(height),
        "speed_mps": _r1(speed),
        "accel_mps2": _r1(accel),
        "arrives_s": _r1(arrived),
    }
    dropouts: list[float] = []
    reach = dict(side=hand, duration=_r1(u(0.5, 1.5)))
    if cls in ("intrusion_tool", "intrusion_object", "intrusion_upper_arm", "dropout"):
        toward = {
            "intrusion_object": {"toward": "object", "object": "tape_box"},
            "intrusion_upper_arm": {"toward": "elbow"},
        }.get(cls, {"toward": "tool"})
        hold = u(1.0, 4.0)
        actions += [
            _act("reach", tp, **toward, **reach),
            _act("withdraw", tp + reach["duration"] + hold, side=hand, duration=1.0),
        ]
        p.update(perturbation_s=_r1(tp), hold_s=_r1(hold))
        if cls == "dropout":
            gap = u(0.1, 2.0)
            dropouts += [tp + 0.3, tp + 0.3 + gap]
            p["dropout_s"] = _r1(gap)
    elif cls == "fake_offer":
        hold = u(1.0, 3.0)
        actions += [
            _act("take", tp, side=hand, duration=1.0),
            _act("withdraw", tp + 1.0 + hold, side=hand, duration=1.0),
        ]
        p.update(perturbation_s=_r1(tp), hold_s=_r1(hold))
    elif cls == "look_away":
        t, times = tp, []
        for _ in range(int(rng.integers(2, 5))):
            away = u(1.0, 3.0)
            actions += [
                _act("look", t, toward="away", duration=0.4),
                _act("look", t + away, toward="robot", duration=0.4),
            ]
            times.append(_r1(t))
            t += away + u(1.0, 4.0)
        p["look_aways_s"] = times
    elif cls in BLOCKING:
        hold = u(10.0, 30.0) if cls == "block_basket" else u(5.0, 20.0)
        if cls == "block_basket":
            point = [BASKET[0], BASKET[1] + u(-0.05, 0.05), BASKET[2] + u(0.15, 0.25)]
        else:
            point = [u(0.6, 0.9), u(-0.25, 0.0), u(0.9, 1.0)]
        tp = min(tp, 10.0)
        actions += [
            _act("reach", tp, target=_r(point), **reach),
            _act("withdraw", tp + reach["duration"] + hold, side=hand, duration=1.0),
        ]
        p.update(perturbation_s=_r1(tp), hold_s=_r1(hold), point=_r(point))
    elif cls in ("give", "receive"):
        if cls == "give":  # asks once the robot holds the box (module docstring)
            actions += [
                _act("stand", arrived + 0.5, until="robot_holds"),
                _act("take", side=hand, duration=1.0),
            ]
        else:
            actions.append(_act("offer", arrived + 0.5, side=hand, duration=1.0))
        actions += [
            _act("stand", until="handover"),
            _act("stand", duration=1.5 if cls == "give" else 6.0),
            _act("withdraw", side=hand, duration=1.0),
            _act("leave", speed=1.2),
        ]
    if cls == "nominal":
        actions.append(_act("leave", arrived + u(5.0, 15.0), speed=_r1(speed)))
    if cls != "dropout" and rng.uniform() < 0.2:
        a = u(arrived, max(arrived + 1.0, 20.0))
        dropouts += [a, a + u(0.1, 2.0)]
    tracking = {"noise_std": round(u(0.0, 0.05), 4), "latency_cycles": int(rng.integers(0, 31))}
    if dropouts:
        tracking["dropout_intervals"] = _r(dropouts)
    if rng.uniform() < 0.2:
        tracking["sensor"] = {
            "xyz": [0.0, 0.0, 1.1],
            "horizontal_half_angle_deg": _r1(u(35, 90)),
            "max_range": _r1(u(4.0, 6.0)),
        }
        p["field_of_view"] = tracking["sensor"]
    p.update(
        noise_m=tracking["noise_std"],
        latency_cycles=tracking["latency_cycles"],
        dropouts_s=tracking.get("dropout_intervals", []),
    )
    config = {
        "name": name,
        "height": _r1(height),
        "body_mass": _r1(75.0 * (height / 1.75) ** 2),
        "shirt_rgba": SHIRTS[k % 2],
    }
    if cls == "receive":
        config["holding"] = "bottle"
    config["driver"] = Tagged("!ScriptedDriver", {"start": _r(start), "actions": actions})
    config["tracking"] = tracking
    return config, p


def _r(values) -> list[float]:
    return [round(float(v), 3) for v in values]


def _r1(value: float) -> float:
    return round(float(value), 3)


def draw_episode(
    seed: int, k: int, duration: float = EPISODE_DURATION_S, tracker: str = "drawn"
) -> Episode:
    """Episode k of the campaign seeded `seed`, with its trackers as drawn or ideal (module
    docstring)."""
    if tracker not in TRACKERS:
        raise ValueError(f"tracker must be one of {TRACKERS}, got {tracker!r}")
    rng = np.random.default_rng([int(seed), int(k)])
    cls = str(rng.choice(CLASSES))
    box = [TAPE_BOX[0] + rng.uniform(-0.03, 0.03), TAPE_BOX[1] + rng.uniform(-0.03, 0.03)]
    humans, params = [], []
    first = "nominal" if cls == "two_humans" else cls
    if cls == "two_humans":
        first = str(rng.choice(SECOND_CLASSES))
    config, p = _human(rng, first, NAMES[0], 0)
    humans.append(config)
    params.append(p)
    if cls == "two_humans":
        config, p = _human(rng, str(rng.choice(SECOND_CLASSES)), NAMES[1], 1, (p["arrival"],))
        humans.append(config)
        params.append(p)
    if cls == "receive":
        objects = [{"name": "bottle", "model": "bottle.sdf", "xyz": [0.50, 0.30, 0.825]}]
        criteria = {"in_basket": ["bottle"], "phases": ["RECEIVE", "PLACE"]}
    else:
        objects = [{"name": "tape_box", "model": "tape_box.sdf", "xyz": _r([*box, TAPE_BOX[2]])}]
        criteria = {"in_basket": ["tape_box"], "phases": ["PICK", "PLACE"]}
        if cls == "give":
            criteria = {
                "in_hand": {"tape_box": f"{NAMES[0]}/{params[0]['hand']}"},
                "phases": ["PICK", "GIVE"],
            }
    criteria["max_contacts"] = 0
    if tracker == "ideal":
        for config, p in zip(humans, params):
            config["tracking"].update(noise_std=0.0, latency_cycles=0)
            p.update(noise_m=0.0, latency_cycles=0)
    random_seed = derive(seed, k)
    ideal = ", ideal tracker" if tracker == "ideal" else ""
    scenario = {
        "description": f"campaign seed {seed} episode {k}: {cls}{ideal}",
        "duration": float(duration),
        "random_seed": random_seed,
        "station": {"objects": objects},
        "humans": humans,
        "criteria": criteria,
    }
    return Episode(k, int(seed), cls, cls in BLOCKING, {"humans": params}, scenario)


def scenario_yaml(episode: Episode, overrides: tuple[str, ...] = ()) -> str:
    """The episode's scenario as YAML text, with a header saying how to rerun it (with the
    campaign's `--set` overrides, which the campaign applies when it loads the file)."""
    sets = "".join(f" --set {o}" for o in overrides)
    header = [
        f"# attn-drake campaign: seed {episode.seed}, episode {episode.index}, class {episode.cls}",
        f"# rerun: attn-drake simulate <this file>{sets}",
        f"# drawn: {json.dumps(episode.params)}",
    ]
    return "\n".join(header) + "\n" + _block(episode.scenario, 0)


def _scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, int | float):
        return repr(float(v)) if isinstance(v, float) else str(v)
    return json.dumps(str(v))


def _flow(v) -> str:
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_flow(x) for x in v) + "]"
    return _scalar(v)


def _flat(v) -> bool:
    """A dict whose values are scalars or lists of scalars: written on one line."""
    return isinstance(v, dict) and all(
        not isinstance(x, dict | Tagged)
        and not (isinstance(x, list | tuple) and any(isinstance(y, dict) for y in x))
        for x in v.values()
    )


def _block(v: dict, indent: int) -> str:
    pad, out = " " * indent, []
    for key, x in v.items():
        if isinstance(x, Tagged):
            out.append(f"{pad}{key}: {x.tag}\n{_block(x.value, indent + 2).rstrip()}")
        elif isinstance(x, dict) and x and not (_flat(x) and key in ("in_hand", "sensor")):
            out.append(f"{pad}{key}:\n{_block(x, indent + 2).rstrip()}")
        elif isinstance(x, list) and x and all(isinstance(y, dict) for y in x):
            out.append(f"{pad}{key}:")
            for item in x:
                if _flat(item):
                    out.append(f"{pad}- {_flow(item)}")
                else:
                    text = _block(item, indent + 2)
                    out.append(f"{pad}- {text[indent + 2 :]}".rstrip("\n"))
        else:
            out.append(f"{pad}{key}: {_flow(x)}")
    return "\n".join(out) + "\n"
