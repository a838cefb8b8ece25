"""Competing hypotheses: which poses differ, their ranking, and how decisive a near-tie is."""

import numpy as np
import pytest
from test_detector import T_TRUE, _detections

from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.perception.body import Body
from maris_vision.perception.hypotheses import Hypothesis, PoseDistance, decisiveness, ranked
from maris_vision.perception.optimizer import Refinement


@pytest.fixture(scope="module")
def amphora() -> Body:
    return Body(load_object("amphora"))


def _pose(tilt_deg: float, centre=(0.1, -0.05, 1.0)) -> np.ndarray:
    """The model's z axis laid along the image's x axis, then tilted towards the camera about the image's y axis."""
    R = rotation_about_axis([0.0, 1.0, 0.0], np.deg2rad(tilt_deg)) @ rotation_about_axis([0.0, 1.0, 0.0], np.pi / 2)
    return make_T(R, centre)


def end_over_end(T_rect_obj, axis_obj, centre_obj):
    """The pose turned end over end: a half turn about the body's centre and the image-plane direction square to its axis."""
    R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
    centre = R @ centre_obj + t
    across = np.cross(centre, R @ axis_obj)
    Q = rotation_about_axis(across / np.linalg.norm(across), np.pi)
    return make_T(Q @ R, centre - Q @ R @ centre_obj)


def test_poses_one_symmetry_apart_are_not_distinct(amphora):
    distance = PoseDistance(amphora)
    T = _pose(20.0)
    spun = T @ make_T(rotation_about_axis([0.0, 0.0, 1.0], 1.0), np.zeros(3))  # about the lathe axis: the same pose
    assert distance(T, spun) < 0.02 * amphora.diameter_m  # within the spin sampling (10 deg steps) of zero
    flipped = end_over_end(T, np.array([0.0, 0.0, 1.0]), amphora.centre)  # an amphora's ends differ
    assert distance(T, flipped) > 0.5 * amphora.diameter_m


def _hypothesis(T, score):
    return Hypothesis(Refinement(T, None, {}, 0, np.zeros(6)), score)


def test_ranking_keeps_the_best_distinct_hypotheses_best_first(amphora):
    distance = PoseDistance(amphora)

    def distinct(a, b):
        return distance(a, b) > 0.1 * amphora.diameter_m

    T = _pose(20.0)
    flipped = end_over_end(T, np.array([0.0, 0.0, 1.0]), amphora.centre)
    mirrored = _pose(-20.0)  # tilted the other way in depth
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
    so the detection keeps that twin as its rival and says it is not sure; with the true stereo the best is right."""
    (outline,), _ = _detections(amphora, bleed=False, levels=(0.5,))
    distance = PoseDistance(amphora)
    assert outline.rivals, "the twin must be kept as a rival"
    assert distance(outline.rivals[0].refinement.T_rect_obj, outline.refinement.T_rect_obj) > 0.1 * amphora.diameter_m
    assert outline.score - outline.rivals[0].score < outline.tie_margin
    assert outline.decisiveness < 0.5
    (stereo,), view = _detections(amphora, bleed=False, levels=(0.5,), disparity=true_disparity(amphora, T_TRUE))
    assert len(view.asked) == 1  # one disparity image serves every hypothesis
    assert distance(stereo.refinement.T_rect_obj, T_TRUE) < 0.1 * amphora.diameter_m
