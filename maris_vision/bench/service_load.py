"""`make bench` section `service`: the pose service under load at 10 and 20 Hz with three subscribers, and its memory.

The frames are the `demo` approach to the pipe (datasets/demo.yaml, coastal water, the arm crossing
the view), rendered into a temporary dataset and replayed in a loop by one client over real
loopback sockets to a `maris serve` process (`load_generator.run_load`) for a minute per rate;
three subscribers read every pose. Reported per rate: frames sent, processed, dropped, rejected,
latency received -> published and sent -> received, and the service's resident memory.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from maris_vision.bench.load_generator import LOAD_TABLE_HEADER, LoadResult, demo_frames, load_table_row, run_load
from maris_vision.bench.report import command, machine_description
from maris_vision.service.process import ServiceProcess, free_ports, write_config

LOAD_RATES_HZ = (10.0, 20.0)
LOAD_SECONDS = 60.0


def service_section() -> str:
    """Load at 10 and 20 Hz, three subscribers: latency, drops, memory."""
    with tempfile.TemporaryDirectory() as tmp:
        frames, rig = demo_frames(Path(tmp) / "demo")
        ports = free_ports()
        service = ServiceProcess(write_config(Path(tmp) / "service.yaml", ports, rig=str(rig)))
        try:
            idle_mib = service.rss_bytes() / 2**20
            results = [run_load(service, ports, frames, rate, LOAD_SECONDS) for rate in LOAD_RATES_HZ]
        finally:
            service.stop()
    return service_text(len(frames), idle_mib, results)


def service_text(frame_count: int, idle_mib: float, results: list[LoadResult]) -> str:
    """The section's text: one row per rate (`results` in the order of `LOAD_RATES_HZ`), the idle memory in MiB."""
    fast = results[-1]
    lines = [
        "## Pose service under load",
        "",
        f"{command('`maris bench --only service`')}; {machine_description()}.  ",
        f"A `maris serve` process (default config, tracking pipe_orange) fed by one client over loopback with the {frame_count} frames of "
        f"the `demo` approach (640x480 stereo, raw rgb8, 1.8 MB per frame) in a loop, {LOAD_SECONDS:.0f} s per rate, three subscribers "
        "reading every pose. Latency 'received -> published' is the service's own measure (the `total` of each pose); 'sent -> received' "
        "is end to end, client to the first subscriber.",
        "",
        LOAD_TABLE_HEADER,
        *[load_table_row(r) for r in results],
        "",
        f"- Resident memory with the tracker loaded, idle: {idle_mib:.0f} MiB; at most {max(r.rss_max_mib for r in results):.0f} MiB "
        "under load (target <= 1536 MiB).",
        f"- p99 received -> published at 20 Hz: {fast.latency_ms['p99']:.1f} ms (target <= 80 ms).",
        "- Drops are latest-frame-wins: a frame that arrives while the tracker is busy replaces the waiting one.",
    ]
    return "\n".join(lines)
