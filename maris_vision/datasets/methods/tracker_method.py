"""`tracker`: the project's model-based stereo tracker, from nothing (no first pose), with ablation switches."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from maris_vision.datasets.methods.base import Estimate, LiveFrame, Method
from maris_vision.errors import MarisError
from maris_vision.objects import ObjectModel
from maris_vision.perception.tracker import Tracker, TrackerConfig
from maris_vision.rig import StereoRig
from maris_vision.robot import UVMSModel

# The tracker switches (`maris eval --no-arm-mask` and the like, and the bench's variants): TrackerConfig fields.
SWITCHES = ("arm_mask", "preprocess", "segnet", "depth", "fuse_histograms", "remember_orientation")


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
        """The default tracker with some switches set, e.g. arm_mask=False."""
        unknown = set(switches) - set(SWITCHES)
        if unknown:
            raise MarisError(f"unknown tracker switch {sorted(unknown)}; known: {list(SWITCHES)}")
        return cls(replace(TrackerConfig(), **switches))

    def start_sequence(self, rig: StereoRig, model: ObjectModel, first_pose: NDArray[np.float64] | None) -> None:
        """Reuse the object's tracker (its body and maps are built once) and reset it."""
        key = str(model.mesh_path)
        if key not in self._trackers:
            self._trackers[key] = Tracker(rig, model, self._robot, self.config)
        self._tracker = self._trackers[key]
        self._tracker.reset()

    def process(self, frame: LiveFrame) -> Estimate | None:
        """The tracker's estimate; None while it has never found the object."""
        if self._tracker is None:
            raise RuntimeError("process() called before start_sequence()")
        result = self._tracker.process(frame)
        if result.T_cam_left_obj is None:
            return None
        return Estimate(result.T_cam_left_obj, score=result.confidence, state=result.state, timings_ms=result.timings_ms)
