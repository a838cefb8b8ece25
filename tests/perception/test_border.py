"""The image border on a real render: a pipe at close range whose end lies off the image.

Where the object crosses the border its outline is cut, not ended. The lines at the estimate's end,
drawn just inside the border, see object up to it: they may not put the edge there, nor report the
position along the axis as known (`modalities/region.py`).
"""

import numpy as np
import pytest
from renders import render_at_range

from maris_vision.geometry import make_T
from maris_vision.objects.model import load_object
from maris_vision.perception.body import Body, projection
from maris_vision.perception.evidence import EvidenceImage, SegnetEvidence
from maris_vision.perception.modalities.base import Iteration, Measurements
from maris_vision.perception.modalities.region import region_modalities
from maris_vision.perception.optimizer import Optimizer
from maris_vision.perception.quality import IN_VIEW_LOW, covariance_cam, position_sigma, track_quality
from maris_vision.perception.roi import RoiGeometry
from maris_vision.render.placement import ObjectPlacement
from maris_vision.rig import SIDES


@pytest.fixture(scope="module")
def cut_pipe():
    """Coastal water, the pipe lying across the view 0.7 m ahead, the camera moved 8 cm along its axis, both ends off the left
    image: the rig, the pipe's true pose in the rectified left frame, and each camera's network evidence."""
    rig, T_rect_obj, rectified = render_at_range(ObjectPlacement("pipe_orange", ahead=(2.0, 0.0, np.pi / 2)), "coastal", 0.7, slide_m=0.08)
    segnet = SegnetEvidence()
    evidence = {side: EvidenceImage.of(segnet.probability(side, rectified[side]), (0, 0, *rig.size), None, segnet.edge_bias_px) for side in SIDES}
    return rig, T_rect_obj, evidence


def _end_centre_u(T: np.ndarray, P: np.ndarray) -> float:
    """Where the centre of the pipe's end nearer the left border projects (u, px)."""
    ends = projection(P, np.array([T[:3, :3] @ [0.0, 0.0, s] + T[:3, 3] for s in (-0.5, 0.5)]))
    return float(ends[:, 0].min())


def test_the_lines_at_an_end_drawn_inside_the_border_give_no_equations(cut_pipe):
    """The estimate 5 cm along the axis, its end back inside the image: the lines off its rim are dropped at every spacing."""
    rig, T_true, evidence = cut_pipe
    body = Body(load_object("pipe_orange"))
    assert -40.0 < _end_centre_u(T_true, rig.P1) < -10.0
    axis = T_true[:3, :3] @ body.symmetry_axes[0]
    T = make_T(T_true[:3, :3], T_true[:3, 3] + 0.05 * np.sign(axis[0]) * axis)
    assert 5.0 < _end_centre_u(T, rig.P1) < 30.0
    left = region_modalities({"left": rig.P1}, rig.size)[0]
    contour = body.contour(T, rig.P1, rig.size)
    rim = np.flatnonzero((contour.uv[:, 0] < 60.0) & (contour.normals_uv[:, 0] < -0.7))  # pointing off the border
    assert len(rim) >= 3
    only_rim = contour.subset(rim)
    for step_px in (4.0, 2.0, 1.0):
        equations = left.equations(T, Measurements(evidence), Iteration(step_px, {"left": only_rim}))
        assert equations.count == 0 and not equations.H.any()


def test_the_position_along_the_axis_is_reported_unknown_with_both_ends_off_the_image(cut_pipe):
    """Refined from the true pose, the covariance along the axis: a metre, the unconstrained variance (the lines left at the border
    claim nothing along it)."""
    rig, T_true, evidence = cut_pipe
    body = Body(load_object("pipe_orange"))
    projections = {"left": rig.P1, "right": rig.P2}
    refined = Optimizer(body, projections, rig.size, region_modalities(projections, rig.size)).refine(T_true, Measurements(evidence))
    axis = T_true[:3, :3] @ body.symmetry_axes[0]
    cov = covariance_cam(refined.equations.H, T_true[:3, :3], 1.0, body.symmetry_axes)
    assert np.sqrt(axis @ cov[:3, :3] @ axis) > 0.5


def test_a_pose_with_its_ends_off_the_image_cannot_be_confident(cut_pipe):
    """Refined from the true pose, both ends off the left image, the pipe fits its visible part well and still gets no
    confidence from it (`quality.track_quality`), and the covariance leaves its position along the axis unknown (more than
    5 cm). The same pipe farther away, both ends in view in both cameras, would be confident."""
    rig, T_true, evidence = cut_pipe
    body = Body(load_object("pipe_orange"))
    projections = {"left": rig.P1, "right": rig.P2}
    refined = Optimizer(body, projections, rig.size, region_modalities(projections, rig.size)).refine(T_true, Measurements(evidence))
    sigma = position_sigma(covariance_cam(refined.equations.H, T_true[:3, :3], 1.0, body.symmetry_axes))
    geometry = RoiGeometry(body, projections, rig.size, growth=0.15, pad_px=8)
    perfect = {"iou": 1.0, "stability": 1.0, "settled": 1.0, "decisiveness": 1.0, "depth_m": 0.7}
    cut = geometry.in_view(refined.T_rect_obj)
    assert cut < IN_VIEW_LOW and sigma > 0.05
    assert track_quality(perfect | {"in_view": cut, "position_sigma_m": sigma}) == 0.0
    farther = make_T(T_true[:3, :3], T_true[:3, 3] + [0.0, 0.0, 0.6])
    ends = projection(rig.P1, np.array([farther[:3, :3] @ [0.0, 0.0, s] + farther[:3, 3] for s in (-0.5, 0.5)]))
    assert np.all((ends[:, 0] > 0) & (ends[:, 0] < rig.size[0]))
    assert geometry.in_view(farther) == 1.0

