"""`maris serve` and `maris listen` as processes: clear errors at start, clean signals, clients outliving a restart."""

import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from service_helpers import ALL_TOPICS, stamped

from maris_vision.service import protocol
from maris_vision.service.client import PoseClient
from maris_vision.service.config import Ports
from maris_vision.service.process import ServiceProcess, free_ports, write_config

START_TIMEOUT_S = 120


def _maris(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "maris_vision.cli", *args], capture_output=True, text=True, timeout=timeout, check=False)


def _config(tmp_path, smoke, ports: Ports, **extra) -> Path:
    return write_config(tmp_path / "service.yaml", ports, rig=str(smoke / "camera_rig.yaml"), **extra)


def test_bad_config_and_busy_port_exit_non_zero_with_one_line(tmp_path, smoke):
    broken = tmp_path / "broken.yaml"
    broken.write_text("ports: {frames: [1, 2\n")
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("objekt: pipe_orange\n")
    for path, message in ((broken, "malformed YAML"), (unknown, "objekt"), (tmp_path / "missing.yaml", "not found")):
        result = _maris("serve", "--config", str(path))
        assert result.returncode == 2 and message in result.stderr and str(path) in result.stderr, result.stderr
    ports = free_ports()
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", ports.poses))
        busy.listen()
        result = _maris("serve", "--config", str(_config(tmp_path, smoke, ports)))
    assert result.returncode == 2 and "cannot bind the poses socket" in result.stderr, result.stderr
    result = _maris("serve", "--bind", "0.0.0.0")
    assert result.returncode == 2 and "requires CurveZMQ keys" in result.stderr


@pytest.mark.slow  # restarts a service process; the service's sockets are in CI's subset
def test_clients_reconnect_after_a_restart_within_2_s(tmp_path, smoke, smoke_frames, stamps):
    ports = free_ports()
    config = _config(tmp_path, smoke, ports)
    service = ServiceProcess(config, threads=1)
    stop = threading.Event()
    with PoseClient(ports=ports, topics=ALL_TOPICS) as client:

        def stream():  # a camera at 10 Hz that never stops, whatever the service does
            i = 0
            while not stop.wait(0.1):
                client.frames.send(stamped(smoke_frames[i % len(smoke_frames)][0], stamps.next()))
                i += 1

        sender = threading.Thread(target=stream, daemon=True)
        sender.start()
        try:
            assert client.poses.next(protocol.Pose, timeout_s=30.0) is not None
            assert service.stop(signal.SIGTERM) == 0
            assert any("service stopped" in line for line in service.stderr_lines)
            while client.poses.receive(0.2) is not None:  # what the old service sent
                pass
            restarted_ns = time.time_ns()
            service = ServiceProcess(config, threads=1)
            ready = time.monotonic()
            pose = client.poses.next(protocol.Pose, timeout_s=10.0)
            assert pose is not None and time.monotonic() - ready <= 2.0, "no pose within 2 s of the restart"
            assert pose.stamp_published_ns > restarted_ns  # from the new service, not one queued from the old
            assert client.control.status().frames_processed >= 1
        finally:
            stop.set()
            sender.join()
            assert service.stop(signal.SIGINT) == 0


def test_replay_source_and_listen(tmp_path, smoke):
    ports = free_ports()
    service = ServiceProcess(_config(tmp_path, smoke, ports), "--source", f"replay:{smoke}:0", "--rate", "5", "--loop", threads=1)
    try:
        result = _maris("listen", "--port", str(ports.poses), "--count", "4", "--duration", "60", timeout=120)
        pose_lines = [line for line in result.stdout.splitlines() if line.startswith("pose")]
        assert result.returncode == 0 and len(pose_lines) == 4, result.stdout + result.stderr
        assert "Hz" in pose_lines[-1] and "latency" in pose_lines[-1]
    finally:
        assert service.stop() == 0


@pytest.mark.parametrize("source", ["replay:/no/such/dataset", "sim:no_such_spec", "camera:0"])
def test_bad_source_is_one_line(source):
    result = _maris("serve", "--source", source)
    assert result.returncode == 2 and result.stderr.startswith("maris: error:"), result.stderr
