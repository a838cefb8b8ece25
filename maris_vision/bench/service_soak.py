"""`make bench` section `service_soak`: the pose service for half an hour at 10 Hz, its memory growth and errors.

The same set-up as the `service` section (the `demo` approach's frames replayed in a loop by one
client over loopback to a `maris serve` process, three subscribers), one long run; the service's
resident memory is sampled every 10 s and its growth measured from the time it has settled.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from maris_vision.bench.load_generator import LOAD_TABLE_HEADER, LoadResult, demo_frames, load_table_row, run_load
from maris_vision.bench.report import command, machine_description
from maris_vision.service.process import ServiceProcess, free_ports, write_config

SOAK_MINUTES = 30.0
SOAK_SETTLE_S = 120.0  # memory growth is measured from here: allocators and caches fill during the first minutes


def service_soak_section(minutes: float = SOAK_MINUTES) -> str:
    """A long run at 10 Hz: memory growth and errors."""
    with tempfile.TemporaryDirectory() as tmp:
        frames, rig = demo_frames(Path(tmp) / "demo")
        ports = free_ports()
        service = ServiceProcess(write_config(Path(tmp) / "service.yaml", ports, rig=str(rig)))
        try:
            result = run_load(service, ports, frames, 10.0, 60.0 * minutes, rss_every_s=10.0)
        finally:
            service.stop()
    return service_soak_text(minutes, result)


def service_soak_text(minutes: float, result: LoadResult) -> str:
    """The section's text: the run's row, the memory growth after `SOAK_SETTLE_S`, errors and rejections."""
    settled = [mib for t, mib in result.rss_mib if t >= SOAK_SETTLE_S] or [m for _, m in result.rss_mib]
    growth = 100.0 * (settled[-1] / settled[0] - 1.0)
    lines = [
        "## Pose service soak",
        "",
        f"{command('`maris bench --only service_soak`')}; {machine_description()}.  ",
        f"{minutes:.0f} minutes at 10 Hz, three subscribers, the same set-up as the load section.",
        "",
        LOAD_TABLE_HEADER,
        load_table_row(result),
        "",
        f"- Resident memory from {SOAK_SETTLE_S / 60:.0f} min to the end: {settled[0]:.0f} -> {settled[-1]:.0f} MiB, "
        f"{growth:+.1f} % (target <= 5 %).",
        f"- Errors: {result.errors}; rejected frames: {result.frames_rejected} (target 0).",
    ]
    return "\n".join(lines)
