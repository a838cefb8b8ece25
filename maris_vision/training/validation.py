"""How well a segmentation network finds the object: IoU of its ROI and whole-image probability against the masks.

ROIs are taken as the tracker takes them: the object's true box grown by 25 % with a seeded shift of
up to 5 % of its size; probability >= 0.5 counts as object.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.perception import segnet
from maris_vision.perception.preprocess import Preprocessor
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.roi import Roi, clip_roi
from maris_vision.rig import SIDES
from maris_vision.training.data import OBJECT, box_of, grow_box, open_split, rectified_labels

log = logging.getLogger(__name__)

EVAL_ROI_GROW = 1.25  # evaluation ROI: GT box grown by 25 %, as the tracker does
EVAL_JITTER = 0.05  # evaluation ROI: seeded shift of up to 5 % of the box size
WATER_CLASSES = ("clear", "coastal", "turbid")


@dataclass
class EvalItem:
    """One rectified camera image to score: the image, its object mask, the evaluation ROI and water class."""

    rgb: NDArray[np.uint8]
    mask: NDArray[np.bool_]
    roi: Roi
    water: str


def eval_items(dataset: BopStereoDataset, scenes: list[int], stride: int, seed: int, limit: int | None) -> list[EvalItem]:
    """Rectified images (every stride-th frame, both cameras) whose target shows, with a seeded ROI each."""
    rectifier, rng, items = Rectifier(dataset.rig()), np.random.default_rng(seed), []
    for scene_id in scenes:
        water = str(dataset.conditions(scene_id).water.get("name", "unknown"))
        for index, frame in enumerate(dataset.frames(scene_id)):
            if index % stride:
                continue
            for side in SIDES:
                labels = rectified_labels(rectifier, side, frame.mask_visib[side][0], frame.mask_arm[side])
                box = box_of(labels & OBJECT)
                if box is None or (box[2] - box[0]) * (box[3] - box[1]) < 16:
                    continue
                dx, dy = rng.uniform(-EVAL_JITTER, EVAL_JITTER, 2)
                roi = grow_box(box, EVAL_ROI_GROW, EVAL_ROI_GROW, dx, dy)
                items.append(EvalItem(rectifier.image(side, frame.rgb[side]), (labels & OBJECT) > 0, roi, water))
            if limit is not None and len(items) >= limit:
                return items[:limit]
    return items


def validation_items(dataset: BopStereoDataset, scenes: list[int], seed: int) -> list[EvalItem]:
    """The held-out scenes' evaluation items (every 4th frame)."""
    return eval_items(dataset, scenes, 4, seed, None)


def iou(pred: NDArray[np.bool_], truth: NDArray[np.bool_]) -> float:
    """Intersection over union (1 when both are empty)."""
    union = np.count_nonzero(pred | truth)
    return float(np.count_nonzero(pred & truth) / union) if union else 1.0


def roi_iou(segmenter: segnet.ObjectSegmenter, item: EvalItem) -> float:
    """IoU of the thresholded ROI probability against the mask inside the (clipped) ROI."""
    height, width = item.mask.shape
    x0, y0, x1, y1 = clip_roi(item.roi, width, height)
    prob = segmenter.probability(item.rgb, item.roi)
    return iou(prob >= 0.5, item.mask[y0:y1, x0:x1])


def validate(model: segnet.SegNet, items: list[EvalItem], preprocessor: Preprocessor | None = None) -> float:
    """Mean ROI IoU of the model, reading its input through `preprocessor`, on validation items."""
    if not items:
        return float("nan")
    model.eval()
    segmenter = segnet.ObjectSegmenter.from_model(model, preprocessor)
    return float(np.mean([roi_iou(segmenter, item) for item in items]))


def evaluate_iou(dataset_dir: str | Path, split: str = "test", weights: str | Path | None = None, limit: int | None = None,
                 *, stride: int = 3, seed: int = 0) -> dict[str, Any]:  # fmt: skip
    """ROI and whole-image IoU (probability >= 0.5 vs mask_visib) per water class and overall, on every stride-th frame."""
    dataset = open_split(dataset_dir, split)
    segmenter = segnet.ObjectSegmenter(weights)
    items = eval_items(dataset, dataset.scenes(), stride, seed, limit)
    roi = {"all": [], **{w: [] for w in WATER_CLASSES}}
    full = {"all": [], **{w: [] for w in WATER_CLASSES}}
    for item in items:
        item_roi_iou = roi_iou(segmenter, item)
        full_iou = iou(segmenter.probability(item.rgb) >= 0.5, item.mask)
        for key in ("all", item.water):
            roi.setdefault(key, []).append(item_roi_iou)
            full.setdefault(key, []).append(full_iou)
    summary = {
        "roi_iou": {k: float(np.mean(v)) for k, v in roi.items() if v},
        "full_iou": {k: float(np.mean(v)) for k, v in full.items() if v},
        "count": {k: len(v) for k, v in roi.items() if v},
        "weights": str(segmenter.weights), "split": split, "stride": stride,
    }  # fmt: skip
    log.info("segmentation IoU (ROI) %s", {k: round(v, 3) for k, v in summary["roi_iou"].items()})
    return summary
