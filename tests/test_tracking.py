"""The tracker's pure model (`attn_drake.tracking`): ideal pass-through, dropout, noise, exit."""

import dataclasses

import numpy as np

from attn_drake.human import HumanModel
from attn_drake.sensor_view import SensorView
from attn_drake.tracking import TrackingConfig, TrackingModel, noise

TRUTH = HumanModel().state("h", [1.5, 0.0, 0.95], np.pi, 0.0, 0.0, {}, {})


def test_an_ideal_sensor_passes_the_truth_object_through():
    model = TrackingModel(TrackingConfig())
    assert model.ideal and model.perceive(TRUTH, 3.0, 300) is TRUTH


def test_dropout_intervals_lose_the_track_inside_them_only():
    model = TrackingModel(TrackingConfig(dropout_intervals=[1.0, 2.0]))
    assert not model.ideal
    assert model.perceive(TRUTH, 0.99, 99) is TRUTH
    lost = model.perceive(TRUTH, 1.0, 100)
    assert not lost.tracked and np.array_equal(lost.pelvis, TRUTH.pelvis)
    assert model.perceive(TRUTH, 2.0, 200).tracked


def test_noise_is_a_function_of_seed_and_cycle():
    model = TrackingModel(TrackingConfig(noise_std=0.01), seed=4)
    a, b = model.perceive(TRUTH, 0.5, 50), model.perceive(TRUTH, 0.5, 50)
    np.testing.assert_array_equal(a.pelvis, b.pelvis)
    assert not np.array_equal(a.pelvis, TRUTH.pelvis)
    assert not np.array_equal(a.pelvis, model.perceive(TRUTH, 0.51, 51).pelvis)
    # the pelvis gets the first normal draw of stream 2 at that cycle
    first = noise(4, 50, 2).normal(0.0, 0.01, (12, 3))[0]
    np.testing.assert_array_equal(a.pelvis, TRUTH.pelvis + first)


def test_a_track_lost_at_the_far_edge_of_the_range_has_exited():
    view = SensorView(xyz=[0.0, 0.0, 1.0], max_range=1.6)
    model = TrackingModel(TrackingConfig(sensor=view))
    assert model.exited(TRUTH)  # pelvis 1.5 m away: within 0.3 m of a 1.6 m range
    near = dataclasses.replace(
        TRUTH, pelvis=np.array([0.5, 0.0, 0.95]), head=np.array([0.5, 0, 1.6])
    )
    assert not model.exited(near)
    assert model.exited(dataclasses.replace(near, tracked=False, exited=True))
    assert not model.exited(dataclasses.replace(near, tracked=False))
