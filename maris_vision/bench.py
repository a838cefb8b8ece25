"""`maris bench` / `make bench`: measured figures, written to docs/benchmarks.md with command and machine.

Rendering throughput is measured on the default scene: both cameras at 640x480, with water effects,
lens distortion, depth and segmentation ground truth. The baseline in the same run is MuJoCo's
clean render of the same cameras (colour, depth and segmentation, no water, no lens), reported as a
ratio so that the figure means something on another machine.
"""

from __future__ import annotations

import datetime
import logging
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from maris_vision.render.scene import DEFAULT_ARM_POSTURE, DEFAULT_FINGERS, build_default_world
from maris_vision.render.stereo import SIDES, StereoRenderer
from maris_vision.render.water import WATER_CLASSES, load_water_class
from maris_vision.render.world import make_data, set_joint_angles

log = logging.getLogger(__name__)


@dataclass
class Throughput:
    """Stereo frames per second and milliseconds per stereo frame (median over the run)."""

    name: str
    fps: float
    ms_median: float


def _time(fn, frames: int) -> Throughput:
    fn(0)  # warm-up: first-frame allocations and texture uploads
    times = []
    start = time.perf_counter()
    for i in range(1, frames + 1):
        t0 = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t0)
    total = time.perf_counter() - start
    return Throughput(name="", fps=frames / total, ms_median=1000 * float(np.median(times)))


def measure_rendering(frames: int) -> list[Throughput]:
    """Throughput of the clean render (baseline) and of the full raw-image pipeline per water class."""
    world = build_default_world()
    data = make_data(world)
    set_joint_angles(world.model, data, DEFAULT_ARM_POSTURE | DEFAULT_FINGERS)
    renderer = StereoRenderer(world, None, seed=0)
    results = []
    try:
        def clean(i: int) -> None:
            for side in SIDES:
                renderer.render_clean(data, side)

        results.append(_named(_time(clean, frames), "MuJoCo clean render only (baseline)"))
        for water in WATER_CLASSES:
            renderer.water = load_water_class(water).sample(np.random.default_rng(0))
            results.append(_named(_time(lambda i: renderer.render(data, frame_index=i), frames), f"full pipeline, {water}"))
        renderer.lighting = "dynamic"
        results.append(_named(_time(lambda i: renderer.render(data, frame_index=i), frames), f"full pipeline, {water}, dynamic lighting"))
    finally:
        renderer.close()
    return results


def _named(t: Throughput, name: str) -> Throughput:
    t.name = name
    return t


def machine_description() -> str:
    """CPU model, cores, Python and MuJoCo versions, GL backend."""
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, MuJoCo {mujoco.__version__}, "
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')} (software EGL when no GPU)"
    )


PAGE_HEADER = "# Benchmarks\n\nMeasured figures only; each section names the command that produced it and the machine.\n"


def write_section(page: Path, key: str, body: str) -> None:
    """Replace (or append) the section between `<!-- bench:KEY -->` markers, keeping the rest of the page."""
    start, end = f"<!-- bench:{key} -->", f"<!-- /bench:{key} -->"
    text = page.read_text() if page.exists() else PAGE_HEADER
    block = f"{start}\n{body.rstrip()}\n{end}"
    if start in text and end in text:
        text = text[: text.index(start)] + block + text[text.index(end) + len(end) :]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)


def run(out: Path, frames: int = 40) -> None:
    """Measure and write the benchmark sections of the page."""
    results = measure_rendering(frames)
    baseline = results[0]
    lines = [
        "## Rendering throughput (issue 2)",
        "",
        f"Command: `make bench` (`maris bench --frames {frames}`), {datetime.date.today().isoformat()}.  ",
        f"Machine: {machine_description()}.",
        "",
        "Default scene (pool, orange pipe, arm in view), both cameras 640x480, one process. The full pipeline",
        "is MuJoCo colour+depth+segmentation, water image formation, spotlight path attenuation, forward",
        "scatter, marine snow, vignetting, lens distortion of RGB/depth/labels and sensor noise. Target: >= 8",
        "stereo frames/s.",
        "",
        "| pipeline | stereo frames/s | ms per stereo frame (median) | time vs baseline |",
        "| --- | ---: | ---: | ---: |",
    ]
    for r in results:
        lines.append(f"| {r.name} | {r.fps:.1f} | {r.ms_median:.1f} | {baseline.fps / r.fps:.2f}x |")
    write_section(out, "rendering", "\n".join(lines))
    log.info("wrote %s", out)
    for r in results:
        print(f"{r.name:55s} {r.fps:6.1f} fps  {r.ms_median:6.1f} ms")
