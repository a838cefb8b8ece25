"""Every section module imports, and each section's text is assembled from small made-up figures as the page prints them.

The long sections (dataset, tracker, service, grasp) are not run here: their text functions take
what the measurement would have returned.
"""

import importlib
import json
import pkgutil
from pathlib import Path

import maris_vision.bench
from maris_vision.bench import SECTIONS
from maris_vision.bench.dataset import evaluation_text, generation_text
from maris_vision.bench.grasp import grasp_text
from maris_vision.bench.load_generator import LOAD_TABLE_HEADER, LoadResult
from maris_vision.bench.rendering import Throughput, rendering_text
from maris_vision.bench.segnet import segnet_text
from maris_vision.bench.service_load import service_text
from maris_vision.bench.service_soak import service_soak_text
from maris_vision.bench.tpc import tpc_section
from maris_vision.bench.tracker_acceptance import VARIANTS, tracker_text
from maris_vision.bench.tracker_speed import speed_text
from maris_vision.datasets.spec import load_spec

WATERS = ("clear", "coastal", "turbid")


def _group(translation_mm: float, ms: float) -> dict:
    return {"grasp_ready_within_1.2m": 0.97, "grasp_ready_10mm_5deg": 0.9, "rbot_5cm_5deg": 0.99, "add_s_below_0.1d": 0.95, "auc_add_s_10cm": 0.9,
            "translation_error_mm_median": translation_mm, "rotation_error_deg_median": 0.5, "wrong_while_tracking_rate": None,
            "time_ms_mean": ms, "time_ms_p95": 2 * ms, "translation_error_mm_median_within_1m": 2.0, "locked_within_5_frames": 1.0,
            "confident_wrong_frames": 0.0}  # fmt: skip


def _report(translation_mm: float, ms: float) -> dict:
    return {"by_water": {w: _group(translation_mm, ms) for w in WATERS}, "overall": _group(translation_mm, ms)}


def _load(rate_hz: float) -> LoadResult:
    return LoadResult(rate_hz=rate_hz, duration_s=60.0, subscribers=3, frames_sent=600, frames_dropped_by_client=1, frames_dropped_by_service=12,
                      frames_processed=587, frames_rejected=0, errors=0, poses_received=[586, 587, 587],
                      latency_ms={"p50": 20.0, "p99": 34.4, "max": 40.0}, end_to_end_ms={"p50": 30.0, "p99": 50.0, "max": 60.0},
                      rss_mib=[(0.0, 480.0), (150.0, 490.0), (1790.0, 494.9)])  # fmt: skip


def test_every_section_module_imports_and_the_sections_are_the_commands():
    modules = [m.name for m in pkgutil.iter_modules(maris_vision.bench.__path__)]
    for name in modules:
        importlib.import_module(f"maris_vision.bench.{name}")
    assert {"rendering", "calibration", "dataset", "segnet", "tracker_acceptance", "tracker_speed", "arm_mask", "service_load", "service_soak",
            "tpc", "grasp", "matrix", "report", "timing"} <= set(modules)  # fmt: skip
    assert SECTIONS == ("dataset", "tracker", "matrix", "rendering", "calibration", "arm_mask", "service", "service_soak", "tpc", "grasp_truth", "grasp")


def test_rendering_text_gives_each_pipeline_against_the_baseline():
    text = rendering_text(40, [Throughput("MuJoCo clean render only (baseline)", 50.0, 20.0), Throughput("full pipeline, clear", 10.0, 99.0)])
    assert text.startswith("## Rendering throughput (issue 2)\n\nCommand: `make bench` (`maris bench --frames 40`), ")
    assert text.endswith("| MuJoCo clean render only (baseline) | 50.0 | 20.0 | 1.00x |\n| full pipeline, clear | 10.0 | 99.0 | 5.00x |")


def test_dataset_and_evaluation_texts():
    spec = load_spec("test")
    generation = generation_text("test", spec, 2, 100.0, 400, 812.4)
    assert f"| datasets/test.yaml | {spec.scenes} x {spec.frames_per_scene} | 100 s | 4.0 | 812 MiB |" in generation
    evaluation = evaluation_text("test", {"icp-baseline": _report(20.0, 300.0)})
    assert "### `icp-baseline`" in evaluation and "| figure | clear | coastal | turbid | all |" in evaluation
    assert "| wrong while tracking (state tracking, error > 5 cm) | - | - | - | - |" in evaluation
    assert "| time per frame (mean / p95) | 300 / 600 ms |" in evaluation


def test_tracker_text_compares_with_icp_and_the_trained_objects():
    reports = {label: _report(2.0, 40.0) for label in VARIANTS}
    text = tracker_text(reports, _report(20.0, 300.0), _report(2.0, 40.0), {"tracker": (0.95, 40), "--no-arm-mask": (float("nan"), 0)})
    assert "| grasp-ready (10 mm, 5 deg), frames within 1.2 m | 97.0% | 97.0% | 97.0% | >= 97.0% / 95.0% / 85.0% |" in text
    assert "coastal 10.0x lower median translation error (2.0 vs 20.0 mm)" in text and "frame rate 7.5x" in text
    assert "- tracker: grasp-ready 95.0% of 40 frames" in text and "- --no-arm-mask: grasp-ready - of 0 frames" in text
    assert "- turbid: unseen 99.0%, trained 99.0%, ratio 100%" in text


def test_segnet_text_lists_the_water_classes_it_has(tmp_path):
    weights = tmp_path / "perception" / "weights" / "segnet.pt"
    weights.parent.mkdir(parents=True)
    weights.write_bytes(b"0" * 2048)
    spec = {"found": True, "name": "train_sea", "world": ["pool", "seabed"], "objects": ["can", "procedural:lathe:7"], "procedural": {"families": ["lathe"]}}
    weights.with_name("segnet_training.json").write_text(json.dumps({"spec": spec}))
    result = {"roi_iou": {"clear": 0.95, "all": 0.9}, "full_iou": {"clear": 0.9, "all": 0.85}, "count": {"clear": 10, "all": 20}}
    text = segnet_text(result, weights)
    assert "Weights `perception/weights/segnet.pt` (2 KiB)" in text
    assert "on datasets/train_sea.yaml (pool, seabed; objects can and procedural lathe)" in text  # from the weights' log
    assert text.endswith("| clear | 0.950 | 0.900 | 10 |\n| all | 0.900 | 0.850 | 20 |")


def test_speed_text_with_and_without_rechecks():
    stages = {"segnet": [5.0, 7.0], "recheck": [90.0]}
    text = speed_text(4, [20.0, 24.0], [110.0, 130.0], stages, (3.57, 3.54))
    assert "median **22.0 ms**" in text and "1 of them re-checked a doubtful track with the detector (the re-check itself 90 ms at most)." in text
    assert "took 3.57 ms before and 3.54 ms after the timing" in text and "| segnet | 6.0 | 7.0 |" in text
    assert "none of them re-checked a doubtful track" in speed_text(4, [20.0], [110.0], {"segnet": [5.0]}, (3.5, 3.5))


def test_service_texts():
    text = service_text(120, 470.0, [_load(10.0), _load(20.0)])
    assert "with the 120 frames of the `demo` approach" in text and LOAD_TABLE_HEADER in text
    assert "| 20 Hz | 600 | 587 | 12 + 1 | 0 / 0 | 20.0 / 34.4 | 30.0 / 50.0 | 586-587 | 495 |" in text
    assert "idle: 470 MiB; at most 495 MiB" in text and "p99 received -> published at 20 Hz: 34.4 ms" in text
    soak = service_soak_text(30.0, _load(10.0))
    assert "30 minutes at 10 Hz" in soak and "from 2 min to the end: 490 -> 495 MiB, +1.0 %" in soak


def test_grasp_text_counts_successes_per_water_and_failures_by_reason():
    records = [{"spec": {"water": "clear"}, "success": True, "reason": ""}, {"spec": {"water": "turbid"}, "success": False, "reason": "search"}]
    summary = {"records": records, "trials": 2, "success_rate": 0.5, "time_to_grasp_s": {"mean": 30.0, "p90": None}, "joint_limit_violations": 0,
               "seabed_collisions": 0, "max_roll_pitch_approach_deg": 2.34, "in_hand_frames": 110, "in_hand_confident_wrong": 3}  # fmt: skip
    text = grasp_text(summary, "service", 2, 2, Path("out/g"))
    assert text.startswith("## Closed-loop grasps, vision through the pose service\n\nCommand: `make bench` (`maris bench --only grasp --grasp-dir out/g`;")
    assert "--pose-source service --workers 2 --out out/g/service --resume`)" in text
    assert "| lift and hold: poses with confidence >= 0.5 beyond 10 mm / 5 deg of the truth | 3 of 110 frames |" in text
    assert "| success, turbid | 0 / 1 |" in text and "| time to grasp, mean / p90 | 30.0 s / - |" in text and text.endswith("Failures: 1 x search")
    assert "`maris bench --only grasp_truth`" in grasp_text(summary, "truth", 2, 2, None)


def test_tpc_section_ends_with_the_command_and_the_machine():
    text = tpc_section(n=50)
    assert text.startswith("## Task-priority control (one core)") and "\n\nCommand: `make bench` (`maris bench --only tpc`), " in text
    assert text.endswith(" (software EGL when no GPU).")
