"""A local optimum of the eq.-(19) path cost near a path: the planners' yardstick.

`descend` moves the interior via points of a path down the gradient of `path_cost` (without a
cost: of the length), estimated by central finite differences, with a backtracking line
search; a step is taken only if the whole path stays collision-free (`path_free`) and within
the joint limits, so the result is a path a planner could return, never costlier than its
input. The finite differences are batched: moving via point i changes only its two segments,
whose samples (the base path's count per segment, so the estimate is smooth) for all 2·7·K
perturbations go to the cost in one call.

`optimise_path` resamples a path to evenly spaced via points first and descends until it
stalls: sims/bench/planning.py (`--optimum`) runs it from every path a planner returned, to
measure how far the cost could fall near the planners' paths (same ends, same homotopy).
Decision: not a smoothing stage of the planner. Tried as one (15 steps, 0.15 s cap, after the
perturbation): the bench's mean costs moved by < 1 %, and the tighter paths made 2 % of the
timed trajectories graze obstacles.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from attn_drake.planning.smoothing import CostFn, path_cost, path_length

PathFreeFn = Callable[[np.ndarray], bool]


def resample(path: np.ndarray, via: int) -> np.ndarray:
    """The path's ends and `via` interior points evenly spaced along it by arc length."""
    path = np.asarray(path, dtype=float)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    s = np.linspace(0.0, cum[-1], via + 2)
    return np.stack([np.interp(s, cum, path[:, j]) for j in range(path.shape[1])], axis=1)


def _criterion(cost: CostFn | None, resolution: float) -> Callable[[np.ndarray], float]:
    return path_length if cost is None else (lambda p: path_cost(p, cost, resolution))


def _gradient(x: np.ndarray, cost: CostFn | None, h: float, resolution: float) -> np.ndarray:
    """Central-difference gradient of the criterion w.r.t. the interior via points."""
    k, n = x.shape
    grad = np.zeros_like(x)
    if cost is None:  # length: the exact gradient, sum of the unit vectors into each via point
        d = np.diff(x, axis=0)
        u = d / np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]
        grad[1:-1] = u[:-1] - u[1:]
        return grad
    seg = np.linalg.norm(np.diff(x, axis=0), axis=1)
    counts = np.maximum(1, np.ceil(seg / resolution)).astype(int)
    u = [np.linspace(0.0, 1.0, c + 1) for c in counts]
    queries, spans = [], []
    for i in range(1, k - 1):
        for j in range(n):
            for sign in (1.0, -1.0):
                q = x[i].copy()
                q[j] += sign * h
                a = x[i - 1] + (q - x[i - 1]) * u[i - 1][:, None]
                b = q + (x[i + 1] - q) * u[i][:, None]
                la, lb = np.linalg.norm(q - x[i - 1]), np.linalg.norm(x[i + 1] - q)
                spans.append((len(a), len(b), la, lb))
                queries += [a, b]
    c = np.asarray(cost(np.concatenate(queries)), dtype=float)
    values, at = [], 0
    for na, nb, la, lb in spans:
        ca, cb = c[at : at + na], c[at + na : at + na + nb]
        at += na + nb
        values.append(
            la / (na - 1) * np.sum(0.5 * (ca[:-1] + ca[1:]))
            + lb / (nb - 1) * np.sum(0.5 * (cb[:-1] + cb[1:]))
        )
    v = np.asarray(values).reshape(k - 2, n, 2)
    grad[1:-1] = (v[..., 0] - v[..., 1]) / (2.0 * h)
    return grad


def descend(
    path: np.ndarray,
    cost: CostFn | None,
    lower: np.ndarray,
    upper: np.ndarray,
    path_free: PathFreeFn,
    iterations: int = 30,
    time_limit_s: float = 0.3,
    h: float = 1e-3,
    resolution: float = 0.05,
    step: float = 0.05,
) -> np.ndarray:
    """`path` with its interior via points moved down the criterion's gradient (module
    docstring); `step` (rad) is the first trial step, doubled after a success."""
    if iterations < 0 or not h > 0.0 or not step > 0.0:
        raise ValueError(f"need iterations >= 0, h > 0, step > 0; got {iterations}, {h}, {step}")
    x = np.array(path, dtype=float)
    if len(x) < 3:
        return x
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    crit = _criterion(cost, resolution)
    best, t0 = crit(x), time.perf_counter()
    for _ in range(iterations):
        if time.perf_counter() - t0 > time_limit_s:
            break
        grad = _gradient(x, cost, h, resolution)
        norm = np.linalg.norm(grad)
        if norm < 1e-9:
            break
        while step > 1e-4:  # backtracking: the largest step that lowers the criterion
            cand = x - step * grad / norm
            cand[1:-1] = np.clip(cand[1:-1], lower, upper)
            value = crit(cand)
            if value < best - 1e-12 and path_free(cand):
                x, best, step = cand, value, 2.0 * step
                break
            step *= 0.5
        else:
            break
    return x


def optimise_path(
    path: np.ndarray,
    cost: CostFn | None,
    lower: np.ndarray,
    upper: np.ndarray,
    path_free: PathFreeFn,
    via: int = 6,
    iterations: int = 100,
) -> np.ndarray | None:
    """`path` resampled to `via` interior via points, then `descend`ed with no time limit;
    None if the resampled path is not free."""
    if via < 1:
        raise ValueError(f"via must be >= 1, got {via}")
    x = resample(path, via)
    if not path_free(x):
        return None
    return descend(x, cost, lower, upper, path_free, iterations, time_limit_s=np.inf)
