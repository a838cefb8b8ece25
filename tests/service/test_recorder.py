"""`--record FILE.mcap`: images, masks, overlays, poses and status in a standard MCAP file; the Foxglove bridge listens."""

import socket

import pytest
from mcap.reader import make_reader
from service_helpers import connect, stamped, start_service

from maris_vision.errors import MarisError
from maris_vision.rig import StereoRig
from maris_vision.service import protocol
from maris_vision.service.process import free_ports
from maris_vision.service.recorder import Recorder


def test_recording_holds_every_channel(tmp_path, smoke_config, smoke_frames, stamps):
    path = tmp_path / "run.mcap"
    port = free_ports().frames  # any free port: the Foxglove bridge's
    recorder = Recorder(StereoRig.load(smoke_config.rig), path, foxglove_port=port)
    service = start_service(smoke_config, recorder=recorder)
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=5):  # the Foxglove WebSocket bridge accepts
            pass
        with connect(service) as client:
            for frame, _ in smoke_frames:
                seq = client.frames.send(stamped(frame, stamps.next()), wait_s=2.0)
                while (pose := client.poses.next(protocol.Pose, timeout_s=20.0)) is not None and pose.frame_seq != seq:
                    pass
                assert pose is not None
            assert client.poses.next(protocol.Heartbeat, timeout_s=3.0) is not None
    finally:
        service.stop()
        service.join(timeout=10)
    counts: dict[str, int] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        for _, channel, _ in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    n = len(smoke_frames)
    for topic in ("/cam_left/image", "/cam_right/image", "/cam_left/arm_mask", "/cam_right/overlay", "/tf", "/pose_message"):
        assert counts.get(topic) == n, (topic, counts)
    assert counts.get("/pose", 0) >= n - 1 and counts.get("/object") == 1 and counts.get("/status", 0) >= 1


def test_an_existing_recording_is_not_overwritten(tmp_path, smoke_config):
    path = tmp_path / "old.mcap"
    path.write_bytes(b"precious")
    with pytest.raises(MarisError, match="not overwriting"):
        Recorder(StereoRig.load(smoke_config.rig), path)
    assert path.read_bytes() == b"precious"
