"""The stereo renderer: both cameras, exact ground truth in the raw image geometry, deterministic bytes."""

import cv2
import numpy as np
import pytest

from maris_vision.geometry import invert_T, transform_points
from maris_vision.render.scene import DEFAULT_ARM_POSTURE, DEFAULT_FINGERS, build_default_world
from maris_vision.render.stereo import ROBOT_LABEL_BASE, StereoRenderer, arm_mask, geom_labels
from maris_vision.render.water import load_water_class
from maris_vision.render.world import make_data, set_joint_angles
from maris_vision.rig import SIDES
from maris_vision.robot import ARM_JOINTS


@pytest.fixture(scope="module")
def scene():
    world = build_default_world("pool", ["pipe_orange"], seed=0)
    data = make_data(world)
    set_joint_angles(world.model, data, DEFAULT_ARM_POSTURE | DEFAULT_FINGERS)
    params = load_water_class("turbid").sample(np.random.default_rng(0))
    renderer = StereoRenderer(world, params, seed=4)
    yield world, data, renderer
    renderer.close()


def test_one_call_gives_both_cameras_with_ground_truth_and_robot_state(scene):
    world, data, renderer = scene
    frame = renderer.render(data, frame_index=0)
    for side in SIDES:
        cam = frame.camera(side)
        assert cam.rgb.shape == (480, 640, 3) and cam.rgb.dtype == np.uint8
        assert cam.depth.dtype == np.float32 and cam.labels.dtype == np.int32
        assert (cam.labels == 1).sum() > 2000, "the pipe is in view"
        assert arm_mask(cam.labels).sum() > 2000, "the arm is in view"
        seen = cam.labels != 0
        assert np.isfinite(cam.depth[seen]).all()
    assert frame.robot.joint_angles[: len(ARM_JOINTS)] == pytest.approx([DEFAULT_ARM_POSTURE[j] for j in ARM_JOINTS])
    np.testing.assert_allclose(frame.robot.T_world_vehicle, world.vehicle_pose, atol=1e-9)


def test_model_points_land_on_the_object_mask_through_rig_and_distortion(scene):
    """Ground truth is exact: mesh vertices projected with K, the true pose and D hit label 1 where visible."""
    world, data, renderer = scene
    frame = renderer.render(data, frame_index=0)
    obj = world.objects[0]
    T_world_obj = np.eye(4)
    T_world_obj[:3, :3] = data.xmat[world.model.body(obj.body_name).id].reshape(3, 3)
    T_world_obj[:3, 3] = data.xpos[world.model.body(obj.body_name).id]
    # Vertices touching the floor are left out: there the floor pixel has the same depth.
    p_world = transform_points(T_world_obj, obj.model.vertices)
    above_floor = obj.model.vertices[p_world[:, 2] > p_world[:, 2].min() + 0.02]
    for side in SIDES:
        cam = frame.camera(side)
        p_cam = transform_points(invert_T(cam.T_world_cam) @ T_world_obj, above_floor)
        uv, _ = cv2.projectPoints(p_cam, np.zeros(3), np.zeros(3), renderer.rig.K(side), renderer.rig.D(side))
        uv = np.round(uv.reshape(-1, 2)).astype(int)
        inside = (uv[:, 0] >= 0) & (uv[:, 0] < 640) & (uv[:, 1] >= 0) & (uv[:, 1] < 480)
        u, v, z = uv[inside, 0], uv[inside, 1], p_cam[inside, 2]
        visible = np.abs(cam.depth[v, u] - z) < 0.004  # the vertex is the surface the pixel sees
        assert visible.sum() > 100
        assert (cam.labels[v, u][visible] == 1).mean() > 0.99, side


def test_same_seed_same_bytes_other_seed_or_frame_other_noise(scene):
    world, data, renderer = scene
    params = renderer.water
    with StereoRenderer(world, params, seed=4) as fresh, StereoRenderer(world, params, seed=5) as other:
        a, b = renderer.render(data, frame_index=3), fresh.render(data, frame_index=3)
        for side in SIDES:
            assert a.camera(side).rgb.tobytes() == b.camera(side).rgb.tobytes(), side
        c = other.render(data, frame_index=3)
        d = renderer.render(data, frame_index=4)
    for side in SIDES:
        assert a.camera(side).rgb.tobytes() != c.camera(side).rgb.tobytes(), side
        assert a.camera(side).rgb.tobytes() != d.camera(side).rgb.tobytes(), side
        assert np.array_equal(a.camera(side).labels, c.camera(side).labels), "ground truth does not depend on the noise"


def test_geom_labels_separate_world_objects_hull_and_arm(scene):
    world, _, renderer = scene
    labels = geom_labels(world.model, world, renderer.robot)
    body_of = world.model.geom_bodyid
    for g in range(world.model.ngeom):
        body = world.model.body(body_of[g]).name
        if body == "vehicle":
            assert labels[g] == ROBOT_LABEL_BASE
        elif body.startswith(("link", "finger_", "arm_base")):
            assert labels[g] > ROBOT_LABEL_BASE
        elif body == world.objects[0].body_name:
            assert labels[g] == 1
        else:
            assert labels[g] == 0, body
    assert not arm_mask(np.array([0, 1, ROBOT_LABEL_BASE])).any()


def test_dynamic_lighting_is_deterministic_and_changes_over_time(scene):
    world, data, _ = scene
    params = load_water_class("coastal").sample(np.random.default_rng(1))
    renderer = StereoRenderer(world, params, seed=2, lighting="dynamic", depth_below_surface_m=3.0)
    try:
        data.time = 0.0
        first = renderer.render(data, frame_index=0).left.rgb
        again = renderer.render(data, frame_index=0).left.rgb
        data.time = 0.7
        later = renderer.render(data, frame_index=0).left.rgb
    finally:
        renderer.close()
        data.time = 0.0
    assert first.tobytes() == again.tobytes()
    # Same noise draw (same frame index), so what differs is the light: flicker, lamp motion, sun rays.
    assert np.abs(first.astype(int) - later.astype(int)).mean() > 0.5
