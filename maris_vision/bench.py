"""`maris bench` / `make bench`: measured figures, written to docs/benchmarks.md with command and machine.

Rendering throughput is measured on the default scene: both cameras at 640x480, with water effects,
lens distortion, depth and segmentation ground truth. The baseline in the same run is MuJoCo's
clean render of the same cameras (colour, depth and segmentation, no water, no lens), reported as a
ratio so that the figure means something on another machine.
"""

from __future__ import annotations

import datetime
import logging
import multiprocessing as mp
import os
import platform
import resource
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import mujoco
import numpy as np

from maris_vision.bench_grasp import GRASP_TRIALS, grasp_section, tpc_section
from maris_vision.bench_service import service_section, service_soak_section
from maris_vision.calib.underwater import calibrate_underwater
from maris_vision.errors import MarisError
from maris_vision.datasets.check import check_dataset
from maris_vision.datasets.evaluate import evaluate
from maris_vision.datasets.generator import generate
from maris_vision.datasets.spec import load_spec
from maris_vision.render.scene import DEFAULT_ARM_POSTURE, DEFAULT_FINGERS, build_default_world
from maris_vision.render.stereo import SIDES, StereoRenderer
from maris_vision.render.water import WATER_CLASSES, load_water_class
from maris_vision.render.world import World, make_data, set_joint_angles

log = logging.getLogger(__name__)


@dataclass
class Throughput:
    """Stereo frames per second over a run, and the median milliseconds per stereo frame."""

    name: str
    fps: float
    ms_median: float


def _time(name: str, fn: Callable[[int], object], frames: int) -> Throughput:
    fn(0)  # warm-up: first-frame allocations and texture uploads
    times = []
    start = time.perf_counter()
    for i in range(1, frames + 1):
        t0 = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t0)
    total = time.perf_counter() - start
    return Throughput(name=name, fps=frames / total, ms_median=1000 * float(np.median(times)))


def _default_scene() -> tuple[World, mujoco.MjData]:
    world = build_default_world()
    data = make_data(world)
    set_joint_angles(world.model, data, DEFAULT_ARM_POSTURE | DEFAULT_FINGERS)
    return world, data


def measure_rendering(frames: int) -> list[Throughput]:
    """Single-process figures: the clean render (baseline) and the full pipeline per water class."""
    world, data = _default_scene()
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
    world, data = _default_scene()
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


def calibration_section(views: int = 30) -> str:
    """`maris calib` on rendered underwater ChArUco views, against the model's true cameras."""
    with tempfile.TemporaryDirectory() as tmp:
        report = calibrate_underwater(Path(tmp), water="coastal", views=views, seed=0)
    f, pp = report.focal_error_pct, report.principal_point_error_px
    rows = [
        ("reprojection RMS, left / right / stereo", f"{report.rms_left_px:.3f} / {report.rms_right_px:.3f} / {report.rms_stereo_px:.3f} px", "<= 0.3 px"),
        ("focal length error fx, fy (left)", f"{f['left_fx']:+.3f} %, {f['left_fy']:+.3f} %", "within 0.5 %"),
        ("focal length error fx, fy (right)", f"{f['right_fx']:+.3f} %, {f['right_fy']:+.3f} %", "within 0.5 %"),
        ("principal point error cx, cy (left)", f"{pp['left_cx']:+.2f}, {pp['left_cy']:+.2f} px", ""),
        ("principal point error cx, cy (right)", f"{pp['right_cx']:+.2f}, {pp['right_cy']:+.2f} px", ""),
        ("baseline", f"{report.baseline_m * 1000:.2f} mm (error {report.baseline_error_mm:+.3f} mm)", "within 1 mm"),
        ("left-to-right rotation error", f"{report.rotation_error_deg:.3f} deg", ""),
    ]
    lines = [
        "## Stereo calibration from underwater ChArUco views (issue 2)",
        "",
        f"Command: `make bench` (the same as `maris calib --water coastal --views {views} --seed 0`), {datetime.date.today().isoformat()}.  ",
        f"Machine: {machine_description()}.",
        "",
        f"{report.views_rendered} board poses rendered in coastal water through the full raw-image pipeline;",
        f"{report.pairs_used} seen by both cameras. Truth: the MuJoCo cameras of render/uvms.xml.",
        "",
        "| figure | measured | target |",
        "| --- | --- | --- |",
        *[f"| {name} | {value} | {target} |" for name, value, target in rows],
    ]
    return "\n".join(lines)


def dataset_sections(spec: str = "test", workers: int = 2, tracker: bool = True) -> dict[str, str]:
    """Generate a spec (wall time, frames/s, the largest worker's memory), then evaluate the methods on it.

    With `tracker`, also the tracker's acceptance figures, its ablations, the trained-objects set
    for the unseen-object ratio, and its speed on one core.
    """
    spec_obj = load_spec(spec)
    with tempfile.TemporaryDirectory() as tmp:
        dataset = Path(tmp) / "dataset"
        start = time.perf_counter()
        generate(spec, dataset, workers=workers)
        elapsed = time.perf_counter() - start
        check_dataset(dataset)
        # ru_maxrss of the children: the peak resident memory of the largest worker process (KiB on Linux).
        worker_peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        reports = {"icp-baseline": evaluate(dataset, Path(tmp) / "icp", method="icp-baseline")}
        sections = {}
        if tracker:
            from maris_vision import bench_tracker  # torch loads only for the tracker's sections

            sections = bench_tracker.sections(dataset, Path(tmp), reports["icp-baseline"], workers)
    frames = spec_obj.scenes * spec_obj.frames_per_scene
    return {"dataset": _generation_text(spec, spec_obj, workers, elapsed, frames, worker_peak_mib),
            "evaluation": _evaluation_text(spec, reports), **sections}  # fmt: skip


EVAL_FIGURES = (
    ("grasp-ready (10 mm, 5 deg), frames within 1.2 m", "grasp_ready_within_1.2m", "{:.1%}"),
    ("grasp-ready (10 mm, 5 deg), all frames", "grasp_ready_10mm_5deg", "{:.1%}"),
    ("5 cm / 5 deg (RBOT)", "rbot_5cm_5deg", "{:.1%}"),
    ("ADD(-S) < 0.1 d", "add_s_below_0.1d", "{:.1%}"),
    ("AUC of ADD(-S) to 10 cm", "auc_add_s_10cm", "{:.3f}"),
    ("median translation error", "translation_error_mm_median", "{:.1f} mm"),
    ("median rotation error", "rotation_error_deg_median", "{:.2f} deg"),
    ("confident but wrong (tracking, > 5 cm)", "confident_but_wrong_rate", "{:.1%}"),
    ("time per frame (mean / p95)", None, None),
)


def _evaluation_text(spec: str, reports: dict[str, dict]) -> str:
    """The evaluation table: one column per water class and overall, per method."""
    lines = [
        "## Evaluation on the test set (issue 3)",
        "",
        f"Command: `make bench` (the same as `maris eval DATASET --method M` on datasets/{spec}.yaml, generated as above), "
        f"{datetime.date.today().isoformat()}.  ",
        f"Machine: {machine_description()}.",
    ]
    for method, report in reports.items():
        groups = {**report["by_water"], "all": report["overall"]}
        lines += ["", f"### `{method}`", "", "| figure | " + " | ".join(groups) + " |", "| --- |" + " ---: |" * len(groups)]
        for title, key, fmt in EVAL_FIGURES:
            if key is None:
                cells = [f"{g['time_ms_mean']:.0f} / {g['time_ms_p95']:.0f} ms" for g in groups.values()]
            else:
                cells = [fmt.format(g[key]) if g.get(key) is not None else "-" for g in groups.values()]
            lines.append(f"| {title} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _generation_text(spec: str, spec_obj, workers: int, elapsed: float, frames: int, worker_peak_mib: float) -> str:
    return "\n".join(
        [
            "## Dataset generation (issue 3)",
            "",
            f"Command: `make bench` (the same as `maris dataset generate {spec} --workers {workers}` into a temporary directory, "
            f"then `maris dataset check`), {datetime.date.today().isoformat()}.  ",
            f"Machine: {machine_description()}.",
            "",
            "| spec | scenes x frames | wall time | stereo frames/s | largest worker's peak memory |",
            "| --- | --- | ---: | ---: | ---: |",
            f"| datasets/{spec}.yaml | {spec_obj.scenes} x {spec_obj.frames_per_scene} | {elapsed:.0f} s | {frames / elapsed:.1f} | {worker_peak_mib:.0f} MiB |",
        ]
    )


def rendering_section(frames: int) -> str:
    """Rendering throughput, single process per water class and the machine's throughput, vs the baseline."""
    results = measure_rendering(frames)
    results.append(measure_parallel(frames))
    baseline = results[0]
    lines = [
        "## Rendering throughput (issue 2)",
        "",
        f"Command: `make bench` (`maris bench --frames {frames}`), {datetime.date.today().isoformat()}.  ",
        f"Machine: {machine_description()}.",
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
        print(f"{r.name:55s} {r.fps:6.1f} fps  {r.ms_median:6.1f} ms")
    return "\n".join(lines)


def arm_mask_section(repeats: int = 300) -> str:
    """The kinematic arm mask: recall against the renderer's arm pixels and time per stereo pair."""
    from maris_vision.perception.arm_mask import ArmMasker
    from maris_vision.render.stereo import arm_mask

    world, data = _default_scene()
    with StereoRenderer(world, None, seed=0) as renderer:
        frame = renderer.render(data)
        masker = ArmMasker(renderer.rig, renderer.robot)
        masks = masker.masks(frame.robot.joint_names, frame.robot.joint_angles)
        start = time.perf_counter()
        for _ in range(repeats):
            masker.masks(frame.robot.joint_names, frame.robot.joint_angles)
        ms = 1000 * (time.perf_counter() - start) / repeats
        rig, rows = renderer.rig, []
        for side in SIDES:
            mx, my = rig.rectification_maps(side)
            truth = cv2.remap(arm_mask(frame.camera(side).labels).astype(np.uint8), mx, my, cv2.INTER_NEAREST).astype(bool)
            recall = (masks[side] & truth).sum() / truth.sum()
            rows.append(f"| {side} | {recall:.3f} | {masks[side].sum() / truth.sum():.2f} |")
    return "\n".join(
        [
            "## Arm and hand mask from kinematics (issue 4)",
            "",
            f"Command: `make bench` (or `maris bench --only arm_mask`), {datetime.date.today().isoformat()}.  ",
            f"Machine: {machine_description()}.",
            "",
            f"Default scene, margins 10 mm and 3 px; truth: the renderer's arm labels, rectified. Time per stereo pair "
            f"(both masks, FK included), mean of {repeats}: **{ms:.2f} ms** (target <= 3 ms).",
            "",
            "| camera | recall (target >= 0.98) | mask area / arm area |",
            "| --- | ---: | ---: |",
            *rows,
        ]
    )


SECTIONS = ("dataset", "tracker", "rendering", "calibration", "arm_mask", "service", "service_soak", "tpc", "grasp_truth", "grasp")


def run(out: Path, frames: int = 40, only: tuple[str, ...] = SECTIONS, grasp_trials: int = GRASP_TRIALS, grasp_dir: Path | None = None) -> None:
    """Measure and write the benchmark sections of the page (all, or those named in `only`).

    `grasp_dir` keeps the grasp trials' records (one folder per pose source) and resumes an interrupted run from them.
    """
    unknown = set(only) - set(SECTIONS)
    if unknown:
        raise MarisError(f"unknown bench sections {sorted(unknown)}; known: {list(SECTIONS)}")
    if "tracker" in only and "dataset" not in only:
        raise MarisError("the tracker section evaluates on the test set the dataset section generates: add 'dataset'")
    # Dataset first: its memory figure reads the peak of this process's children, and no other child may precede.
    if "dataset" in only:
        for key, text in dataset_sections(tracker="tracker" in only).items():
            write_section(out, key, text)
    if "rendering" in only:
        write_section(out, "rendering", rendering_section(frames))
    if "calibration" in only:
        write_section(out, "calibration", calibration_section())
    if "arm_mask" in only:
        write_section(out, "arm_mask", arm_mask_section())
    if "service" in only:
        write_section(out, "service", service_section(machine_description()))
    if "service_soak" in only:
        write_section(out, "service_soak", service_soak_section(machine_description()))
    if "tpc" in only:
        write_section(out, "tpc", tpc_section(machine_description()))
    if "grasp_truth" in only:
        write_section(out, "grasp_truth", grasp_section(machine_description(), "truth", grasp_trials, out_dir=grasp_dir))
    if "grasp" in only:
        write_section(out, "grasp", grasp_section(machine_description(), "service", grasp_trials, out_dir=grasp_dir))
    log.info("wrote %s", out)
