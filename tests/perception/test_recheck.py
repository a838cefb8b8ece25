"""When a track is re-checked: after a run of doubtful frames, or once it has been followed for a while however well it fits."""

import numpy as np

from maris_vision.estimate import PoseEstimate
from maris_vision.perception.recheck import Recheck, RecheckParams

SURE = {"iou": 0.95, "stability": 1.0, "settled": 1.0, "decisiveness": 1.0, "in_view": 1.0}


def _estimate(state: str, cues: dict[str, float]) -> PoseEstimate:
    return PoseEstimate(np.eye(4), state, 0.0, cues=cues)


def test_a_confident_track_is_rechecked_every_so_many_tracked_frames():
    recheck = Recheck(detector=None, params=RecheckParams(every=3))
    assert [recheck.due(_estimate("tracking", SURE)) for _ in range(7)] == [False, False, True, False, False, True, False]


def test_frames_not_tracked_do_not_count_towards_the_periodic_recheck():
    recheck = Recheck(detector=None, params=RecheckParams(every=3, after=10**6))
    assert not any(recheck.due(_estimate("searching", {})) for _ in range(5))
    assert [recheck.due(_estimate("tracking", SURE)) for _ in range(3)] == [False, False, True]


def test_a_run_of_doubtful_frames_is_rechecked_before_the_period_ends():
    recheck = Recheck(detector=None, params=RecheckParams(every=100, after=2))
    doubtful = SURE | {"iou": 0.6}  # no confidence from the silhouette
    assert [recheck.due(_estimate("tracking", doubtful)) for _ in range(2)] == [False, True]
