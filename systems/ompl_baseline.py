"""Baseline planner: OMPL's RRTConnect (PyPI `ompl` 2.0.1) on the planner's own checkers.

It solves the same problem as `attn_drake.planning.trrt.plan_trrt` (same joint box, same
`is_free`; OMPL validates motions every `edge_resolution` rad, given to OMPL as a fraction of
the space's extent; the solution's edges are re-checked with the planner's `edge_free`) and
returns the same `PlanOutcome`, so the planner smooths and times both alike. RRTConnect knows
no cost: it is the human-unaware reference of the benchmark. Determinism: OMPL's global RNG is
seeded with `seed` before each solve (`ompl.util.RNG.setSeed` is process-wide, so calls
must not interleave across threads).
"""

from __future__ import annotations

import time

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from attn_drake.planning.trrt import OK, PlanOutcome

ou.setLogLevel(ou.LOG_NONE)


def plan_rrtconnect(
    start: np.ndarray,
    goal: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    is_free,
    time_limit_s: float,
    seed: int,
    step: float = 0.2,
    edge_resolution: float = 0.03,
    edge_free=None,
) -> PlanOutcome:
    """RRTConnect from `start` to `goal` in [lower, upper]; never raises for a bad query.

    The returned path's edges are re-checked with `edge_free` when given (OMPL's discrete
    checks use the Euclidean metric); an edge that fails makes the outcome a failure.
    """
    t0 = time.perf_counter()
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    n = len(start)

    def fail(reason: str) -> PlanOutcome:
        return PlanOutcome(False, None, reason, 0, time.perf_counter() - t0)

    for name, q in (("start", start), ("goal", goal)):
        if np.any(q < lower) or np.any(q > upper):
            return fail(f"{name} outside the joint limits")
        if not is_free(q):
            return fail(f"{name} in collision")
    if edge_free is not None and edge_free(start, goal):
        return PlanOutcome(True, np.array([start, goal]), OK, 0, time.perf_counter() - t0)
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    buf = np.empty(n)

    def valid(state) -> bool:
        for i in range(n):
            buf[i] = state[i]
        return bool(is_free(buf))

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(edge_resolution / space.getMaximumExtent())
    s, g = space.allocState(), space.allocState()
    for i in range(n):
        s[i], g[i] = float(start[i]), float(goal[i])
    ss.setStartAndGoalStates(s, g)
    planner = og.RRTConnect(si)
    planner.setRange(step)
    ss.setPlanner(planner)
    left = time_limit_s - (time.perf_counter() - t0)
    if left <= 0.0 or not ss.solve(left) or not ss.haveExactSolutionPath():
        return fail("time limit")
    path = ss.getSolutionPath()
    states = np.array(
        [[path.getState(k)[i] for i in range(n)] for k in range(path.getStateCount())]
    )
    states[0], states[-1] = start, goal
    if edge_free is not None and not all(edge_free(a, b) for a, b in zip(states[:-1], states[1:])):
        return fail("edge in collision")
    return PlanOutcome(True, states, OK, 0, time.perf_counter() - t0, [], len(states))
