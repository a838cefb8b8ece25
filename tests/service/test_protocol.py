"""The wire protocol on its own: round trips, schema versions, evolution, malformed bytes."""

import msgspec
import numpy as np
import pytest

from maris_vision.estimate import PoseEstimate
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.perception.frame import LiveFrame
from maris_vision.service import protocol
from maris_vision.service.frames import (
    decode_image,
    encode_image,
    estimate_from_message,
    frame_from_message,
    frame_message,
    pose_message,
)
from maris_vision.service.protocol import Frame, ProtocolError


def _frame(seed=0, size=(64, 48)) -> LiveFrame:
    rng = np.random.default_rng(seed)
    w, h = size
    images = {side: rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for side in ("left", "right")}
    T = np.eye(4)
    T[:3, 3] = [1.0, -2.0, 0.5]
    return LiveFrame(images, 123, ("arm_j1", "arm_j2"), np.array([0.1, -0.2]), T)


@pytest.mark.parametrize("encoding", ["rgb8", "png"])
def test_frame_round_trip_is_lossless(encoding):
    frame = _frame()
    message = protocol.decode(protocol.encode(frame_message(frame, 7, encoding)), Frame)
    back = frame_from_message(message, (64, 48))
    assert message.seq == 7 and back.stamp_ns == 123 and back.joint_names == frame.joint_names
    np.testing.assert_array_equal(back.rgb["left"], frame.rgb["left"])
    np.testing.assert_allclose(back.T_world_vehicle_nav, frame.T_world_vehicle_nav, atol=1e-12)


@pytest.mark.parametrize("state", ["tracking", "held", "searching"])
def test_a_pose_estimate_crosses_the_wire_and_back(state):
    """pose_message and estimate_from_message are inverses (to float rounding): pose, state, confidence, covariance, reason."""
    found = state != "searching"
    T = make_T(rotation_about_axis([0.2, 1.0, -0.3], 0.7), [0.1, -0.2, 1.4]) if found else None
    covariance = np.diag(np.arange(1.0, 7.0)) * 1e-4
    estimate = PoseEstimate(T, state, 0.8 if found else 0.0, covariance, {"refine": 3.5}, "" if found else "not yet")
    frame = protocol.decode(protocol.encode(frame_message(_frame(), 5)), Frame)
    wire = protocol.decode(protocol.encode(pose_message(estimate, frame, 9, "pipe_orange", np.eye(4), 1.0, 2.0)), protocol.Pose)
    back = estimate_from_message(wire)
    assert (back.state, back.confidence, back.reason) == (estimate.state, estimate.confidence, estimate.reason)
    np.testing.assert_allclose(back.covariance, covariance)
    assert back.timings_ms["refine"] == 3.5 and back.timings_ms["total"] == 2.0
    if found:
        np.testing.assert_allclose(back.T_cam_left_obj, T, atol=1e-12)
    else:
        assert back.T_cam_left_obj is None and wire.position_m is None


def test_jpeg_is_close():
    rgb = np.full((48, 64, 3), 120, np.uint8)
    assert np.abs(decode_image(encode_image(rgb, "jpeg"), "left", (64, 48)).astype(int) - 120).max() <= 3


def test_wrong_schema_version_is_refused_by_name():
    body = msgspec.to_builtins(frame_message(_frame(), 1), builtin_types=(bytes,)) | {"schema": 2}
    with pytest.raises(ProtocolError, match="schema version 2 is not supported"):
        protocol.decode(msgspec.msgpack.encode(body), Frame)


def test_added_fields_are_ignored_and_missing_defaults_filled():
    """Schema evolution: a newer sender's extra field is ignored; an optional field may be left out."""
    body = msgspec.to_builtins(frame_message(_frame(), 1), builtin_types=(bytes,)) | {"exposure_us": 800}
    assert protocol.decode(msgspec.msgpack.encode(body), Frame).seq == 1
    pose = {"schema": 1, "type": "pose", "seq": 3, "frame_seq": 2, "stamp_acquired_ns": 1, "stamp_published_ns": 2,
            "object_id": "pipe", "state": "searching", "confidence": 0.0}  # fmt: skip
    decoded = protocol.decode(msgspec.msgpack.encode(pose), protocol.Pose)
    assert decoded.position_m is None and decoded.frame_id == "cam_left"


@pytest.mark.parametrize(
    ("payload", "match"),
    [
        (b"", "not a protocol message"),
        (b"\xc1garbage", "not a protocol message"),
        (protocol.encode(frame_message(_frame(), 1))[:-500], "not a protocol message|bad frame"),
        (msgspec.msgpack.encode({"schema": 1, "type": "frame", "seq": 1}), "bad frame"),
        (msgspec.msgpack.encode({"schema": 1, "type": "pose", "seq": 1}), "bad pose|bad frame"),
    ],
)
def test_malformed_bytes_raise_protocol_error(payload, match):
    with pytest.raises(ProtocolError, match=match):
        protocol.decode(payload, Frame)


def test_image_problems_are_named():
    frame = frame_message(_frame(), 1)
    with pytest.raises(ProtocolError, match="the left image is 64x48, the rig's cameras are 640x480"):
        frame_from_message(frame, (640, 480))
    frame.right.data = frame.right.data[:-3]
    with pytest.raises(ProtocolError, match="right rgb8 image has"):
        frame_from_message(frame, (64, 48))
    frame = frame_message(_frame(), 1, "png")
    frame.left.data = frame.left.data[:40]
    with pytest.raises(ProtocolError, match="not a readable png"):
        frame_from_message(frame, (64, 48))


def test_requests_decode_by_type():
    for request in (protocol.StatusRequest(), protocol.SelectTarget(object="can"), protocol.Reset(), protocol.Shutdown()):
        assert type(protocol.decode(protocol.encode(request), protocol.Request)) is type(request)
    with pytest.raises(ProtocolError, match="bad status|bad launch|bad"):
        protocol.decode(msgspec.msgpack.encode({"schema": 1, "type": "launch"}), protocol.Request)
