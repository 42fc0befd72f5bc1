"""The attentional clock of a behaviour (paper Section 2.2.1, eqs. 8-10, Algorithm 1).

Time is counted in control cycles (10 ms each). `ClockState` holds the cycle counter t, the
cycle t' of the previous activation and the period p. Each cycle the clock ticks (t += 1);
when t - t' reaches p (trigger rho, eq. 9) the perceptual schema runs - an *activation* - the
monitoring function gives a new attention level phi(f_b) (eq. 8) and t' is reset to t (eq. 10).

Decisions:
- The initial period is 1 and t' = 0, so every behaviour's first activation is at cycle 1.
- The clock maps the attention level phi(f_b) to its next period: `AttentionalClock` uses it
  as the period (eq. 10); `FixedPeriod(p)` ignores it and always waits p cycles (p = 1: the
  schema runs every cycle, the non-attentional baseline). The level itself is still reported,
  so a fixed clock changes only how often the behaviour senses, not what it concludes.
- The velocity terms of f_b use the elapsed time (t - t') * 10 ms in seconds.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

from attn_drake.immutable import Immutable

DT = 0.01  # seconds per control cycle


def phi(x: float, p_min: int, p_max: int) -> int:
    """Eq. (8): map a monitoring-function value onto an integer period in [p_min, p_max]."""
    if x >= p_max:
        return p_max
    if x <= p_min:
        return p_min
    return int(math.floor(x))


def rho(t: int, t_last: int, period: int) -> int:
    """Eq. (9): 1 when the period has elapsed since the previous activation."""
    return 1 if t - t_last == period else 0


@dataclass(frozen=True)
class ClockState(Immutable):
    t: int = 0  # cycles since start
    t_last: int = 0  # cycle of the previous activation (t')
    period: int = 1


@dataclass
class AttentionalClock:
    """Eq. (10): the period follows the attention level computed at each activation.

    Clocks are plain dataclasses so a scenario can pick one with a YAML tag
    (`!AttentionalClock {}`, `!FixedPeriod {p: 1}`) through `yaml_load_typed`.
    """

    def validate(self) -> "AttentionalClock":
        return self

    def next_period(self, level: int) -> int:
        return level


@dataclass
class FixedPeriod:
    """A clock with a constant period of `p` cycles (p = 1: sense every cycle)."""

    p: int = 1

    def validate(self) -> "FixedPeriod":
        if not isinstance(self.p, int) or self.p < 1:
            raise ValueError(f"FixedPeriod.p must be an integer >= 1, got {self.p!r}")
        return self

    def next_period(self, level: int) -> int:
        return self.p


Clock = AttentionalClock | FixedPeriod


def advance(
    clock: Clock, state: ClockState, level_of: Callable[[float], int]
) -> tuple[ClockState, int | None]:
    """One cycle (Algorithm 1): tick, and on activation call `level_of(elapsed_s)`.

    Returns the new state and the attention level (None when the schema did not run).
    """
    t = state.t + 1
    if not rho(t, state.t_last, state.period):
        return ClockState(t, state.t_last, state.period), None
    level = level_of((t - state.t_last) * DT)
    return ClockState(t, t, clock.next_period(level)), level
