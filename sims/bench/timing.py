"""The benchmarks' one timing helper: best of N runs, wall and process CPU time.

These machines are shared (2 cores, other jobs): the fastest of several runs is the least
disturbed, and process CPU time is far less disturbed than wall time. Report a speed as a ratio
to a baseline measured in the same process, absolute figures beside it (DESIGN.md).

    from attn_drake.sims.bench.timing import best_of, measure, us_per_call

    t = best_of(lambda: simulator.AdvanceTo(next_t()), repeat=3)
    t.wall_s, t.cpu_s, t.spread        # fastest run's wall and CPU seconds, worst / best wall
    us = us_per_call(lambda: f(x), calls=1000, repeat=5)   # CPU µs per call, best block
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Best", "Timing", "best_of", "measure", "us_per_call"]


@dataclass(frozen=True)
class Timing:
    """One timed call: wall and process CPU seconds, and what it returned."""

    wall_s: float
    cpu_s: float
    value: Any = None


@dataclass(frozen=True)
class Best:
    """The best of several `Timing`s: `wall_s` / `cpu_s` the minima (each over all runs),
    `runs` every run in order (their `value`s too)."""

    wall_s: float
    cpu_s: float
    runs: tuple[Timing, ...] = field(default=())

    @property
    def spread(self) -> float:
        """Slowest / fastest wall time (1.0 for one run): how disturbed the runs were."""
        walls = [r.wall_s for r in self.runs]
        return max(walls) / min(walls) if walls and min(walls) > 0 else 1.0

    @property
    def value(self) -> Any:
        """The last run's return value."""
        return self.runs[-1].value if self.runs else None


def measure(fn: Callable[[], Any]) -> Timing:
    """Call `fn()` once: its wall and process CPU seconds and its value."""
    wall, cpu = time.perf_counter(), time.process_time()
    value = fn()
    return Timing(time.perf_counter() - wall, time.process_time() - cpu, value)


def best_of(fn: Callable[[], Any], repeat: int = 3, warmup: int = 0) -> Best:
    """Call `fn()` `warmup` times untimed, then `repeat` times timed (at least once): the
    fastest wall and CPU time (each its own minimum) and every run."""
    for _ in range(max(0, warmup)):
        fn()
    runs = tuple(measure(fn) for _ in range(max(1, repeat)))
    return Best(min(r.wall_s for r in runs), min(r.cpu_s for r in runs), runs)


def us_per_call(fn: Callable[[], Any], calls: int, repeat: int = 3, warmup: int = 0) -> float:
    """CPU µs per call of `fn()`: blocks of `calls` calls, the fastest of `repeat` blocks."""
    calls = max(1, int(calls))

    def block() -> None:
        for _ in range(calls):
            fn()

    return 1e6 * best_of(block, repeat, warmup).cpu_s / calls
