"""`maris eval`: run a method over a dataset exactly as it would run live, and report how it did.

Frames go to the method in order, scene by scene, with only what a live system has (raw images,
the rig file, the object mesh, the robot state); the ground truth is used afterwards, to score,
and before, only for the first frame's pose of a method that declares `needs_first_pose`.
"""

from __future__ import annotations

import csv
import json
import logging
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.cell_figures import by_water
from maris_vision.datasets.check import DISTANCE_EDGES_M, OCCLUSION_EDGES, splits
from maris_vision.datasets.methods import DEFAULT_METHOD, METHODS, make_method
from maris_vision.datasets.methods.base import Method
from maris_vision.datasets.metrics import (
    Symmetry,
    TrackedFrame,
    auc,
    band,
    breakdown,
    frame_errors,
    sequence_figures,
    wrong_while_tracking_rate,
)
from maris_vision.datasets.records import GRASP_RANGE_M, LOCK_FRAMES, FrameRecord
from maris_vision.errors import MarisError
from maris_vision.estimate import PoseEstimate

log = logging.getLogger(__name__)

ADD_AUC_MAX_M = 0.10  # AUC of ADD(-S) up to 10 cm, as YCB-Video reports it
POINTS_FOR_METRICS = 2000  # model vertices used for ADD/ADD-S/MSSD/MSPD (deterministic subsample)


def _points(vertices: np.ndarray) -> np.ndarray:
    step = max(1, len(vertices) // POINTS_FOR_METRICS)
    return np.asarray(vertices[::step], dtype=float)


def run_method(
    dataset_dir: Path, method_name: str, limit: int | None = None, switches: dict[str, bool] | None = None,
    scenes: list[int] | None = None,
) -> tuple[list[FrameRecord], dict]:  # fmt: skip
    """Run a method over every finished scene (or `scenes`); returns the frame records and the dataset's context."""
    run = SceneRun(dataset_dir)
    records: list[FrameRecord] = []
    chosen = [s for s in run.dataset.scenes() if scenes is None or s in scenes]
    method = make_method(method_name, switches)  # one instance: what it prepares per object is reused
    for scene_id in tqdm(chosen, desc=f"eval {method_name}", unit="scene"):
        records += run.scene(method, scene_id, None if limit is None else limit - len(records))
        if limit is not None and len(records) >= limit:
            break
    return records, run.context


class SceneRun:
    """What running a method over a dataset's scenes needs once: the split, the rig, the models and their symmetries."""

    def __init__(self, dataset_dir: Path):
        self.split = one_split(dataset_dir)
        self.dataset = BopStereoDataset(dataset_dir, self.split)
        self.rig = self.dataset.rig()
        self.models = {obj_id: self.dataset.model(obj_id) for obj_id in self.dataset.models_info()}
        self.symmetries = {obj_id: Symmetry.of(model) for obj_id, model in self.models.items()}

    @property
    def context(self) -> dict:
        """The dataset's context the report needs."""
        return {"split": self.split, "rig": self.rig, "models": self.models}

    def scene(self, method: Method, scene_id: int, limit: int | None = None) -> list[FrameRecord]:
        """The method over one scene's frames in order (at most `limit` of them), from a fresh sequence."""
        conditions = self.dataset.conditions(scene_id)
        records: list[FrameRecord] = []
        for n, sample in enumerate(self.dataset.frames(scene_id)):
            if limit is not None and len(records) >= limit:
                break
            gt = sample.gt["left"][0]
            model = self.models[gt.obj_id]
            if n == 0:
                method.start_sequence(self.rig, model, gt.T_cam_obj if method.needs_first_pose else None)
            t0 = time.perf_counter()
            estimate = method.process(sample.live_frame())
            elapsed_ms = 1000 * (time.perf_counter() - t0)
            records.append(_record(scene_id, sample, gt, model, self.symmetries[gt.obj_id], conditions, estimate, elapsed_ms, self.rig.K1))
        return records


def one_split(dataset_dir: Path) -> str:
    """The name of a dataset directory's only split (MarisError when it is missing or has several)."""
    if not Path(dataset_dir).is_dir():
        raise MarisError("dataset directory not found", dataset_dir)
    found = splits(Path(dataset_dir))
    if len(found) != 1:
        raise MarisError(f"expected one split folder, found {found}", dataset_dir)
    return found[0]


def _record(scene_id, sample, gt, model, symmetry, conditions, estimate: PoseEstimate | None, elapsed_ms: float, K) -> FrameRecord:
    errors = None
    if estimate is not None:
        errors = frame_errors(estimate.T_cam_left_obj, gt.T_cam_obj, _points(model.vertices), K, model.diameter_m, symmetry)
    return FrameRecord(
        scene_id=scene_id,
        im_id=sample.im_id,
        obj_id=gt.obj_id,
        water=str(conditions.water.get("name", "?")),
        lighting=conditions.lighting,
        time_s=int(sample.robot["stamp_ns"]) * 1e-9,
        distance_m=float(np.linalg.norm(gt.T_cam_obj[:3, 3])),
        occlusion=1.0 - gt.visib_fract,
        estimated=estimate is not None,
        state=estimate.state if estimate is not None else "searching",
        confidence=float(estimate.confidence) if estimate is not None else 0.0,
        time_ms=elapsed_ms,
        errors=errors,
        T_est=estimate.T_cam_left_obj.tolist() if estimate is not None else None,
        cues=dict(estimate.cues) if estimate is not None else {},
    )


def figures(records: list[FrameRecord]) -> dict:
    """The issue's figures over a group of frames (a frame without an estimate counts as a failure)."""
    n = len(records)
    if n == 0:
        return {"frames": 0}
    scored = [r.errors for r in records if r.errors is not None]
    near = [r for r in records if r.distance_m <= GRASP_RANGE_M]

    def rate(items, test) -> float:
        return sum(1 for r in items if r.errors is not None and test(r.errors)) / len(items) if items else float("nan")

    sequences = {}
    for r in records:
        sequences.setdefault(r.scene_id, []).append(TrackedFrame(r.time_s, r.state, r.errors.translation_m if r.errors else np.inf))
    seq = [sequence_figures(frames) for frames in sequences.values()]
    locks = [s.time_to_first_lock_s for s in seq if s.initialised]
    within_1m = [r.errors.translation_m for r in records if r.errors is not None and r.distance_m <= 1.0]
    return {
        "frames": n,
        "estimated_fraction": len(scored) / n,
        "rbot_5cm_5deg": rate(records, lambda e: e.rbot_success),
        "grasp_ready_10mm_5deg": rate(records, lambda e: e.grasp_ready),
        "grasp_ready_within_1.2m": rate(near, lambda e: e.grasp_ready),
        "add_s_below_0.1d": rate(records, lambda e: e.add_success),
        "auc_add_s_10cm": auc([e.add_or_add_s_m for e in scored] + [np.inf] * (n - len(scored)), ADD_AUC_MAX_M),
        "rotation_error_deg_median": float(np.median([e.rotation_deg for e in scored])) if scored else float("nan"),
        "translation_error_mm_median": float(1000 * np.median([e.translation_m for e in scored])) if scored else float("nan"),
        "translation_error_mm_mean": float(1000 * np.mean([e.translation_m for e in scored])) if scored else float("nan"),
        "mssd_mm_median": float(1000 * np.median([e.mssd_m for e in scored])) if scored else float("nan"),
        "mspd_px_median": float(np.median([e.mspd_px for e in scored])) if scored else float("nan"),
        "initialisation_success": sum(s.initialised for s in seq) / len(seq),
        "time_to_first_lock_s_median": float(np.median(locks)) if locks else float("inf"),
        "wrong_while_tracking_rate": wrong_while_tracking_rate(seq),
        "confident_wrong_frames": sum(r.confident_wrong for r in records) / n,
        "locked_within_5_frames": _locked_within(records, LOCK_FRAMES),
        "translation_error_mm_median_within_1m": float(1000 * np.median(within_1m)) if within_1m else float("nan"),
        "time_ms_mean": float(np.mean([r.time_ms for r in records])),
        "time_ms_p95": float(np.percentile([r.time_ms for r in records], 95)),
    }


def _locked_within(records: list[FrameRecord], frames: int) -> float:
    """Share of scenes whose estimate is tracking and within 5 cm / 5 deg by their `frames`-th frame."""
    scenes: dict[int, list[FrameRecord]] = {}
    for r in records:
        scenes.setdefault(r.scene_id, []).append(r)
    locked = 0
    for items in scenes.values():
        first = sorted(items, key=lambda r: r.im_id)[:frames]
        locked += any(r.state == "tracking" and r.errors is not None and r.errors.rbot_success for r in first)
    return locked / len(scenes) if scenes else float("nan")


def report(records: list[FrameRecord]) -> dict:
    """All figures, overall and by water class, lighting, distance band and occlusion band."""
    return {
        "overall": figures(records),
        "by_water": breakdown(records, lambda r: r.water, figures),
        "by_lighting": breakdown(records, lambda r: r.lighting, figures),
        "by_distance_m": breakdown(records, lambda r: band(r.distance_m, DISTANCE_EDGES_M), figures),
        "by_occlusion": breakdown(records, lambda r: band(r.occlusion, OCCLUSION_EDGES), figures),
    }


def write_results_csv(path: Path, records: list[FrameRecord]) -> None:
    """BOP results format: scene_id,im_id,obj_id,score,R,t,time (left camera, R row-major, t in mm, time in s; the score is the confidence)."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["scene_id", "im_id", "obj_id", "score", "R", "t", "time"])
        for r in records:
            if r.T_est is None:
                continue
            T = np.asarray(r.T_est)
            writer.writerow([
                r.scene_id, r.im_id, r.obj_id, f"{r.confidence:.6f}",
                " ".join(f"{v:.9f}" for v in T[:3, :3].ravel()), " ".join(f"{v:.6f}" for v in 1000 * T[:3, 3]),
                f"{r.time_ms / 1000:.6f}",
            ])  # fmt: skip


def evaluate(
    dataset_dir: str | Path, out_dir: str | Path, method: str = DEFAULT_METHOD, limit: int | None = None,
    switches: dict[str, bool] | None = None, scenes: list[int] | None = None,
) -> dict:  # fmt: skip
    """`maris eval`: run, score, and write results.csv, report.json, report.md and its plots."""
    if method not in METHODS:
        raise MarisError(f"unknown method {method!r}; known: {sorted(METHODS)}")
    dataset_dir, out_dir = Path(dataset_dir), Path(out_dir)
    records, context = run_method(dataset_dir, method, limit, switches, scenes)
    label = " ".join([method] + [f"--{'' if on else 'no-'}{k.replace('_', '-')}" for k, on in (switches or {}).items()])
    out_dir.mkdir(parents=True, exist_ok=True)
    write_results_csv(out_dir / "results.csv", records)
    summary = {"method": label, "dataset": str(dataset_dir), "split": context["split"], **report(records)}
    (out_dir / "frames.json").write_text(json.dumps([asdict(r) for r in records], default=json_default))
    # matplotlib loads only when a report is written
    from maris_vision.datasets import report_plots

    dataset = BopStereoDataset(dataset_dir, context["split"])
    summary["intervals_by_water"] = by_water(records)
    summary["worst_scenes"] = {
        water: report_plots.worst_scene_entries([r for r in records if r.water == water], dataset, context, out_dir / "worst")
        for water in summary["intervals_by_water"]
    }
    (out_dir / "report.json").write_text(json.dumps(summary, indent=2, default=json_default))
    plots = report_plots.write_plots(out_dir, records, dataset, context)
    (out_dir / "report.md").write_text(report_plots.markdown(summary, plots))
    return summary


def json_default(value):
    """JSON for numpy values (json.dumps' `default`)."""
    if isinstance(value, float | np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value)}")


COMPARED = (
    "frames", "grasp_ready_within_1.2m", "grasp_ready_10mm_5deg", "rbot_5cm_5deg", "add_s_below_0.1d", "auc_add_s_10cm",
    "translation_error_mm_median", "translation_error_mm_median_within_1m", "rotation_error_deg_median",
    "locked_within_5_frames", "confident_wrong_frames", "wrong_while_tracking_rate", "time_ms_mean",
)  # fmt: skip


def compare(out_a: str | Path, out_b: str | Path) -> str:
    """`maris eval --compare A B`: the main figures of two reports side by side, overall and by water class."""
    reports = []
    for out in (Path(out_a), Path(out_b)):
        path = out / "report.json"
        if not path.is_file():
            raise MarisError("no report.json (run `maris eval` first)", out)
        reports.append(json.loads(path.read_text()))
    from maris_vision.datasets.report_plots import fmt

    a, b = reports
    rows = [f"{'figure':34s} {a['method']:>16s} {b['method']:>16s}"]
    groups = [("overall", a["overall"], b["overall"])]
    groups += [(f"water {w}", a["by_water"][w], b["by_water"].get(w, {})) for w in a["by_water"]]
    for title, fa, fb in groups:
        rows.append(f"-- {title}")
        for key in COMPARED:
            rows.append(f"{key:34s} {fmt(fa.get(key)):>16s} {fmt(fb.get(key)):>16s}")
    return "\n".join(rows)
