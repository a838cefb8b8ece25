"""When a track is re-checked: after a run of doubtful frames (the others counting down), waiting twice as long
after each re-check that leaves the track standing; a confident track is not re-checked however long it is followed."""

import numpy as np

from maris_vision.estimate import PoseEstimate
from maris_vision.perception.recheck import Recheck, RecheckParams

SURE = {"iou": 0.95, "stability": 1.0, "settled": 1.0, "decisiveness": 1.0, "in_view": 1.0}
DOUBTFUL = SURE | {"iou": 0.6}  # no confidence from the silhouette


def _estimate(state: str, cues: dict[str, float]) -> PoseEstimate:
    return PoseEstimate(np.eye(4), state, 0.0, cues=cues)


def test_a_confident_track_is_never_rechecked():
    recheck = Recheck(detector=None, params=RecheckParams(after=2))
    assert not any(recheck.due(_estimate("tracking", SURE)) for _ in range(500))


def test_a_run_of_doubtful_frames_is_rechecked():
    recheck = Recheck(detector=None, params=RecheckParams(after=2))
    assert [recheck.due(_estimate("tracking", DOUBTFUL)) for _ in range(4)] == [False, True, False, True]


def test_confident_frames_count_the_doubt_down():
    recheck = Recheck(detector=None, params=RecheckParams(after=3))
    frames = [DOUBTFUL, DOUBTFUL, SURE, DOUBTFUL, DOUBTFUL]
    assert [recheck.due(_estimate("tracking", cues)) for cues in frames] == [False, False, False, False, True]


def test_frames_not_tracked_are_no_doubt():
    recheck = Recheck(detector=None, params=RecheckParams(after=2))
    assert not any(recheck.due(_estimate("searching", {})) for _ in range(10))


def test_a_recheck_that_leaves_the_track_standing_doubles_the_wait_until_a_new_lock():
    recheck = Recheck(detector=None, params=RecheckParams(after=2, backoff=2.0))
    recheck.stood()
    assert [recheck.due(_estimate("tracking", DOUBTFUL)) for _ in range(4)] == [False, False, False, True]
    recheck.reset()
    assert [recheck.due(_estimate("tracking", DOUBTFUL)) for _ in range(2)] == [False, True]
