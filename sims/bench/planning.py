"""Planning benchmark (paper Table 2, Figure 10): pick then give, T-RRT against OMPL RRTConnect.

Each seeded trial draws a layout: the tape box on the table (x 0.50-0.70, y -0.05-0.30, at
least 0.12 m from the cube and the bottle), a human and, in every other trial ("cluttered",
Fig. 10b), obstacles. In trials 0, 1 mod 4 the human stands across the table (x 1.30-1.70,
y -0.30-0.40, facing the robot ±0.3 rad, right hand either down or reaching toward the
table); in trials 2, 3 mod 4 ("beside", as in Fig. 10) beside the table on the robot's left
(x 0.45-0.75, y 0.95-1.10, facing the table, -y, ±0.3 rad), right hand held out over the
table's left edge (0.35 m from the pelvis), so that the straight route from `HOME` to the box
passes 0.4-0.6 m from the body. The cluttered obstacles: a screen (0.04 x 0.2-0.3 x
0.25-0.35 m) beyond the box (+x) plus two or three boxes away from the tape box and the
basket. The arm starts folded to the left (`HOME`). Both planners solve the same two requests
on the same planning scene: PICK (grasp the box from HOME) and GIVE (from the grasp, into the
human's right hand, or at its transfer point when the hand is out of reach: the Table 2
protocol, `hand_out_of_reach: transfer_point`). Figures: planning time (wall,
mean/min/max/std) per phase, success rate (both phases READY), eq.-(19) path cost (integral)
and mechanical work, minimum clearance to the human along the timed trajectory, execution
time at full speed; and T-RRT / RRTConnect ratios over the trials both planners solved;
all of it for every trial and again (`beside.*`, `ratio_beside.*`) for the human-beside
trials; `ratio_blocked.*`: the ratios over the trials where a planner had to search (the
straight start-goal edge blocked in a phase), the only ones where the two can differ by more
than T-RRT's cost-driven perturbation of the edge. `--criterion` picks T-RRT's smoothing
criterion (`PlannerConfig.smoothing_criterion`: eq.-19 integral, the default, or mechanical
work); `--weights`, `--distance-power` change the eq.-19 cost (a sensitivity study outside the
paper's setting, where distance and visibility are equally weighted).

`free_edge_cost_share`: the share of RRTConnect's cost in phases where the straight edge was
free for both (both then return it, T-RRT deformed only by its perturbation); `--optimum`:
every returned path descended to a local optimum (`attn_drake.planning.optimize`), and
`cost_optimum_over_rrtconnect` the best of the two per phase over RRTConnect's cost: how far
any path near the planners' could take the ratio.

Measured (53 trials, seed 0, docs/planning_benchmark.md): T-RRT / RRTConnect eq.-19 integral
1.008 (beside 1.006, blocked 1.018); free-edge cost share 0.685; local optimum 0.958 (blocked
0.944): the eq.-19 cost is nearly a constant floor times the path length here.

The human-in-the-sweep family (issue 13, `--family sweep|paper|both`, default both; its
figures under `sweep.*`): pick from HOME, then place into the basket, nobody else, no
obstacles. Trial k puts the person (`sweep_layout`) at the table's left side next to the
pick route (k % 3 = 0: x 0.2-0.8, y 0.75-1.0, facing -y), at its right side next to the
basket (1: x 0.35-0.95, y -1.0 to -0.75, facing +y) or across it between the box and the
basket (2: x 1.2-1.4, y -0.35-0.15, facing -x), yaw ±0.3 rad, box and person redrawn until
the torso/head (eq.-1 c_dist, head a 0.3 m sphere) lies 0.3-0.6 m from that phase's
straight tool route (HOME's tool to 0.1 m above the box; from there to 0.2 m above the
basket). Looking at the route's middle, or (k // 3 odd) away from it by 1.2-1.6 rad of
head yaw; (k // 6 odd) the hand nearer the route held out over the table toward it,
0.35-0.5 m from the pelvis, with the whole arm 0.25 m clear of the tool at both goals.
Each phase also reports `outside_view_share` (the share of the trajectory's duration with
the tool more than `VIEW_HALF_ANGLE` = 60° from the gaze) and `time_near_s` (the time the
arm is within `NEAR` = 0.5 m of the body), and both families run the cost-optimising peer
`optimizer` (`attn_drake.systems.path_optimizer`) from RRTConnect's path of each phase:
its planning time is RRTConnect's plus the optimisation and the timing;
`ratio.cost_trrt_over_optimizer` and `ratio.plan_time_trrt_over_optimizer` compare it.
Statistics carry a 95th percentile (`p95`).

    python -m attn_drake.sims.bench.planning --trials 53 --optimum --json out/bench.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from attn_drake import lwr
from attn_drake.costmaps.exact import distance_cost
from attn_drake.geometry import human_capsules
from attn_drake.human import HumanModel
from attn_drake.planning.config import TRRT, PlannerConfig, RRTConnect
from attn_drake.planning.optimize import optimise_path
from attn_drake.planning.smoothing import CRITERIA, path_cost
from attn_drake.station import TABLE_TOP_Z, ObstacleConfig, StationConfig
from attn_drake.systems.planning import HumanAwarePlanner
from attn_drake.tasks import (
    GIVE,
    GOAL_GRASP,
    GOAL_HANDOVER,
    GOAL_PLACE,
    PICK,
    PLACE,
    READY,
    Goal,
    PlanRequest,
)

ALGORITHMS = ("trrt", "rrtconnect", "optimizer")  # optimizer: the peer, from RRTConnect's path
PAIR = ("trrt", "rrtconnect")  # the planners every paired trial has
FAMILIES = ("paper", "sweep")
PHASES = ("pick", "give")  # the paper family's; the sweep family's are SWEEP_PHASES
SWEEP_PHASES = ("pick", "place")
HOME = [1.4, -0.2, 0.0, 1.9, 0.0, -0.8, 0.0]  # arm folded to the left, tool at (0.08, 0.45, 1.08)
TOOL_HOME = np.array([0.08, 0.45, 1.08])  # the tool at HOME, world frame
METRICS = (
    "plan_time_s", "cost", "mechanical_work", "min_human_clearance", "execution_s",
    "outside_view_share", "time_near_s",
)  # fmt: skip
VIEW_HALF_ANGLE = np.deg2rad(60.0)  # the person's field of view: within 60° of the gaze
NEAR = 0.5  # metres: "time within 0.5 m of the person" (arm surface to body surface)
SWEEP_DISTANCE = (0.3, 0.6)  # metres, eq.-(1) c_dist of torso/head to the straight route


def layout(trial: int, seed: int) -> tuple[StationConfig, object, bool]:
    """Station (box, obstacles), human and whether the layout is cluttered, for a trial."""
    rng = np.random.default_rng([seed, trial])
    station = StationConfig()
    others = [np.array(o.xyz[:2]) for o in station.objects[1:]]
    while True:  # the tape box, clear of the cube and the bottle
        box = np.array([rng.uniform(0.50, 0.70), rng.uniform(-0.05, 0.30), TABLE_TOP_Z + 0.05])
        if min(np.linalg.norm(box[:2] - p) for p in others) >= 0.12:
            break
    station.objects[0].xyz = box.tolist()
    station.initial_q = list(HOME)
    cluttered = trial % 2 == 1
    placed = [box[:2], np.array(station.basket_xyz[:2]), *others]
    if cluttered:  # a screen between the box and the human
        xy = box[:2] + [rng.uniform(0.14, 0.20), rng.uniform(-0.05, 0.05)]
        size = [0.04, rng.uniform(0.20, 0.30), rng.uniform(0.25, 0.35)]
        station.obstacles.append(ObstacleConfig("screen", size, [*xy, TABLE_TOP_Z + size[2] / 2]))
        placed.append(xy)
    while cluttered and len(station.obstacles) < 3 + trial % 4 // 2:
        xy = np.array([rng.uniform(0.40, 0.90), rng.uniform(-0.25, 0.50)])
        if min(np.linalg.norm(xy - p) for p in placed) < 0.15:
            continue
        size = [rng.uniform(0.05, 0.10), rng.uniform(0.05, 0.10), rng.uniform(0.12, 0.30)]
        z = TABLE_TOP_Z + size[2] / 2
        station.obstacles.append(ObstacleConfig(f"obstacle{len(placed)}", size, [*xy, z]))
        placed.append(xy)
    model = HumanModel()
    if beside(trial):
        x, y = rng.uniform(0.45, 0.75), rng.uniform(0.95, 1.10)
        yaw = -np.pi / 2 + rng.uniform(-0.3, 0.3)
        hand = {"right": np.array([x - 0.15, y - 0.35, 1.05])}
    else:
        x, y = rng.uniform(1.30, 1.70), rng.uniform(-0.30, 0.40)
        yaw = np.pi + rng.uniform(-0.3, 0.3)
        hand = None
        if rng.random() < 0.5:
            hand = {"right": np.array([x - 0.45, y - 0.15, 1.05])}
    human = model.state("human", [x, y, model.standing_pelvis_height], yaw=yaw, hand_targets=hand)
    return station, human, cluttered


SWEEP_PLACES = ("pick_left", "place_right", "place_across")  # trial % 3


def sweep_route(trial: int, box: np.ndarray, basket: np.ndarray) -> tuple[str, np.ndarray]:
    """The phase a sweep trial's person stands by and its straight route (tool, world)."""
    place = SWEEP_PLACES[trial % 3]
    if place == "pick_left":
        return "pick", np.array([TOOL_HOME, box + [0.0, 0.0, 0.10]])
    return "place", np.array([box + [0.0, 0.0, 0.10], basket + [0.0, 0.0, 0.20]])


def route_distance(route: np.ndarray, human) -> float:
    """Smallest eq.-(1) c_dist (torso axis, head as a 0.3 m sphere) along a straight route."""
    s = np.linspace(0.0, 1.0, 101)[:, None]
    points = route[0] + s * (route[1] - route[0])
    return float(np.min(distance_cost(points, human.head, human.feet)))


def sweep_layout(trial: int, seed: int) -> tuple[StationConfig, object, dict]:
    """A human-in-the-sweep layout (module docstring): station, human and its class."""
    rng = np.random.default_rng([seed, trial, 13])
    station = StationConfig()
    station.initial_q = list(HOME)
    others = [np.array(o.xyz[:2]) for o in station.objects[1:]]
    basket = np.array(station.basket_xyz, dtype=float)
    place = SWEEP_PLACES[trial % 3]
    away, hand = (trial // 3) % 2 == 1, (trial // 6) % 2 == 1
    model = HumanModel()
    z = model.standing_pelvis_height
    for _ in range(20_000):  # rejection: torso/head 0.3-0.6 m from the straight route
        box = np.array([rng.uniform(0.50, 0.70), rng.uniform(-0.05, 0.30), TABLE_TOP_Z + 0.05])
        if min(np.linalg.norm(box[:2] - p) for p in others) < 0.12:
            continue
        phase, route = sweep_route(trial, box, basket)
        if place == "pick_left":
            xy, yaw = [rng.uniform(0.20, 0.80), rng.uniform(0.75, 1.00)], -np.pi / 2
        elif place == "place_right":
            xy, yaw = [rng.uniform(0.35, 0.95), rng.uniform(-1.00, -0.75)], np.pi / 2
        else:
            xy, yaw = [rng.uniform(1.20, 1.40), rng.uniform(-0.35, 0.15)], np.pi
        yaw += rng.uniform(-0.3, 0.3)
        human = model.state("human", [*xy, z], yaw=yaw)
        if SWEEP_DISTANCE[0] <= route_distance(route, human) <= SWEEP_DISTANCE[1]:
            break
    station.objects[0].xyz = box.tolist()
    mid = route[0] + rng.uniform(0.3, 0.7) * (route[1] - route[0])
    head_yaw, head_pitch = model.look_at([*xy, z], yaw, mid)
    if away:  # looking away from the route, to either side
        head_yaw += rng.choice([-1.0, 1.0]) * rng.uniform(1.2, 1.6)
    targets = None
    if hand:  # the hand nearer the route on the table, toward the route, clear of the goals
        side = min(("left", "right"), key=lambda k: np.linalg.norm(human.shoulders[k] - mid))
        toward = (mid[:2] - xy) / np.linalg.norm(mid[:2] - xy)
        goals = (box + [0.0, 0.0, 0.10], basket + [0.0, 0.0, 0.20])  # the tool there
        facing = np.array([np.cos(yaw), np.sin(yaw)])
        for k in range(6000):  # the whole arm 0.25 m clear of the tool at either goal
            if k < 2000:  # toward the route
                p = np.asarray(xy) + rng.uniform(0.35, 0.50) * toward + rng.uniform(-0.1, 0.1, 2)
            else:  # else anywhere on the table in front of the person (next to the basket)
                ang = np.arctan2(facing[1], facing[0]) + rng.uniform(-1.2, 1.2)
                p = np.asarray(xy) + rng.uniform(0.30, 0.50) * np.array([np.cos(ang), np.sin(ang)])
            p = np.clip(p, [0.32, -0.58], [1.08, 0.58])
            targets = {side: np.array([*p, TABLE_TOP_Z + 0.05])}
            reaching = model.state("human", [*xy, z], yaw=yaw, hand_targets=targets)
            if min(_body_distance(g, reaching) for g in goals) >= 0.25:
                break
    human = model.state(
        "human", [*xy, z], yaw=yaw, head_yaw=head_yaw, head_pitch=head_pitch, hand_targets=targets
    )
    kind = {"place": place, "phase": phase, "away": away, "hand": hand}
    kind["route_distance"] = route_distance(route, human)
    return station, human, kind


def _body_distance(point, human) -> float:
    """Distance from a point to the surface of the human's body capsules."""
    caps = human_capsules(human)
    ab = caps.b - caps.a
    u = np.clip(np.sum((point - caps.a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-12),
                0.0, 1.0)  # fmt: skip
    return float(np.min(np.linalg.norm(point - (caps.a + u[:, None] * ab), axis=1) - caps.r))


def beside(trial: int) -> bool:
    """Whether the trial's human stands beside the straight route (module docstring)."""
    return trial % 4 >= 2


def run_trial(
    trial: int,
    seed: int,
    costmaps,
    criterion: str = "integral",
    optimum: bool = False,
    family: str = "paper",
    **cost,
) -> dict:
    """The planners on one layout of `family` ("paper": pick then give; "sweep": pick then
    place into the basket): {algorithm: {phase: metrics or None}}, the `optimizer` peer
    from RRTConnect's result of each phase; `criterion` is T-RRT's smoothing criterion
    (`PlannerConfig.smoothing_criterion`), `cost` optional `weights` / `distance_power` of
    the eq.-19 cost (PlannerConfig defaults otherwise); with `optimum`, each READY phase also
    gets `optimum_cost`, the eq.-19 integral of its path after `optimise_path`
    (collision-free gradient descent, module docstring)."""
    if family == "sweep":
        station, human, kind = sweep_layout(trial, seed)
        out = {"family": family, "cluttered": False, "beside": False, "phases": SWEEP_PHASES}
        out.update(kind=kind)
    else:
        station, human, cluttered = layout(trial, seed)
        out = {"family": family, "cluttered": cluttered, "beside": beside(trial)}
        out["phases"] = PHASES
    humans = {"human": human}
    requests = {
        "pick": PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, "tape_box")),
        "give": PlanRequest(
            2, GIVE, "give", Goal(GOAL_HANDOVER, human="human", hand="right"), "tape_box"
        ),
        "place": PlanRequest(2, PLACE, "place", Goal(GOAL_PLACE, target="basket"), "tape_box"),
    }
    for algorithm in PAIR:
        config = PlannerConfig(
            algorithm={"trrt": TRRT(), "rrtconnect": RRTConnect()}[algorithm],
            hand_out_of_reach="transfer_point",
            smoothing_criterion=criterion,
            **cost,
        )
        planner = HumanAwarePlanner(station, config, costmaps=costmaps, seed=seed)
        q = np.array(station.initial_q)
        out[algorithm] = {phase: None for phase in out["phases"]}
        if algorithm == "rrtconnect":
            out["optimizer"] = {phase: None for phase in out["phases"]}
        for phase in out["phases"]:
            request = requests[phase]
            result = planner.plan(request, q, humans)
            out[algorithm][phase] = _metrics(result, planner, human)
            if result.status != READY:
                break
            if optimum:
                out[algorithm][phase]["optimum_cost"] = _optimum(planner, request, result, humans)
            if algorithm == "rrtconnect":
                peer = planner.optimized(request, result, humans)
                out["optimizer"][phase] = _metrics(peer, planner, human)
            q = result.trajectory.end
    return out


def _optimum(planner: HumanAwarePlanner, request, result, humans) -> float:
    """Eq.-19 integral of `result`'s path after `optimise_path` (its approach tail kept),
    on the planning scene as the plan left it; the path's own cost if resampling collides."""
    info = dict(result.info)
    cost = planner.cost_function(humans.values(), planner.target_hand(request, humans))
    path, tail = info["path"], info["tail_points"]
    head = path[: len(path) - tail]
    if cost is None or len(head) < 2:
        return result.cost
    best = optimise_path(head, cost, planner.lower, planner.upper, planner.scene.path_free)
    if best is None:
        return result.cost
    return path_cost(np.vstack([best, path[len(path) - tail :]]), cost)


def _metrics(result, planner: HumanAwarePlanner | None = None, human=None) -> dict | None:
    """A phase's figures; with the `planner` (its scene as the plan left it) and the
    `human`, also the share of the trajectory's duration with the tool outside the
    person's field of view (`VIEW_HALF_ANGLE` from the gaze) and the time the arm is within
    `NEAR` of the person's body, both on 10 ms samples."""
    if result is None:
        return None
    info = dict(result.info)
    m = {"status": result.status, "reason": result.reason, "plan_time_s": result.plan_time_s}
    if result.status == READY:
        m.update(
            cost=result.cost,
            mechanical_work=info.get("mechanical_work", 0.0),
            min_human_clearance=info["min_human_clearance"],
            execution_s=result.trajectory.duration,
            grasp=info.get("grasp"),
            searched=info.get("search_time_s", 0.0) > 0.0,
        )
        if planner is not None and human is not None:
            m.update(exposure(result.trajectory, planner, human))
    return m


def exposure(traj, planner: HumanAwarePlanner, human, dt: float = 0.01) -> dict:
    """`outside_view_share` and `time_near_s` of a timed trajectory (see `_metrics`)."""
    ts = np.append(np.arange(0.0, traj.duration, dt), traj.duration)
    qs = traj.sample(ts)
    points, _ = lwr.fk(qs)
    tool = points[:, lwr.TOOL] + planner.scene.X_WB.translation()
    outside = ~in_view(tool, human.eye, human.gaze)
    near = planner.scene.human_clearance(qs, everyone=True) < NEAR
    w = np.diff(ts)  # each sample stands for the time to the next one
    total = float(np.sum(w))
    return {
        "outside_view_share": float(np.sum(w * outside[:-1])) / total if total > 0 else 0.0,
        "time_near_s": float(np.sum(w * near[:-1])),
    }


def in_view(points: np.ndarray, eye, gaze) -> np.ndarray:
    """Whether each point lies within `VIEW_HALF_ANGLE` of the gaze seen from the eye."""
    d = np.atleast_2d(points) - np.asarray(eye, dtype=float)
    g = np.asarray(gaze, dtype=float) / np.linalg.norm(gaze)
    cos = (d @ g) / np.maximum(np.linalg.norm(d, axis=1), 1e-12)
    return cos >= np.cos(VIEW_HALF_ANGLE)


def _stats(values: list[float]) -> dict:
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"mean": None, "min": None, "max": None, "std": None, "p95": None, "n": 0}
    return {
        "mean": v.mean(), "min": v.min(), "max": v.max(), "std": v.std(),
        "p95": float(np.percentile(v, 95)), "n": int(v.size),
    }  # fmt: skip


def _phases(t: dict) -> tuple:
    return t.get("phases", PHASES)


def _algorithms(trials: list[dict]) -> list[str]:
    return [a for a in ALGORITHMS if trials and all(a in t for t in trials)]


def _ready(t: dict, alg: str) -> bool:
    return all((t[alg][p] or {}).get("status") == READY for p in _phases(t))


def summarise(trials: list[dict]) -> dict:
    """Per-algorithm figures and ratios over the paper family's trials (those without a
    family are paper trials); the same under "beside" for the trials whose human stands
    beside the route; and everything again under "sweep" for the human-in-the-sweep family."""
    paper = [t for t in trials if t.get("family", "paper") == "paper"]
    sweep = [t for t in trials if t.get("family") == "sweep"]
    summary = _family(paper) if paper else {}
    if paper:
        summary["beside"] = _summary([t for t in paper if t["beside"]])
        summary["ratio_beside"] = summary["beside"]["ratio"]
    if sweep:
        summary["sweep"] = _family(sweep)
    return summary


def _family(trials: list[dict]) -> dict:
    summary = _summary(trials)
    summary["ratio_blocked"] = _ratios(
        [
            t for t in _paired(trials)
            if any(t[a][p]["searched"] for a in PAIR for p in _phases(t))
        ]
    )  # fmt: skip
    return summary


def _paired(trials: list[dict], algorithms=PAIR) -> list[dict]:
    """The trials both planners (and any other of `algorithms`) solved (all phases READY)."""
    return [t for t in trials if all(_ready(t, a) for a in algorithms)]


def _summary(trials: list[dict]) -> dict:
    summary = {}
    for alg in _algorithms(trials):
        s = {}
        ok = [t for t in trials if _ready(t, alg)]
        s["success_rate"] = len(ok) / len(trials) if trials else None
        phases = sorted(
            {p for t in trials for p in _phases(t)}, key=list(SWEEP_PHASES + PHASES).index
        )
        for phase in phases:
            runs = [t[alg].get(phase) for t in trials if phase in _phases(t)]
            done = [d for d in runs if (d or {}).get("status") == READY]
            s[phase] = {m: _stats([d.get(m) for d in done]) for m in METRICS}
            tried = [d for d in runs if d is not None]
            s[phase]["plan_time_s"] = _stats([d["plan_time_s"] for d in tried])
            s[phase]["failures"] = sorted({d["reason"] for d in tried if d["status"] != READY})
        summary[alg] = s
    summary["ratio"] = _ratios(_paired(trials))
    return summary


def _ratios(both: list[dict]) -> dict:
    """T-RRT / RRTConnect ratios of the totals over trials both planners solved (T-RRT /
    optimizer over those the optimizer also solved, when it ran), and the share of
    RRTConnect's cost spent in phases where neither planner searched (the straight edge was
    free): both planners then return that edge, deformed only by T-RRT's perturbation, so
    the cost ratio cannot fall much below this share (module docstring)."""

    def total(trials, alg, metric):
        return float(sum(t[alg][p][metric] for t in trials for p in _phases(t)))

    def ratio(metric, trials=both, other="rrtconnect"):
        den = total(trials, other, metric)
        return total(trials, "trrt", metric) / den if den > 0 else None

    free = [
        t["rrtconnect"][p]["cost"]
        for t in both
        for p in _phases(t)
        if not any(t[a][p]["searched"] for a in PAIR)
    ]
    den = total(both, "rrtconnect", "cost")
    optimum = None
    if both and all("optimum_cost" in t[a][p] for t in both for a in PAIR for p in _phases(t)):
        best = sum(min(t[a][p]["optimum_cost"] for a in PAIR) for t in both for p in _phases(t))
        optimum = best / den if den > 0 else None
    out = {
        "paired_trials": len(both),
        "free_edge_cost_share": float(sum(free)) / den if den > 0 else None,
        "cost_optimum_over_rrtconnect": optimum,
        "cost_trrt_over_rrtconnect": ratio("cost"),
        "work_trrt_over_rrtconnect": ratio("mechanical_work"),
        "execution_trrt_over_rrtconnect": ratio("execution_s"),
        "plan_time_trrt_over_rrtconnect": ratio("plan_time_s"),
        "clearance_trrt_over_rrtconnect": _clearance_ratio(both, "rrtconnect"),
    }
    with_peer = [t for t in both if "optimizer" in t and _ready(t, "optimizer")]
    if with_peer:
        out["optimizer_trials"] = len(with_peer)
        out["cost_trrt_over_optimizer"] = ratio("cost", with_peer, "optimizer")
        out["plan_time_trrt_over_optimizer"] = ratio("plan_time_s", with_peer, "optimizer")
        out["clearance_trrt_over_optimizer"] = _clearance_ratio(with_peer, "optimizer")
    return out


def _clearance_ratio(trials: list[dict], other: str) -> float | None:
    if not trials:
        return None
    return _mean_clearance(trials, "trrt") / _mean_clearance(trials, other)


def _mean_clearance(trials: list[dict], alg: str) -> float:
    return float(
        np.mean([min(t[alg][p]["min_human_clearance"] for p in _phases(t)) for t in trials])
    )


def _print(summary: dict, n: int, criterion: str) -> None:
    print(f"planning benchmark, {n} trials per family, T-RRT smoothing criterion {criterion}")
    parts = []
    if "trrt" in summary:
        parts += [
            ("paper family (pick then give; half cluttered)", summary, ("ratio", "ratio_blocked")),
            ("paper family, human beside the route", summary["beside"], ()),
        ]
    if "sweep" in summary:
        parts.append(
            ("human-in-the-sweep family (pick then place)", summary["sweep"],
             ("ratio", "ratio_blocked"))
        )  # fmt: skip
    for title, part, ratios in parts:
        _print_algorithms(part, title)
        for key in ratios:
            what = "straight edge blocked (a search ran)" if key == "ratio_blocked" else "all"
            print(f"\nratios, {title}, {what}:")
            for k, v in part[key].items():
                print(f"  {k}: {v if v is None or isinstance(v, int) else round(float(v), 3)}")


def _print_algorithms(summary: dict, title: str) -> None:
    for alg in ALGORITHMS:
        if alg not in summary:
            continue
        s = summary[alg]
        print(f"\n{alg}, {title}: success {100 * s['success_rate']:.1f} %")
        for phase in (p for p in (*PHASES, *SWEEP_PHASES[1:]) if p in s):
            print(f"  {phase}: failures {s[phase]['failures']}")
            for m in METRICS:
                st = s[phase][m]
                if st["n"]:
                    print(
                        f"    {m:20s} mean {st['mean']:.3f}  p95 {st['p95']:.3f}  "
                        f"min {st['min']:.3f}  max {st['max']:.3f}  (n={st['n']})"
                    )


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, key + "."))
        else:
            out[key] = v.item() if isinstance(v, np.generic) else v
    return out


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=53)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--criterion", choices=CRITERIA, default=PlannerConfig.smoothing_criterion)
    parser.add_argument("--weights", type=float, nargs=2, default=None, help="distance, visibility")
    parser.add_argument("--distance-power", type=float, default=None)
    parser.add_argument(
        "--optimum", action="store_true", help="also descend every path to a local optimum"
    )
    parser.add_argument(
        "--family", choices=(*FAMILIES, "both"), default="both", help="layout family"
    )
    args = parser.parse_args(argv)
    cost = {"weights": args.weights, "distance_power": args.distance_power}
    cost = {k: v for k, v in cost.items() if v is not None}
    from attn_drake.costmaps.maps import load_costmaps

    costmaps = load_costmaps()
    trials = []
    families = FAMILIES if args.family == "both" else (args.family,)
    for family in families:
        for k in range(args.trials):
            trials.append(
                run_trial(k, args.seed, costmaps, args.criterion, args.optimum, family, **cost)
            )
            print(f"{family} trial {k + 1}/{args.trials}", file=sys.stderr, flush=True)
    summary = summarise(trials)
    _print(summary, args.trials, args.criterion)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        flat = _flat(summary)
        flat["trials"] = args.trials
        flat["families"] = list(families)
        flat["criterion"] = args.criterion
        flat.update({f"cost.{k}": v for k, v in cost.items()})
        args.json.write_text(json.dumps(flat, indent=1, default=str))
    return summary


if __name__ == "__main__":
    main()
