"""The shading fit on a real render: a rock's true pose explains its shading, the same rock turned a half turn does not."""

import numpy as np
import pytest
from renders import render_at_range

from maris_vision.objects.model import load_object
from maris_vision.objects.procedural.registry import procedural_name
from maris_vision.perception.body import Body
from maris_vision.perception.detector import Detector, DetectorParams
from maris_vision.perception.evidence import SegnetEvidence
from maris_vision.perception.hypotheses import half_turns
from maris_vision.perception.modalities.region import region_modalities
from maris_vision.perception.optimizer import Optimizer
from maris_vision.perception.roi import RoiGeometry
from maris_vision.perception.shading import Shading
from maris_vision.perception.view import FrameView
from maris_vision.render.placement import ObjectPlacement

ROCK = procedural_name("rock", 5)


@pytest.fixture(scope="module")
def rock():
    """Turbid water, a procedural rock 0.8 m ahead of the left camera: its body, true pose (rectified left frame),
    the rig's projections and the frame's view."""
    rig, T_rect_obj, rectified = render_at_range(ObjectPlacement(ROCK, ahead=(1.5, 0.0, 0.4)), "turbid", 0.8)
    body = Body(load_object(ROCK))
    projections = {"left": rig.P1, "right": rig.P2}
    view = FrameView(rectified, None, RoiGeometry(body, projections, rig.size, 0.25, 12), None)
    return body, T_rect_obj, projections, view, rig


def test_the_true_pose_explains_the_shading_and_a_half_turn_does_not(rock):
    body, T_true, projections, view, _ = rock
    shading = Shading(body, projections)
    true = shading.explained(T_true, view)
    assert true > 0.5
    for T in half_turns(body, T_true):
        assert shading.explained(T, view) < true - 0.25


def test_an_even_surface_or_a_hidden_one_explains_nothing(rock):
    body, T_true, projections, view, _ = rock
    shading = Shading(body, projections)
    even = FrameView({side: np.full_like(image, 90) for side, image in view.rectified.items()}, None, view.geometry, None)
    assert shading.explained(T_true, even) == 0.0
    hidden = FrameView(view.rectified, {side: np.ones(image.shape[:2], bool) for side, image in view.rectified.items()}, view.geometry, None)
    assert shading.explained(T_true, hidden) == 0.0


def test_hypotheses_compared_lose_score_by_the_shading_they_explain_less(rock):
    body, T_true, projections, view, rig = rock
    optimizer = Optimizer(body, projections, rig.size, list(region_modalities(projections, rig.size)))
    turned = half_turns(body, T_true)[0]
    shading = Shading(body, projections)
    gap = shading.explained(T_true, view) - shading.explained(turned, view)
    weighted = Detector(body, optimizer, SegnetEvidence(), params=DetectorParams())
    np.testing.assert_allclose(weighted.shaded([T_true, turned], np.array([0.9, 0.92]), view), [0.9, 0.92 - DetectorParams().shading_weight * gap])
    unweighted = Detector(body, optimizer, SegnetEvidence(), params=DetectorParams(shading_weight=0.0))
    np.testing.assert_allclose(unweighted.shaded([T_true, turned], np.array([0.9, 0.92]), view), [0.9, 0.92])


@pytest.mark.parametrize(
    "name, informative",
    [("box", False), (procedural_name("extrusion", 1000001), False), (procedural_name("handled_box", 1000001), False),
     ("amphora", True), ("pipe_orange", True), (ROCK, True)],  # fmt: skip
)
def test_a_faceted_body_s_shading_tells_nothing(name, informative):
    """A box or a beam shows a few flat faces, whose brightnesses any linear shading fits at a wrong pose too."""
    body = Body(load_object(name))
    assert Shading(body, {"left": np.eye(3, 4)}).informative is informative
