"""The built-in frame sources feed a running service through the same path as socket frames."""

import pytest
from service_helpers import connect, start_service

from maris_vision.errors import MarisError
from maris_vision.estimate import TRACKER_STATES
from maris_vision.service import protocol
from maris_vision.service.sources import ReplaySource, SimSource, make_source


def _poses(client, n: int, timeout_s: float = 60.0) -> list:
    poses = []
    while len(poses) < n and (pose := client.poses.next(protocol.Pose, timeout_s)) is not None:
        poses.append(pose)
    return poses


@pytest.mark.parametrize("kind", ["replay", "sim"])
def test_source_frames_become_poses(kind, smoke, smoke_config):
    service = start_service(smoke_config)
    # Both loop: the smoke scene has 3 frames, and a frame arriving while the tracker is busy
    # replaces the waiting one (latest-frame-wins), so one pass may give fewer than 3 poses.
    source = ReplaySource(smoke, 0, rate_hz=5.0, loop=True) if kind == "replay" else SimSource("smoke", rate_hz=5.0, loop=True)
    try:
        with connect(service) as client:
            source.start(service)
            poses = _poses(client, 3)
            assert len(poses) == 3, f"{kind}: {len(poses)} poses"
            assert all(p.state in TRACKER_STATES for p in poses)
            assert [p.frame_seq for p in poses] == sorted(p.frame_seq for p in poses)
            status = client.control.status()
            assert status.frames_rejected == 0 and status.errors == 0
    finally:
        source.stop()
        service.stop()
        service.join(timeout=10)


def test_replay_across_scenes_keeps_stamps_increasing(smoke, smoke_config):
    """Every scene restarts its stamps; the source shifts them so the tracker never sees time go back."""
    service = start_service(smoke_config)
    source = ReplaySource(smoke, None, rate_hz=20.0)
    try:
        with connect(service) as client:
            source.start(service)
            poses = _poses(client, 4, timeout_s=30.0)
            assert poses and all(b.stamp_acquired_ns > a.stamp_acquired_ns for a, b in zip(poses, poses[1:]))
            assert client.control.status().frames_rejected == 0
    finally:
        source.stop()
        service.stop()
        service.join(timeout=10)


@pytest.mark.parametrize("text", ["replay:", "replay:/no/such/dir", "sim:no_such_spec", "camera:0"])
def test_bad_sources_are_clear_errors(text):
    with pytest.raises(MarisError):
        make_source(text)
