"""A client written only from docs/protocol.md (raw pyzmq + msgspec msgpack, no project client) gets correct poses."""

import time

import msgspec
import numpy as np
import zmq


def _image(rgb):
    return {"encoding": "rgb8", "width": rgb.shape[1], "height": rgb.shape[0], "data": rgb.tobytes()}


def _quat_xyzw(R):
    """Unit quaternion (x y z w) of a rotation matrix (w > 0 branch is enough for these poses)."""
    w = np.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    if w < 1e-3:
        raise ValueError("rotation too close to 180 degrees for this simple conversion")
    return [(R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w), w]


def test_doc_only_client_receives_correct_poses(service, smoke_frames):
    ctx = zmq.Context()
    push = ctx.socket(zmq.PUSH)
    push.setsockopt(zmq.IMMEDIATE, 1)
    push.connect(f"tcp://127.0.0.1:{service.ports['frames']}")
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.SUBSCRIBE, b"pose")
    sub.setsockopt(zmq.SUBSCRIBE, b"heartbeat")
    sub.connect(f"tcp://127.0.0.1:{service.ports['poses']}")
    req = ctx.socket(zmq.REQ)
    req.connect(f"tcp://127.0.0.1:{service.ports['control']}")
    try:
        req.send(msgspec.msgpack.encode({"schema": 1, "type": "reset", "seq": 1}))
        assert req.poll(10_000) and msgspec.msgpack.decode(req.recv())["ok"]
        while sub.recv_multipart()[0] != b"heartbeat":  # the subscription is live
            pass
        stamp = time.time_ns() + 10**12  # later than anything the shared service has seen
        last = truth = None
        for seq, (frame, T_true) in enumerate(smoke_frames, start=1):
            T = frame.T_world_vehicle_nav
            message = {
                "schema": 1, "type": "frame", "seq": seq, "stamp_acquired_ns": stamp + seq * 100_000_000,
                "left": _image(frame.rgb["left"]), "right": _image(frame.rgb["right"]),
                "robot": {"joint_names": list(frame.joint_names), "joint_angles": [float(a) for a in frame.joint_angles],
                          "vehicle_position_m": [float(v) for v in T[:3, 3]], "vehicle_quat_xyzw": [float(v) for v in _quat_xyzw(T[:3, :3])]},
            }  # fmt: skip
            push.send(msgspec.msgpack.encode(message))
            while True:
                assert sub.poll(20_000), "no pose within 20 s"
                topic, body = sub.recv_multipart()
                pose = msgspec.msgpack.decode(body)
                if topic == b"pose" and pose["frame_seq"] == seq:
                    break
            assert pose["schema"] == 1 and pose["type"] == "pose" and pose["frame_id"] == "cam_left"
            assert len(pose["covariance"]) == 36 and pose["state"] in ("searching", "tracking", "lost", "held")
            last, truth = pose, T_true
        assert last["state"] == "tracking" and last["confidence"] >= 0.0
        assert np.linalg.norm(np.array(last["position_m"]) - truth[:3, 3]) < 0.015
        q = np.array(last["quat_xyzw"])
        assert abs(np.linalg.norm(q) - 1.0) < 1e-6
        req.send(msgspec.msgpack.encode({"schema": 1, "type": "status", "seq": 2}))
        assert req.poll(10_000)
        status = msgspec.msgpack.decode(req.recv())["status"]
        assert status["frames_processed"] >= len(smoke_frames) and status["errors"] == 0
    finally:
        for s in (push, sub, req):
            s.close(linger=0)
        ctx.term()
