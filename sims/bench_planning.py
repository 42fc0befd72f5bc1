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

    python -m attn_drake.sims.bench_planning --trials 53 --optimum --json out/bench.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from attn_drake.human import HumanModel
from attn_drake.planning.optimize import optimise_path
from attn_drake.planning.smoothing import CRITERIA, path_cost
from attn_drake.systems.planner import HumanAwarePlanner, PlannerConfig
from attn_drake.systems.station import TABLE_TOP_Z, ObstacleConfig, StationConfig
from attn_drake.tasks import GIVE, GOAL_GRASP, GOAL_HANDOVER, PICK, READY, Goal, PlanRequest

ALGORITHMS = ("trrt", "rrtconnect")
PHASES = ("pick", "give")
HOME = [1.4, -0.2, 0.0, 1.9, 0.0, -0.8, 0.0]  # arm folded to the left, tool at (0.08, 0.45, 1.08)
METRICS = ("plan_time_s", "cost", "mechanical_work", "min_human_clearance", "execution_s")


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


def beside(trial: int) -> bool:
    """Whether the trial's human stands beside the straight route (module docstring)."""
    return trial % 4 >= 2


def run_trial(
    trial: int, seed: int, costmaps, criterion: str = "integral", optimum: bool = False, **cost
) -> dict:
    """Both planners on one layout: {algorithm: {phase: metrics or None}}; `criterion` is
    T-RRT's smoothing criterion (`PlannerConfig.smoothing_criterion`), `cost` optional
    `weights` / `distance_power` of the eq.-19 cost (PlannerConfig defaults otherwise); with
    `optimum`, each READY phase also gets `optimum_cost`, the eq.-19 integral of its path
    after `optimise_path` (collision-free gradient descent, module docstring)."""
    station, human, cluttered = layout(trial, seed)
    humans = {"human": human}
    out = {"cluttered": cluttered, "beside": beside(trial)}
    for algorithm in ALGORITHMS:
        config = PlannerConfig(
            algorithm=algorithm,
            seed=seed,
            hand_out_of_reach="transfer_point",
            smoothing_criterion=criterion,
            **cost,
        )
        planner = HumanAwarePlanner(station, config, costmaps=costmaps)
        q0 = np.array(station.initial_q)
        requests = {
            "pick": PlanRequest(1, PICK, "approach", Goal(GOAL_GRASP, "tape_box")),
            "give": PlanRequest(
                2, GIVE, "give", Goal(GOAL_HANDOVER, human="human", hand="right"), "tape_box"
            ),
        }
        out[algorithm], q = {phase: None for phase in PHASES}, q0
        for phase, request in requests.items():
            result = planner.plan(request, q, humans)
            out[algorithm][phase] = _metrics(result)
            if result.status != READY:
                break
            if optimum:
                out[algorithm][phase]["optimum_cost"] = _optimum(planner, request, result, humans)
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


def _metrics(result) -> dict | None:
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
            searched=info["search_time_s"] > 0.0,
        )
    return m


def _stats(values: list[float]) -> dict:
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"mean": None, "min": None, "max": None, "std": None, "n": 0}
    return {"mean": v.mean(), "min": v.min(), "max": v.max(), "std": v.std(), "n": int(v.size)}


def summarise(trials: list[dict]) -> dict:
    """Per-algorithm figures and ratios over all trials; the same under "beside" for the
    trials whose human stands beside the route."""
    summary = _summary(trials)
    summary["beside"] = _summary([t for t in trials if t["beside"]])
    summary["ratio_beside"] = summary["beside"]["ratio"]
    summary["ratio_blocked"] = _ratios(
        [t for t in _paired(trials) if any(t[a][p]["searched"] for a in ALGORITHMS for p in PHASES)]
    )
    return summary


def _paired(trials: list[dict]) -> list[dict]:
    """The trials both planners solved (both phases READY)."""
    return [
        t for t in trials
        if all((t[a][p] or {}).get("status") == READY for a in ALGORITHMS for p in PHASES)
    ]  # fmt: skip


def _summary(trials: list[dict]) -> dict:
    summary = {}
    for alg in ALGORITHMS:
        s = {}
        ok = [t for t in trials if all((t[alg][p] or {}).get("status") == READY for p in PHASES)]
        s["success_rate"] = len(ok) / len(trials)
        for phase in PHASES:
            done = [t[alg][phase] for t in trials if (t[alg][phase] or {}).get("status") == READY]
            s[phase] = {m: _stats([d[m] for d in done]) for m in METRICS}
            tried = [t[alg][phase] for t in trials if t[alg][phase] is not None]
            s[phase]["plan_time_s"] = _stats([d["plan_time_s"] for d in tried])
            s[phase]["failures"] = sorted({d["reason"] for d in tried if d["status"] != READY})
        summary[alg] = s
    summary["ratio"] = _ratios(_paired(trials))
    return summary


def _ratios(both: list[dict]) -> dict:
    """T-RRT / RRTConnect ratios of the totals over trials both planners solved, and the
    share of RRTConnect's cost spent in phases where neither planner searched (the straight
    edge was free): both planners then return that edge, deformed only by T-RRT's
    perturbation, so the cost ratio cannot fall much below this share (module docstring)."""

    def total(alg, metric):
        return float(sum(t[alg][p][metric] for t in both for p in PHASES))

    def ratio(metric):
        den = total("rrtconnect", metric)
        return total("trrt", metric) / den if den > 0 else None

    free = [
        t["rrtconnect"][p]["cost"]
        for t in both
        for p in PHASES
        if not any(t[a][p]["searched"] for a in ALGORITHMS)
    ]
    den = total("rrtconnect", "cost")
    optimum = None
    if both and all("optimum_cost" in t[a][p] for t in both for a in ALGORITHMS for p in PHASES):
        best = sum(min(t[a][p]["optimum_cost"] for a in ALGORITHMS) for t in both for p in PHASES)
        optimum = best / den if den > 0 else None
    return {
        "paired_trials": len(both),
        "free_edge_cost_share": float(sum(free)) / den if den > 0 else None,
        "cost_optimum_over_rrtconnect": optimum,
        "cost_trrt_over_rrtconnect": ratio("cost"),
        "work_trrt_over_rrtconnect": ratio("mechanical_work"),
        "execution_trrt_over_rrtconnect": ratio("execution_s"),
        "plan_time_trrt_over_rrtconnect": ratio("plan_time_s"),
        "clearance_trrt_over_rrtconnect": (
            _mean_clearance(both, "trrt") / _mean_clearance(both, "rrtconnect") if both else None
        ),
    }  # fmt: skip


def _mean_clearance(trials: list[dict], alg: str) -> float:
    return float(np.mean([min(t[alg][p]["min_human_clearance"] for p in PHASES) for t in trials]))


def _print(summary: dict, n: int, criterion: str) -> None:
    print(f"planning benchmark, {n} trials (pick then give; half cluttered), T-RRT smoothing")
    print(f"criterion {criterion}")
    for title, part in (("all trials", summary), ("human beside the route", summary["beside"])):
        _print_algorithms(part, title)
    for key, title in (
        ("ratio", "all trials"),
        ("ratio_beside", "human beside the route"),
        ("ratio_blocked", "straight edge blocked (a search ran in a phase)"),
    ):
        print(f"\nratios T-RRT / RRTConnect, {title}:")
        for k, v in summary[key].items():
            print(f"  {k}: {v if v is None or isinstance(v, int) else round(float(v), 3)}")


def _print_algorithms(summary: dict, title: str) -> None:
    for alg in ALGORITHMS:
        s = summary[alg]
        print(f"\n{alg}, {title}: success {100 * s['success_rate']:.1f} %")
        for phase in PHASES:
            print(f"  {phase}: failures {s[phase]['failures']}")
            for m in METRICS:
                st = s[phase][m]
                if st["n"]:
                    print(
                        f"    {m:20s} mean {st['mean']:.3f}  min {st['min']:.3f}  "
                        f"max {st['max']:.3f}  std {st['std']:.3f}  (n={st['n']})"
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
    args = parser.parse_args(argv)
    cost = {"weights": args.weights, "distance_power": args.distance_power}
    cost = {k: v for k, v in cost.items() if v is not None}
    from attn_drake.costmaps.maps import load_costmaps

    costmaps = load_costmaps()
    trials = []
    for k in range(args.trials):
        trials.append(run_trial(k, args.seed, costmaps, args.criterion, args.optimum, **cost))
        print(f"trial {k + 1}/{args.trials}", file=sys.stderr, flush=True)
    summary = summarise(trials)
    _print(summary, args.trials, args.criterion)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        flat = _flat(summary)
        flat["trials"] = args.trials
        flat["criterion"] = args.criterion
        flat.update({f"cost.{k}": v for k, v in cost.items()})
        args.json.write_text(json.dumps(flat, indent=1, default=str))
    return summary


if __name__ == "__main__":
    main()
