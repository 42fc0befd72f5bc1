"""Benchmark the costmaps: batched grid lookup vs exact functions, grid build times, error.

Run: python -m attn_drake.sims.bench.costmaps [--build]   (--build: rebuild the 5 cm
reachability grids in a temporary cache and time them; targets: lookup >= 5 M points/s,
reachability build <= 60 s).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np

from attn_drake.costmaps.exact import distance_cost, visibility_cost
from attn_drake.costmaps.maps import CostmapParams, load_costmaps, nominal_distance
from attn_drake.costmaps.reach import human_reachability, robot_reachability
from attn_drake.sims.bench.timing import best_of, measure


def _rate(fn, pts: np.ndarray, repeat: int = 3) -> float:
    """Best points per CPU second of fn(pts) over `repeat` runs (CPU time: the machine may be
    shared, and wall time then counts other processes' turns)."""
    return len(pts) / best_of(lambda: fn(pts), repeat).cpu_s


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--build", action="store_true", help="time a fresh 5 cm grid build")
    parser.add_argument("--points", type=int, default=1_000_000)
    args = parser.parse_args(argv)
    params = CostmapParams()
    out = {}
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; rates per CPU second")
    if args.build:
        with tempfile.TemporaryDirectory() as tmp:
            built = measure(lambda: load_costmaps(params, Path(tmp)))
            maps, out["build_cpu_s"] = built.value, built.cpu_s
        out["build_wall_s"] = dict(maps.build_seconds)
        for name, s in maps.build_seconds.items():
            print(f"build {name:12s} {s:7.2f} s wall")
        print(f"build total CPU {out['build_cpu_s']:.2f} s (all four grids)")
    else:
        maps = load_costmaps(params)
    rng = np.random.default_rng(0)
    h = params.human.height
    head, feet = np.array([0, 0, 0.392 * h]), np.array([0, 0, -0.543 * h])
    for name, grid, exact in [
        ("distance", maps.distance, lambda p: distance_cost(p, head, feet)),
        ("visibility", maps.visibility, lambda p: visibility_cost(p, np.zeros(3), [1, 0, 0])),
        ("human_reach", maps.human_reach, None),
        ("robot_reach", maps.robot_reach, None),
    ]:
        pts = rng.uniform(grid.lower, grid.upper, (args.points, 3))
        g = _rate(grid.lookup, pts)
        line = f"lookup {name:12s} {g / 1e6:6.2f} M points/s"
        if exact is not None:
            e = _rate(exact, pts)
            line += f"   exact {e / 1e6:6.2f} M points/s   grid/exact {g / e:5.2f}"
            sample = pts[:100_000]
            err = np.abs(grid.lookup(sample) - exact(sample))
            line += f"   |err| max {err.max():.4f} mean {err.mean():.5f}"
        out[name] = g
        print(line)
    assert np.allclose(nominal_distance(head[None], params), 0.0)
    # Lookup error of the reachability grids against the exact GIK at random points.
    for name, grid, exact in [
        ("human_reach", maps.human_reach, lambda p: human_reachability(p, params.human)),
        ("robot_reach", maps.robot_reach, lambda p: robot_reachability(p, params.robot)),
    ]:
        pts = rng.uniform(grid.lower, grid.upper, (4000, 3))
        timed = measure(lambda exact=exact, pts=pts: exact(pts))
        ex, t_exact = timed.value, timed.cpu_s
        gv = grid.lookup(pts)
        both = (ex < 1.0) & (gv < 1.0)
        err = np.abs(gv - ex)[both]
        flips = np.mean((ex < 0.5) != (gv < 0.5))
        print(
            f"error {name:12s} vs exact: |err| median {np.median(err):.4f} "
            f"p95 {np.percentile(err, 95):.4f} (both reachable, {both.sum()} pts); "
            f"K=0.5 decisions differing {100 * flips:.2f} %; "
            f"exact {len(pts) / t_exact:.0f} pts/s CPU"
        )
    return out


if __name__ == "__main__":
    main()
