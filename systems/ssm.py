"""SeparationMonitor: ISO/TS 15066 speed-and-separation monitoring between executive and arm.

A thin adapter over `attn_drake.ssm.monitor`: from the poster (every human, lost ones at
their fail-safe distances), the measured arm and the time scaling's path derivative q'(τ),
it outputs the largest |α| the protective separation allows, as the time scaling's
``alpha_limit`` (applied at the arm's deceleration limit, not the comfort bounds). AVOID's own
protective stop (released, α = 0, not only because the robot is unseen) is passed on as a
limit 0 too, so it also decelerates at the arm's limits. The outputs are computed from the
inputs and the monitor's state, every person's last perceived separations for the running
mean (`attn_drake.ssm.averaged`) and whether their retreat test passed (a retreat moves the
arm once it has passed on each of the window's cycles; no state when every window is 1):
every input is a state output, so there is no algebraic loop and no cycle of delay is
added. A periodic unrestricted update stores each cycle's separations and retreat results:
it runs on the same context as the time scaling's update, before the spatial reasoning's new
assessment is applied, so the stored entry is the perception this cycle's limit was computed
from (the verdict is one cache entry, computed once for the limit and the update), and the
next cycle's outputs read it as the newest earlier one.

.. pydrake_system::

    name: SeparationMonitor
    input_ports:
    - assessment
    - arm_state
    - path_velocity
    - avoid_status (optional)
    - alpha_command (optional)
    - progress (optional)
    - trajectory (optional)
    output_ports:
    - alpha_limit
    - ssm_numbers

``trajectory`` and ``progress`` (the time scaling's: the trajectory it runs, τ and α_s) and
``alpha_command`` (the executive's α) give the arm's path ahead for the retreat test
(`attn_drake.ssm.retreat_clear`): in every direction it runs or is commanded to (both while
it still decelerates one way), forward when neither is known.

``ssm_numbers`` (`attn_drake.signals.SSM`, logged as ``log.ssm``): S_p, separation (of the
deciding human, the running mean the clamp used), the limit, v₁ (the largest arm-point speed
at α = 1) and the deciding human's index in the poster (the scenario's order), NaN where no
human decides.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from attn_drake import lwr
from attn_drake.assessment import Assessment
from attn_drake.behaviors import Avoid, avoid_distance, in_final_approach
from attn_drake.clock import DT
from attn_drake.geometry import lwr_chain_points
from attn_drake.params import AttentionParams
from attn_drake.signals import SSM
from attn_drake.ssm import (
    RETREAT_LOOKAHEAD_S,
    SafetyConfig,
    Separation,
    averaging_window,
    monitor,
    point_speeds,
    retreat_clear,
    stop_rate,
)


class SeparationMonitor(LeafSystem):
    """The speed-and-separation monitor (module docstring).

    Args:
        config: `SafetyConfig`.
        params: the attention parameters (AVOID's handover exemption and stop).
        robot_base_pose: X_WB of the LWR base.
        reaction_s, z_d: per human name, T_r (s) and Z_d (m) (from the tracker's latency and
            noise), in the poster's order.
        time_step: the control cycle (s).
    """

    def __init__(
        self,
        config: SafetyConfig,
        params: AttentionParams,
        robot_base_pose: RigidTransform,
        reaction_s: dict[str, float],
        z_d: dict[str, float],
        time_step: float = DT,
    ):
        super().__init__()
        config.validate()
        self._config, self._params = config, params
        self._avoid = Avoid(params)
        X = robot_base_pose.GetAsMatrix4()
        self._R, self._p = X[:3, :3].copy(), X[:3, 3].copy()
        self._reaction, self._z_d = dict(reaction_s), dict(z_d)
        self._dt, self._names = time_step, list(reaction_s)
        v_h = config.near_human_speed
        self._windows = {n: averaging_window(z, v_h, time_step) for n, z in self._z_d.items()}
        self._kept = max(self._windows.values(), default=1) - 1  # earlier cycles read
        # [per human kept separations, then per human kept retreat test results (1 passed,
        # 0 not), oldest first]
        if self._kept:
            initial = np.full(2 * len(self._names) * self._kept, np.nan)
            self._history = self.DeclareDiscreteState(initial)
            self.DeclarePeriodicUnrestrictedUpdateEvent(time_step, 0.0, self._store)
        self._assessment = self.DeclareAbstractInputPort(
            "assessment", AbstractValue.Make(Assessment())
        )
        self._arm = self.DeclareVectorInputPort("arm_state", 2 * lwr.NUM_JOINTS)
        self._path = self.DeclareVectorInputPort("path_velocity", lwr.NUM_JOINTS)
        self._avoid_status = self.DeclareAbstractInputPort(
            "avoid_status", AbstractValue.Make(object())
        )
        self._command = self.DeclareVectorInputPort("alpha_command", 1)
        self._progress = self.DeclareVectorInputPort("progress", 4)
        self._trajectory = self.DeclareAbstractInputPort("trajectory", AbstractValue.Make(None))
        self._verdict = self.DeclareCacheEntry(
            "the monitor's verdict",
            ValueProducer(
                allocate=AbstractValue.Make((Separation(), 0.0)).Clone, calc=self._calc_verdict
            ),
            prerequisites_of_calc={self.all_input_ports_ticket(), self.xd_ticket()},  # no time
        )
        numbers = self.DeclareVectorOutputPort("ssm_numbers", len(SSM), self._calc_numbers)
        self.DeclareVectorOutputPort(
            "alpha_limit",
            1,
            lambda context, out: out.SetAtIndex(0, numbers.Eval(context)[2]),
        )

    def _calc_verdict(self, context, value) -> None:
        """(`attn_drake.ssm.monitor`'s verdict, v₁) of this cycle, for the outputs and the
        update alike."""
        a = self._assessment.Eval(context)
        q = self._arm.Eval(context)[: lwr.NUM_JOINTS]
        q_prime = self._path.Eval(context)
        chain = lwr_chain_points(q, self._R, self._p)  # one chain at q for all that need it
        v1, tool_velocity = point_speeds(q, q_prime, self._R, self._p, chain=chain)
        rate = stop_rate(q_prime, self._config.stop_accel)
        ahead = []  # the path ahead, looked up at the first human's retreat test

        def retreat(h, clear_of, slack):
            if not ahead:
                ahead.append(self._path_ahead(context))
            if ahead[0] is None:
                return None
            return retreat_clear(chain, ahead[0], h.body_terms, clear_of, slack)

        verdict = monitor(
            a,
            v1,
            tool_velocity,
            rate,
            self._config,
            self._params.avoid,
            self._reaction,
            self._z_d,
            retreat,
            *self._past(context),
        )
        value.set_value((verdict, v1))

    def _calc_numbers(self, context, output: BasicVector) -> None:
        a = self._assessment.Eval(context)
        verdict, v1 = self._verdict.Eval(context)
        limit = verdict.limit
        if self._avoid_status.HasValue(context):
            s = self._avoid_status.Eval(context)
            if s.released and s.alpha == 0.0 and not self._avoid.blind_only(s.sigma):
                limit = 0.0
        s_p = verdict.s_p if verdict.human is not None else math.nan
        names = [h.name for h in a.humans]
        who = names.index(verdict.human) if verdict.human in names else math.nan
        output.SetFromVector(np.array([s_p, verdict.separation, limit, v1, who]))

    def _separations(self, a: Assessment) -> np.ndarray:
        """Every human's separation this cycle as the monitor averages it, in the poster's
        order: NaN unless tracked and not in hand-over mode (a mean over a lost person's
        fail-safe distances, or over a hand-over's exempt ones, would mix distances of
        another kind into the first cycles after it)."""
        out = np.full(len(self._names), np.nan)
        avoid = self._params.avoid
        for h in a.humans:
            if h.tracked and h.name in self._names and not in_final_approach(a, h, avoid):
                d, _ = avoid_distance(a, h, avoid)
                out[self._names.index(h.name)] = 0.0 if d is None else d
        return out

    def _store(self, context, state) -> None:
        """Append this cycle's separations and retreat test results to every human's history
        (module docstring)."""
        x = context.get_discrete_state(self._history).get_value()
        shape = (2, len(self._names), self._kept)
        rows = x.reshape(shape).copy()
        rows[:, :, :-1] = rows[:, :, 1:]
        rows[0, :, -1] = self._separations(self._assessment.Eval(context))
        passed = self._verdict.Eval(context)[0].retreats
        rows[1, :, -1] = [float(name in passed) for name in self._names]
        state.get_mutable_discrete_state(self._history).SetFromVector(rows.ravel())

    def _past(self, context) -> tuple:
        """(past, windows, period, passes) for `monitor`: each human's last `kept`
        separations stored, the consecutive ones only (oldest first), and the number of
        cycles in a row before this one that their retreat test passed."""
        if not self._kept:
            return None, None, self._dt, None
        x = context.get_discrete_state(self._history).get_value()
        seps, bits = x.reshape(2, len(self._names), self._kept).tolist()
        past, passes = {}, {}
        for name, row, passed in zip(self._names, seps, bits, strict=True):
            j = len(row)
            while j > 0 and row[j - 1] == row[j - 1]:  # back to the last NaN (NaN != NaN)
                j -= 1
            past[name] = row[j:]
            j = len(passed)
            while j > 0 and passed[j - 1] == 1.0:
                j -= 1
            passes[name] = len(passed) - j
        return past, self._windows, self._dt, passes

    def _path_ahead(self, context) -> list | None:
        """The arm chains `RETREAT_LOOKAHEAD_S` ahead on the trajectory being run, in each
        direction it runs or is commanded to (module docstring); None without a trajectory."""
        if not self._trajectory.HasValue(context) or not self._progress.HasValue(context):
            return None
        trajectory = self._trajectory.Eval(context)
        tau, duration, alpha_s, _ = self._progress.Eval(context).tolist()
        if trajectory is None:
            return None
        signs = {math.copysign(1.0, alpha_s)} if alpha_s != 0.0 else set()
        if self._command.HasValue(context):
            alpha = float(self._command.Eval(context)[0])
            if alpha != 0.0:
                signs.add(math.copysign(1.0, alpha))
        return [
            lwr_chain_points(
                trajectory.value(min(duration, max(0.0, tau + sign * dt))), self._R, self._p
            )
            for sign in sorted(signs) or (1.0,)
            for dt in RETREAT_LOOKAHEAD_S
        ]
