"""Benchmark: T-RRT vs RRT-Connect on a toy cluttered 7-D problem with an analytic cost.

Configuration space [−2, 2]^7. A slab |q0| < 0.25 separates start and goal except through a
window q1 > 1, q2 < −0.5; 40 seeded random boxes (half-width 0.35) add clutter. The cost is a
unit Gaussian "human" bump (σ = 0.6) centred in the window, so a good path crosses the window
away from its centre. Each planner runs on the same seeds; figures are medians, the cost ratio
is per seed (planner's ∫cost ds / RRT-Connect's), raw and after `smooth` (by cost for all);
t/RRTC is the median planning CPU time over RRT-Connect's (`sims/bench/timing.measure`).

    attn-drake bench trrt [--runs 20]
"""

from __future__ import annotations

import argparse

import numpy as np

from attn_drake.planning.smoothing import path_cost, smooth
from attn_drake.planning.trrt import TRRTConfig, plan_trrt, straight_edge_checker
from attn_drake.sims.bench.timing import measure

LO, HI = np.full(7, -2.0), np.full(7, 2.0)
START = np.array([-1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
GOAL = np.array([1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
BUMP = np.array([0.0, 1.4, -1.0, 0.0, 0.0, 0.0, 0.0])


def make_problem(seed: int = 7):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(LO, HI, size=(200, 7))
    far = np.minimum(
        np.max(np.abs(centres - START), axis=1), np.max(np.abs(centres - GOAL), axis=1)
    )
    centres = centres[far > 0.6][:40]
    half = 0.35

    def is_free(q: np.ndarray) -> bool:
        if abs(q[0]) < 0.25 and not (q[1] > 1.0 and q[2] < -0.5):
            return False
        return not np.any(np.all(np.abs(centres - q) < half, axis=1))

    def cost(qs: np.ndarray) -> np.ndarray:
        d2 = np.sum((np.atleast_2d(qs) - BUMP) ** 2, axis=1)
        return np.exp(-d2 / (2 * 0.6**2))

    return is_free, cost


def run(runs: int) -> None:
    is_free, cost = make_problem()
    edge = straight_edge_checker(is_free, 0.05)
    modes = {
        "RRT-Connect (cost=None)": (None, TRRTConfig(time_limit_s=10.0)),
        "T-RRT bidirectional": (cost, TRRTConfig(time_limit_s=10.0)),
        "T-RRT unidirectional": (cost, TRRTConfig(time_limit_s=10.0, bidirectional=False)),
    }
    results = {}
    for name, (c, base) in modes.items():
        rows = []
        for seed in range(runs):
            cfg = TRRTConfig(**{**base.__dict__, "seed": seed})
            timed = measure(lambda c=c, cfg=cfg: plan_trrt(START, GOAL, LO, HI, is_free, c, cfg))
            out, t_plan = timed.value, timed.cpu_s
            if not out.success:
                rows.append((False, t_plan, np.nan, np.nan, np.nan, out.iterations))
                continue
            rng = np.random.default_rng(seed)
            timed = measure(
                lambda out=out, rng=rng: smooth(
                    out.path, is_free, edge, cost, rng, LO, HI, time_limit_s=5.0
                )
            )
            sm, t_smooth = timed.value, timed.cpu_s
            rows.append(
                (
                    True,
                    t_plan,
                    path_cost(out.path, cost),
                    path_cost(sm, cost),
                    t_smooth,
                    out.iterations,
                )
            )
        results[name] = np.array(rows, dtype=float)
    base = results["RRT-Connect (cost=None)"]
    t_base = np.median(base[:, 1])
    print(f"{runs} runs per planner, toy 7-D slab+window+40 boxes, Gaussian cost bump")
    print(
        f"{'planner':26s} {'success':>7s} {'t_plan':>8s} {'t/RRTC':>6s} {'iters':>7s} "
        f"{'cost':>7s} {'ratio':>6s} {'smoothed':>8s} {'ratio':>6s} {'t_smooth':>8s}"
    )
    for name, r in results.items():
        ok = r[:, 0] == 1
        both = ok & (base[:, 0] == 1)
        print(
            f"{name:26s} {ok.mean():7.0%} {np.median(r[:, 1]):8.3f} "
            f"{np.median(r[:, 1]) / t_base:6.2f} {np.median(r[:, 5]):7.0f} "
            f"{_median(r[ok, 2]):7.3f} {_median(r[both, 2] / base[both, 2]):6.2f} "
            f"{_median(r[ok, 3]):8.3f} {_median(r[both, 3] / base[both, 3]):6.2f} "
            f"{_median(r[ok, 4]):8.3f}"
        )


def _median(x: np.ndarray) -> float:
    return float(np.median(x)) if x.size else float("nan")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="attn-drake bench trrt", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--runs", type=int, default=20)
    run(parser.parse_args(argv).runs)
    return 0


if __name__ == "__main__":
    main()
