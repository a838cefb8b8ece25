"""The controller's object estimate: bad measurements refused with a reason, symmetric flips harmless, jumps gated."""

import numpy as np
import pytest

from maris_vision.control.pose_filter import PoseFilter, PoseMeasurement
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects import load_object

T_OBJ = make_T(rotation_about_axis([0, 1, 0], np.pi / 2), [2.0, 0.1, 0.05])


def _m(t, T_world_obj=T_OBJ, state="tracking", confidence=0.9):
    return PoseMeasurement(t, None if T_world_obj is None else T_world_obj.copy(), np.eye(4), state, confidence)


@pytest.fixture
def pipe_filter():
    return PoseFilter(load_object("pipe_orange"))


@pytest.mark.parametrize(
    ("measurement", "reason"),
    [
        (_m(1.0, None), "no pose (tracker tracking)"),
        (_m(1.0, np.full((4, 4), np.nan)), "non-finite"),
        (_m(1.0, state="lost"), "tracker lost"),
        (_m(1.0, confidence=0.2), "confidence"),
        (_m(1.0, confidence=float("nan")), "confidence"),
        (_m(-2.0), "stale"),
    ],
)
def test_bad_measurements_are_refused(pipe_filter, measurement, reason):
    assert reason in pipe_filter.update(1.0, measurement)
    assert pipe_filter.T_world_obj is None and pipe_filter.lost(1.0)


def test_end_for_end_flip_does_not_corrupt_the_estimate(pipe_filter):
    flipped = T_OBJ @ make_T(rotation_about_axis([1, 0, 0], np.pi), [0, 0, 0])
    for k in range(10):
        assert pipe_filter.update(0.1 * k, _m(0.1 * k, flipped if k % 2 else T_OBJ)) is None
    axis_true, axis_est = T_OBJ[:3, 2], pipe_filter.T_world_obj[:3, 2]
    assert abs(abs(axis_true @ axis_est) - 1.0) < 1e-6
    np.testing.assert_allclose(pipe_filter.T_world_obj[:3, 3], T_OBJ[:3, 3], atol=1e-9)


def test_a_single_jump_is_gated_but_a_persistent_one_replaces_the_estimate(pipe_filter):
    pipe_filter.update(0.0, _m(0.0))
    moved = T_OBJ.copy()
    moved[:3, 3] += [0.5, 0, 0]
    assert "jump" in pipe_filter.update(0.1, _m(0.1, moved))
    assert np.allclose(pipe_filter.T_world_obj, T_OBJ)
    pipe_filter.update(0.2, _m(0.2, moved))
    assert pipe_filter.update(0.3, _m(0.3, moved)) is None
    np.testing.assert_allclose(pipe_filter.T_world_obj[:3, 3], moved[:3, 3], atol=1e-9)


def test_target_lost_after_a_gap(pipe_filter):
    pipe_filter.update(0.0, _m(0.0))
    assert not pipe_filter.lost(2.9) and pipe_filter.lost(3.1)
