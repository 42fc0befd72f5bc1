"""Probe: turn an abstract-valued port into a vector for Drake's loggers.

The behaviours, the executive and the spatial reasoning publish typed values (statuses, the
assessment); `VectorLogSink` needs vectors. A probe applies a pure function to the value and
outputs its numbers, with `NaN` for unknown values. It has no state and feeds only loggers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem


class Probe(LeafSystem):
    """Numbers from a typed value.

    .. pydrake_system::

        name: Probe
        input_ports:
        - value
        output_ports:
        - numbers
    """

    def __init__(self, model_value, fields: Sequence[str], extract: Callable[[object], Sequence]):
        super().__init__()
        self.fields = tuple(fields)
        self._extract = extract
        self._value = self.DeclareAbstractInputPort("value", AbstractValue.Make(model_value))
        self.DeclareVectorOutputPort("numbers", len(self.fields), self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        numbers = self._extract(self._value.Eval(context))
        output.SetFromVector(
            np.array([np.nan if x is None else float(x) for x in numbers], dtype=float)
        )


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
