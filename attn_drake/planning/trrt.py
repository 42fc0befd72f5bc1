"""T-RRT: RRT on a configuration-space costmap (Jaillet, Cortés, Siméon 2010), Drake-free.

Each tree grows by one `step` toward a uniform sample (or, with probability `goal_bias`, toward
the other end). A new node is kept only if its edge is free and it passes
  * the *transition test* — downhill or flat moves always pass; a climb of Δc passes with
    probability exp(−Δc / (K·T)), K the cost range seen so far (max − min over the tree nodes,
    the ends and 64 uniform samples drawn at the start, ≥ 1e-9), T the tree's temperature.
    After an accepted climb T ← T / factor^(Δc / (0.1 K)) (tiny climbs barely cool it);
    after every `max_failures` + 1 rejections T ← T · factor. Decision: accepted climbs do not
    reset the rejection count; with a reset, the many tiny accepted climbs of a nearly flat
    landscape kept the count from ever reaching `max_failures`, and T only ever fell (to
    ≈1e-3 · K on `sims/bench/trrt.py`, where the tree then could not climb at all);
  * the *minimal-expansion control* — an extension is a refinement when the sample lies within
    one step of its nearest node; refinements are refused while #refinements / #frontier
    extensions exceeds `refinement_ratio`, so the tree keeps exploring instead of filling in
    valleys it already covers.
Bidirectional mode (default) grows a tree from each end, alternating; after each extension the
other tree greedily steps toward the new node (each step checked like an extension, with that
tree's temperature) and the trees are joined when it gets there.

With `cost=None` there is no transition test and no expansion control: bidirectional mode is
RRT-Connect, unidirectional mode is RRT with goal bias. Randomness comes only from `seed`, so a
run that stops on `max_iterations` is reproducible (one stopped by `time_limit_s` may not be).

Decision: `time_limit_s` is the process's CPU time (`time.process_time`), not wall time. On
the 2-core machine loaded by other jobs (load average 6-10) a 2 s wall limit gave T-RRT a
fraction of its iterations and 2 of 53 feasible gives failed "no path within time limit"
(sims/bench/planning.py); a CPU budget is the same search on a quiet or a loaded machine
(the wall time it takes grows with the load). `PlanOutcome.time_s` stays wall time.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

CostFn = Callable[[np.ndarray], np.ndarray]
FreeFn = Callable[[np.ndarray], bool]
EdgeFn = Callable[[np.ndarray, np.ndarray], bool]

OK = "ok"


@dataclass
class TRRTConfig:
    max_iterations: int = 20000
    time_limit_s: float = 2.0  # CPU seconds of this process (module docstring)
    step: float = 0.2  # rad, extension step
    goal_bias: float = 0.1
    init_temperature: float = 0.1  # relative to the cost range K (see module docstring)
    temperature_factor: float = 2.0
    max_failures: int = 20
    refinement_ratio: float = 0.1
    bidirectional: bool = True
    edge_resolution: float = 0.05  # rad, spacing of the straight-line edge checks
    max_cost: float | None = None  # configurations costlier than this are refused
    seed: int = 0

    def validate(self) -> None:
        positive = {
            "max_iterations": self.max_iterations,
            "time_limit_s": self.time_limit_s,
            "step": self.step,
            "init_temperature": self.init_temperature,
            "edge_resolution": self.edge_resolution,
        }
        for name, value in positive.items():
            if not value > 0:
                raise ValueError(f"TRRTConfig.{name} must be > 0, got {value!r}")
        if not 0.0 <= self.goal_bias <= 1.0:
            raise ValueError(f"TRRTConfig.goal_bias must lie in [0, 1], got {self.goal_bias!r}")
        if not self.temperature_factor > 1.0:
            raise ValueError(
                f"TRRTConfig.temperature_factor must be > 1, got {self.temperature_factor!r}"
            )
        if self.max_failures < 0:
            raise ValueError(f"TRRTConfig.max_failures must be >= 0, got {self.max_failures!r}")
        if not self.refinement_ratio >= 0.0:
            raise ValueError(
                f"TRRTConfig.refinement_ratio must be >= 0, got {self.refinement_ratio!r}"
            )


@dataclass
class PlanOutcome:
    success: bool
    path: np.ndarray | None  # (K, n) via points, start first, goal last
    reason: str  # "ok" or why not
    iterations: int
    time_s: float
    temperature_history: list[float] = field(default_factory=list)  # start tree, per test
    num_nodes: int = 0


class TransitionTest:
    """The T-RRT transition test with its adaptive temperature (one per tree)."""

    def __init__(self, temperature: float, factor: float, max_failures: int):
        self.temperature = temperature
        self.factor = factor
        self.max_failures = max_failures
        self.failures = 0

    def __call__(self, c_from: float, c_to: float, cost_range: float, u: float) -> bool:
        """Accept the move c_from -> c_to? `u` is a uniform draw in [0, 1)."""
        if c_to <= c_from:
            return True
        dc = c_to - c_from
        if u < np.exp(-dc / (cost_range * self.temperature)):
            self.temperature /= self.factor ** (dc / (0.1 * cost_range))
            self.temperature = max(self.temperature, 1e-12)
            return True
        self.failures += 1
        if self.failures > self.max_failures:
            self.temperature *= self.factor
            self.failures = 0
        return False


def straight_edge_checker(is_free: FreeFn, resolution: float) -> EdgeFn:
    """edge_free(q1, q2): `is_free` at points ≤ `resolution` apart on the segment (q1 excluded)."""

    def edge_free(q1: np.ndarray, q2: np.ndarray) -> bool:
        n = max(1, int(np.ceil(np.max(np.abs(q2 - q1)) / resolution)))
        return all(is_free(q1 + (q2 - q1) * (i / n)) for i in range(1, n + 1))

    return edge_free


class _Tree:
    def __init__(self, root: np.ndarray, root_cost: float, test: TransitionTest | None):
        self.q = np.empty((1024, root.size))
        self.q[0] = root
        self.parent = [-1]
        self.cost = [root_cost]
        self.n = 1
        self.test = test
        self.frontier = 0
        self.refinement = 0

    def add(self, q: np.ndarray, parent: int, cost: float) -> int:
        if self.n == len(self.q):
            self.q = np.concatenate([self.q, np.empty_like(self.q)])
        self.q[self.n] = q
        self.parent.append(parent)
        self.cost.append(cost)
        self.n += 1
        return self.n - 1

    def nearest(self, q: np.ndarray) -> tuple[int, float]:
        d2 = np.sum((self.q[: self.n] - q) ** 2, axis=1)
        i = int(np.argmin(d2))
        return i, float(np.sqrt(d2[i]))

    def branch(self, i: int) -> list[np.ndarray]:
        out = []
        while i >= 0:
            out.append(self.q[i].copy())
            i = self.parent[i]
        return out  # node first, root last


class _Search:
    """Mutable state of one planning query."""

    def __init__(self, start, goal, lower, upper, is_free, edge_free, cost, config, rng):
        self.lower, self.upper = lower, upper
        self.is_free, self.edge_free, self.cost_fn = is_free, edge_free, cost
        self.config, self.rng = config, rng
        self.cost_mode = cost is not None
        if self.cost_mode:
            probe = rng.uniform(lower, upper, size=(64, lower.size))
            c = np.asarray(cost(np.vstack([start, goal, probe])), dtype=float)
            self.cmin, self.cmax = float(np.min(c)), float(np.max(c))
            c_start, c_goal = float(c[0]), float(c[1])
        else:
            c_start = c_goal = 0.0
        self.trees = [
            _Tree(start, c_start, self._new_test()),
            _Tree(goal, c_goal, self._new_test()),
        ]
        self.history: list[float] = []

    def _new_test(self) -> TransitionTest | None:
        if not self.cost_mode:
            return None
        c = self.config
        return TransitionTest(c.init_temperature, c.temperature_factor, c.max_failures)

    @property
    def cost_range(self) -> float:
        return max(self.cmax - self.cmin, 1e-9)

    def endpoint_cost_error(self) -> str:
        """Why the start or goal is too costly for `max_cost` ("" when neither is)."""
        if self.cost_mode and self.config.max_cost is not None:
            for name, tree in (("start", self.trees[0]), ("goal", self.trees[1])):
                if tree.cost[0] > self.config.max_cost:
                    return f"{name} cost {tree.cost[0]:.3g} above max_cost"
        return ""

    def outcome(self, path, reason: str, iterations: int, t0: float) -> PlanOutcome:
        """The query's outcome: a success when `path` (start first) is given."""
        nodes = sum(t.n for t in self.trees)
        elapsed = time.perf_counter() - t0
        return PlanOutcome(path is not None, path, reason, iterations, elapsed, self.history, nodes)

    def iterate(self, a: int, b: int, goal: np.ndarray) -> np.ndarray | None:
        """One iteration growing tree `a` (toward a sample, or the other tree's root with
        `goal_bias`): the path when the trees meet (bidirectional) or the goal is reached."""
        c, rng = self.config, self.rng
        ta, tb = self.trees[a], self.trees[b]
        target = (
            tb.q[0].copy() if rng.random() < c.goal_bias else rng.uniform(self.lower, self.upper)
        )
        new = self.extend(ta, target)
        if new is None:
            return None
        if c.bidirectional:
            j = self.connect(tb, ta.q[new])
            if j is None:
                return None
            pa, pb = ta.branch(new), tb.branch(tb.parent[j])
            start_first = (pa, pb) if a == 0 else (pb, pa)
            return np.array(start_first[0][::-1] + start_first[1])
        if np.linalg.norm(ta.q[new] - goal) <= c.step and self._accept(ta, new, goal, tb.cost[0]):
            return np.array(ta.branch(new)[::-1] + [goal])
        return None

    def _cost(self, qs: np.ndarray) -> np.ndarray:
        return np.asarray(self.cost_fn(qs), dtype=float)

    def _accept(self, tree: _Tree, parent: int, q_new: np.ndarray, c_new: float) -> bool:
        """Free edge, cost threshold and transition test for parent -> q_new."""
        max_cost = self.config.max_cost
        if self.cost_mode and max_cost is not None and c_new > max_cost:
            return False
        if not (self.is_free(q_new) and self.edge_free(tree.q[parent], q_new)):
            return False
        if not self.cost_mode:
            return True
        ok = tree.test(tree.cost[parent], c_new, self.cost_range, self.rng.random())
        if tree is self.trees[0]:
            self.history.append(tree.test.temperature)
        if ok:
            self.cmin, self.cmax = min(self.cmin, c_new), max(self.cmax, c_new)
        return ok

    def extend(self, tree: _Tree, target: np.ndarray) -> int | None:
        """One step of `tree` toward `target`; the new node's index, or None."""
        i, d = tree.nearest(target)
        if d < 1e-12:
            return None
        step = self.config.step
        refinement = d <= step
        if self.cost_mode and refinement:
            if tree.refinement > self.config.refinement_ratio * max(tree.frontier, 1):
                return None
        if not refinement:
            tree.frontier += 1
        q_new = target if refinement else tree.q[i] + (target - tree.q[i]) * (step / d)
        c_new = float(self._cost(q_new[None])[0]) if self.cost_mode else 0.0
        if not self._accept(tree, i, q_new, c_new):
            return None
        tree.refinement += refinement
        return tree.add(q_new, i, c_new)

    def connect(self, tree: _Tree, target: np.ndarray) -> int | None:
        """Step `tree` greedily toward `target`; the index of the node at `target`, or None."""
        i, d = tree.nearest(target)
        n = max(1, int(np.ceil(d / self.config.step)))
        base = tree.q[i].copy()
        qs = base + (target - base) * (np.arange(1, n + 1) / n)[:, None]
        costs = self._cost(qs) if self.cost_mode else np.zeros(n)
        for q, c in zip(qs, costs):
            if not self._accept(tree, i, q, float(c)):
                return None
            i = tree.add(q, i, float(c))
        return i


def plan_trrt(
    start: np.ndarray,
    goal: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    is_free: FreeFn,
    cost: CostFn | None,
    config: TRRTConfig,
    edge_free: EdgeFn | None = None,
) -> PlanOutcome:
    """Plan from `start` to `goal` inside the box [lower, upper].

    `is_free(q)` checks one configuration, `cost(qs)` maps (N, n) -> (N,) (None: collision
    only), `edge_free(q1, q2)` checks a straight edge (default: `is_free` every
    `config.edge_resolution`). Never raises for an infeasible query: the outcome says why.
    """
    config.validate()
    t0, cpu0 = time.perf_counter(), time.process_time()
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    reason = _query_error(start, goal, lower, upper, is_free)
    if reason:
        return PlanOutcome(False, None, reason, 0, time.perf_counter() - t0)
    edge_free = edge_free or straight_edge_checker(is_free, config.edge_resolution)
    rng = np.random.default_rng(config.seed)
    s = _Search(start, goal, lower, upper, is_free, edge_free, cost, config, rng)
    reason = s.endpoint_cost_error()
    if reason:
        return PlanOutcome(False, None, reason, 0, time.perf_counter() - t0)
    if edge_free(start, goal) and (not s.cost_mode or np.allclose(start, goal)):
        return s.outcome(np.array([start, goal]), OK, 0, t0)
    a, b = 0, 1
    for it in range(1, config.max_iterations + 1):
        if time.process_time() - cpu0 > config.time_limit_s:
            return s.outcome(None, "time limit", it - 1, t0)
        path = s.iterate(a, b, goal)
        if path is not None:
            return s.outcome(path, OK, it, t0)
        if config.bidirectional:
            a, b = b, a
    return s.outcome(None, "iteration limit", config.max_iterations, t0)


def _query_error(start, goal, lower, upper, is_free) -> str:
    """Why the query cannot be planned at all ("" when it can)."""
    for name, q in (("start", start), ("goal", goal)):
        if np.any(q < lower) or np.any(q > upper):
            return f"{name} outside the joint limits"
        if not is_free(q):
            return f"{name} in collision"
    return ""
