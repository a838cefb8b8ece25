"""`maris dataset check`: read every file of a dataset through the reader and summarise what it holds.

Integrity means: the rig and models load, every scene directory is finished, every frame's images,
depth and masks decode with the camera's size, and every image has its ground truth. The summary
counts frames per water class and lighting mode and histograms the camera-to-object range and the
arm's occlusion of the object (1 - visib_fract).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.errors import MarisError
from maris_vision.rig import SIDES

DISTANCE_EDGES_M = (0.0, 0.5, 0.8, 1.2, 1.6, 2.0, 3.0)
OCCLUSION_EDGES = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0)


@dataclass
class DatasetSummary:
    """What a dataset holds, per split."""

    scenes: int = 0
    frames: int = 0
    frames_per_water: Counter = field(default_factory=Counter)
    frames_per_lighting: Counter = field(default_factory=Counter)
    distances_m: list[float] = field(default_factory=list)
    occlusions: list[float] = field(default_factory=list)

    def text(self) -> str:
        """The summary as a few lines for the terminal."""
        lines = [f"{self.scenes} scenes, {self.frames} stereo frames"]
        lines.append("frames per water class: " + ", ".join(f"{k} {v}" for k, v in sorted(self.frames_per_water.items())))
        lines.append("frames per lighting: " + ", ".join(f"{k} {v}" for k, v in sorted(self.frames_per_lighting.items())))
        lines += _histogram("camera-to-object range (m)", self.distances_m, DISTANCE_EDGES_M)
        lines += _histogram("arm occlusion of the object", self.occlusions, OCCLUSION_EDGES)
        return "\n".join(lines)


def _histogram(title: str, values: list[float], edges: tuple[float, ...]) -> list[str]:
    counts, _ = np.histogram(np.clip(values, edges[0], edges[-1]), bins=edges)
    width = max(counts.max(), 1) if len(counts) else 1
    rows = [f"{title}:"]
    for lo, hi, n in zip(edges[:-1], edges[1:], counts, strict=True):
        rows.append(f"  [{lo:4.2f}, {hi:4.2f})  {n:6d}  {'#' * int(round(40 * n / width))}")
    return rows


def splits(dataset_dir: Path) -> list[str]:
    """The split folders of a dataset (every folder but `models`)."""
    return sorted(p.name for p in dataset_dir.iterdir() if p.is_dir() and p.name != "models")


def check_dataset(dataset_dir: str | Path) -> DatasetSummary:
    """Read every frame of every split; raise MarisError naming the first problem found."""
    dataset_dir = Path(dataset_dir)
    if not dataset_dir.is_dir():
        raise MarisError("dataset directory not found", dataset_dir)
    found = splits(dataset_dir)
    if not found:
        raise MarisError("no split folder (e.g. test/) in the dataset", dataset_dir)
    summary = DatasetSummary()
    for split in found:
        dataset = BopStereoDataset(dataset_dir, split)
        rig, models = dataset.rig(), dataset.models_info()
        unfinished = sorted({p.name for p in (dataset_dir / split).iterdir() if p.is_dir()} - {f"{s:06d}" for s in dataset.scenes()})
        if unfinished:
            raise MarisError(f"unfinished scenes {unfinished} (no scene_done.json): rerun `maris dataset generate`", dataset_dir / split)
        for scene_id in dataset.scenes():
            _check_scene(dataset, scene_id, rig.size, models, summary)
    return summary


def _check_scene(dataset: BopStereoDataset, scene_id: int, size: tuple[int, int], models: dict, summary: DatasetSummary) -> None:
    conditions = dataset.conditions(scene_id)
    summary.scenes += 1
    n = 0
    for sample in dataset.frames(scene_id):
        n += 1
        for side in SIDES:
            where = f"scene {scene_id} image {sample.im_id} ({side})"
            if sample.rgb[side].shape[:2] != (size[1], size[0]) or sample.depth[side].shape != (size[1], size[0]):
                raise MarisError(f"{where}: image size differs from the rig's {size}", sample.scene_dir)
            if not sample.gt[side]:
                raise MarisError(f"{where}: no ground truth", sample.scene_dir)
            for gt, mask in zip(sample.gt[side], sample.mask_visib[side], strict=True):
                if gt.obj_id not in models:
                    raise MarisError(f"{where}: obj_id {gt.obj_id} is not in models_info.json", sample.scene_dir)
                if mask.shape != (size[1], size[0]):
                    raise MarisError(f"{where}: mask size differs from the rig's", sample.scene_dir)
            sample.mask_arm[side]  # decodes the arm mask: a broken PNG is an error here, not later
        first = sample.gt["left"][0]
        summary.distances_m.append(float(np.linalg.norm(first.T_cam_obj[:3, 3])))
        summary.occlusions.append(1.0 - first.visib_fract)
    summary.frames += n
    summary.frames_per_water[str(conditions.water.get("name", "?"))] += n
    summary.frames_per_lighting[conditions.lighting] += n
