"""Where the closed loop's object poses come from: `truth`, `inproc` (the tracker here) or `service` (over sockets).

Each source takes one rendered stereo frame at its acquisition time and answers with the tracker's
estimate for it (`PoseEstimate`; an `unavailable` one when the source gave no answer). Simulation
time is the clock: the loop waits for the answer (so a run is the same from the same seed, however
fast the machine), and the answer reaches the controller `latency_s` of simulation time after
acquisition, as it would on the vehicle.
"""

from __future__ import annotations

import logging
import tempfile
import time
from abc import ABC, abstractmethod
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from maris_vision.errors import MarisError
from maris_vision.estimate import PoseEstimate
from maris_vision.objects.model import ObjectModel
from maris_vision.perception.frame import LiveFrame
from maris_vision.perception.tracker import Tracker
from maris_vision.rig import StereoRig
from maris_vision.robot import UVMSModel

log = logging.getLogger(__name__)

POSE_SOURCES = ("service", "inproc", "truth")
SERVICE_REPLY_TIMEOUT_S = 2.0  # a pose normally comes within a tenth of that


class PoseSource(ABC):
    """Answers stereo frames with object poses."""

    name: str = ""

    @abstractmethod
    def start_trial(self, model: ObjectModel) -> None:
        """Track this object from nothing (a new trial)."""

    @abstractmethod
    def answer(self, frame: LiveFrame, T_cam_obj_true: NDArray[np.float64]) -> PoseEstimate:
        """The estimate for one frame (`T_cam_obj_true` is used only by `truth`)."""

    def close(self) -> None:
        """Release what the source holds."""


class TruthPoses(PoseSource):
    """Ground truth from the simulation: the reference case."""

    name = "truth"

    def start_trial(self, model: ObjectModel) -> None:
        pass

    def answer(self, frame: LiveFrame, T_cam_obj_true: NDArray[np.float64]) -> PoseEstimate:
        return PoseEstimate(np.array(T_cam_obj_true, float), "tracking", 1.0)


class InprocPoses(PoseSource):
    """The tracker in this process, no sockets."""

    name = "inproc"

    def __init__(self, rig: StereoRig, robot: UVMSModel):
        """Trackers are built per object on `start_trial`."""
        self.rig, self.robot = rig, robot
        self.tracker: Tracker | None = None

    def start_trial(self, model: ObjectModel) -> None:
        self.tracker = Tracker(self.rig, model, self.robot)

    def answer(self, frame: LiveFrame, T_cam_obj_true: NDArray[np.float64]) -> PoseEstimate:
        return self.tracker.process(frame)


class ServicePoses(PoseSource):
    """A `maris serve` process on loopback, fed over its frames socket; poses read from its PUB socket."""

    name = "service"

    def __init__(self, rig_path: str | Path, threads: int | None = 1, reply_timeout_s: float = SERVICE_REPLY_TIMEOUT_S):
        """Start the service process (its own free ports) and connect a client."""
        self.reply_timeout_s = reply_timeout_s
        from maris_vision.service import protocol
        from maris_vision.service.client import PoseClient
        from maris_vision.service.process import ServiceProcess, free_ports, write_config

        self._protocol = protocol
        self._tmp = tempfile.TemporaryDirectory(prefix="maris-grasp-service-")
        self.ports = free_ports()
        config = write_config(Path(self._tmp.name) / "service.yaml", self.ports, rig=str(Path(rig_path).resolve()))
        self.process = ServiceProcess(config, threads=threads)
        self.client = PoseClient(ports=self.ports, topics=(protocol.TOPIC_POSE, protocol.TOPIC_REJECTED))
        self.timeouts = 0

    def start_trial(self, model: ObjectModel) -> None:
        # A selected target gets a fresh tracker on the service, which starts from nothing.
        self.client.control.select_target(model.name if model.source == "library" else str(model.mesh_path))

    def answer(self, frame: LiveFrame, T_cam_obj_true: NDArray[np.float64]) -> PoseEstimate:
        from maris_vision.service.frames import estimate_from_message

        seq = self.client.frames.send(frame, wait_s=self.reply_timeout_s)
        if seq is None:
            self.timeouts += 1
            return PoseEstimate.unavailable("the service did not take the frame")
        deadline = time.monotonic() + self.reply_timeout_s
        while (left := deadline - time.monotonic()) > 0:
            message = self.client.poses.receive(left)
            if isinstance(message, self._protocol.Rejected) and message.frame_seq == seq:
                return PoseEstimate.unavailable(f"the service rejected the frame: {message.reason}")
            if isinstance(message, self._protocol.Pose) and message.frame_seq == seq:
                return estimate_from_message(message)
        self.timeouts += 1
        return PoseEstimate.unavailable(f"no pose from the service within {self.reply_timeout_s} s")

    def close(self) -> None:
        self.client.close()
        self.process.stop()
        self._tmp.cleanup()


def make_pose_source(name: str, rig: StereoRig, rig_path: str | Path, robot: UVMSModel) -> PoseSource:
    """The source `--pose-source NAME` names."""
    if name == "truth":
        return TruthPoses()
    if name == "inproc":
        return InprocPoses(rig, robot)
    if name == "service":
        return ServicePoses(rig_path)
    raise MarisError(f"unknown pose source {name!r}; one of {POSE_SOURCES}")
