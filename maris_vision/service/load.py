"""Driving a `maris serve` process under load and measuring it (the service benchmark and its CI soak).

`ServiceProcess` starts the real command and waits for its ready line; `run_load` sends frames at a
fixed rate from one client while several subscribers read the poses, samples the service's
resident memory, and returns the figures: latency from frame received to pose published (the
service's own `total` in each pose), end to end (sent to received by a subscriber), drops on both
sides, rejections and errors.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import msgspec
import numpy as np
import psutil
import yaml

from maris_vision.errors import MarisError
from maris_vision.perception.frame import LiveFrame
from maris_vision.service import protocol
from maris_vision.service.client import ControlClient, FramePublisher, PoseSubscriber
from maris_vision.service.config import Ports

START_TIMEOUT_S = 180


class ServiceProcess:
    """`maris serve --config FILE` as a child process (SIGINT on close)."""

    def __init__(self, config_path: str | Path, *args: str, threads: int | None = None):
        """Start it and wait for the ready line; MarisError with its stderr if it does not come."""
        env = os.environ | ({"OMP_NUM_THREADS": str(threads)} if threads else {})
        command = [sys.executable, "-m", "maris_vision.cli", "serve", "--config", str(config_path), *args]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        self.stderr_lines: list[str] = []
        threading.Thread(target=self._read_stderr, daemon=True).start()
        line: list[str] = []
        reader = threading.Thread(target=lambda: line.append(self.process.stdout.readline()), daemon=True)
        reader.start()
        reader.join(START_TIMEOUT_S)
        if not line or not line[0].startswith("maris serve ready"):
            self.process.kill()
            raise MarisError(f"maris serve did not start: {''.join(self.stderr_lines[-20:])}")
        self.psutil = psutil.Process(self.process.pid)

    def _read_stderr(self) -> None:
        for text in self.process.stderr:
            self.stderr_lines.append(text)

    def rss_bytes(self) -> int:
        """The service's resident memory now."""
        return self.psutil.memory_info().rss

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 30.0) -> int:
        """Signal it and wait; its exit code. One that does not stop dumps its threads' stacks, is killed, and is an error."""
        if self.process.poll() is None:
            self.process.send_signal(sig)
        try:
            return self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.send_signal(signal.SIGUSR1)  # `maris serve` dumps every thread's stack (faulthandler)
            time.sleep(1.0)
            self.process.kill()
            self.process.wait()
            raise MarisError(f"maris serve did not stop within {timeout_s:.0f} s of signal {sig}; its last output: "
                             f"{''.join(self.stderr_lines[-60:])}") from None  # fmt: skip


def free_ports() -> Ports:
    """Three TCP ports free on loopback now (for a service started next)."""
    sockets = [socket.socket() for _ in range(3)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    numbers = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return Ports(frames=numbers[0], poses=numbers[1], control=numbers[2])


def write_config(path: Path, ports: Ports, **keys) -> Path:
    """A service config file with these ports and other keys."""
    path.write_text(yaml.safe_dump({"ports": msgspec.to_builtins(ports)} | keys))
    return path


@dataclass
class LoadResult:
    """What one load run measured."""

    rate_hz: float
    duration_s: float
    subscribers: int
    frames_sent: int
    frames_dropped_by_client: int  # the socket would not take them (service busy or away)
    frames_dropped_by_service: int  # replaced by a newer frame in the service's mailbox
    frames_processed: int
    frames_rejected: int
    errors: int
    poses_received: list[int]  # per subscriber
    latency_ms: dict[str, float]  # frame received -> pose published (the service's clock)
    end_to_end_ms: dict[str, float]  # frame sent -> pose received by the first subscriber
    rss_mib: list[tuple[float, float]] = field(default_factory=list)  # (seconds into the run, MiB)

    @property
    def rss_max_mib(self) -> float:
        """The largest resident memory sampled."""
        return max(m for _, m in self.rss_mib)


def _percentiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
    p50, p99 = np.percentile(values, [50, 99])
    return {"p50": float(p50), "p99": float(p99), "max": float(np.max(values))}


def run_load(service: ServiceProcess, ports: Ports, frames: list[LiveFrame], rate_hz: float, duration_s: float,
             subscribers: int = 3, rss_every_s: float = 1.0) -> LoadResult:  # fmt: skip
    """Send `frames` (cycled, stamps increasing) at `rate_hz` for `duration_s` to a running service, 3 subscribers reading."""
    import zmq

    context = zmq.Context()
    url = "tcp://127.0.0.1:"
    subs = [PoseSubscriber(context, url + str(ports.poses), topics=(protocol.TOPIC_POSE, protocol.TOPIC_HEARTBEAT)) for _ in range(subscribers)]
    control = ControlClient(context, url + str(ports.control))
    publisher = FramePublisher(context, url + str(ports.frames))
    sent_at: dict[int, float] = {}
    received: list[list[tuple[int, float, float]]] = [[] for _ in subs]  # (frame_seq, arrival, service total ms)
    stop = threading.Event()

    def read(i: int) -> None:
        while not stop.is_set():
            message = subs[i].receive(0.2)
            if isinstance(message, protocol.Pose):
                received[i].append((message.frame_seq, time.monotonic(), message.latency_ms.get("total", float("nan"))))

    for sub in subs:  # every subscription live before the first frame (and before its reader owns the socket)
        while sub.next(protocol.Heartbeat, 5.0) is None:
            pass
    readers = [threading.Thread(target=read, args=(i,), daemon=True) for i in range(len(subs))]
    for reader in readers:
        reader.start()
    before = control.status()
    rss: list[tuple[float, float]] = []
    start = time.monotonic()
    next_rss = start
    stamp = time.time_ns()
    i = 0
    try:
        while (now := time.monotonic()) - start < duration_s:
            frame = frames[i % len(frames)]
            stamp += int(1e9 / rate_hz)
            seq = publisher.send(LiveFrame(frame.rgb, stamp, frame.joint_names, frame.joint_angles, frame.T_world_vehicle_nav))
            if seq is not None:
                sent_at[seq] = time.monotonic()
            if now >= next_rss:
                rss.append((now - start, service.rss_bytes() / 2**20))
                next_rss += rss_every_s
            i += 1
            time.sleep(max(0.0, start + i / rate_hz - time.monotonic()))
        time.sleep(1.0)  # the last poses arrive
        after = control.status()
    finally:
        stop.set()
        for reader in readers:
            reader.join()
        for zmq_socket in [*(s.socket for s in subs), control.socket, publisher.socket]:
            zmq_socket.close(linger=0)
        context.term()
    first = received[0]
    return LoadResult(
        rate_hz=rate_hz, duration_s=duration_s, subscribers=len(subs), frames_sent=publisher.sent,
        frames_dropped_by_client=publisher.dropped, frames_dropped_by_service=after.frames_dropped - before.frames_dropped,
        frames_processed=after.frames_processed - before.frames_processed, frames_rejected=after.frames_rejected - before.frames_rejected,
        errors=after.errors - before.errors, poses_received=[len(r) for r in received],
        latency_ms=_percentiles([total for _, _, total in first]),
        end_to_end_ms=_percentiles([1e3 * (arrival - sent_at[seq]) for seq, arrival, _ in first if seq in sent_at]),
        rss_mib=rss,
    )  # fmt: skip
