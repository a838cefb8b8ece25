"""The re-check of a doubtful track: when the detector searches afresh, and whether one of its poses clearly wins.

A lock on a wrong pose that the outline fits nearly as well (an amphora turned end over end in
haze) is otherwise kept for good. Once the tracked frames' quality (`quality.track_quality`, the
confidence before its calibration) has stayed mostly low, the detector searches the whole frame,
and one of its hypotheses (its best or a rival it kept, such as the tracked pose's twin end over
end) replaces the tracked pose only when it scores at least a floor and a margin more; either way
the verdict says how decisive it was, which the confidence carries.
Both thresholds are strict because a detection's score alone often favours a wrong pose over a good
track; the trigger backs off for the same reason and for speed (a re-check costs a detection and the
scoring; docs/decisions.md: "Re-check of a doubtful track"). A confident track locked on a twin is left to
the rivals (`rivals.py`), which cost a fraction of a detection.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.estimate import PoseEstimate
from maris_vision.perception.detector import Detection, Detector
from maris_vision.perception.hypotheses import decisiveness
from maris_vision.perception.quality import track_quality
from maris_vision.perception.view import FrameView

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RecheckParams:
    """When a track counts as doubtful, how long it may stay so, and what a detection must score to replace it."""

    # Doubtful frames (state `tracking`, rejected ones included, track quality below `below`) count up, others
    # count down: a re-check once the count reaches `after`. A wrong lock's quality blips up now and then
    # (a frame whose outline happens to fit), which must not restart the count.
    after: int = 4
    below: float = 0.3
    # Each re-check that leaves the track standing doubles the run the next one waits for (until a
    # replacement or a new lock): a track that stays doubtful but right costs a few re-checks, not one every `after` frames.
    backoff: float = 2.0
    min_score: float = 0.9  # the detection's score must reach this...
    margin: float = 0.05  # ...and beat the tracked pose's by this much


class Recheck:
    """Counts doubtful tracked frames and judges a fresh detection against the tracked pose."""

    def __init__(self, detector: Detector, params: RecheckParams = RecheckParams()):
        self.detector, self.params = detector, params
        self.reset()

    def reset(self) -> None:
        """Forget the run of doubtful frames and the back-off (a new lock)."""
        self._doubtful = 0
        self._wait = float(self.params.after)

    def due(self, estimate: PoseEstimate) -> bool:
        """Count this frame's estimate; True (and the count restarts) once the doubtful frames, less the others, are enough."""
        quality = track_quality(estimate.cues) if estimate.cues else 0.0  # a rejected frame has none
        doubtful = estimate.state == "tracking" and quality < self.params.below
        self._doubtful = self._doubtful + 1 if doubtful else max(0, self._doubtful - 1)
        if self._doubtful < self._wait:
            return False
        self._doubtful = 0
        return True

    def verdict(self, view: FrameView, T_tracked: NDArray[np.float64], found: Detection) -> Verdict:
        """Whether one of the detection's hypotheses (its best, then its rivals) outscores the tracked pose by the
        margin and the floor, and how decisively the winner beat the best distinct loser.

        All poses are scored as the detector scores its hypotheses, in one evidence image and one
        stereo covering them all, so none gains from its own region of interest; and each on the
        network's plain evidence and on the level the detection was found at (its core, in haze),
        the worse of the two counting, so the detection does not win only by being judged on the
        evidence it was fitted to; then shaded (`Detector.compare`)."""
        poses = [T_tracked, found.refinement.T_rect_obj] + [rival.refinement.T_rect_obj for rival in found.rivals]
        scores = self.detector.compare(poses, view, (self.detector.evidence, found.evidence))
        kept, challenger = float(scores[0]), 1 + int(np.argmax(scores[1:]))
        detected = float(scores[challenger])
        replace = detected >= max(kept + self.params.margin, self.params.min_score) and self.detector.distinct(poses[0], poses[challenger])
        winner = challenger if replace else 0
        losers = [float(score) for i, score in enumerate(scores) if i != winner and self.detector.distinct(poses[i], poses[winner])]
        sure = decisiveness(float(scores[winner]), max(losers, default=None), self.detector.params.tie_margin)
        if replace:
            log.info("re-check: hypothesis %d of the detection (score %.2f) replaces the track (%.2f)", challenger - 1, detected, kept)
            return Verdict(challenger - 1, sure)
        log.debug("re-check: the track stands (score %.2f against the detection's %.2f)", kept, detected)
        self.stood()
        return Verdict(None, sure)

    def stood(self) -> None:
        """A re-check left the track standing: the next one waits twice as long (the back-off)."""
        self._wait *= self.params.backoff


@dataclass(frozen=True)
class Verdict:
    """A re-check's outcome: which of the detection's hypotheses replaces the track (0 its best, 1... its rivals;
    None: the track stands), and how decisively the winner beat its best distinct rival (0 to 1)."""

    replacement: int | None
    decisiveness: float
