"""The re-check of a doubtful track: when the detector searches afresh, and whether its pose clearly wins.

A lock on a wrong pose that the outline fits nearly as well (an amphora turned end over end in
haze) is otherwise kept for good. After a run of tracked frames whose confidence stays low, the
detector searches the whole frame, and its pose replaces the tracked one only when it scores at
least a floor and a margin more. Both thresholds are strict because a detection's score alone often
favours a wrong pose over a good track; the trigger is rare for the same reason and for speed (a
re-check costs a detection and the scoring; docs/decisions.md: "Re-check of a doubtful track").
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.estimate import PoseEstimate
from maris_vision.perception.detector import Detection, Detector
from maris_vision.perception.view import FrameView

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RecheckParams:
    """When a track counts as doubtful, how long it may stay so, and what a detection must score to replace it."""

    after: int = 8  # frames in a row in state `tracking` (rejected ones included) with a confidence below `below`
    below: float = 0.1
    min_score: float = 0.9  # the detection's score must reach this...
    margin: float = 0.05  # ...and beat the tracked pose's by this much


class Recheck:
    """Counts doubtful tracked frames and judges a fresh detection against the tracked pose."""

    def __init__(self, detector: Detector, params: RecheckParams = RecheckParams()):
        self.detector, self.params = detector, params
        self._doubtful = 0

    def reset(self) -> None:
        """Forget the run of doubtful frames."""
        self._doubtful = 0

    def due(self, estimate: PoseEstimate) -> bool:
        """Count this frame's estimate; True (and the count restarts) once the run of doubtful frames is long enough."""
        doubtful = estimate.state == "tracking" and estimate.confidence < self.params.below
        self._doubtful = self._doubtful + 1 if doubtful else 0
        if self._doubtful < self.params.after:
            return False
        self._doubtful = 0
        return True

    def clearly_better(self, view: FrameView, T_tracked: NDArray[np.float64], found: Detection) -> bool:
        """Whether the detection outscores the tracked pose by the margin and the floor.

        Both poses are scored as the detector scores its hypotheses, in one evidence image and one
        stereo covering both, so neither gains from its own region of interest; and both on the
        network's plain evidence and on the level the detection was found at (its core, in haze),
        so the detection does not win only by being judged on the evidence it was fitted to."""
        poses = [T_tracked, found.refinement.T_rect_obj]
        rois = view.geometry.covering(poses)
        for provider in dict.fromkeys((self.detector.evidence, found.evidence)):
            shared = view.evidence(rois, provider)
            disparity = view.disparity_of_poses(poses, shared)
            kept, detected = (self.detector.score(T, shared, disparity) for T in poses)
            if detected < max(kept + self.params.margin, self.params.min_score):
                log.debug("re-check: the track stands (score %.2f against the detection's %.2f)", kept, detected)
                return False
        log.info("re-check: the detection (score %.2f) replaces the doubtful track (%.2f)", detected, kept)
        return True
