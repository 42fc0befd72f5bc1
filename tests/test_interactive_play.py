"""Interactive play, headless: the documented keys, sent as the browser sends them (Meshcat's
websocket button messages, through `Meshcat._InjectWebsocketMessage`), complete a handover."""

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from attn_drake.diagrams.build import build_diagram
from attn_drake.sims.scenario import load_scenario
from attn_drake.systems.human_drivers import KEY_HELP, button_name


def _msgpack_button(name: str) -> bytes:
    """Meshcat's button message {"type": "button", "name": name}, msgpack-encoded."""

    def s(x: str) -> bytes:
        b = x.encode()
        return (bytes([0xA0 | len(b)]) if len(b) < 32 else bytes([0xD9, len(b)])) + b

    return bytes([0x82]) + s("type") + s("button") + s("name") + s(name)


def test_keys_w_and_h_get_the_player_the_object():
    # interactive.yaml's story: W five times (2.5 m -> 1.25 m), H: the empty hand asks for
    # the object; the robot picks the tape box and gives it (about 30 s simulated).
    assert KEY_HELP.startswith("H hand out") and "WASD walk" in KEY_HELP
    _, scenario = load_scenario("interactive", [])
    meshcat = Meshcat()
    diagram = build_diagram(scenario, meshcat)
    simulator = Simulator(diagram)
    context = simulator.get_context()
    simulator.AdvanceTo(0.1)
    for key in ["KeyW"] * 5 + ["KeyH"]:
        meshcat._InjectWebsocketMessage(_msgpack_button(button_name("you", key)))
    holder, driver = (diagram.GetSubsystemByName(n) for n in ("holder", "you_driver"))
    hud = diagram.GetSubsystemByName("hud")
    peak_hand_speed, held_by, t = 0.0, {}, 0.1
    while t < 60.0 and held_by.get("tape_box") != "you/right":
        t += 0.1
        simulator.AdvanceTo(t)
        human = driver.GetOutputPort("human_state").Eval(driver.GetMyContextFromRoot(context))
        peak_hand_speed = max(peak_hand_speed, np.linalg.norm(human.hand_velocities["right"]))
        held_by = holder.GetOutputPort("held_by").Eval(holder.GetMyContextFromRoot(context))
    assert held_by.get("tape_box") == "you/right", f"no handover by {t:.1f} s"
    np.testing.assert_allclose(human.pelvis[:2], [1.25, 0.0], atol=1e-3)
    assert peak_hand_speed < 2.0  # hand (0.8 m/s) plus walking (1 m/s): no jump
    text = hud.text(hud.GetMyContextFromRoot(context))
    assert "YOU  hand out (ask) · gaze: robot · you hold tape_box" in text
    # H again: the hand goes back, still holding the tape box
    meshcat._InjectWebsocketMessage(_msgpack_button(button_name("you", "KeyH")))
    simulator.AdvanceTo(t + 2.0)
    held_by = holder.GetOutputPort("held_by").Eval(holder.GetMyContextFromRoot(context))
    assert held_by.get("tape_box") == "you/right"
    assert "hand down" in hud.text(hud.GetMyContextFromRoot(context))
