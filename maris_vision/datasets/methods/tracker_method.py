"""`tracker`: the project's model-based stereo tracker, from nothing (no first pose), with ablation switches."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from maris_vision.datasets.methods.base import Method
from maris_vision.estimate import PoseEstimate
from maris_vision.objects.model import ObjectModel
from maris_vision.perception.frame import LiveFrame
from maris_vision.perception.tracker import Tracker, TrackerConfig
from maris_vision.rig import StereoRig
from maris_vision.robot import UVMSModel


class TrackerMethod(Method):
    """The tracker as an evaluated method; one Tracker per object model, reset per sequence."""

    name = "tracker"

    def __init__(self, config: TrackerConfig = TrackerConfig()):
        self.config = config
        self._robot = UVMSModel()
        self._trackers: dict[str, Tracker] = {}
        self._tracker: Tracker | None = None

    @classmethod
    def with_switches(cls, **switches: bool) -> TrackerMethod:
        """The default tracker with some switches set, e.g. arm_mask=False (MarisError for an unknown one)."""
        return cls(TrackerConfig.with_switches(**switches))

    def start_sequence(self, rig: StereoRig, model: ObjectModel, first_pose: NDArray[np.float64] | None) -> None:
        """Reuse the object's tracker (its body and maps are built once) and reset it."""
        key = str(model.mesh_path)
        if key not in self._trackers:
            self._trackers[key] = Tracker(rig, model, self._robot, self.config)
        self._tracker = self._trackers[key]
        self._tracker.reset()

    def process(self, frame: LiveFrame) -> PoseEstimate | None:
        """The tracker's estimate; None while it has never found the object."""
        if self._tracker is None:
            raise RuntimeError("process() called before start_sequence()")
        estimate = self._tracker.process(frame)
        return None if estimate.T_cam_left_obj is None else estimate
