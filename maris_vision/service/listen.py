"""`maris listen`: print the poses a running service publishes, with the rate they arrive at."""

from __future__ import annotations

import time
from collections import deque

from maris_vision.service import protocol
from maris_vision.service.client import PoseSubscriber
from maris_vision.service.protocol import Heartbeat, Pose, Rejected

RATE_WINDOW_S = 2.0


def pose_line(pose: Pose, rate_hz: float) -> str:
    """One pose as one line: seq, state, confidence, position (mm) in cam_left, latency, rate."""
    where = "no pose yet" if pose.position_m is None else "xyz " + " ".join(f"{1e3 * v:7.1f}" for v in pose.position_m) + " mm"
    latency = pose.latency_ms.get("total", float("nan"))
    return (f"pose {pose.seq:6d} frame {pose.frame_seq:6d} {pose.object_id} {pose.state:9s} conf {pose.confidence:4.2f} "
            f"{where}  latency {latency:5.1f} ms  {rate_hz:5.1f} Hz")  # fmt: skip


def listen(subscriber: PoseSubscriber, count: int | None = None, duration_s: float | None = None, out=print) -> int:
    """Print poses (and heartbeats and rejections) until `count` poses or `duration_s`; returns poses seen."""
    arrivals: deque[float] = deque()
    seen, start = 0, time.monotonic()
    while (count is None or seen < count) and (duration_s is None or time.monotonic() - start < duration_s):
        try:
            message = subscriber.receive(0.5)
        except protocol.ProtocolError as exc:
            out(f"unreadable message: {exc}")
            continue
        now = time.monotonic()
        if isinstance(message, Pose):
            seen += 1
            arrivals.append(now)
            while arrivals and now - arrivals[0] > RATE_WINDOW_S:
                arrivals.popleft()
            rate = (len(arrivals) - 1) / max(arrivals[-1] - arrivals[0], 1e-9) if len(arrivals) > 1 else 0.0
            out(pose_line(message, rate))
        elif isinstance(message, Heartbeat):
            s = message.status
            out(f"heartbeat: {s.tracker_state}, frames in {s.frames_in} processed {s.frames_processed} dropped {s.frames_dropped} "
                f"rejected {s.frames_rejected}, latency p50 {s.latency_ms.p50:.1f} p99 {s.latency_ms.p99:.1f} ms")  # fmt: skip
        elif isinstance(message, Rejected):
            out(f"rejected frame {message.frame_seq}: {message.reason}")
    return seen



