"""What an evaluated method sees and returns: exactly what a live system has, nothing more.

A method gets, per sequence, the rig, the object model and (only if it declares
`needs_first_pose`) the first frame's ground-truth pose; per frame, the raw stereo images and the
robot state the vehicle reports (joint angles, navigation pose, timestamp). It never sees ground
truth otherwise.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import NDArray

from maris_vision.estimate import PoseEstimate
from maris_vision.objects.model import ObjectModel
from maris_vision.perception.frame import LiveFrame
from maris_vision.rig import StereoRig


class Method(ABC):
    """A pose estimation method run by `maris eval`, one sequence at a time, frames in order."""

    name: str = ""
    needs_first_pose: bool = False  # True: the harness passes the first frame's true pose

    @abstractmethod
    def start_sequence(self, rig: StereoRig, model: ObjectModel, first_pose: NDArray[np.float64] | None) -> None:
        """Reset for a new sequence of the object `model` seen by `rig`."""

    @abstractmethod
    def process(self, frame: LiveFrame) -> PoseEstimate | None:
        """The estimate for this frame (with a pose), or None when the method has nothing to report."""
