"""Recording the service to MCAP and showing it live in Foxglove (foxglove-sdk), off the tracker's thread.

Both sinks share one foxglove Context and the same channels:
- `/cam_left/image`, `/cam_right/image`: the raw images (JPEG);
- `/cam_left/arm_mask`, `/cam_right/arm_mask`: the arm and hand mask from kinematics (PNG, rectified);
- `/cam_left/overlay`, `/cam_right/overlay`: the rectified image with the arm tinted and the
  estimated model outline (green when confident, orange when not);
- `/pose`: the object's pose in cam_left (foxglove PoseInFrame); `/tf`: world -> vehicle (navigation),
  vehicle -> cam_left, cam_left -> obj; `/object`: the object's mesh, drawn at `obj`;
- `/pose_message`, `/status`: the service's own Pose and Status messages as JSON.
The tracker thread only hands frames over; a bounded queue drops the oldest when the sinks fall
behind (counted), so recording never slows the tracker down.
"""

from __future__ import annotations

import io
import logging
import queue
import threading
from pathlib import Path

import cv2
import foxglove
import msgspec
import numpy as np
import trimesh
from foxglove.channels import (
    CompressedImageChannel,
    FrameTransformsChannel,
    PoseInFrameChannel,
    SceneUpdateChannel,
)
from foxglove.messages import (
    CompressedImage,
    FrameTransform,
    FrameTransforms,
    ModelPrimitive,
    Pose,
    PoseInFrame,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)  # fmt: skip

from maris_vision.errors import MarisError
from maris_vision.estimate import PoseEstimate
from maris_vision.geometry import quat_xyzw_from_matrix
from maris_vision.perception.arm_mask import ArmMasker
from maris_vision.perception.frame import LiveFrame
from maris_vision.perception.overlay import draw_outline, estimate_colour, tint_mask
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.tracker import Tracker
from maris_vision.rig import SIDES, StereoRig
from maris_vision.robot import UVMSModel
from maris_vision.service import protocol

log = logging.getLogger(__name__)

QUEUE_FRAMES = 2


class Recorder:
    """MCAP file and/or Foxglove WebSocket bridge for a running service."""

    def __init__(self, rig: StereoRig, path: str | Path | None = None, foxglove_port: int | None = None, foxglove_host: str = "127.0.0.1"):
        """Open the MCAP file (refusing to overwrite one) and/or start the WebSocket server."""
        if path is None and foxglove_port is None:
            raise ValueError("a Recorder needs an MCAP path, a Foxglove port, or both")
        self.rig, self.path = rig, None if path is None else Path(path)
        self.context = foxglove.Context()
        self._writer = self._server = None
        if self.path is not None:
            if self.path.exists():
                raise MarisError("recording file already exists; not overwriting it", self.path)
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = foxglove.open_mcap(self.path, context=self.context)
        if foxglove_port is not None:
            try:
                self._server = foxglove.start_server(name="maris-vision", host=foxglove_host, port=foxglove_port, context=self.context)
            except Exception as exc:  # noqa: BLE001 -- the SDK raises its own error type for a port in use
                self.close()
                raise MarisError(f"cannot start the Foxglove bridge on {foxglove_host}:{foxglove_port}: {exc}") from None
        self._channels()
        self._rectifier = Rectifier(rig)
        self._T_rect_cam = rig.T_rect_cam_left
        self._masker = ArmMasker(rig, UVMSModel())  # its own robot model: Pinocchio data is not shared across threads
        self._queue: queue.Queue = queue.Queue(maxsize=QUEUE_FRAMES)
        self._object_sent: str | None = None
        self.dropped = 0
        self._thread = threading.Thread(target=self._loop, name="maris-recorder", daemon=True)
        self._thread.start()

    def _channels(self) -> None:
        ctx = self.context
        self._images = {side: CompressedImageChannel(f"/cam_{side}/image", context=ctx) for side in SIDES}
        self._masks = {side: CompressedImageChannel(f"/cam_{side}/arm_mask", context=ctx) for side in SIDES}
        self._overlays = {side: CompressedImageChannel(f"/cam_{side}/overlay", context=ctx) for side in SIDES}
        self._pose = PoseInFrameChannel("/pose", context=ctx)
        self._tf = FrameTransformsChannel("/tf", context=ctx)
        self._scene = SceneUpdateChannel("/object", context=ctx)
        self._pose_message = foxglove.Channel("/pose_message", schema=_json_schema(protocol.Pose), context=ctx)
        self._status = foxglove.Channel("/status", schema=_json_schema(protocol.Status), context=ctx)

    def offer(self, frame: LiveFrame, estimate: PoseEstimate, pose: protocol.Pose, tracker: Tracker) -> None:
        """Hand one processed frame over (returns at once; the oldest waiting frame is dropped if the sinks lag)."""
        item = (frame, estimate, pose, tracker)
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            try:
                self._queue.get_nowait()
                self.dropped += 1
            except queue.Empty:
                pass
            self._queue.put_nowait(item)

    def status(self, status: protocol.Status) -> None:
        """Record one Status (the heartbeat's)."""
        self._status.log(msgspec.to_builtins(status))

    def close(self) -> None:
        """Flush what is queued, then close the MCAP file and stop the WebSocket server."""
        if getattr(self, "_thread", None) is not None:
            self._queue.put(None)
            self._thread.join(timeout=10)
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            log.info("recording written: %s", self.path)
        if self._server is not None:
            self._server.stop()
            self._server = None

    def _loop(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            try:
                self._write(*item)
            except Exception:  # a recording problem must not stop the service
                log.exception("recording a frame failed")

    def _write(self, frame: LiveFrame, estimate: PoseEstimate, pose: protocol.Pose, tracker: Tracker) -> None:
        stamp = _timestamp(frame.stamp_ns)
        masks = self._masker.masks(frame.joint_names, frame.joint_angles)
        for side in SIDES:
            frame_id = f"cam_{side}"
            self._images[side].log(_jpeg(frame.rgb[side], stamp, frame_id), log_time=frame.stamp_ns)
            self._masks[side].log(_png(masks[side].astype(np.uint8) * 255, stamp, frame_id), log_time=frame.stamp_ns)
            rectified = self._rectifier.image(side, frame.rgb[side])
            tint_mask(rectified, masks[side])
            if estimate.T_cam_left_obj is not None:
                P = self.rig.P1 if side == "left" else self.rig.P2
                colour = estimate_colour(estimate.state, estimate.confidence)
                draw_outline(rectified, tracker.body, self._T_rect_cam @ estimate.T_cam_left_obj, P, colour, 2)
            self._overlays[side].log(_jpeg(rectified, stamp, frame_id), log_time=frame.stamp_ns)
        transforms = [_transform("world", "vehicle", frame.T_world_vehicle_nav, stamp),
                      _transform("vehicle", "cam_left", self.rig.T_vehicle_cam_left, stamp)]  # fmt: skip
        if estimate.T_cam_left_obj is not None:
            transforms.append(_transform("cam_left", "obj", estimate.T_cam_left_obj, stamp))
            self._pose.log(PoseInFrame(timestamp=stamp, frame_id="cam_left", pose=_pose(estimate.T_cam_left_obj)), log_time=frame.stamp_ns)
        self._tf.log(FrameTransforms(transforms=transforms), log_time=frame.stamp_ns)
        self._pose_message.log(msgspec.to_builtins(pose), log_time=frame.stamp_ns)
        if self._object_sent != pose.object_id:
            self._scene.log(_object_entity(tracker, stamp), log_time=frame.stamp_ns)
            self._object_sent = pose.object_id


def _json_schema(kind: type) -> dict:
    """A struct's JSON schema with the object at the top (foxglove wants an object schema, msgspec gives a $ref)."""
    schema = msgspec.json.schema(kind)
    return {**schema["$defs"][kind.__name__], "$defs": schema["$defs"]}


def _timestamp(stamp_ns: int) -> Timestamp:
    return Timestamp(sec=int(stamp_ns // 1_000_000_000), nsec=int(stamp_ns % 1_000_000_000))


def _vector_quaternion(T: np.ndarray) -> tuple[Vector3, Quaternion]:
    T = np.asarray(T, float)
    x, y, z, w = (float(v) for v in quat_xyzw_from_matrix(T[:3, :3]))
    return Vector3(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])), Quaternion(x=x, y=y, z=z, w=w)


def _pose(T: np.ndarray) -> Pose:
    position, orientation = _vector_quaternion(T)
    return Pose(position=position, orientation=orientation)


def _transform(parent: str, child: str, T: np.ndarray, stamp: Timestamp) -> FrameTransform:
    translation, rotation = _vector_quaternion(T)
    return FrameTransform(timestamp=stamp, parent_frame_id=parent, child_frame_id=child, translation=translation, rotation=rotation)


def _jpeg(rgb: np.ndarray, stamp: Timestamp, frame_id: str) -> CompressedImage:
    _, data = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 85])
    return CompressedImage(timestamp=stamp, frame_id=frame_id, data=data.tobytes(), format="jpeg")


def _png(grey: np.ndarray, stamp: Timestamp, frame_id: str) -> CompressedImage:
    _, data = cv2.imencode(".png", grey)
    return CompressedImage(timestamp=stamp, frame_id=frame_id, data=data.tobytes(), format="png")


def _object_entity(tracker: Tracker, stamp: Timestamp) -> SceneUpdate:
    """The tracked object's mesh as an STL model attached to the `obj` frame."""
    mesh = trimesh.Trimesh(tracker.body.vertices, tracker.body.faces, process=False)
    buffer = io.BytesIO()
    mesh.export(buffer, file_type="stl")
    model = ModelPrimitive(pose=_pose(np.eye(4)), scale=Vector3(x=1.0, y=1.0, z=1.0), media_type="model/stl", data=buffer.getvalue())
    return SceneUpdate(entities=[SceneEntity(timestamp=stamp, frame_id="obj", id="target", frame_locked=True, models=[model])])
