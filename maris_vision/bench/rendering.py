"""`make bench` section `rendering`: stereo frames per second of the renderer, against MuJoCo's clean render.

Measured on the default scene: both cameras at 640x480, with water effects, lens distortion, depth
and segmentation ground truth; one process per water class (latency), then one renderer process per
core at once (the machine's throughput, as a dataset generator runs them). The baseline in the same
run is MuJoCo's clean render of the same cameras (colour, depth and segmentation, no water, no
lens), reported as a ratio so that the figure means something on another machine.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from maris_vision.bench.report import command, machine_line
from maris_vision.bench.scene import default_scene
from maris_vision.bench.timing import time_calls
from maris_vision.render.stereo import StereoRenderer
from maris_vision.render.water import WATER_CLASSES, load_water_class
from maris_vision.rig import SIDES

log = logging.getLogger(__name__)


@dataclass
class Throughput:
    """Stereo frames per second over a run, and the median milliseconds per stereo frame."""

    name: str
    fps: float
    ms_median: float


def _time(name: str, fn: Callable[[int], object], frames: int) -> Throughput:
    fn(0)  # warm-up: first-frame allocations and texture uploads
    timing = time_calls(fn, frames, first=1)
    return Throughput(name=name, fps=timing.calls_per_s, ms_median=1000 * timing.median_s)


def measure_rendering(frames: int) -> list[Throughput]:
    """Single-process figures: the clean render (baseline) and the full pipeline per water class."""
    world, data = default_scene()
    renderer = StereoRenderer(world, None, seed=0)
    try:
        results = [_time("MuJoCo clean render only (baseline)", lambda i: [renderer.render_clean(data, s) for s in SIDES], frames)]
        for water in WATER_CLASSES:
            renderer.water = load_water_class(water).sample(np.random.default_rng(0))
            results.append(_time(f"full pipeline, {water}", lambda i: renderer.render(data, frame_index=i), frames))
        renderer.lighting = "dynamic"
        name = f"full pipeline, {WATER_CLASSES[-1]}, dynamic lighting"
        results.append(_time(name, lambda i: renderer.render(data, frame_index=i), frames))
    finally:
        renderer.close()
    return results


def _render_worker(water: str, frames: int, barrier, results) -> None:
    """One process of the parallel measurement: its own world, GL context and renderer."""
    # One rasteriser thread per process: the processes themselves fill the cores.
    os.environ["LP_NUM_THREADS"] = "1"
    world, data = default_scene()
    renderer = StereoRenderer(world, load_water_class(water).sample(np.random.default_rng(0)), seed=0)
    with renderer:
        renderer.render(data, frame_index=0)
        barrier.wait(timeout=300)
        start = time.perf_counter()
        for i in range(1, frames + 1):
            renderer.render(data, frame_index=i)
        results.put(time.perf_counter() - start)


def measure_parallel(frames: int, water: str = "turbid", processes: int | None = None) -> Throughput:
    """Machine throughput: one renderer per core, all running at once (how datasets are generated)."""
    processes = processes or os.cpu_count() or 1
    ctx = mp.get_context("spawn")  # GL contexts must not be inherited through fork
    barrier, results = ctx.Barrier(processes), ctx.Queue()
    workers = [ctx.Process(target=_render_worker, args=(water, frames, barrier, results)) for _ in range(processes)]
    for w in workers:
        w.start()
    try:
        elapsed = [results.get(timeout=600) for _ in workers]
    finally:
        for w in workers:
            w.join(timeout=60)
            if w.is_alive():
                w.terminate()
    if any(w.exitcode != 0 for w in workers):
        raise RuntimeError(f"a benchmark worker failed (exit codes {[w.exitcode for w in workers]})")
    fps = processes * frames / max(elapsed)
    return Throughput(name=f"full pipeline, {water}, {processes} processes", fps=fps, ms_median=1000 * max(elapsed) / frames)


def rendering_section(frames: int) -> str:
    """Rendering throughput, single process per water class and the machine's throughput, vs the baseline."""
    results = measure_rendering(frames)
    results.append(measure_parallel(frames))
    for r in results:
        log.info("%-55s %6.1f fps  %6.1f ms", r.name, r.fps, r.ms_median)
    return rendering_text(frames, results)


def rendering_text(frames: int, results: list[Throughput]) -> str:
    """The section's text; the first of `results` is the baseline."""
    baseline = results[0]
    lines = [
        "## Rendering throughput (issue 2)",
        "",
        f"{command(f'`maris bench --frames {frames}`')}.  ",
        machine_line(),
        "",
        "Default scene (pool, orange pipe, arm in view), both cameras 640x480 (no MSAA: edges softened by the lens PSF). The full pipeline",
        "is MuJoCo colour+depth+segmentation, water image formation, spotlight path attenuation, forward",
        "scatter, marine snow, vignetting, lens PSF and distortion of RGB/depth/labels, sensor noise. Target: >= 8",
        "stereo frames/s on this machine: the machine's throughput is the last row (one renderer process per",
        "core, as a dataset generator runs them); the other rows are one process (latency).",
        "The ms column of the parallel row is wall time per frame in each process.",
        "",
        "| pipeline | stereo frames/s | ms per stereo frame (median) | time vs baseline |",
        "| --- | ---: | ---: | ---: |",
    ]
    for r in results:
        lines.append(f"| {r.name} | {r.fps:.1f} | {r.ms_median:.1f} | {baseline.fps / r.fps:.2f}x |")
    return "\n".join(lines)
