"""The one place where wire frames and poses meet the tracker's types: Frame <-> LiveFrame, PoseEstimate <-> Pose."""

from __future__ import annotations

import time

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.estimate import PoseEstimate
from maris_vision.geometry import make_T, matrix_from_quat_xyzw, quat_xyzw_from_matrix
from maris_vision.perception.frame import LiveFrame
from maris_vision.rig import SIDES
from maris_vision.service.protocol import (
    IMAGE_ENCODINGS,
    Frame,
    FramedPose,
    Image,
    Pose,
    ProtocolError,
    RobotState,
)

JPEG_QUALITY = 95


def encode_image(rgb: NDArray[np.uint8], encoding: str = "rgb8") -> Image:
    """An RGB uint8 H x W x 3 image as a wire Image, raw or PNG/JPEG-encoded."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w = rgb.shape[:2]
    if encoding == "rgb8":
        return Image(encoding="rgb8", width=w, height=h, data=rgb.tobytes())
    if encoding not in IMAGE_ENCODINGS:
        raise ValueError(f"unknown image encoding {encoding!r} (one of {IMAGE_ENCODINGS})")
    params = [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY] if encoding == "jpeg" else []
    ok, buffer = cv2.imencode(".png" if encoding == "png" else ".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), params)
    if not ok:
        raise ValueError(f"OpenCV could not encode a {w}x{h} image as {encoding}")
    return Image(encoding=encoding, width=w, height=h, data=buffer.tobytes())


def decode_image(image: Image, side: str, size: tuple[int, int]) -> NDArray[np.uint8]:
    """A wire Image as RGB uint8 of the rig's `size` (w, h); ProtocolError naming the problem otherwise."""
    w, h = size
    if (image.width, image.height) != (w, h):
        raise ProtocolError(f"the {side} image is {image.width}x{image.height}, the rig's cameras are {w}x{h}")
    if image.encoding == "rgb8":
        if len(image.data) != w * h * 3:
            raise ProtocolError(f"the {side} rgb8 image has {len(image.data)} bytes, {w}x{h}x3 = {w * h * 3} expected")
        return np.frombuffer(image.data, np.uint8).reshape(h, w, 3)
    if image.encoding not in IMAGE_ENCODINGS:
        raise ProtocolError(f"the {side} image's encoding {image.encoding!r} is not one of {IMAGE_ENCODINGS}")
    bgr = cv2.imdecode(np.frombuffer(image.data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ProtocolError(f"the {side} image is not a readable {image.encoding} file")
    if bgr.shape[:2] != (h, w):
        raise ProtocolError(f"the {side} {image.encoding} image decodes to {bgr.shape[1]}x{bgr.shape[0]}, not the declared {w}x{h}")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def frame_message(frame: LiveFrame, seq: int, encoding: str = "rgb8") -> Frame:
    """A tracker frame as the wire Frame a client sends."""
    T = np.asarray(frame.T_world_vehicle_nav, float)
    robot = RobotState(
        joint_names=list(frame.joint_names),
        joint_angles=[float(a) for a in frame.joint_angles],
        vehicle_position_m=[float(x) for x in T[:3, 3]],
        vehicle_quat_xyzw=[float(x) for x in quat_xyzw_from_matrix(T[:3, :3])],
    )
    images = {side: encode_image(frame.rgb[side], encoding) for side in SIDES}
    return Frame(seq=seq, stamp_acquired_ns=int(frame.stamp_ns), left=images["left"], right=images["right"], robot=robot)


def frame_from_message(message: Frame, size: tuple[int, int]) -> LiveFrame:
    """The tracker frame of a wire Frame, images decoded; ProtocolError for anything malformed."""
    robot = message.robot
    if len(robot.vehicle_position_m) != 3 or len(robot.vehicle_quat_xyzw) != 4:
        raise ProtocolError("the vehicle pose needs 3 position values and 4 quaternion values (x y z w)")
    q = np.asarray(robot.vehicle_quat_xyzw, float)
    position = np.asarray(robot.vehicle_position_m, float)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(position))) or abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise ProtocolError("the vehicle pose is not finite with a unit quaternion")
    rgb = {side: decode_image(getattr(message, side), side, size) for side in SIDES}
    return LiveFrame(
        rgb=rgb,
        stamp_ns=int(message.stamp_acquired_ns),
        joint_names=tuple(robot.joint_names),
        joint_angles=np.asarray(robot.joint_angles, dtype=float),
        T_world_vehicle_nav=make_T(matrix_from_quat_xyzw(q), position),
    )


def pose_message(
    estimate: PoseEstimate, frame: Frame, seq: int, object_id: str, T_vehicle_cam_left: NDArray[np.float64], queue_ms: float, total_ms: float,
) -> Pose:  # fmt: skip
    """The wire Pose for a tracker estimate of `frame`."""
    latency = {k: round(float(v), 3) for k, v in estimate.timings_ms.items() if k != "total"}
    latency |= {"queue": round(queue_ms, 3), "total": round(total_ms, 3)}
    pose = Pose(
        seq=seq, frame_seq=frame.seq, stamp_acquired_ns=frame.stamp_acquired_ns, stamp_published_ns=time.time_ns(),
        object_id=object_id, state=estimate.state, confidence=float(estimate.confidence),
        covariance=[] if estimate.covariance is None else [float(x) for x in np.asarray(estimate.covariance, float).reshape(-1)],
        latency_ms=latency, reason=estimate.reason,
    )  # fmt: skip
    T = estimate.T_cam_left_obj
    if T is not None:
        pose.position_m, pose.quat_xyzw = _position_quat(T)
        position, quat = _position_quat(np.asarray(T_vehicle_cam_left, float) @ T)
        pose.in_vehicle = FramedPose(frame_id="vehicle", position_m=position, quat_xyzw=quat)
    return pose


def estimate_from_message(pose: Pose) -> PoseEstimate:
    """The tracker's estimate a wire Pose carries (its latencies as the timings)."""
    T = None if pose.position_m is None else pose_matrix(pose.position_m, pose.quat_xyzw)
    covariance = np.asarray(pose.covariance, float).reshape(6, 6) if len(pose.covariance) == 36 else None
    return PoseEstimate(T, pose.state, float(pose.confidence), covariance, dict(pose.latency_ms), pose.reason)


def pose_matrix(position_m: list[float], quat_xyzw: list[float]) -> NDArray[np.float64]:
    """The 4x4 transform of a wire pose."""
    return make_T(matrix_from_quat_xyzw(quat_xyzw), position_m)


def _position_quat(T: NDArray[np.float64]) -> tuple[list[float], list[float]]:
    return [float(x) for x in T[:3, 3]], [float(x) for x in quat_xyzw_from_matrix(T[:3, :3])]
