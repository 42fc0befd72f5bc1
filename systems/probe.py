"""Probes: numbers from plant outputs and ground truth, for scripted humans and loggers.

(The behaviours, the executive and the spatial reasoning publish their logged numbers
themselves, as state output ports.) A probe has no state: its output is a function of its
inputs.

Speed: every probe of one cycle reads the same arm state and, per human, the same posture.
The probes of one diagram share one `ProbeMemo` (`build_diagram` makes it): the arm's chain
points at q and one finite-difference step ahead (q + 1e-4 v) and their capsule terms, once
per arm state, and the arm x body distance matrix of both chains once per (human, arm state)
(one `terms_matrix` call for both chains: the same numbers as two calls), read by the contact
probe and `ArmMotion`; the contact probe leaves the matrix's whole-body distance in the spatial
reasoning's `DistanceMemo`. These memos hold pure functions of immutable inputs: every output
is the number the probe computed on its own before.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from attn_drake import lwr
from attn_drake.costmaps.assess import DistanceMemo
from attn_drake.geometry import (
    HUMAN_RADIUS_FRACTIONS,
    PairTerms,
    _terms,
    lwr_chain_points,
    stacked_robot_terms,
    terms_matrix,
)
from attn_drake.holding import ROBOT
from attn_drake.human import INTENT_OFFER, INTENT_TAKE, HumanState
from attn_drake.safety_metrics import (
    _FD_STEP,
    CONTACT_COLUMNS,
    HANDS,
    SEGMENTS,
    contact_row,
)
from attn_drake.systems.attention import _input_or


class FramePosition(LeafSystem):
    """World position of one plant frame (e.g. the tool, for a scripted human reaching to it).

    .. pydrake_system::

        name: FramePosition
        input_ports:
        - body_poses
        output_ports:
        - position
    """

    def __init__(self, plant, frame):
        super().__init__()
        self._body = int(frame.body().index())
        self._p_BF = frame.GetFixedPoseInBodyFrame().translation().copy()
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", plant.get_body_poses_output_port().Allocate()
        )
        self.DeclareVectorOutputPort("position", 3, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._poses.Eval(context)[self._body] @ self._p_BF)


class ContactProbe(LeafSystem):
    """Per body part, the true signed distance of one human to the arm, for the safety figures.

    Output `contact_numbers`: the `safety_metrics.CONTACT_COLUMNS` (`contact_row`): signed
    capsule distance (negative inside) of each human segment to the arm + gripper, which hands
    take part in a handover (intent offer/take), the gripper's distance to the body and the
    arm's approach speed toward the body. Ground-truth posture, measured arm.

    .. pydrake_system::

        name: ContactProbe
        input_ports:
        - human_state
        - arm_state
        output_ports:
        - contact_numbers
    """

    def __init__(self, name: str, base_xyz, memo: ProbeMemo | None = None):
        super().__init__()
        self._p_WB = tuple(float(v) for v in base_xyz)
        self._memo = memo or ProbeMemo()
        self._human = self.DeclareAbstractInputPort(
            "human_state", AbstractValue.Make(HumanState(name))
        )
        self._arm = self.DeclareVectorInputPort("arm_state", 2 * lwr.NUM_JOINTS)
        self.DeclareVectorOutputPort("contact_numbers", len(CONTACT_COLUMNS), self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        x, h, memo = self._arm.Eval(context), self._human.Eval(context), self._memo
        arm = memo.arm(x, self._p_WB)
        m = memo.pair(h, arm)
        if m is None:  # a non-finite end: the plain computation, NaN where unknown
            n = lwr.NUM_JOINTS
            terms = memo.human_pair_terms(h)
            output.SetFromVector(contact_row(x[:n], x[n:], h, self._p_WB, terms))
            return
        # `safety_metrics.contact_row` from the shared matrix of both chains.
        k = len(m) // 2
        m0, m1 = m[:k], m[k:]
        handover = [float(h.intents.get(s) in (INTENT_OFFER, INTENT_TAKE)) for s in HANDS]
        d0, d1 = np.fmin.reduce(m0, axis=None), np.fmin.reduce(m1, axis=None)
        memo.distances.remember(arm.chain, h, float(d0))  # = `body_distance` (all ends finite)
        output.SetFromVector(
            [
                *m0.min(axis=0).tolist(),
                *handover,
                float(np.fmin.reduce(m0[4])),
                (d0 - d1) / _FD_STEP,
            ]
        )


class ArmMotion(LeafSystem):
    """The arm's speed: `arm_motion` = [tool speed, fastest chain point's speed] (m/s), from the
    measured joint positions and velocities (`safety_metrics.chain_speeds`).

    .. pydrake_system::

        name: ArmMotion
        input_ports:
        - arm_state
        output_ports:
        - arm_motion
    """

    def __init__(self, base_xyz, memo: ProbeMemo | None = None):
        super().__init__()
        self._p_WB = tuple(float(v) for v in base_xyz)
        self._memo = memo or ProbeMemo()
        self._arm = self.DeclareVectorInputPort("arm_state", 2 * lwr.NUM_JOINTS)
        self.DeclareVectorOutputPort("arm_motion", 2, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        speeds = self._memo.arm(self._arm.Eval(context), self._p_WB).speeds  # = `chain_speeds`
        output.SetFromVector([speeds[-1], speeds.max()])


class ObjectProbe(LeafSystem):
    """Where the objects are and who holds them: `objects` = per object (in the given order)
    x, y, z of its body origin (world) and its holder (0 nobody, 1 the robot, 2 a human).

    .. pydrake_system::

        name: ObjectProbe
        input_ports:
        - body_poses
        - held_by
        output_ports:
        - objects
    """

    def __init__(self, plant, bodies: dict):
        super().__init__()
        self._names = list(bodies)
        self._index = [int(b.index()) for b in bodies.values()]
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", plant.get_body_poses_output_port().Allocate()
        )
        self._held = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))
        self.DeclareVectorOutputPort("objects", 4 * len(self._names), self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        poses = self._poses.Eval(context)
        held = _input_or(self._held, context, {})  # one Eval (HasValue would be a second)
        out = []
        for name, i in zip(self._names, self._index):
            who = held.get(name)
            out += [*poses[i].translation(), 0.0 if not who else 1.0 if who == ROBOT else 2.0]
        output.SetFromVector(out)


class _Arm(NamedTuple):
    """One arm state's points: `chain` = `lwr_chain_points(q)` and `ahead` at q + 1e-4 v
    (world), `terms` = `stacked_robot_terms(chain, ahead)` (None if not finite) and `speeds`
    = `chain_speeds(q, v)`."""

    key: tuple
    chain: list
    ahead: list
    terms: PairTerms | None
    speeds: np.ndarray


class ProbeMemo:
    """What the probes of one diagram share (module docstring): the last arm state's `_Arm`;
    per human name, the last state object's pair terms and its distance matrix to the last arm
    state; `distances`, the spatial reasoning's memo."""

    def __init__(self, distances: DistanceMemo | None = None):
        self.distances = distances or DistanceMemo()
        self._arm: _Arm | None = None
        self._pairs: dict = {}  # human name -> [HumanState, its pair terms, arm key, matrix]

    def arm(self, x, p_WB: tuple) -> _Arm:
        """The `_Arm` of arm state x (q, v)."""
        x = np.asarray(x, dtype=float)
        key = (x.tobytes(), p_WB)
        last = self._arm
        if last is not None and last.key == key:
            return last
        n = lwr.NUM_JOINTS
        q, v = x[:n], x[n:]
        chain = lwr_chain_points(q, p_WB=p_WB)
        ahead = lwr_chain_points(q + _FD_STEP * v, p_WB=p_WB)
        speeds = np.linalg.norm(np.array(ahead) - np.array(chain), axis=1) / _FD_STEP
        self._arm = arm = _Arm(key, chain, ahead, stacked_robot_terms(chain, ahead), speeds)
        return arm

    def human_pair_terms(self, h: HumanState) -> PairTerms | None:
        """`pair_terms(*human_segments(h), 1)` (`segment_terms`)."""
        memo = self._pairs.get(h.name)
        if memo is None or memo[0] is not h:
            self._pairs[h.name] = memo = [h, segment_terms(h), None, None]
        return memo[1]

    def pair(self, h: HumanState, arm: _Arm) -> np.ndarray | None:
        """Signed distances (10, `SEGMENTS`) of the arm's capsules at `chain` (rows 0-4) and
        at `ahead` (rows 5-9) to the body of `h` (`safety_metrics.distance_matrix` of each
        chain); None if a capsule end is not finite (then use the plain computation)."""
        human = self.human_pair_terms(h)
        memo = self._pairs[h.name]
        if memo[2] != arm.key:
            m = None if human is None or arm.terms is None else terms_matrix(arm.terms, human)
            memo[2:] = [arm.key, m]
        return memo[3]


def segment_terms(h: HumanState) -> PairTerms | None:
    """`pair_terms(*human_segments(h), 1)` (the `SEGMENTS` of `safety_metrics`, in order) in
    plain floats: the same float operations, without the arrays in between (several times
    faster); None if an end is missing or not finite."""
    H = h.height
    c, s = math.cos(h.yaw), math.sin(h.yaw)
    px, py, pz = _floats(h.pelvis)
    hx, hy = -0.05 * H * s, 0.05 * H * c
    foot_z = _floats(h.feet)[2] + 0.04 * H
    shoulders, elbows, wrists, hands = h.shoulders, h.elbows, h.wrists, h.hands
    sl, sr = _point(shoulders, "left"), _point(shoulders, "right")
    neck = [0.5 * (u + v) for u, v in zip(sl, sr)]
    head = _floats(h.head)
    el, er = _point(elbows, "left"), _point(elbows, "right")
    wl, wr = _point(wrists, "left"), _point(wrists, "right")
    hl, hr = _point(hands, "left"), _point(hands, "right")
    ends = (
        ([px, py, pz], neck),
        ([px + hx, py + hy, pz], [px + hx, py + hy, foot_z]),
        ([px - hx, py - hy, pz], [px - hx, py - hy, foot_z]),
        (sl, el),
        (sr, er),
        (el, wl),
        (er, wr),
        (head, list(head)),  # a sphere as a zero-length segment, as `pair_terms` sees it
        (hl, list(hl)),
        (hr, list(hr)),
    )
    return _terms([(f * H, a, b) for f, (a, b) in zip(_SEGMENT_FRACTIONS, ends)], 1)


_SEGMENT_FRACTIONS = [HUMAN_RADIUS_FRACTIONS[n.split("_", 1)[-1]] for n in SEGMENTS]
_NAN3 = [math.nan] * 3


def _floats(p) -> list[float]:
    if isinstance(p, np.ndarray) and p.dtype == np.float64:
        return p.tolist()
    return [float(v) for v in p]


def _point(points: dict, side: str) -> list[float]:
    p = points.get(side)
    return _NAN3 if p is None else _floats(p)
