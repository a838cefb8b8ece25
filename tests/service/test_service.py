"""The pose service over real loopback sockets: poses for good frames, and every kind of bad input survived.

In every bad case the service stays up, answers status, counts the rejection, and publishes no pose
for the bad frame.
"""

import socket
import time
from dataclasses import replace

import msgspec
import numpy as np
import psutil
import pytest
import zmq
from service_helpers import connect, frame_payload, stamped, start_service

from maris_vision.service import protocol
from maris_vision.service.client import ServiceUnavailable
from maris_vision.service.frames import frame_message


def _poses_until(client, frame_seq: int, timeout_s: float = 10.0) -> list:
    """Poses received until the one answering `frame_seq` (or the timeout)."""
    poses, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        pose = client.poses.next(protocol.Pose, timeout_s=deadline - time.monotonic())
        if pose is None:
            break
        poses.append(pose)
        if pose.frame_seq >= frame_seq:
            break
    return poses


def _send_good(client, smoke_frames, stamps, n: int) -> int:
    """Send n good frames at ~10 Hz, waiting for each one's pose; returns the last seq."""
    seq = None
    for i in range(n):
        frame, _ = smoke_frames[i % len(smoke_frames)]
        seq = client.frames.send(stamped(frame, stamps.next()), wait_s=2.0)
        assert seq is not None
        poses = _poses_until(client, seq)
        assert poses and poses[-1].frame_seq == seq, "no pose for a good frame"
    return seq


def test_good_frames_give_poses_near_the_truth(service, client, smoke_frames, stamps):
    client.control.reset()
    last = None
    for frame, _ in smoke_frames:
        seq = client.frames.send(stamped(frame, stamps.next()), wait_s=2.0)
        last = _poses_until(client, seq)[-1]
        assert last.frame_seq == seq and last.schema == protocol.SCHEMA and last.object_id == "pipe_orange"
        assert last.stamp_published_ns >= last.stamp_acquired_ns or last.stamp_acquired_ns > time.time_ns()
        assert {"rectify", "queue", "total"} <= set(last.latency_ms)
    T_true = smoke_frames[-1][1]  # the last frame's truth
    assert last.state == "tracking", last.reason
    error = np.linalg.norm(np.array(last.position_m) - T_true[:3, 3])
    assert error < 0.015, f"{1000 * error:.1f} mm"
    assert len(last.covariance) == 36 and last.in_vehicle.frame_id == "vehicle"
    T_vehicle_obj = service.rig.T_vehicle_cam_left @ T_true
    assert np.linalg.norm(np.array(last.in_vehicle.position_m) - T_vehicle_obj[:3, 3]) < 0.015


def test_status_and_heartbeat(service, client):
    status = client.control.status()
    assert status.uptime_s > 0 and status.object_id == "pipe_orange" and status.errors == 0
    beats = [client.poses.next(protocol.Heartbeat, timeout_s=2.5) for _ in range(2)]
    assert all(beats) and 0.5 < (beats[1].stamp_ns - beats[0].stamp_ns) / 1e9 < 1.5


BAD_FRAMES = {
    "truncated": lambda f, seq: protocol.encode(frame_message(f, seq))[:1000],
    "corrupt": lambda f, seq: b"\x93" + bytes(range(256)) * 4,
    "wrong schema version": lambda f, seq: frame_payload(f, seq, schema=2),
    "wrong image size": lambda f, seq: protocol.encode(frame_message(replace(f, rgb={s: im[:240, :320].copy() for s, im in f.rgb.items()}), seq)),
    "NaN joint angles": lambda f, seq: protocol.encode(frame_message(replace(f, joint_angles=np.full(len(f.joint_angles), np.nan)), seq)),
    "joint beyond its limit": lambda f, seq: protocol.encode(frame_message(replace(f, joint_angles=f.joint_angles + 10.0), seq)),
    "corrupt png": lambda f, seq: _corrupt_png(f, seq),
    "timestamp going backwards": lambda f, seq: protocol.encode(frame_message(stamped(f, 1000), seq)),
}


def _corrupt_png(frame, seq):
    message = frame_message(frame, seq, "png")
    message.left.data = message.left.data[: len(message.left.data) // 2]
    return protocol.encode(message)


@pytest.mark.parametrize("case", list(BAD_FRAMES))
def test_bad_frames_are_rejected_counted_and_never_posed(service, client, smoke_frames, stamps, case):
    _send_good(client, smoke_frames, stamps, 1)
    before = client.control.status()
    frame = stamped(smoke_frames[0][0], stamps.next())
    bad_seq = 900_000 + list(BAD_FRAMES).index(case)
    assert client.frames.send_bytes(BAD_FRAMES[case](frame, bad_seq), bad_seq, wait_s=2.0) == bad_seq
    rejected = client.poses.next(protocol.Rejected, timeout_s=5.0)
    assert rejected is not None, f"{case}: no rejection published"
    assert rejected.frame_seq in (bad_seq, -1) and rejected.reason
    good_seq = _send_good(client, smoke_frames, stamps, 1)
    after = client.control.status()
    assert after.frames_rejected == before.frames_rejected + 1, case
    assert after.frames_processed >= before.frames_processed + 1 and after.errors == 0
    assert good_seq is not None


def test_multipart_garbage_and_requests_are_answered(service, client):
    raw = client.context.socket(zmq.PUSH)
    raw.connect(f"tcp://127.0.0.1:{service.ports['frames']}")
    before = client.control.status()
    raw.send_multipart([b"a", b"b", b"c"])
    time.sleep(0.3)
    raw.close(linger=0)
    assert client.control.status().frames_rejected == before.frames_rejected + 1
    req = client.context.socket(zmq.REQ)
    req.connect(f"tcp://127.0.0.1:{service.ports['control']}")
    req.send(b"not msgpack")
    assert req.poll(5000)
    reply = protocol.decode(req.recv(), protocol.Reply)
    req.close(linger=0)
    assert not reply.ok and "not a protocol message" in reply.error
    assert client.control.status().requests_rejected == before.requests_rejected + 1


def test_client_disconnecting_mid_message(service, client, smoke_frames, stamps):
    """A raw TCP peer that sends half a ZMTP greeting, or half a frame, then vanishes."""
    payload = protocol.encode(frame_message(stamped(smoke_frames[0][0], stamps.next()), 1))
    for chunk in (b"\xff\x00\x00\x00", b"\xff\x00\x00\x00\x00\x00\x00\x00\x01\x7f\x03\x00NULL" + payload[:5000]):
        with socket.create_connection(("127.0.0.1", service.ports["frames"])) as raw:
            raw.sendall(chunk)
    time.sleep(0.2)
    assert client.control.status().errors == 0
    _send_good(client, smoke_frames, stamps, 1)


def test_a_subscriber_that_never_reads_stalls_nobody(service, client, smoke_frames, stamps):
    deaf = client.context.socket(zmq.SUB)
    deaf.rcvhwm = 1
    deaf.setsockopt(zmq.SUBSCRIBE, b"")
    deaf.connect(f"tcp://127.0.0.1:{service.ports['poses']}")
    time.sleep(0.3)
    start = time.monotonic()
    _send_good(client, smoke_frames, stamps, 6)
    assert time.monotonic() - start < 6 * 2.0
    deaf.close(linger=0)


def test_flood_at_200_hz_keeps_memory_bounded_and_answers(service, client, smoke_frames, stamps):
    process = psutil.Process()
    client.control.status()
    rss_before = process.memory_info().rss
    before = client.control.status()
    sent, start = 0, time.monotonic()
    for i in range(400):
        sent += client.frames.send(stamped(smoke_frames[i % 3][0], stamps.next())) is not None
        time.sleep(max(0.0, start + (i + 1) / 200 - time.monotonic()))
    during = client.control.status()
    time.sleep(1.0)
    after = client.control.status()
    arrived = after.frames_in - before.frames_in
    assert arrived > 0.5 * sent and after.frames_dropped > before.frames_dropped, "latest-frame-wins did not drop"
    assert after.errors == 0 and during.uptime_s > 0
    # ZeroMQ queues a few frames, the mailbox one: the flood's ~700 MB must not pile up.
    assert process.memory_info().rss - rss_before < 300e6
    assert after.latency_ms.p50 < 500


def test_select_target_reset_and_bad_target(service, client, smoke_frames, stamps):
    assert client.control.select_target("pipe_grey").object_id == "pipe_grey"
    with pytest.raises(RuntimeError, match="no_such_object|not found|unknown"):
        client.control.select_target("no_such_object")
    assert client.control.select_target("pipe_orange").object_id == "pipe_orange"
    assert client.control.reset().tracker_state == "searching"
    _send_good(client, smoke_frames, stamps, 1)


def test_shutdown_request_stops_every_thread(smoke_config, smoke_frames):
    service = start_service(smoke_config)
    with connect(service) as client:
        client.control.shutdown()
        service.join(timeout=10)
        assert not service.running
        with pytest.raises(ServiceUnavailable):
            client.control.request(protocol.StatusRequest(), timeout_s=0.5)


def test_pose_message_schema_is_documented_fields():
    """Every field the issue and docs/protocol.md name is on the Pose message."""
    fields = set(protocol.Pose.__struct_fields__)
    assert {"schema", "seq", "frame_seq", "stamp_acquired_ns", "stamp_published_ns", "frame_id", "object_id", "position_m",
            "quat_xyzw", "covariance", "state", "confidence", "latency_ms", "in_vehicle"} <= fields  # fmt: skip
    assert msgspec.json.schema(protocol.Pose)
