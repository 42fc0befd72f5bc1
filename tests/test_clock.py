"""The attentional clock: eqs. (8)-(10) with Algorithm 1's cycle semantics."""

import itertools

import pytest
from hypothesis import given
from hypothesis import strategies as st

from attn_drake.clock import DT, AttentionalClock, ClockState, FixedPeriod, advance, phi, rho


@pytest.mark.parametrize(
    "x, expected",
    [(-3.0, 1), (1.0, 1), (1.2, 1), (2.0, 2), (2.99, 2), (9.99, 9), (10.0, 10), (42.0, 10)],
)
def test_phi_floors_into_range(x, expected):
    assert phi(x, 1, 10) == expected


def test_rho_fires_only_at_equality():
    assert rho(13, 10, 3) == 1
    assert rho(12, 10, 3) == 0
    assert rho(14, 10, 3) == 0


def _run(clock, levels, cycles):
    """Run `cycles` cycles, feeding the levels in order; return activation cycles and elapsed."""
    state, fired, elapsed = ClockState(), [], []
    feed = iter(levels)

    def level_of(seconds):
        elapsed.append(round(seconds / DT))
        return next(feed)

    for _ in range(cycles):
        state, level = advance(clock, state, level_of)
        if level is not None:
            fired.append(state.t)
    return fired, elapsed, state


def test_hand_worked_attentional_sequence():
    # First activation at cycle 1 (initial period 1); level 3 -> next at 4; level 2 -> 6;
    # level 5 -> 11; level 1 -> 12, 13, ...
    fired, elapsed, state = _run(AttentionalClock(), [3, 2, 5, 1, 1, 1], 13)
    assert fired == [1, 4, 6, 11, 12, 13]
    assert elapsed == [1, 3, 2, 5, 1, 1]
    assert state.period == 1 and state.t_last == 13


def test_fixed_period_ignores_level():
    fired, _, state = _run(FixedPeriod(4), [1] * 10, 13)
    assert fired == [1, 5, 9, 13]
    assert state.period == 4
    fired, _, _ = _run(FixedPeriod(1), [10] * 20, 7)
    assert fired == [1, 2, 3, 4, 5, 6, 7]


def test_fixed_period_rejects_bad_p():
    assert FixedPeriod(3).validate() == FixedPeriod(3)
    with pytest.raises(ValueError, match="FixedPeriod.p must be an integer >= 1, got 0"):
        FixedPeriod(0).validate()


@given(st.lists(st.floats(-50, 50, allow_nan=False), min_size=1, max_size=60))
def test_period_always_in_range_and_fires_at_period(values):
    state = ClockState()
    feed = itertools.cycle(values)
    for _ in range(300):
        before = state
        state, level = advance(AttentionalClock(), state, lambda s: phi(next(feed), 1, 10))
        assert 1 <= state.period <= 10
        due = before.t + 1 - before.t_last == before.period
        assert (level is not None) == due
        if level is not None:
            assert state.t_last == state.t and state.period == level
        else:
            assert state.t - state.t_last < state.period


@given(st.floats(0.0, 6.0, allow_nan=False), st.floats(-20.0, 20.0, allow_nan=False))
def test_constant_input_reaches_fixed_period(distance, gain):
    """A still target: f depends on the velocity, which is 0 after the first activation."""
    state, last = ClockState(), None
    periods = []
    for _ in range(100):

        def level_of(seconds, last=last):
            v = 0.0 if last is None else (distance - last) / seconds
            return phi(4.5 * distance + gain * v - 11.5, 1, 10)

        state, level = advance(AttentionalClock(), state, level_of)
        if level is not None:
            last = distance
            periods.append(state.period)
    assert len(set(periods)) == 1
    assert periods[0] == phi(4.5 * distance - 11.5, 1, 10)
