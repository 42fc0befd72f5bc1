"""The cost-optimising peer (STOMP/TrajOpt-like): a Drake MathematicalProgram from a path.

`optimize_path(path, cost, lower, upper, path_free)` minimises, over the interior via points
of a path (its ends fixed), the eq.-(19) integral along it plus `length_weight` times its
joint-space length, within the joint limits and collision-free: sequential quadratic
programming with a trust region, as TrajOpt (Schulman et al. 2014) does. Each iteration
builds one `MathematicalProgram` over the step d of the K interior via points (K·7
variables): the linearised objective g·d (g: the exact batched central-difference gradient
of `attn_drake.planning.optimize`, plus the length's own gradient), a proximal term
(d·d) / (2 · trust), the joint limits as bounding boxes on x + d and the trust region
|d|∞ ≤ trust as bounds too; it is solved by Drake's default solver for a QP (OSQP or
Clarabel). The step is kept when the true objective falls, the eq.-(19) integral does not
rise above the start's and the whole new path is collision-free (`path_free`: edges at the
planner's `edge_step`); then trust grows ×1.5, else it halves. Collision is handled by
rejection, not by TrajOpt's linearised signed distances: the obstacles here are the
planning scene's (Drake shapes and the humans' capsules), and a rejected step only costs a
smaller trust region. So the result is collision-free, within limits and never costlier
(eq. 19) than the given path: the descent starts from the path resampled to `via` points
(more via points when that resampled path collides; the given path unchanged when every
resampling does), and the given path is returned when the result is costlier than it.

Decision: the start is RRTConnect's smoothed path (the issue: "from RRTConnect's path"); the
benchmark's `optimizer` is RRTConnect's planning time plus this optimisation plus the same
timing and timed check as the planner's (`HumanAwarePlanner.timed`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import MathematicalProgram, Solve

from attn_drake.planning.optimize import _gradient, resample
from attn_drake.planning.smoothing import CostFn, path_cost, path_length

PathFreeFn = Callable[[np.ndarray], bool]


@dataclass
class OptimizerConfig:
    via: int = 8  # interior via points of the first resampling (doubled while it collides)
    iterations: int = 40
    time_limit_s: float = 2.0
    length_weight: float = 0.1  # objective: eq.-19 integral + length_weight · length (rad)
    trust: float = 0.2  # rad, first trust region (max-norm of a via point's step)
    min_trust: float = 2e-3
    resolution: float = 0.05  # rad, the cost integral's sampling (as `path_cost`)

    def validate(self) -> None:
        for name in ("via", "iterations", "time_limit_s", "trust", "min_trust", "resolution"):
            if not getattr(self, name) > 0:
                raise ValueError(f"OptimizerConfig.{name} must be > 0, got {getattr(self, name)}")
        if self.length_weight < 0.0:
            raise ValueError(
                f"OptimizerConfig.length_weight must be >= 0, got {self.length_weight}"
            )


@dataclass
class OptimizeOutcome:
    path: np.ndarray
    start_cost: float  # eq.-19 integral of the given path
    cost: float  # eq.-19 integral of the result
    iterations: int
    accepted: int
    time_s: float


def _length_gradient(x: np.ndarray) -> np.ndarray:
    d = np.diff(x, axis=0)
    u = d / np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]
    g = np.zeros_like(x)
    g[1:-1] = u[:-1] - u[1:]
    return g


def _qp_step(x, g, lower, upper, trust) -> np.ndarray | None:
    """argmin_d g·d + d·d / (2 trust), lower ≤ x + d ≤ upper, |d|∞ ≤ trust (interior only)."""
    k, n = x.shape[0] - 2, x.shape[1]
    prog = MathematicalProgram()
    d = prog.NewContinuousVariables(k * n, "d")
    gi = g[1:-1].reshape(-1)
    prog.AddQuadraticCost(np.eye(k * n) / trust, gi, d, is_convex=True)
    xi = x[1:-1].reshape(-1)
    lo = np.maximum(np.tile(lower, k) - xi, -trust)
    hi = np.minimum(np.tile(upper, k) - xi, trust)
    prog.AddBoundingBoxConstraint(np.minimum(lo, 0.0), np.maximum(hi, 0.0), d)
    result = Solve(prog)
    if not result.is_success():
        return None
    out = np.zeros_like(x)
    out[1:-1] = result.GetSolution(d).reshape(k, n)
    return out


def optimize_path(
    path: np.ndarray,
    cost: CostFn,
    lower: np.ndarray,
    upper: np.ndarray,
    path_free: PathFreeFn,
    config: OptimizerConfig | None = None,
) -> OptimizeOutcome:
    """`path` optimised (module docstring); never raises for a colliding start."""
    c = config or OptimizerConfig()
    c.validate()
    t0 = time.perf_counter()
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    path = np.asarray(path, dtype=float)
    x = None
    for via in (c.via, 2 * c.via, 4 * c.via):
        cand = resample(path, via)
        if np.all(cand >= lower) and np.all(cand <= upper) and path_free(cand):
            x = cand
            break
    if x is None or len(path) < 2:
        value = path_cost(path, cost, c.resolution)
        return OptimizeOutcome(path, value, value, 0, 0, time.perf_counter() - t0)
    start_cost = path_cost(x, cost, c.resolution)
    value = start_cost
    objective = value + c.length_weight * path_length(x)
    trust, accepted, it = c.trust, 0, 0
    while it < c.iterations:
        if trust < c.min_trust or time.perf_counter() - t0 > c.time_limit_s:
            break
        it += 1
        g = _gradient(x, cost, 1e-3, c.resolution) + c.length_weight * _length_gradient(x)
        if np.linalg.norm(g) < 1e-9:
            break
        d = _qp_step(x, g, lower, upper, trust)
        if d is None:
            trust *= 0.5
            continue
        cand = x + d
        cand_value = path_cost(cand, cost, c.resolution)
        cand_objective = cand_value + c.length_weight * path_length(cand)
        if cand_objective < objective - 1e-9 and cand_value <= start_cost and path_free(cand):
            x, value, objective = cand, cand_value, cand_objective
            trust *= 1.5
            accepted += 1
        else:
            trust *= 0.5
    given = path_cost(path, cost, c.resolution)
    if value > given:  # the resampling cut corners into costlier places: keep the given path
        x, value = path, given
    return OptimizeOutcome(x, given, value, it, accepted, time.perf_counter() - t0)
