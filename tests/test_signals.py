"""The logged signals' column names (`attn_drake.signals`) and the ports that fill them."""

import numpy as np
import pytest

from attn_drake.assessment import HumanAssessment
from attn_drake.behaviors import BehaviorStatus
from attn_drake.executive import ExecutiveState
from attn_drake.signals import HUMAN, STATUS, TASK, TASK_INDEX, column, layout
from attn_drake.systems.attention import status_numbers, task_numbers
from attn_drake.systems.spatial_reasoning import human_numbers
from attn_drake.tasks import IDLE, TASKS


def test_columns_by_name_and_family():
    signals = {"executive": np.array([[2.0, 0.4, 1.0], [3.0, 0.3, 0.0]]),
               "behavior.give": np.array([[4.0, 1.0, 0.0, 0.5]])}  # fmt: skip
    np.testing.assert_array_equal(column(signals, "executive", "alpha"), [0.4, 0.3])
    np.testing.assert_array_equal(column(signals, "behavior.give", "released"), [0.0])
    assert layout("human.alice") == HUMAN and layout("behavior.give") == STATUS
    with pytest.raises(KeyError, match="contact.alice"):
        layout("contact.alice")
    with pytest.raises(ValueError):
        column(signals, "executive", "speed")


def test_the_ports_fill_the_named_columns():
    """Each system's numbers are as long as their layout, in its order."""
    status = BehaviorStatus("give", period=4, activated=True, released=False, alpha=0.5)
    assert dict(zip(STATUS, status_numbers(status))) == {
        "period": 4.0, "activated": 1.0, "released": 0.0, "alpha": 0.5}  # fmt: skip
    numbers = task_numbers(ExecutiveState(task=TASKS[1], alpha=0.3, grip=1.0))
    assert dict(zip(TASK, numbers)) == {"task": 2.0, "alpha": 0.3, "grip": 1.0}
    assert TASK_INDEX[IDLE] == 0 and TASK_INDEX[TASKS[1]] == 2
    assert len(human_numbers(HumanAssessment("alice"))) == len(HUMAN)
