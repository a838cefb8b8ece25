"""Competing hypotheses: the twins of a pose, their ranking, and how decisive a near-tie is."""

import numpy as np
import pytest
from test_detector import T_TRUE, _detections

from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.perception.body import Body
from maris_vision.perception.hypotheses import Hypothesis, PoseDistance, decisiveness, ranked, twins
from maris_vision.perception.optimizer import Refinement


@pytest.fixture(scope="module")
def amphora() -> Body:
    return Body(load_object("amphora"))


def _pose(tilt_deg: float, centre=(0.1, -0.05, 1.0)) -> np.ndarray:
    """The model's z axis laid along the image's x axis, then tilted towards the camera about the image's y axis."""
    R = rotation_about_axis([0.0, 1.0, 0.0], np.deg2rad(tilt_deg)) @ rotation_about_axis([0.0, 1.0, 0.0], np.pi / 2)
    return make_T(R, centre)


def test_the_twins_keep_the_centre_and_turn_the_axis_end_over_end_and_in_depth():
    T = _pose(30.0)
    axis, ray = T[:3, 2], T[:3, 3] / np.linalg.norm(T[:3, 3])
    flipped, mirrored, both = twins(T, np.array([0.0, 0.0, 1.0]), np.zeros(3))
    for twin in (flipped, mirrored, both):
        np.testing.assert_allclose(twin[:3, 3], T[:3, 3], atol=1e-12)  # turned about the centre
        np.testing.assert_allclose(twin[:3, :3] @ twin[:3, :3].T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(flipped[:3, 2], -axis, atol=1e-12)
    np.testing.assert_allclose(mirrored[:3, 2], axis - 2 * (axis @ ray) * ray, atol=1e-12)
    np.testing.assert_allclose(both[:3, 2], -mirrored[:3, 2], atol=1e-12)
    square = _pose(0.0, centre=(0.0, 0.0, 1.0))  # the axis square to the line of sight: no tilt to mirror
    assert len(twins(square, np.array([0.0, 0.0, 1.0]), np.zeros(3))) == 1


def test_poses_one_symmetry_apart_are_not_distinct(amphora):
    distance = PoseDistance(amphora)
    T = _pose(20.0)
    spun = T @ make_T(rotation_about_axis([0.0, 0.0, 1.0], 1.0), np.zeros(3))  # about the lathe axis: the same pose
    assert distance(T, spun) < 0.02 * amphora.diameter_m  # within the spin sampling (10 deg steps) of zero
    flipped = twins(T, np.array([0.0, 0.0, 1.0]), amphora.centre)[0]  # an amphora's ends differ
    assert distance(T, flipped) > 0.5 * amphora.diameter_m


def _hypothesis(T, score):
    return Hypothesis(Refinement(T, None, {}, 0, np.zeros(6)), score)


def test_ranking_keeps_the_best_distinct_hypotheses_best_first(amphora):
    distance = PoseDistance(amphora)

    def distinct(a, b):
        return distance(a, b) > 0.1 * amphora.diameter_m

    T = _pose(20.0)
    flipped, mirrored, _ = twins(T, np.array([0.0, 0.0, 1.0]), amphora.centre)
    nearby = T @ make_T(np.eye(3), [0.0, 0.0, 0.01])  # one centimetre along the axis: the same hypothesis
    hypotheses = [_hypothesis(mirrored, 0.7), _hypothesis(nearby, 0.85), _hypothesis(T, 0.9), _hypothesis(flipped, 0.88)]
    best = ranked(hypotheses, 3, distinct)
    assert [h.score for h in best] == [0.9, 0.88, 0.7]  # the nearby duplicate of the best is dropped
    assert [h.score for h in ranked(hypotheses, 2, distinct)] == [0.9, 0.88]


def test_decisiveness_is_zero_on_a_tie_and_full_from_the_margin():
    assert decisiveness(0.8, 0.8, 0.05) == 0.0
    assert decisiveness(0.8, 0.81, 0.05) == 0.0  # a rival ahead (scored in other evidence): no more sure
    assert decisiveness(0.8, 0.78, 0.05) == pytest.approx(0.4)
    assert decisiveness(0.8, 0.7, 0.05) == 1.0
    assert decisiveness(0.8, None, 0.05) == 1.0


def test_a_detection_whose_outline_fits_its_twin_as_well_is_unsure(amphora, true_disparity):
    """The amphora seen from above at 1.7 m: the outline alone fits it end over end nearly as well (a near-tie),
    so the detection keeps that twin as its rival and says it is not sure; the true stereo is consulted too."""
    (outline,), _ = _detections(amphora, bleed=False, levels=(0.5,))
    distance = PoseDistance(amphora)
    assert outline.rivals, "the twin must be kept as a rival"
    assert distance(outline.rivals[0].refinement.T_rect_obj, outline.refinement.T_rect_obj) > 0.1 * amphora.diameter_m
    assert outline.score - outline.rivals[0].score < outline.tie_margin
    assert outline.decisiveness < 0.5
    (stereo,), view = _detections(amphora, bleed=False, levels=(0.5,), disparity=true_disparity(amphora, T_TRUE))
    assert len(view.asked) == 1  # one disparity image serves every hypothesis, the twins included
    assert distance(stereo.refinement.T_rect_obj, T_TRUE) < 0.1 * amphora.diameter_m
