"""The tracker on real renders (the smoke dataset): lock from nothing, track, and survive bad input."""

import dataclasses
import logging

import numpy as np
import pytest
from renders import generated_dataset

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.metrics import Symmetry, pose_error
from maris_vision.estimate import TRACKER_STATES
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.perception.quality import track_quality
from maris_vision.perception.recheck import RecheckParams
from maris_vision.perception.tracker import Tracker, TrackerConfig
from maris_vision.perception.view import FrameView
from maris_vision.robot import UVMSModel


@pytest.fixture(scope="module")
def smoke_dataset(smoke):
    return BopStereoDataset(smoke, "test")


@pytest.fixture(scope="module")
def tracker(smoke_dataset):
    first = next(smoke_dataset.frames(smoke_dataset.scenes()[0]))
    return Tracker(smoke_dataset.rig(), smoke_dataset.model(first.gt["left"][0].obj_id), UVMSModel())


def _run(tracker, samples):
    tracker.reset()
    return [(s, tracker.process(s.live_frame())) for s in samples]


def test_locks_from_nothing_and_tracks_within_centimetres(tracker, smoke_dataset):
    """The detection lands near the object (within 15 cm, turbid, 1.3 m) and the next frames lock within 1.5 cm."""
    for scene in smoke_dataset.scenes():
        results = _run(tracker, list(smoke_dataset.frames(scene)))
        for n, (sample, estimate) in enumerate(results):
            assert estimate.state == "tracking", estimate.reason
            error = np.linalg.norm(estimate.T_cam_left_obj[:3, 3] - sample.gt["left"][0].T_cam_obj[:3, 3])
            assert error < (0.15 if n == 0 else 0.015), f"scene {scene} frame {sample.im_id}: {1000 * error:.1f} mm"
            assert 0.0 <= estimate.confidence <= 1.0
            assert estimate.confidence == pytest.approx(track_quality(estimate.cues))  # what it was computed from, recorded
            assert 0.5 < estimate.cues["depth_m"] < 3.0
            assert estimate.covariance.shape == (6, 6) and np.all(np.linalg.eigvalsh(estimate.covariance) > 0)
        assert "detect" in results[0][1].timings_ms and "detect" not in results[-1][1].timings_ms
        confidences = [estimate.confidence for _, estimate in results]
        assert confidences[0] == 0.0  # a fresh detection is not trusted until it has held for a few frames


def _bad(frame, **changes):
    return dataclasses.replace(frame, **changes)


@pytest.mark.parametrize(
    "spoil, reason",
    [
        (lambda f: _bad(f, rgb={"left": f.rgb["left"]}), "right image is missing"),
        (lambda f: _bad(f, rgb={"left": f.rgb["left"][:240], "right": f.rgb["right"]}), "left image must be"),
        (lambda f: _bad(f, rgb={"left": f.rgb["left"].astype(np.float32), "right": f.rgb["right"]}), "left image must be"),
        (lambda f: _bad(f, joint_angles=np.where(np.arange(len(f.joint_angles)) == 2, np.nan, f.joint_angles)), "non-finite"),
        (lambda f: _bad(f, joint_angles=f.joint_angles + 10.0), "outside its limits"),
        (lambda f: _bad(f, T_world_vehicle_nav=np.full((4, 4), np.nan)), "navigation pose"),
        (lambda f: _bad(f, stamp_ns=0), "does not follow"),
    ],
)
def test_bad_input_gives_lost_with_a_reason_and_never_a_confident_pose(tracker, smoke_dataset, spoil, reason):
    samples = list(smoke_dataset.frames(smoke_dataset.scenes()[0]))
    tracker.reset()
    good = tracker.process(samples[0].live_frame())
    bad = tracker.process(spoil(samples[1].live_frame()))
    assert bad.state == "lost" and bad.confidence == 0.0 and reason in bad.reason and bad.refused and not good.refused
    after = tracker.process(samples[2].live_frame())  # the bad frame left the tracker's state alone
    assert good.state == after.state == "tracking"
    assert after.state in TRACKER_STATES


def test_without_the_arm_mask_it_still_runs(smoke_dataset):
    first = next(smoke_dataset.frames(smoke_dataset.scenes()[0]))
    bare = Tracker(smoke_dataset.rig(), smoke_dataset.model(first.gt["left"][0].obj_id), config=TrackerConfig(arm_mask=False))
    assert bare.masker is None
    assert bare.process(first.live_frame()).state in TRACKER_STATES


def test_the_stereo_reads_only_the_rectified_rois(tracker, smoke_dataset):
    """Tracking rectifies each camera's ROI (and the histograms' band) only: the disparity is what the whole images give."""
    samples = list(smoke_dataset.frames(smoke_dataset.scenes()[0]))
    _run(tracker, samples[:2])  # locked: a pose to predict the ROIs from
    frame = samples[2].live_frame()
    T = tracker._T_rect_obj
    rois, span = tracker.geometry.rois(T), tracker.geometry.depth_span(T)
    masks = tracker.masker.masks(frame.joint_names, frame.joint_angles)
    part, whole = (FrameView(tracker.rectifier.pair(frame.rgb, regions), masks, tracker.geometry, tracker.stereo)
                   for regions in (tracker.geometry.regions(rois, tracker.evidence.context_px), None))  # fmt: skip
    evidence = part.evidence(rois, tracker.evidence)
    from_part = part.disparity(evidence, rois["left"], span).disparity
    from_whole = whole.disparity(evidence, rois["left"], span).disparity
    assert np.isfinite(from_part).mean() > 0.05
    np.testing.assert_array_equal(from_part, from_whole)


def test_rectifying_a_region_matches_the_whole_image_there(tracker, smoke_dataset):
    frame = next(smoke_dataset.frames(smoke_dataset.scenes()[0])).live_frame()
    whole = tracker.rectifier.pair(frame.rgb)
    regions = {"left": (100, 50, 420, 300), "right": (60, 80, 380, 330)}
    part = tracker.rectifier.pair(frame.rgb, regions)
    for side, (x0, y0, x1, y1) in regions.items():
        np.testing.assert_array_equal(part[side][y0:y1, x0:x1], whole[side][y0:y1, x0:x1])
        assert not part[side][:y0].any() and not part[side][:, :x0].any() and not part[side][y1:].any()


def _rotation_error_deg(T_est, T_gt, model):
    return pose_error(T_est, T_gt, Symmetry.of(model))[0]


def _wrong_lock(tracker, samples):
    """Lock on frames 0-1, then turn the held pose 90 deg about the line of sight: a lock frame 2's fit cannot mend."""
    _run(tracker, samples[:2])
    T = tracker._T_rect_obj
    centre = T[:3, :3] @ tracker.body.centre + T[:3, 3]
    turn = make_T(rotation_about_axis(centre / np.linalg.norm(centre), np.pi / 2), np.zeros(3))
    about_centre = make_T(np.eye(3), centre) @ turn @ make_T(np.eye(3), -centre)
    tracker._T_rect_obj = about_centre @ T
    return tracker.process(samples[2].live_frame())


def test_a_doubtful_track_is_rechecked_and_a_clearly_better_detection_replaces_it(smoke_dataset):
    """A wrong lock stays wrong without the re-check; with it the detector's pose takes over within the frame."""
    scene = smoke_dataset.scenes()[0]
    samples = list(smoke_dataset.frames(scene))
    model = smoke_dataset.model(samples[0].gt["left"][0].obj_id)
    rig = smoke_dataset.rig()
    never = Tracker(rig, model, config=TrackerConfig(recheck=RecheckParams(after=10**6)))
    at_once = Tracker(rig, model, config=TrackerConfig(recheck=RecheckParams(after=1, backoff=1.0)))  # every doubtful frame
    kept, rechecked = _wrong_lock(never, samples), _wrong_lock(at_once, samples)
    truth = samples[2].gt["left"][0].T_cam_obj
    assert "recheck" not in kept.timings_ms and _rotation_error_deg(kept.T_cam_left_obj, truth, model) > 45
    assert "recheck" in rechecked.timings_ms and _rotation_error_deg(rechecked.T_cam_left_obj, truth, model) < 5
    assert rechecked.state == "tracking" and rechecked.confidence == 0.0  # a fresh detection is not trusted at once


def test_a_recheck_never_trades_a_good_track_for_a_worse_pose(smoke_dataset, caplog):
    """Re-checking every frame (as if each were doubtful) keeps the track within 1.5 cm and 5 deg on both smoke scenes."""
    first = next(smoke_dataset.frames(smoke_dataset.scenes()[0]))
    model = smoke_dataset.model(first.gt["left"][0].obj_id)
    tracker = Tracker(smoke_dataset.rig(), model, config=TrackerConfig(recheck=RecheckParams(after=1, below=1.01, backoff=1.0)))
    with caplog.at_level(logging.DEBUG, logger="maris_vision.perception.recheck"):
        results = [result for scene in smoke_dataset.scenes() for result in _run(tracker, list(smoke_dataset.frames(scene)))[1:]]
    assert sum("re-check: the track stands" in message for message in caplog.messages) >= len(results) // 2  # the scores were compared
    for sample, estimate in results:
        truth = sample.gt["left"][0].T_cam_obj
        error = np.linalg.norm(estimate.T_cam_left_obj[:3, 3] - truth[:3, 3])
        assert "recheck" in estimate.timings_ms and estimate.state == "tracking"
        assert error < 0.015 and _rotation_error_deg(estimate.T_cam_left_obj, truth, model) < 5, f"frame {sample.im_id}: {1000 * error:.1f} mm"


WRONG_LOCK_SPEC = """\
name: wrong_lock
seed: 5
split: val
world: pool
objects: [amphora]
water: [turbid]
lighting: [static]
scenes: 1
frames_per_scene: 13
distance_m: [0.9, 1.2]
arm_occlusion: [0.0, 0.0]
"""


@pytest.fixture(scope="module")
def turbid_amphora(tmp_path_factory):
    """An amphora approached in turbid water at about 1 m (real renders, 13 frames)."""
    return generated_dataset(tmp_path_factory, WRONG_LOCK_SPEC)


def test_a_lock_end_over_end_is_replaced_within_ten_frames(turbid_amphora):
    """Locked on frames 0-1, then turned end over end (the twin the haze's outline barely tells apart): its
    evidence stays poor, a re-check detects afresh, and a hypothesis that explains the frame better takes over."""
    from test_hypotheses import end_over_end

    samples = list(turbid_amphora.frames(turbid_amphora.scenes()[0]))
    model = turbid_amphora.model(samples[0].gt["left"][0].obj_id)
    tracker = Tracker(turbid_amphora.rig(), model)
    locked = _run(tracker, samples[:2])
    assert all(_rotation_error_deg(e.T_cam_left_obj, s.gt["left"][0].T_cam_obj, model) < 5 for s, e in locked)
    tracker._T_rect_obj = end_over_end(tracker._T_rect_obj, tracker.detector._long_axis, tracker.body.centre)
    tracker.orientation.reset()  # the memory held the right orientation: the wrong lock starts without it
    errors, rechecked = [], False
    for sample in samples[2:12]:
        estimate = tracker.process(sample.live_frame())
        errors.append(_rotation_error_deg(estimate.T_cam_left_obj, sample.gt["left"][0].T_cam_obj, model))
        rechecked |= "recheck" in estimate.timings_ms
        if errors[-1] > 45:
            assert estimate.confidence < 0.5, "a confident pose end over end"
    assert errors[0] > 90 and rechecked, f"rotation errors after the wrong lock: {np.round(errors, 1)}"
    assert errors[-1] < 5, f"rotation errors after the wrong lock: {np.round(errors, 1)}"
