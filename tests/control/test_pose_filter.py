"""The controller's object estimate: bad measurements refused with a reason, symmetric flips harmless, jumps gated."""

import numpy as np
import pytest

from maris_vision.control.pose_filter import PoseFilter, PoseMeasurement
from maris_vision.estimate import PoseEstimate
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object

T_OBJ = make_T(rotation_about_axis([0, 1, 0], np.pi / 2), [2.0, 0.1, 0.05])


def _m(t, T_world_obj=T_OBJ, state="tracking", confidence=0.9):
    return PoseMeasurement(t, np.eye(4), PoseEstimate(None if T_world_obj is None else T_world_obj.copy(), state, confidence))


@pytest.fixture
def pipe_filter():
    return PoseFilter(load_object("pipe_orange"))


@pytest.mark.parametrize(
    ("measurement", "reason"),
    [
        (_m(1.0, None), "no pose (tracker tracking)"),
        (_m(1.0, np.full((4, 4), np.nan)), "non-finite"),
        (_m(1.0, state="lost"), "tracker lost"),
        (_m(1.0, state="held"), "tracker held"),  # moving with the hand: not a resting object's pose, however confident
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


def _moved(dx):
    T = T_OBJ.copy()
    T[:3, 3] += [dx, 0, 0]
    return T


def test_a_single_jump_is_gated_but_a_persistent_one_replaces_the_estimate(pipe_filter):
    pipe_filter.update(0.0, _m(0.0))
    moved = _moved(0.5)
    jumps = pipe_filter.params.jumps_to_reset
    for k in range(1, jumps):
        assert "jump" in pipe_filter.update(0.1 * k, _m(0.1 * k, moved))
        assert np.allclose(pipe_filter.T_world_obj, T_OBJ)
    assert pipe_filter.update(0.1 * jumps, _m(0.1 * jumps, moved)) is None
    np.testing.assert_allclose(pipe_filter.T_world_obj[:3, 3], moved[:3, 3], atol=1e-9)


def test_scattered_jumps_never_replace_the_estimate(pipe_filter):
    pipe_filter.update(0.0, _m(0.0))
    for k in range(1, 30):  # wrong locks all over the place, each far from the one before
        assert "jump" in pipe_filter.update(0.1 * k, _m(0.1 * k, _moved(0.5 + 0.3 * (k % 3))))
    assert np.allclose(pipe_filter.T_world_obj, T_OBJ)


def test_target_lost_after_a_gap(pipe_filter):
    pipe_filter.update(0.0, _m(0.0))
    assert not pipe_filter.lost(2.9) and pipe_filter.lost(3.1)


def _confirm(pipe_filter, T=T_OBJ):
    n = pipe_filter.params.confirmed_after
    for k in range(n):
        pipe_filter.update(0.1 * k, _m(0.1 * k, T))
    assert pipe_filter.confirmed
    return 0.1 * (n - 1)


def test_a_confirmed_estimate_outlasts_a_longer_gap_but_not_broken_data(pipe_filter):
    params = pipe_filter.params
    last = _confirm(pipe_filter)
    gap = last + params.lost_after_s + 1.0
    assert "tracker lost" in pipe_filter.update(gap, _m(gap, state="lost"))  # the hand hides the object
    assert not pipe_filter.lost(gap) and pipe_filter.fault(gap) is None
    assert pipe_filter.lost(last + params.confirmed_lost_after_s + 0.1)
    assert "non-finite" in pipe_filter.update(gap, _m(gap, np.full((4, 4), np.nan)))
    assert "non-finite" in pipe_filter.fault(gap)  # a broken source stops the approach after the short timeout


def test_a_track_sliding_off_a_confirmed_estimate_does_not_drag_it_along(pipe_filter):
    t = _confirm(pipe_filter)
    for k in range(1, 200):  # 6 cm/s at 10 Hz, for 20 s
        t += 0.1
        pipe_filter.update(t, _m(t, _moved(0.006 * k)))
    assert np.linalg.norm(pipe_filter.T_world_obj[:3, 3] - T_OBJ[:3, 3]) < 0.03


def test_a_confirmed_estimate_is_replaced_by_a_long_run_of_agreeing_jumps(pipe_filter):
    t = _confirm(pipe_filter)
    n = pipe_filter.params.confirmed_jumps_to_reset
    for k in range(1, n):
        assert "jump" in pipe_filter.update(t + 0.1 * k, _m(t + 0.1 * k, _moved(0.5)))
    assert pipe_filter.update(t + 0.1 * n, _m(t + 0.1 * n, _moved(0.5))) is None
    np.testing.assert_allclose(pipe_filter.T_world_obj[:3, 3], _moved(0.5)[:3, 3], atol=1e-9)
    assert not pipe_filter.confirmed
