"""The probes' shared per-cycle work (systems/probe.py: one arm chain pair and one distance
matrix per human and arm state) gives exactly the numbers of the plain functions."""

from dataclasses import replace

import numpy as np
import pytest

from attn_drake import safety_metrics as sm
from attn_drake.geometry import (
    human_terms,
    lwr_chain_points,
    pair_terms,
    robot_terms,
    stacked_robot_terms,
    terms_distance,
    terms_matrix,
)
from attn_drake.human import HumanModel
from attn_drake.safety_metrics import human_segments

BASE = (0.0, 0.0, 0.75)


def _cases(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    model = HumanModel(1.75)
    for _ in range(n):
        pelvis = [rng.uniform(0.3, 2.5), rng.uniform(-1.0, 1.0), model.standing_pelvis_height]
        hand = [rng.uniform(0.2, 1.2), rng.uniform(-0.5, 0.5), rng.uniform(0.8, 1.5)]
        intent = rng.choice(["none", "offer", "take"])
        h = model.state("h", pelvis, rng.uniform(-3, 3), 0.0, 0.0, {"right": hand},
                        {"right": intent, "left": "none"})  # fmt: skip
        x = np.concatenate([rng.uniform(-2, 2, 7), rng.uniform(-1, 1, 7)])
        yield h, x


def test_stacked_terms_give_each_chains_matrix_exactly():
    for h, x in _cases(200):
        human = pair_terms(*human_segments(h), 1)
        c0 = lwr_chain_points(x[:7], p_WB=BASE)
        c1 = lwr_chain_points(x[:7] + 1e-4 * x[7:], p_WB=BASE)
        m = terms_matrix(stacked_robot_terms(c0, c1), human)
        assert np.array_equal(m[:5], terms_matrix(robot_terms(c0), human))
        assert np.array_equal(m[5:], terms_matrix(robot_terms(c1), human))


def test_segment_terms_are_pair_terms_of_human_segments():
    from attn_drake.systems.probe import segment_terms

    cases = [h for h, _ in _cases(100, 3)]
    h = cases[0]
    cases += [
        replace(h, hands={"right": h.hands["right"]}),  # a hand missing: None
        replace(h, pelvis=[1, 0, 1], height=2),  # integers
        replace(h, head=np.array([np.nan, 0.0, 1.6])),
    ]
    for h in cases:
        expected, got = pair_terms(*human_segments(h), 1), segment_terms(h)
        if expected is None:
            assert got is None
            continue
        for e, g in zip(expected, got):
            assert e.shape == g.shape and np.array_equal(e, g)


def _eval(system, h, x):
    context = system.CreateDefaultContext()
    if system.HasInputPort("human_state"):
        system.GetInputPort("human_state").FixValue(context, h)
    system.GetInputPort("arm_state").FixValue(context, x)
    return np.asarray(system.get_output_port().Eval(context))


@pytest.mark.parametrize("seed", [0, 1])
def test_probes_equal_the_plain_functions(seed):
    from attn_drake.systems.probe import ArmMotion, ContactProbe, ProbeMemo

    memo = ProbeMemo()  # shared, as in a diagram
    contact, motion = ContactProbe("h", BASE, memo), ArmMotion(BASE, memo)
    for h, x in _cases(100, seed):
        q, v = x[:7], x[7:]
        row = _eval(contact, h, x)
        assert np.array_equal(row, sm.contact_row(q, v, h, BASE))
        speeds = sm.chain_speeds(q, v, BASE)
        assert np.array_equal(_eval(motion, h, x), [speeds[-1], speeds.max()])
        chain = lwr_chain_points(q, p_WB=BASE)
        whole = terms_distance(robot_terms(chain), human_terms(h))
        # the whole body, handover hands included, from the segment columns (the summary's
        # `min_separation_with_handover_hands_m`)
        assert np.array_equal(np.fmin.reduce(row[: len(sm.SEGMENTS)]), whole, equal_nan=True)
        if human_terms(h) is not None:  # it left the whole-body distance in the shared memo
            answer = memo.distances.body_distance(chain, h, None)
            assert np.array_equal(answer, whole, equal_nan=True)
