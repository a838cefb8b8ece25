"""A load generator for a running `maris serve`: frames at a fixed rate from one client, several subscribers reading.

`run_load` sends frames over real loopback sockets at a fixed rate while the subscribers read the
poses, samples the service's resident memory, and returns what it measured (`LoadResult`): latency
from frame received to pose published (the service's own `total` in each pose), end to end (sent
to received by a subscriber), drops on both sides, rejections and errors. The service sections send
the `demo` approach's frames (`demo_frames`) and tabulate each run as one row (`LOAD_TABLE_HEADER`,
`load_table_row`).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.evaluate import one_split
from maris_vision.datasets.generator import generate
from maris_vision.perception.frame import LiveFrame
from maris_vision.service import protocol
from maris_vision.service.client import ControlClient, FramePublisher, PoseSubscriber
from maris_vision.service.config import Ports
from maris_vision.service.process import ServiceProcess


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


def demo_frames(tmp: Path) -> tuple[list[LiveFrame], Path]:
    """The demo dataset's frames (datasets/demo.yaml, rendered into `tmp`) as a live system receives them, and its rig file."""
    generate("demo", tmp, workers=2)
    dataset = BopStereoDataset(tmp, one_split(tmp))
    frames = [s.live_frame() for scene in dataset.scenes() for s in dataset.frames(scene)]
    return frames, tmp / "camera_rig.yaml"


LOAD_TABLE_HEADER = (
    "| rate | frames sent | processed | dropped (service + client) | rejected / errors | received -> published p50 / p99 (ms) "
    "| sent -> received p50 / p99 (ms) | poses per subscriber | max RSS (MiB) |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
)


def load_table_row(r: LoadResult) -> str:
    """One run as a row under `LOAD_TABLE_HEADER`."""
    lat, e2e = r.latency_ms, r.end_to_end_ms
    return (f"| {r.rate_hz:.0f} Hz | {r.frames_sent} | {r.frames_processed} | {r.frames_dropped_by_service} + {r.frames_dropped_by_client} | "
            f"{r.frames_rejected} / {r.errors} | {lat['p50']:.1f} / {lat['p99']:.1f} | {e2e['p50']:.1f} / {e2e['p99']:.1f} | "
            f"{min(r.poses_received)}-{max(r.poses_received)} | {r.rss_max_mib:.0f} |")  # fmt: skip
