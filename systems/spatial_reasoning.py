"""SpatialReasoning: the SPARK situation assessment as a 10 ms LeafSystem.

A thin adapter over `attn_drake.costmaps.assess.assess` (see its docstring for the readings,
among them OUR READING of c_reach(h, t): the human's reachability cost of the hand's current
position). Every period it reads the arm state, the plant's body poses (object positions), who
holds what, the perceived humans and, when connected, the gripper command, and stores the new
`Assessment` in its abstract state; the output is that state (a state output port), so it
depends on no input. ``handover`` (abstract, optional): (human, hand) of the executing
handover task, the executive's `handover` output (one cycle late), for AVOID's exemption.
``human_numbers_<name>`` (5, for the loggers) holds `attn_drake.signals.HUMAN` of that human's entry
(`human_numbers`), a discrete state group written by the same update: a state output port, so
logging it runs no Python.

.. pydrake_system::

    name: SpatialReasoning
    input_ports:
    - arm_state
    - body_poses
    - held_by
    - grip (optional)
    - handover (optional)
    - human_<name> (one per human)
    output_ports:
    - assessment
    - human_numbers_<name> (one per human)
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from attn_drake import lwr
from attn_drake.assessment import Assessment, HumanAssessment
from attn_drake.costmaps.assess import (
    DistanceMemo,
    PlaceTarget,
    Scene,
    SpatialReasoningParams,
    assess,
)
from attn_drake.costmaps.maps import Costmaps
from attn_drake.human import HumanState
from attn_drake.signals import HUMAN
from attn_drake.systems.attention import _input_or


def human_numbers(h: HumanAssessment | None) -> list[float]:
    """`attn_drake.signals.HUMAN` of one human's entry: distances, visibility, and the
    distance to the tool and the speed of the hand nearest the tool; NaN where unknown (all
    NaN: untracked)."""
    if h is None or not h.tracked:
        return [math.nan] * len(HUMAN)
    hands = [x for x in h.hands if x.c_dist_rt is not None]
    hand = min(hands, key=lambda x: x.c_dist_rt) if hands else None
    values = (
        h.c_dist_rp,
        h.c_dist_hr,
        h.c_visib_hr,
        None if hand is None else hand.c_dist_rt,
        None if hand is None else hand.speed,
    )
    return [math.nan if v is None else float(v) for v in values]


def _object_body_index(plant: MultibodyPlant, name: str):
    """The body named `name`, else the first body of the model instance named `name`."""
    if plant.HasBodyNamed(name):
        return plant.GetBodyByName(name).index()
    if plant.HasModelInstanceNamed(name):
        return plant.GetBodyIndices(plant.GetModelInstanceByName(name))[0]
    raise ValueError(f"SpatialReasoning: no body or model instance named {name!r}")


class SpatialReasoning(LeafSystem):
    """Publishes the `Assessment` (abstract) of the scene every `params.period` seconds.

    Args:
        plant: the station's plant (finalized), for the objects' body indices and port types.
        human_names: one `human_<name>` input (abstract `HumanState`, perceived) per name.
        object_names: graspable objects (body or model instance names).
        place_target: the basket (`PlaceTarget`).
        robot_base_pose: X_WB of the LWR base.
        costmaps: the grids (`attn_drake.costmaps.maps.load_costmaps`).
        params: `SpatialReasoningParams`.
        distances: the diagram's arm x body distance memo, shared with its separation probes
            (default: its own).
        views: per human name, the `SensorView` of its tracker (default: sees everywhere);
            a human known nowhere counts in the space a limited one does not see.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        human_names: list[str],
        object_names: list[str],
        place_target: PlaceTarget,
        robot_base_pose: RigidTransform,
        costmaps: Costmaps,
        params: SpatialReasoningParams | None = None,
        distances: DistanceMemo | None = None,
        views: dict | None = None,
    ):
        super().__init__()
        params = params or SpatialReasoningParams()
        params.validate()
        place_target.validate()
        X = robot_base_pose.GetAsMatrix4()
        self._scene = Scene(
            costmaps,
            X[:3, :3].copy(),
            X[:3, 3].copy(),
            place_target,
            params,
            distances or DistanceMemo(),
            {n: v for n, v in (views or {}).items() if not v.unlimited},
        )
        self._objects = [(n, int(_object_body_index(plant, n))) for n in object_names]
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * lwr.NUM_JOINTS)
        self._body_poses = self.DeclareAbstractInputPort(
            "body_poses", plant.get_body_poses_output_port().Allocate()
        )
        self._held_by = self.DeclareAbstractInputPort("held_by", AbstractValue.Make({}))
        self._grip = self.DeclareVectorInputPort("grip", 1)
        self._handover = self.DeclareAbstractInputPort("handover", AbstractValue.Make(None))
        self._humans = [
            self.DeclareAbstractInputPort(f"human_{n}", AbstractValue.Make(HumanState(name=n)))
            for n in human_names
        ]
        self._state = self.DeclareAbstractState(AbstractValue.Make(Assessment()))
        self._numbers = [(n, self.DeclareDiscreteState(human_numbers(None))) for n in human_names]
        self.DeclarePeriodicUnrestrictedUpdateEvent(params.period, 0.0, self._update)
        self.DeclareStateOutputPort("assessment", self._state)
        for name, group in self._numbers:
            self.DeclareStateOutputPort(f"human_numbers_{name}", group)

    def _update(self, context, state) -> None:
        poses = self._body_poses.Eval(context)
        objects = {n: poses[i].translation() for n, i in self._objects}
        grip = _input_or(self._grip, context, None)
        grip = None if grip is None else grip[0]
        held = _input_or(self._held_by, context, {})
        handover = _input_or(self._handover, context, None)
        previous = context.get_abstract_state(self._state).get_value()
        value = assess(
            self._scene,
            context.get_time(),
            np.asarray(self._arm_state.Eval(context))[: lwr.NUM_JOINTS],
            [port.Eval(context) for port in self._humans],
            objects,
            held,
            grip,
            previous if previous.time < context.get_time() else None,
            handover,
        )
        state.get_mutable_abstract_state(self._state).set_value(value)
        for name, group in self._numbers:
            h = value.human(name)
            if h is None or h is not previous.human(name):  # the same entry: nothing changed
                state.get_mutable_discrete_state(group).set_value(human_numbers(h))
