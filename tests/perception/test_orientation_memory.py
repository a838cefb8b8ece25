"""The world-frame orientation memory: when it starts, what it predicts, what drops it; and the optimizer's prior."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from maris_vision.geometry import make_T, rotation_about_axis, rotation_angle
from maris_vision.objects import load_object
from maris_vision.perception.body import Body
from maris_vision.perception.optimizer import Optimizer
from maris_vision.perception.orientation_memory import OrientationMemory, OrientationMemoryParams
from tests.perception.test_refinement import PROJECTIONS, RIG, UNBIASED, _evidence, _pose

R_TRUE = rotation_about_axis([0.2, -1.0, 0.4], 0.9)
STRONG = np.diag([1e6] * 3 + [1e8] * 3)  # normal equations of a well-seen frame
NO_PULL = np.zeros(6)


def _turned(R: np.ndarray, degrees: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(np.deg2rad(degrees)).as_matrix() @ R


def _steady_memory(frames: int, axes=()) -> OrientationMemory:
    memory = OrientationMemory([np.asarray(a, float) for a in axes])
    for _ in range(frames):
        memory.observe(R_TRUE, STRONG, NO_PULL, 1e3)
    return memory


def test_it_starts_only_after_the_estimate_has_been_steady():
    frames = OrientationMemoryParams().steady_frames
    assert not _steady_memory(frames).active  # the first frame has nothing to be steady against
    assert _steady_memory(frames + 1).active
    memory = OrientationMemory([])
    for k in range(3 * frames):  # converging by a degree per frame, as after a detection: never steady
        memory.observe(_turned(R_TRUE, np.array([1.0, 0.0, 0.0]) * k), STRONG, NO_PULL, 1e3)
    assert not memory.active


def test_a_resting_object_through_jittery_navigation_is_predicted_within_the_jitter():
    rng = np.random.default_rng(3)
    memory = OrientationMemory([])
    jitter_deg = OrientationMemoryParams().attitude_jitter_deg
    errors = []
    for _ in range(40):
        memory.observe(_turned(R_TRUE, rng.normal(0.0, jitter_deg, 3)), STRONG, NO_PULL, 1e3)
        if memory.active:
            errors.append(np.degrees(rotation_angle(memory.R_world_obj @ R_TRUE.T)))
    assert len(errors) > 20
    assert np.median(errors) < jitter_deg  # averaged: better than one frame's jitter
    R_world_rect = rotation_about_axis([1.0, 0.3, 0.0], 0.4)
    R_rect_obj, information = memory.prediction(R_world_rect)
    np.testing.assert_allclose(R_rect_obj, R_world_rect.T @ memory.R_world_obj, atol=1e-12)
    # Navigation's jitter bounds what the prediction may claim, however many frames it saw.
    assert np.linalg.eigvalsh(information).max() <= 1.0 / np.deg2rad(jitter_deg) ** 2 * 1.001


def test_data_pulling_harder_than_a_bias_explains_drops_it():
    memory = _steady_memory(10)
    memory.observe(R_TRUE, STRONG, np.deg2rad(np.r_[1.5, 0.0, 0.0, 0.0, 0.0, 0.0]), 1e3)
    assert memory.active
    memory.observe(R_TRUE, STRONG, np.deg2rad(np.r_[0.0, 2.5, 0.0, 0.0, 0.0, 0.0]), 1e3)
    assert not memory.active
    memory.reset()
    assert not memory.active and not _steady_memory(1).active


def test_a_symmetric_bodys_spin_gets_no_information():
    axis = np.array([0.0, 0.0, 1.0])
    memory = _steady_memory(20, axes=[axis])
    _, information = memory.prediction(np.eye(3))  # object frame
    assert axis @ information @ axis < 1e3  # about nothing: the spin is the optimizer's to hold
    across = np.array([1.0, 0.0, 0.0])
    assert across @ information @ across > 1e5


def test_bad_forgetting_is_refused():
    with pytest.raises(ValueError, match="forgetting"):
        OrientationMemory([], OrientationMemoryParams(forgetting=1.0))


def test_a_prior_holds_the_rotation_and_the_data_pull_points_back_to_the_truth():
    pipe = Body(load_object("pipe_orange"))
    T_true = _pose(1.2)
    evidence = _evidence(pipe, T_true)
    tilt = np.deg2rad(np.array([0.0, 3.0, 0.0]))  # about the pipe's object-frame y axis: across its axis
    start = T_true @ make_T(Rotation.from_rotvec(tilt).as_matrix(), np.zeros(3))
    optimizer = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED)
    free = optimizer.refine(start, evidence)
    assert np.degrees(rotation_angle(free.T_rect_obj[:3, :3].T @ T_true[:3, :3])) < 0.5
    held = optimizer.refine(start, evidence, prior=np.diag([1e10] * 3 + [0.0] * 3))
    assert np.degrees(rotation_angle(held.T_rect_obj[:3, :3].T @ start[:3, :3])) < 0.1
    pull = held.data_pull[:3]
    assert np.degrees(np.linalg.norm(pull)) == pytest.approx(3.0, rel=0.3)
    assert pull @ -tilt / (np.linalg.norm(pull) * np.linalg.norm(tilt)) > 0.9  # back towards the truth
