"""The rivals of a lock, followed through an approach on real renders: a rock's track turned to its twin is won back."""

import numpy as np
import pytest
from renders import generated_dataset

from maris_vision.datasets.metrics import Symmetry, pose_error
from maris_vision.perception.hypotheses import half_turns
from maris_vision.perception.recheck import RecheckParams
from maris_vision.perception.tracker import Tracker, TrackerConfig

ROCK_SPEC = """\
name: rock_twin
seed: 7
split: val
world: pool
objects: ["procedural:rock:1000005"]
water: [clear]
lighting: [static]
scenes: 1
frames_per_scene: 22
camera_rate_hz: 10
distance_m: [0.7, 1.4]
arm_occlusion: [0.0, 0.0]
"""
NO_RECHECK = RecheckParams(after=10**6)  # the rivals alone


@pytest.fixture(scope="module")
def approached_rock(tmp_path_factory):
    """A procedural rock approached in clear water from about 1.4 m (real renders, 22 frames at 10 Hz)."""
    dataset = generated_dataset(tmp_path_factory, ROCK_SPEC)
    samples = list(dataset.frames(dataset.scenes()[0]))
    return dataset.rig(), dataset.model(samples[0].gt["left"][0].obj_id), samples


def _errors_after_a_twin_lock(tracker, samples, model):
    """Lock on frames 0-1, turn the track to its twin that explains the outline best (a half turn about a principal axis),
    follow that wrong lock's rivals from there, and track the remaining frames: the rotation errors and confidences."""
    symmetry = Symmetry.of(model)
    for sample in samples[:2]:
        locked = tracker.process(sample.live_frame())
    assert pose_error(locked.T_cam_left_obj, samples[1].gt["left"][0].T_cam_obj, symmetry)[0] < 5
    T_right = tracker._T_rect_obj
    tracker._T_rect_obj = half_turns(tracker.body, T_right)[0]
    tracker.orientation.reset()  # the memory held the right orientation: the wrong lock starts without it
    tracker._follow(tracker._T_rect_obj, [])
    errors, confidences = [], []
    for sample in samples[2:]:
        estimate = tracker.process(sample.live_frame())
        errors.append(pose_error(estimate.T_cam_left_obj, sample.gt["left"][0].T_cam_obj, symmetry)[0])
        confidences.append(estimate.confidence)
    return np.array(errors), np.array(confidences)


def test_a_twin_lock_stays_without_its_rivals_and_is_won_back_with_them(approached_rock):
    rig, model, samples = approached_rock
    kept, _ = _errors_after_a_twin_lock(Tracker(rig, model, config=TrackerConfig(follow_rivals=False, recheck=NO_RECHECK)), samples, model)
    assert np.all(kept[-5:] > 45), f"rotation errors without the rivals: {np.round(kept)}"
    followed = Tracker(rig, model, config=TrackerConfig(recheck=NO_RECHECK))
    errors, confidences = _errors_after_a_twin_lock(followed, samples, model)
    every, wins = followed.config.rivals.every, followed.config.rivals.wins
    won_back = every * wins  # the comparison that can first replace the track, counted from the wrong lock
    assert np.all(errors[won_back:] < 5), f"rotation errors with the rivals: {np.round(errors)}"
    wrong = errors > 45
    assert np.all(confidences[wrong] < 0.5), f"confidences while wrong: {np.round(confidences[wrong], 2)}"


def test_the_default_tracker_wins_the_twin_lock_back(approached_rock):
    """With the re-check of a doubtful track as well (a wrong lock's quality may fall low enough for one)."""
    rig, model, samples = approached_rock
    errors, confidences = _errors_after_a_twin_lock(Tracker(rig, model), samples, model)
    assert np.all(errors[-4:] < 5), f"rotation errors: {np.round(errors)}"
    assert np.all(confidences[errors > 45] < 0.5), f"confidences while wrong: {np.round(confidences[errors > 45], 2)}"

