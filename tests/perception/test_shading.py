"""The shading fit on a real render: a rock's true pose explains its shading, the same rock turned a half turn does not."""

import mujoco
import numpy as np
import pytest

from maris_vision.datasets.generator import OPEN_FINGERS, vehicle_pose_for_range
from maris_vision.geometry import invert_T, make_T, quat_wxyz_from_matrix
from maris_vision.objects.model import load_object
from maris_vision.objects.procedural.registry import procedural_name
from maris_vision.perception.body import Body
from maris_vision.perception.detector import Detector, DetectorParams
from maris_vision.perception.evidence import SegnetEvidence
from maris_vision.perception.hypotheses import half_turns
from maris_vision.perception.modalities.region import region_modalities
from maris_vision.perception.optimizer import Optimizer
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.roi import RoiGeometry
from maris_vision.perception.shading import Shading
from maris_vision.perception.view import FrameView
from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.stereo import StereoRenderer
from maris_vision.render.water import load_water_class
from maris_vision.render.world import build_world, make_data, set_joint_angles
from maris_vision.rig import SIDES, rig_from_model
from maris_vision.robot import STOWED_POSTURE

ROCK = procedural_name("rock", 5)


@pytest.fixture(scope="module")
def rock():
    """Turbid water, a procedural rock 0.8 m ahead of the left camera: its body, true pose (rectified left frame),
    the rig's projections and the frame's view."""
    world = build_world("pool", objects=[ObjectPlacement(ROCK, ahead=(1.5, 0.0, 0.4))], seed=3)
    data = make_data(world)
    rig = rig_from_model(world.robot_xml)
    renderer = StereoRenderer(world, load_water_class("turbid").sample(np.random.default_rng(5)), seed=11)
    model = world.model
    mujoco.mj_forward(model, data)
    body_id = model.body(world.objects[0].body_name).id
    T_world_obj = make_T(data.xmat[body_id].reshape(3, 3), data.xpos[body_id])
    towards = T_world_obj[:3, 3] - world.vehicle_pose[:3, 3]
    T_world_vehicle = vehicle_pose_for_range(T_world_obj, rig.T_vehicle_cam_left, 0.8, float(np.arctan2(towards[1], towards[0])))
    q = model.jnt_qposadr[model.joint("vehicle_root").id]
    data.qpos[q : q + 3] = T_world_vehicle[:3, 3]
    data.qpos[q + 3 : q + 7] = quat_wxyz_from_matrix(T_world_vehicle[:3, :3])
    set_joint_angles(model, data, dict(STOWED_POSTURE) | OPEN_FINGERS)
    frame = renderer.render(data)
    renderer.close()
    T_rect_obj = make_T(rig.R1, np.zeros(3)) @ invert_T(frame.camera("left").T_world_cam) @ T_world_obj
    body = Body(load_object(ROCK))
    projections = {"left": rig.P1, "right": rig.P2}
    rectified = Rectifier(rig).pair({side: frame.camera(side).rgb for side in SIDES})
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
