"""The tracker's answer for one frame: one type from the tracker (or any evaluated method) to the controller.

The wire message `Pose` converts to and from it in one place (`service/frames.py`); `maris eval`'s
methods return it; the closed loop's pose sources answer with it, and the pose filter reads it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

TrackerState = Literal["searching", "tracking", "lost", "held"]
# searching until a first lock, tracking, lost after repeated rejections; held while the gripper holds the object
# (the pose follows the hand's kinematics, the confidence says how much of it was seen between the fingers).
TRACKER_STATES: tuple[str, ...] = get_args(TrackerState)
UNAVAILABLE = "unavailable"  # the state of an answer no tracker gave: the pose source did not answer


@dataclass(frozen=True)
class PoseEstimate:
    """The object's pose in the left camera's optical frame, the tracker's state and its belief in it."""

    T_cam_left_obj: NDArray[np.float64] | None  # None until the object was found once
    state: TrackerState | Literal["unavailable"]  # one of TRACKER_STATES, or UNAVAILABLE
    confidence: float  # in [0, 1]; high means a small error
    covariance: NDArray[np.float64] | None = None  # 6x6, (x, y, z, rx, ry, rz) in cam_left about the object origin; None: not given
    timings_ms: dict[str, float] = field(default_factory=dict)  # per stage, and `total`
    reason: str = ""  # why the estimate is not trusted, if it is not
    refused: bool = False  # the frame itself was unusable (bad input): nothing was computed from it
    # The measures a tracked frame's confidence is computed from (the tracker's names: silhouette IoU,
    # stability, ...), kept for its calibration (`maris eval` records them); empty where there are none.
    cues: dict[str, float] = field(default_factory=dict)

    @classmethod
    def unavailable(cls, reason: str) -> PoseEstimate:
        """The answer of a pose source that gave none (a silent or refusing service), saying why."""
        return cls(None, UNAVAILABLE, 0.0, reason=reason)
