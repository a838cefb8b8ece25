"""What an evaluated method sees and returns: exactly what a live system has, nothing more.

A method gets, per sequence, the rig, the object model and (only if it declares
`needs_first_pose`) the first frame's ground-truth pose; per frame, the raw stereo images and the
robot state the vehicle reports (joint angles, navigation pose, timestamp). It never sees ground
truth otherwise.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from maris_vision.objects import ObjectModel
from maris_vision.perception.frame import LiveFrame
from maris_vision.rig import StereoRig


@dataclass(frozen=True)
class Estimate:
    """A method's answer for one frame: the object's pose in the left optical frame and its belief in it."""

    T_cam_left_obj: NDArray[np.float64]
    score: float = 1.0  # confidence in [0, 1]
    state: str = "tracking"  # "searching", "tracking" or "lost"
    timings_ms: dict[str, float] = field(default_factory=dict)


class Method(ABC):
    """A pose estimation method run by `maris eval`, one sequence at a time, frames in order."""

    name: str = ""
    needs_first_pose: bool = False  # True: the harness passes the first frame's true pose

    @abstractmethod
    def start_sequence(self, rig: StereoRig, model: ObjectModel, first_pose: NDArray[np.float64] | None) -> None:
        """Reset for a new sequence of the object `model` seen by `rig`."""

    @abstractmethod
    def process(self, frame: LiveFrame) -> Estimate | None:
        """The estimate for this frame, or None when the method has nothing to report."""
