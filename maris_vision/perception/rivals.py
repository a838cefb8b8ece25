"""The hypotheses a lock beat, kept in the world frame and compared with the track now and then as the view changes.

A detection's winner and its rivals often score within a hundredth of each other (a rock end over
end, a box on another face): from one viewpoint the evidence cannot tell them apart, and a track
that locked onto the wrong one stays there, fitting as well as the right one would. But the object
rests while the vehicle moves, so each rival is a fixed pose in the world, and the outline, the
stereo and the shading of a wrong one stop fitting as the viewpoint changes. Every few tracked
frames each rival is carried into the frame by navigation, refined briefly on the outline, and
scored with the tracked pose in one shared evidence (`Detector.compare`); a rival that wins several
comparisons in a row by a margin takes over, and the latest comparison says how decisive the track
is (docs/decisions.md: "Rivals followed through the approach").
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import invert_T
from maris_vision.perception.detector import Detector
from maris_vision.perception.hypotheses import decisiveness, half_turns
from maris_vision.perception.modalities.base import Measurements
from maris_vision.perception.optimizer import Refinement
from maris_vision.perception.view import FrameView

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RivalParams:
    """How often the rivals are compared with the track, and what it takes for one to replace it."""

    every: int = 5  # tracked frames between comparisons (the viewpoint must change between them to tell anything new)
    wins: int = 3  # consecutive comparisons a rival must win...
    margin: float = 0.02  # ...each by at least this score
    # A comparison in which no pose scores this much tells nothing (a flash of light on the haze, the object nearly gone)
    # and counts neither way. Not higher: while the arm crosses the object, every pose scores lower, but a twin whose
    # whole outline fits equally well often differs in the part left in view (docs/decisions.md: "Rivals followed
    # through the approach").
    min_score: float = 0.5
    # A rival this far behind the track in a comparison is given up: the view has ruled it out.
    given_up_below: float = 0.15


@dataclass(frozen=True)
class Comparison:
    """A comparison's outcome: the rival's refinement that replaces the track (None: the track stands) and how
    decisively the winner beat the best distinct loser (0 to 1; None: the comparison told nothing)."""

    replacement: Refinement | None
    decisiveness: float | None


class Rivals:
    """World-frame poses of the distinct hypotheses the track's pose beat, each with its run of won comparisons."""

    def __init__(self, detector: Detector, params: RivalParams = RivalParams()):
        self.detector, self.params = detector, params
        self.reset()

    def reset(self) -> None:
        """No rivals (a new search)."""
        self._T_world_obj: list[NDArray[np.float64]] = []
        self._wins: list[int] = []
        self._frames = 0

    def start(self, T_world_rect: NDArray[np.float64], T_locked: NDArray[np.float64], rivals: list[NDArray[np.float64]]) -> None:
        """A new lock at `T_locked` beat these poses (rectified left frame, camera at `T_world_rect`): follow them and
        the lock's own twins (`half_turns`) from now on, each distinct from the lock and from those before it."""
        poses: list[NDArray[np.float64]] = []
        for candidate in [*rivals, *half_turns(self.detector.body, T_locked)]:
            if all(self.detector.distinct(candidate, T) for T in [T_locked, *poses]):
                poses.append(candidate)
        self._T_world_obj = [T_world_rect @ T for T in poses]
        self._wins = [0] * len(poses)
        self._frames = 0

    def due(self) -> bool:
        """Count a tracked frame; True on every `every`-th while there are rivals."""
        if not self._T_world_obj:
            return False
        self._frames += 1
        return self._frames % self.params.every == 0

    def poses(self, T_world_rect: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """The rivals carried into the rectified left frame of a camera at `T_world_rect`."""
        to_rect = invert_T(T_world_rect)
        return [to_rect @ T for T in self._T_world_obj]

    def compare(self, view: FrameView, T_tracked: NDArray[np.float64], T_world_rect: NDArray[np.float64]) -> Comparison:
        """Refine each rival briefly on the outline, score all with the tracked pose in one evidence, and judge.

        The rivals' refined poses are kept (the world-frame poses follow navigation's drift as the track does). A
        winner is only named: the caller judges whether it takes over, and then `start`s afresh around it."""
        predicted = self.poses(T_world_rect)
        evidence = view.evidence(view.geometry.covering([T_tracked, *predicted]), self.detector.evidence)
        # The tracked pose is refined in this evidence as the rivals are, so that none is judged on evidence it was fitted to
        # and the others not.
        track, *refined = [self.detector.optimizer.refine(T, Measurements(evidence), self.detector.params.coarse) for T in [T_tracked, *predicted]]
        poses = [track.T_rect_obj] + [r.T_rect_obj for r in refined]
        scores = self.detector.compare(poses, view, (self.detector.evidence,))
        tracked, rivals = float(scores[0]), scores[1:]
        log.debug("rivals compared: track %.3f, rivals %s, wins %s", tracked, np.round(rivals, 3).tolist(), self._wins)
        if max(scores) < self.params.min_score:
            return Comparison(None, None)
        keep = [i for i, score in enumerate(rivals) if score >= tracked - self.params.given_up_below and self.detector.distinct(poses[0], poses[1 + i])]
        wins = [self._wins[i] + 1 if rivals[i] >= tracked + self.params.margin else 0 for i in range(len(rivals))]
        self._T_world_obj = [T_world_rect @ refined[i].T_rect_obj for i in keep]
        self._wins = [wins[i] for i in keep]
        best = max(keep, key=lambda i: rivals[i], default=None)
        if best is not None and self._wins[keep.index(best)] >= self.params.wins:
            log.info("rival %d (score %.2f) has beaten the track (%.2f) in %d comparisons", best, rivals[best], tracked, self.params.wins)
            losers = [tracked] + [float(rivals[i]) for i in keep if i != best]
            return Comparison(refined[best], decisiveness(float(rivals[best]), max(losers), self.detector.params.tie_margin))
        rival = max((float(rivals[i]) for i in keep), default=None)
        return Comparison(None, decisiveness(tracked, rival, self.detector.params.tie_margin))
