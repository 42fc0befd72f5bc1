"""The events a human's script or replay waits for, read from the Holder's record.

`held_by` maps an object to its holder: "robot" or "<human>/<side>". A scripted `stand until:
handover` (and a replay's `hold_until: handover`) ends when an object changed hands between
this human and anyone since the wait began; `until: robot_holds` ends when the robot holds an
object (the order of the paper's 3.2.2: the human asks for the object once the robot has it).
"""

from attn_drake.holding import ROBOT


def holds_of(held_by: dict, name: str) -> tuple:
    """The objects human `name` holds (in either hand), sorted."""
    return tuple(sorted(o for o, who in held_by.items() if (who or "").startswith(f"{name}/")))


def wait_events(
    waiting_for: str, events: tuple, holds: tuple | None, t: float, held_by: dict, name: str
) -> tuple[tuple, tuple | None]:
    """(event times, wait snapshot) after a cycle ending at `t` of a wait for `waiting_for`:
    `t` is appended when the wait ends; the snapshot is what `name` held when the wait began
    (None until its first cycle, and once it has ended)."""
    if waiting_for == "robot_holds":
        return ((*events, t), None) if ROBOT in held_by.values() else (events, holds)
    now = holds_of(held_by, name)
    if holds is None:
        return events, now
    if now != holds:
        return (*events, t), None
    return events, holds
