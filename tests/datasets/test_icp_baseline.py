"""The icp-baseline method: tracking on the smoke dataset, convergence, lost state, and its frames.

Measured on the smoke frames (coastal and turbid water, 0.8-1.6 m, the orange pipe) the translation
error is 10-20 mm on five frames and 65 mm on the last (mean 23 mm; it was 8-27 mm before the renderer's
one-quantisation change of issue 22). ICP is chaotic on that frame: scaling its image's brightness by
0.05 % moves its error by several millimetres, so the bounds below leave room for it and test for the
failures that matter (a broken prediction or frame convention, tens of centimetres or more). Most of the
error is the stereo, not the registration: SGBM puts
the shiny, nearly textureless pipe about 1.4 px of disparity too far (its specular band appears
behind the surface), and ICP follows the cloud. Broken variants fail clearly: without the
navigation-based prediction the error reaches 17-21 cm, with ICP started from T_obj_cam (or its
result inverted) about 2 m. Without ICP at all (navigation dead reckoning from the true first pose)
these three-frame scenes stay within 23 mm, so the perturbed-start test is the one that needs the
registration to work. The smoke rig's R1 is the identity, so the R1^T rotation is checked on a
synthetic rotated rig instead (about 1 mm from the true plane; 31 mm without R1^T).
"""

import cv2
import numpy as np
import pytest

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.methods.icp_baseline import (
    IcpBaseline,
    IcpParams,
    disparity_cloud,
    grey,
    make_sgbm,
)
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.perception.frame import LiveFrame
from maris_vision.perception.rectify import Rectifier
from maris_vision.rig import SIDES, StereoRig

TOLERANCE_M = 0.03
WORST_M = 0.1  # a frame may be off by more than TOLERANCE_M, but a broken prediction is off by 17-21 cm, a broken frame by 2 m


@pytest.fixture(scope="module")
def smoke_dataset(smoke):
    """The session's smoke dataset, opened for reading."""
    return BopStereoDataset(smoke, "test")


@pytest.fixture(scope="module")
def model():
    return load_object("pipe_orange")


def _axis_angle_deg(T_a, T_b) -> float:
    """Angle between the pipe axes (object z) of two poses, sign-free: the pipe's symmetries leave only it."""
    return float(np.rad2deg(np.arccos(min(1.0, abs(T_a[:3, 2] @ T_b[:3, 2])))))


@pytest.fixture(scope="module")
def tracked(smoke_dataset, model):
    """Per frame of every smoke scene, in order: (sample, estimate) from the first frame's true pose."""
    rig = smoke_dataset.rig()
    results = []
    for scene_id in smoke_dataset.scenes():
        method = IcpBaseline()
        for i, sample in enumerate(smoke_dataset.frames(scene_id)):
            if i == 0:
                method.start_sequence(rig, model, sample.gt["left"][0].T_cam_obj)
            results.append((sample, method.process(sample.live_frame())))
    return results


def test_tracks_the_smoke_frames_within_3_cm(tracked):
    errors = np.array([np.linalg.norm(e.T_cam_left_obj[:3, 3] - s.gt["left"][0].T_cam_obj[:3, 3]) for s, e in tracked])
    axes = np.array([_axis_angle_deg(e.T_cam_left_obj, s.gt["left"][0].T_cam_obj) for s, e in tracked])
    ms = [sum(e.timings_ms.values()) for _, e in tracked]
    print(f"\ntranslation error mm: {np.round(errors * 1e3, 1).tolist()} (mean {errors.mean() * 1e3:.1f})")
    print(f"axis error deg: {np.round(axes, 2).tolist()}; per-frame ms: {np.round(ms).tolist()}")
    assert len(errors) == 6
    assert np.mean(errors < TOLERANCE_M) >= 2 / 3, errors
    assert np.median(errors) < TOLERANCE_M and errors.max() < WORST_M, errors
    assert np.median(axes) < 3.0, axes
    assert sum(e.state == "tracking" for _, e in tracked) >= 4
    for _, e in tracked:
        assert 0.0 <= e.confidence <= 1.0
        assert set(e.timings_ms) == {"rectify", "sgbm", "icp"}
        assert np.allclose(e.T_cam_left_obj[:3, :3] @ e.T_cam_left_obj[:3, :3].T, np.eye(3), atol=1e-9)


def test_a_perturbed_start_converges(smoke_dataset, model, tracked):
    """From 2 cm and 3 degrees off, ICP ends nearer the estimate it gives from the true start than it began.

    That estimate, not the ground truth, is the target: it carries the stereo's bias (about 2 cm on
    these frames), so from 2 cm away the estimate gets no closer to the truth on average, only to
    where the data put the object.
    """
    rig = smoke_dataset.rig()
    first = [(s, e) for s, e in tracked if s.im_id == 0]
    start_pos, end_pos, start_axis, end_axis = [], [], [], []
    for sample, reference in first:
        T_gt, T_ref = sample.gt["left"][0].T_cam_obj, reference.T_cam_left_obj
        for seed in range(6):
            rng = np.random.default_rng(seed)
            direction = rng.normal(size=3)
            start = T_gt @ make_T(rotation_about_axis(rng.normal(size=3), np.deg2rad(3.0)), np.zeros(3))
            start[:3, 3] += 0.02 * direction / np.linalg.norm(direction)
            method = IcpBaseline()
            method.start_sequence(rig, model, start)
            T = method.process(sample.live_frame()).T_cam_left_obj
            start_pos.append(np.linalg.norm(start[:3, 3] - T_ref[:3, 3]))
            end_pos.append(np.linalg.norm(T[:3, 3] - T_ref[:3, 3]))
            start_axis.append(_axis_angle_deg(start, T_ref))
            end_axis.append(_axis_angle_deg(T, T_ref))
            assert np.linalg.norm(T[:3, 3] - T_gt[:3, 3]) < 0.05
    start_pos, end_pos = np.array(start_pos), np.array(end_pos)
    print(f"\nto the true-start estimate, mm: {np.round(start_pos * 1e3).tolist()} -> {np.round(end_pos * 1e3).tolist()}")
    print(f"axis deg: {np.round(start_axis, 1).tolist()} -> {np.round(end_axis, 1).tolist()}")
    # 0.62 on the smoke frames (since the renderer quantises once; 0.6 was the bound before, on other bytes); without the
    # registration the start would stay put (ratio 1).
    assert end_pos.mean() < 0.75 * start_pos.mean()
    assert np.mean(end_pos < start_pos) >= 0.75
    assert np.mean(end_axis) < 0.75 * np.mean(start_axis)


def test_black_images_are_lost_without_error(smoke_dataset, model):
    sample = next(smoke_dataset.frames(smoke_dataset.scenes()[0]))
    rig = smoke_dataset.rig()
    method = IcpBaseline()
    T0 = sample.gt["left"][0].T_cam_obj
    method.start_sequence(rig, model, T0)
    black = np.zeros((rig.image_height, rig.image_width, 3), np.uint8)
    frame = sample.live_frame()
    for _ in range(2):  # and again: a lost frame leaves the method ready for the next
        estimate = method.process(LiveFrame({"left": black, "right": black}, frame.stamp_ns, frame.joint_names,
                                            frame.joint_angles, frame.T_world_vehicle_nav))  # fmt: skip
        assert estimate.state == "lost" and estimate.confidence == 0.0
        assert np.allclose(estimate.T_cam_left_obj, T0)
    assert method.process(frame).state == "tracking"


def test_misuse_is_refused(model):
    with pytest.raises(RuntimeError):
        IcpBaseline().process(LiveFrame({}, 0, (), np.zeros(0), np.eye(4)))
    with pytest.raises(ValueError):
        IcpBaseline().start_sequence(_rotated_rig(), model, None)
    with pytest.raises(ValueError):
        IcpParams(num_disparities=170)
    assert IcpBaseline.name == "icp-baseline" and IcpBaseline.needs_first_pose


# ---------------------------------------------------------------------------------------------
# The cloud's frame, on a rig whose rectification rotates the left camera (R1 far from identity)

W, H = 640, 480
K = np.array([[554.26, 0.0, 319.5], [0.0, 554.26, 239.5], [0.0, 0.0, 1.0]])
D = np.array([0.092, -0.061, 0.0005, -0.0004, 0.012])
R_RIGHT_LEFT = rotation_about_axis([0, 1, 0], np.deg2rad(-4.0)) @ rotation_about_axis([1, 0, 0], np.deg2rad(1.0))
T_RIGHT_LEFT = np.array([-0.12, 0.004, 0.006])
PLANE_POINT = np.array([0.02, -0.01, 1.0])  # left optical frame
PLANE_NORMAL = np.array([0.25, -0.2, -1.0]) / np.linalg.norm([0.25, -0.2, -1.0])
TEXEL_M = 0.0015


def _rotated_rig() -> StereoRig:
    return StereoRig.from_calibration((W, H), K, D, K, D, R_RIGHT_LEFT, T_RIGHT_LEFT, np.eye(4))


def _render_plane(side: str, texture: np.ndarray) -> np.ndarray:
    """The raw (distorted) RGB image of a textured plane, ray-traced per pixel."""
    u, v = np.meshgrid(np.arange(W, dtype=float), np.arange(H, dtype=float))
    pixels = np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2)
    xy = cv2.undistortPoints(pixels, K, D, criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12))
    rays = np.c_[xy.reshape(-1, 2), np.ones(W * H)]
    if side == "left":
        origin, directions = np.zeros(3), rays
    else:  # p_right = R p_left + T: the right camera's rays in the left frame
        origin, directions = -R_RIGHT_LEFT.T @ T_RIGHT_LEFT, rays @ R_RIGHT_LEFT
    s = ((PLANE_POINT - origin) @ PLANE_NORMAL) / (directions @ PLANE_NORMAL)
    points = origin + s[:, None] * directions - PLANE_POINT
    e1 = np.cross(PLANE_NORMAL, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(PLANE_NORMAL, e1)
    centre = texture.shape[0] / 2
    a = (points @ e1 / TEXEL_M + centre).reshape(H, W).astype(np.float32)
    b = (points @ e2 / TEXEL_M + centre).reshape(H, W).astype(np.float32)
    grey = np.clip(cv2.remap(texture, a, b, cv2.INTER_LINEAR), 0, 255).astype(np.uint8)
    return np.repeat(grey[:, :, None], 3, axis=2)


def test_disparity_cloud_is_in_the_left_optical_frame():
    rig = _rotated_rig()
    assert np.rad2deg(np.arccos((np.trace(rig.R1) - 1) / 2)) > 3.0  # the check needs a real rectifying rotation
    rng = np.random.default_rng(0)
    texture = cv2.GaussianBlur(rng.uniform(0, 255, (1200, 1200)).astype(np.float32), (0, 0), 1.2)
    texture = cv2.normalize(texture, None, 0, 255, cv2.NORM_MINMAX)
    rectifier = Rectifier(rig)
    left, right = (grey(rectifier.image(side, _render_plane(side, texture))) for side in SIDES)
    params = IcpParams()
    points = disparity_cloud(make_sgbm(params), left, right, rig, params)
    assert len(points) > 0.5 * W * H
    distance = np.abs((points - PLANE_POINT) @ PLANE_NORMAL)
    assert np.median(distance) < 0.003 and np.percentile(distance, 90) < 0.006, np.median(distance)
