"""`make bench` section `tracker_speed`: `Tracker.process` time on one core, beside the machine's reference workload.

The tracker runs directly (no `maris eval` harness) on the first scenes of the test set generated
by the dataset section, with torch and OpenCV limited to one thread: the time of `process` while
tracking (median, p99, per stage from the estimate's own timings), and of the initialisation
frames (those that ran the detector). The reference workload (`timing.reference_workload_ms`) is
timed before and after, since this machine's speed drifts.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from maris_vision.bench.report import command, machine_line
from maris_vision.bench.timing import one_thread, reference_workload_ms
from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.perception.tracker import Tracker


def speed_section(dataset: Path, scenes: int = 4) -> str:
    """`Tracker.process` time on one core: median and p99 while tracking, initialisation, per stage."""
    with one_thread():
        reference_before = reference_workload_ms()
        tracking, init, stages = _time_tracker(dataset, scenes)
        reference_after = reference_workload_ms()
    return speed_text(scenes, tracking, init, stages, (reference_before, reference_after))


def speed_text(scenes: int, tracking: list[float], init: list[float], stages: dict[str, list[float]], reference_ms: tuple[float, float]) -> str:
    """The section's text from the times (ms) of tracking frames, initialisation frames, per stage, and the reference workload's before and after."""
    reference_before, reference_after = reference_ms
    stage_rows = [f"| {name} | {np.median(v):.1f} | {np.percentile(v, 99):.1f} |" for name, v in stages.items()]
    return "\n".join([
        "## Tracker speed on one core (issue 4)",
        "",
        f"{command()}; {scenes} test scenes, 640x480 stereo, torch and OpenCV limited to one thread.  ",
        machine_line(),
        "",
        f"- `process` while tracking: median **{np.median(tracking):.1f} ms**, p99 **{np.percentile(tracking, 99):.1f} ms** "
        f"over {len(tracking)} frames (targets <= 30 / <= 60 ms); "
        + (f"{len(stages['recheck'])} of them re-checked a doubtful track with the detector (the re-check itself {np.max(stages['recheck']):.0f} ms at most)."
           if "recheck" in stages else "none of them re-checked a doubtful track with the detector."),
        f"- initialisation from nothing (detection frames): median **{np.median(init):.0f} ms**, max {np.max(init):.0f} ms "
        f"over {len(init)} (target <= 150 ms median, issue 23).",
        f"- this VM's speed at the time: a fixed one-thread workload (OpenCV blur, numpy exp/log, a torch convolution; "
        f"`reference_workload_ms`) took {reference_before:.2f} ms before and {reference_after:.2f} ms after the timing. "
        "This machine's speed drifts by up to a third within an hour: compare speed figures from different runs only with this beside them.",
        "",
        "| stage (tracking frames) | median ms | p99 ms |",
        "| --- | ---: | ---: |",
        *stage_rows,
    ])  # fmt: skip


def _time_tracker(dataset_dir: Path, scenes: int) -> tuple[list[float], list[float], dict[str, list[float]]]:
    dataset = BopStereoDataset(dataset_dir, "test")
    rig = dataset.rig()
    trackers: dict[int, Tracker] = {}
    tracking: list[float] = []
    init: list[float] = []
    stages: dict[str, list[float]] = {}
    for scene in dataset.scenes()[:scenes]:
        samples = list(dataset.frames(scene))
        obj_id = samples[0].gt["left"][0].obj_id
        tracker = trackers.setdefault(obj_id, Tracker(rig, dataset.model(obj_id)))
        tracker.reset()
        for sample in samples:
            frame = sample.live_frame()
            start = time.perf_counter()
            estimate = tracker.process(frame)
            elapsed = 1e3 * (time.perf_counter() - start)
            if "detect" in estimate.timings_ms:
                init.append(elapsed)
            elif estimate.state == "tracking":
                tracking.append(elapsed)
                for name, ms in estimate.timings_ms.items():
                    stages.setdefault(name, []).append(ms)
    return tracking, init, stages
