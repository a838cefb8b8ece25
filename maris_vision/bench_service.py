"""The pose service's benchmark sections: load at 10 and 20 Hz with three subscribers, memory, and the soak.

The frames are the `demo` approach to the pipe (datasets/demo.yaml, coastal water, the arm crossing
the view), rendered into a temporary dataset and replayed in a loop by one client over real
loopback sockets to a `maris serve` process; three subscribers read every pose.
"""

from __future__ import annotations

import datetime
import logging
import tempfile
from pathlib import Path

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.evaluate import live_frame, one_split
from maris_vision.datasets.generator import generate
from maris_vision.perception.frame import LiveFrame
from maris_vision.service.load import (
    LoadResult,
    ServiceProcess,
    free_ports,
    run_load,
    write_config,
)

log = logging.getLogger(__name__)

LOAD_RATES_HZ = (10.0, 20.0)
LOAD_SECONDS = 60.0
SOAK_MINUTES = 30.0
SOAK_SETTLE_S = 120.0  # memory growth is measured from here: allocators and caches fill during the first minutes


def _demo_frames(tmp: Path) -> tuple[list[LiveFrame], Path]:
    """The demo dataset's frames as a live system receives them, and its rig file."""
    generate("demo", tmp, workers=2)
    dataset = BopStereoDataset(tmp, one_split(tmp))
    frames = [live_frame(s) for scene in dataset.scenes() for s in dataset.frames(scene)]
    return frames, tmp / "camera_rig.yaml"


def _row(r: LoadResult) -> str:
    lat, e2e = r.latency_ms, r.end_to_end_ms
    return (f"| {r.rate_hz:.0f} Hz | {r.frames_sent} | {r.frames_processed} | {r.frames_dropped_by_service} + {r.frames_dropped_by_client} | "
            f"{r.frames_rejected} / {r.errors} | {lat['p50']:.1f} / {lat['p99']:.1f} | {e2e['p50']:.1f} / {e2e['p99']:.1f} | "
            f"{min(r.poses_received)}-{max(r.poses_received)} | {r.rss_max_mib:.0f} |")  # fmt: skip


HEADER = ("| rate | frames sent | processed | dropped (service + client) | rejected / errors | received -> published p50 / p99 (ms) "
          "| sent -> received p50 / p99 (ms) | poses per subscriber | max RSS (MiB) |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")  # fmt: skip


def service_section(machine: str) -> str:
    """Load at 10 and 20 Hz, three subscribers: latency, drops, memory."""
    with tempfile.TemporaryDirectory() as tmp:
        frames, rig = _demo_frames(Path(tmp) / "demo")
        ports = free_ports()
        service = ServiceProcess(write_config(Path(tmp) / "service.yaml", ports, rig=str(rig)))
        try:
            idle_mib = service.rss_bytes() / 2**20
            results = [run_load(service, ports, frames, rate, LOAD_SECONDS) for rate in LOAD_RATES_HZ]
        finally:
            service.stop()
    fast = results[-1]
    lines = [
        "## Pose service under load",
        "",
        f"Command: `make bench` (`maris bench --only service`), {datetime.date.today().isoformat()}; {machine}.  ",
        f"A `maris serve` process (default config, tracking pipe_orange) fed by one client over loopback with the {len(frames)} frames of "
        f"the `demo` approach (640x480 stereo, raw rgb8, 1.8 MB per frame) in a loop, {LOAD_SECONDS:.0f} s per rate, three subscribers "
        "reading every pose. Latency 'received -> published' is the service's own measure (the `total` of each pose); 'sent -> received' "
        "is end to end, client to the first subscriber.",
        "",
        HEADER,
        *[_row(r) for r in results],
        "",
        f"- Resident memory with the tracker loaded, idle: {idle_mib:.0f} MiB; at most {max(r.rss_max_mib for r in results):.0f} MiB "
        "under load (target <= 1536 MiB).",
        f"- p99 received -> published at 20 Hz: {fast.latency_ms['p99']:.1f} ms (target <= 80 ms).",
        "- Drops are latest-frame-wins: a frame that arrives while the tracker is busy replaces the waiting one.",
    ]
    return "\n".join(lines)


def service_soak_section(machine: str, minutes: float = SOAK_MINUTES) -> str:
    """A long run at 10 Hz: memory growth and errors."""
    with tempfile.TemporaryDirectory() as tmp:
        frames, rig = _demo_frames(Path(tmp) / "demo")
        ports = free_ports()
        service = ServiceProcess(write_config(Path(tmp) / "service.yaml", ports, rig=str(rig)))
        try:
            result = run_load(service, ports, frames, 10.0, 60.0 * minutes, rss_every_s=10.0)
        finally:
            service.stop()
    settled = [mib for t, mib in result.rss_mib if t >= SOAK_SETTLE_S] or [m for _, m in result.rss_mib]
    growth = 100.0 * (settled[-1] / settled[0] - 1.0)
    lines = [
        "## Pose service soak",
        "",
        f"Command: `make bench` (`maris bench --only service_soak`), {datetime.date.today().isoformat()}; {machine}.  ",
        f"{minutes:.0f} minutes at 10 Hz, three subscribers, the same set-up as the load section.",
        "",
        HEADER,
        _row(result),
        "",
        f"- Resident memory from {SOAK_SETTLE_S / 60:.0f} min to the end: {settled[0]:.0f} -> {settled[-1]:.0f} MiB, "
        f"{growth:+.1f} % (target <= 5 %).",
        f"- Errors: {result.errors}; rejected frames: {result.frames_rejected} (target 0).",
    ]
    return "\n".join(lines)
