"""The world-frame orientation memory: when it starts, what it predicts, what drops it; and the optimizer's prior."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_refinement import PROJECTIONS, RIG, UNBIASED, _evidence, _pose  # the refinement tests' synthetic scene

from maris_vision.geometry import make_T, rotation_about_axis, rotation_angle
from maris_vision.objects.model import load_object
from maris_vision.perception.body import Body
from maris_vision.perception.modalities.base import Measurements
from maris_vision.perception.optimizer import Optimizer
from maris_vision.perception.orientation_memory import OrientationMemory, OrientationMemoryParams

R_TRUE = rotation_about_axis([0.2, -1.0, 0.4], 0.9)
STRONG = np.diag([1e6] * 3 + [1e8] * 3)  # normal equations of a well-seen frame
NO_PULL = np.zeros(6)
STEADY = OrientationMemoryParams().steady_frames


def _turned(R: np.ndarray, degrees) -> np.ndarray:
    """R turned by a world-frame rotation vector given in degrees."""
    return Rotation.from_rotvec(np.deg2rad(np.asarray(degrees, float))).as_matrix() @ R


def _memory(axes=()) -> OrientationMemory:
    return OrientationMemory([np.asarray(a, float) for a in axes], translation_damping=1e3)


def _steady_memory(frames: int, axes=(), H=STRONG) -> OrientationMemory:
    memory = _memory(axes)
    for _ in range(frames):
        memory.observe(R_TRUE, H, NO_PULL)
    return memory


def test_it_starts_only_after_the_estimate_has_been_steady():
    assert not _steady_memory(STEADY).active  # the first frame has nothing to be steady against
    assert _steady_memory(STEADY + 1).active
    memory = _memory()
    for k in range(3 * STEADY):  # converging by a degree per frame, as after a detection: never steady
        memory.observe(_turned(R_TRUE, [k, 0.0, 0.0]), STRONG, NO_PULL)
    assert not memory.active


def test_a_resting_object_through_jittery_navigation_is_predicted_within_the_jitter():
    rng = np.random.default_rng(3)
    memory = _memory()
    jitter_deg = OrientationMemoryParams().attitude_jitter_deg
    errors = []
    for _ in range(40):
        memory.observe(_turned(R_TRUE, rng.normal(0.0, jitter_deg, 3)), STRONG, NO_PULL)
        if memory.active:
            errors.append(np.degrees(rotation_angle(memory.R_world_obj @ R_TRUE.T)))
    assert len(errors) > 20
    assert np.median(errors) < jitter_deg  # averaged: better than one frame's jitter
    R_world_rect = rotation_about_axis([1.0, 0.3, 0.0], 0.4)
    R_rect_obj, information = memory.prediction(R_world_rect)
    np.testing.assert_allclose(R_rect_obj, R_world_rect.T @ memory.R_world_obj, atol=1e-12)
    # Navigation's jitter bounds what the prediction may claim, however many frames it saw.
    assert np.linalg.eigvalsh(information).max() <= 1.0 / np.deg2rad(jitter_deg) ** 2 * 1.001


def test_the_memory_learns_only_along_what_the_frames_saw():
    x_obj, y_obj = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    H = np.diag([1e6, 0.0, 0.0, 1e8, 1e8, 1e8])  # the frames see a turn about the object's x axis only
    memory = _steady_memory(STEADY + 10, H=H)
    memory.observe(_turned(R_TRUE, 0.5 * R_TRUE @ (x_obj + y_obj)), H, NO_PULL)  # offset along both (world frame)
    moved = Rotation.from_matrix(memory.R_world_obj @ R_TRUE.T).as_rotvec()
    along_x, along_y = moved @ (R_TRUE @ x_obj), moved @ (R_TRUE @ y_obj)
    assert along_x > 0.02 * np.deg2rad(0.5)
    assert abs(along_y) < 1e-3 * along_x
    _, information = memory.prediction(np.eye(3))  # object frame: high about x, next to nothing about y
    assert x_obj @ information @ x_obj > 1e5 > 1e3 > y_obj @ information @ y_obj


def test_data_pulling_harder_than_a_bias_explains_drops_it_until_fresh_steady_frames():
    memory = _steady_memory(10)
    memory.observe(R_TRUE, STRONG, np.deg2rad([1.5, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert memory.active
    memory.observe(R_TRUE, STRONG, np.deg2rad([0.0, 2.5, 0.0, 0.0, 0.0, 0.0]))
    assert not memory.active
    for _ in range(STEADY):  # the held estimates looked steady; that does not count
        memory.observe(R_TRUE, STRONG, NO_PULL)
        assert not memory.active
    memory.observe(R_TRUE, STRONG, NO_PULL)
    assert memory.active


def test_broken_data_drop_it_and_a_reset_forgets():
    memory = _steady_memory(10)
    memory.observe(R_TRUE, np.full((6, 6), np.nan), NO_PULL)
    assert not memory.active
    memory = _steady_memory(10)
    memory.observe(R_TRUE, STRONG, np.full(6, np.nan))
    assert not memory.active
    memory = _steady_memory(10)
    memory.reset()
    for _ in range(STEADY):
        memory.observe(R_TRUE, STRONG, NO_PULL)
        assert not memory.active


def test_a_symmetric_bodys_spin_gets_no_information_and_does_not_wander():
    axis = np.array([0.0, 0.0, 1.0])
    H = np.diag([1e6, 1e3, 1e8, 1e8, 1e8, 1e8])  # the weak tilt of a pipe whose near end left the view
    rng = np.random.default_rng(5)
    memory = _steady_memory(STEADY + 1, axes=[axis], H=H)
    start = memory.R_world_obj
    for _ in range(200):  # navigation's jitter turns the world axis a little every frame
        memory.observe(_turned(memory.R_world_obj, rng.normal(0.0, 0.15, 3)), H, NO_PULL)
    R = start.T @ memory.R_world_obj
    spin = np.degrees(abs(Rotation.from_matrix(R).as_rotvec() @ axis))
    assert spin < 1.0  # the estimates keep the memory's spin; the memory must not turn it itself
    _, information = memory.prediction(np.eye(3))  # object frame
    assert axis @ information @ axis < 1e3  # about nothing: the spin is the optimizer's to hold
    across = np.array([1.0, 0.0, 0.0])
    assert across @ information @ across > 1e5


def test_bad_forgetting_is_refused():
    with pytest.raises(ValueError, match="forgetting"):
        OrientationMemory([], 1e3, OrientationMemoryParams(forgetting=1.0))


def test_a_prior_holds_the_rotation_and_the_data_pull_points_back_to_the_truth():
    pipe = Body(load_object("pipe_orange"))
    T_true = _pose(1.2)
    evidence = Measurements(_evidence(pipe, T_true))
    tilt = np.deg2rad(np.array([0.0, 3.0, 0.0]))  # about the pipe's object-frame y axis: across its axis
    start = T_true @ make_T(Rotation.from_rotvec(tilt).as_matrix(), np.zeros(3))
    optimizer = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED)
    free = optimizer.refine(start, evidence)
    assert np.degrees(rotation_angle(free.T_rect_obj[:3, :3].T @ T_true[:3, :3])) < 0.5
    assert np.degrees(np.linalg.norm(free.data_pull[:3])) < 0.2  # converged: the data ask for little more
    held = optimizer.refine(start, evidence, prior=np.diag([1e10] * 3 + [0.0] * 3))
    assert np.degrees(rotation_angle(held.T_rect_obj[:3, :3].T @ start[:3, :3])) < 0.1
    pull = held.data_pull[:3]
    assert np.degrees(np.linalg.norm(pull)) == pytest.approx(3.0, rel=0.3)
    assert pull @ -tilt / (np.linalg.norm(pull) * np.linalg.norm(tilt)) > 0.9  # back towards the truth
