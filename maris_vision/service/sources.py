"""Built-in frame sources of `maris serve --source`: a dataset replayed, or a rendered simulation.

A source runs on its own thread inside the service and hands each frame, encoded as the wire
Frame an external client would send, to `PoseService.submit`: the same decoding, checks and
latest-frame-wins path as the frames socket. Frames are paced at the camera rate (or `rate_hz`).
- `replay:DATASET_DIR[:SCENE]`: the dataset's frames as a live system receives them (raw
  images, joint angles, navigation pose, stamps). Each scene switches the tracker to the scene's
  object and resets it; stamps are shifted so they keep increasing across scenes and loops.
- `sim[:SPEC]`: a scene rendered live from a dataset spec (default `datasets/demo.yaml`, the
  approach to the pipe), navigation given by the simulation's true vehicle pose.
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.evaluate import one_split
from maris_vision.datasets.generator import SceneRenderer, plan_scene
from maris_vision.datasets.spec import load_spec
from maris_vision.errors import MarisError
from maris_vision.objects.model import ObjectModel
from maris_vision.perception.frame import LiveFrame
from maris_vision.rig import SIDES
from maris_vision.service import protocol
from maris_vision.service.frames import frame_message

log = logging.getLogger(__name__)


class FrameSource(ABC):
    """Frames produced inside the service, paced at a rate, submitted like socket frames."""

    name: str = ""

    def __init__(self, rate_hz: float | None = None, loop: bool = False, encoding: str = "rgb8"):
        """Pace at `rate_hz` (None: the source's own camera rate); `loop` repeats the frames forever."""
        if rate_hz is not None and rate_hz <= 0:
            raise MarisError(f"--rate must be positive, got {rate_hz}")
        self.rate_hz, self.loop, self.encoding = rate_hz, loop, encoding
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.sent = 0

    @abstractmethod
    def frames(self, service) -> Iterator[tuple[LiveFrame, float]]:
        """(frame, camera rate in Hz) in order, once; may switch the service's target between scenes."""

    def start(self, service) -> None:
        """Start submitting frames to `service` on a thread."""
        self._thread = threading.Thread(target=self._run, args=(service,), name=f"maris-source-{self.name}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop submitting and wait for the thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)

    def _run(self, service) -> None:
        offset_ns, last_ns, seq = 0, None, 0
        next_time = time.monotonic()
        try:
            while not self._stop.is_set():
                for frame, camera_hz in self.frames(service):
                    period = 1.0 / (self.rate_hz or camera_hz)
                    if last_ns is not None and frame.stamp_ns + offset_ns <= last_ns:
                        offset_ns = last_ns + int(period * 1e9) - frame.stamp_ns
                    stamp = frame.stamp_ns + offset_ns
                    last_ns = stamp
                    if self._stop.wait(max(0.0, next_time - time.monotonic())):
                        return
                    next_time = max(next_time + period, time.monotonic() - period)
                    seq += 1
                    live = LiveFrame(frame.rgb, stamp, frame.joint_names, frame.joint_angles, frame.T_world_vehicle_nav)
                    service.submit(protocol.encode(frame_message(live, seq, self.encoding)))
                    self.sent += 1
                if not self.loop:
                    log.info("source %s finished after %d frames", self.name, self.sent)
                    return
        except Exception:  # a broken dataset file must not take the service down
            log.exception("source %s stopped", self.name)


class ReplaySource(FrameSource):
    """A dataset's scenes replayed as live frames."""

    def __init__(self, dataset_dir: str | Path, scene: int | None = None, **pacing):
        """Replay `scene` (None: every scene in order) of the dataset in `dataset_dir`."""
        super().__init__(**pacing)
        self.dataset_dir = Path(dataset_dir)
        self.dataset = BopStereoDataset(self.dataset_dir, one_split(self.dataset_dir))
        scenes = self.dataset.scenes()
        if scene is not None and scene not in scenes:
            raise MarisError(f"scene {scene} not in the dataset (scenes {scenes})", self.dataset_dir)
        self.scenes = scenes if scene is None else [scene]
        self.name = f"replay:{self.dataset_dir}" + ("" if scene is None else f":{scene}")

    @property
    def rig_path(self) -> Path:
        """The dataset's rig file: the service must use the cameras the images came from."""
        return self.dataset_dir / "camera_rig.yaml"

    def frames(self, service) -> Iterator[tuple[LiveFrame, float]]:
        for scene_id in self.scenes:
            samples = self.dataset.frames(scene_id)
            first = next(samples, None)
            if first is None:
                continue
            model: ObjectModel = self.dataset.model(first.gt["left"][0].obj_id)
            service.select_model(model)  # a fresh tracker: every scene starts from nothing
            camera_hz = None
            previous = None
            for sample in itertools.chain([first], samples):
                frame = sample.live_frame()
                if previous is not None and frame.stamp_ns > previous:
                    camera_hz = 1e9 / (frame.stamp_ns - previous)
                previous = frame.stamp_ns
                yield frame, camera_hz or 10.0


class SimSource(FrameSource):
    """A scene of a dataset spec rendered live (MuJoCo through EGL, water and all), frame by frame."""

    def __init__(self, spec: str | Path = "demo", **pacing):
        """Render scene 0 of `spec` (a path or a name under datasets/)."""
        super().__init__(**pacing)
        self.spec = load_spec(spec)
        self.name = f"sim:{self.spec.name}"

    def frames(self, service) -> Iterator[tuple[LiveFrame, float]]:
        scene = SceneRenderer(self.spec, plan_scene(self.spec, 0))
        try:
            for index in range(self.spec.frames_per_scene):
                rendered, T_world_vehicle, _ = scene.frame(index)
                robot = rendered.robot
                yield LiveFrame(
                    rgb={side: rendered.camera(side).rgb for side in SIDES},
                    stamp_ns=int(robot.stamp_ns),
                    joint_names=tuple(robot.joint_names),
                    joint_angles=np.asarray(robot.joint_angles, float),
                    T_world_vehicle_nav=T_world_vehicle,
                ), self.spec.camera_rate_hz
        finally:
            scene.close()


def make_source(text: str, **pacing) -> FrameSource:
    """The source named by `--source`: `replay:DATASET_DIR[:SCENE]` or `sim[:SPEC]`."""
    kind, _, rest = text.partition(":")
    if kind == "replay":
        if not rest:
            raise MarisError("--source replay needs a dataset: replay:DATASET_DIR[:SCENE]")
        path, _, scene = rest.rpartition(":") if rest.rsplit(":", 1)[-1].isdigit() else (rest, "", "")
        return ReplaySource(path, int(scene) if scene else None, **pacing)
    if kind == "sim":
        return SimSource(rest or "demo", **pacing)
    raise MarisError(f"unknown frame source {text!r}: use replay:DATASET_DIR[:SCENE] or sim[:SPEC]")
