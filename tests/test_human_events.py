"""The waits of a script or replay (`attn_drake.human_events`), by hand."""

from attn_drake.human_events import holds_of, wait_events


def test_holds_of_names_the_objects_in_either_hand_of_that_human_only():
    held_by = {"box": "bob/right", "cup": "bob/left", "pen": "ann/right", "tape": "robot"}
    assert holds_of(held_by, "bob") == ("box", "cup")
    assert holds_of(held_by, "bo") == () and holds_of({"box": None}, "bob") == ()


def test_a_handover_wait_snapshots_then_ends_at_the_first_change():
    held = {"box": "bob/right"}
    assert wait_events("handover", (), None, 1.0, held, "bob") == ((), ("box",))
    assert wait_events("handover", (), ("box",), 1.01, held, "bob") == ((), ("box",))
    given = {"box": "robot"}
    assert wait_events("handover", (0.5,), ("box",), 1.02, given, "bob") == ((0.5, 1.02), None)
    taken = {"box": "robot", "cup": "bob/right"}  # receiving ends the wait too
    assert wait_events("handover", (), (), 2.0, taken, "bob") == ((2.0,), None)


def test_a_robot_holds_wait_ends_once_the_robot_holds_anything():
    assert wait_events("robot_holds", (), None, 1.0, {"box": "bob/right"}, "bob") == ((), None)
    assert wait_events("robot_holds", (), None, 1.5, {"box": "robot"}, "bob") == ((1.5,), None)
