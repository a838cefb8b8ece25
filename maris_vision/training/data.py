"""The training data: every camera image of a train split rectified once and cached in memory.

Each image is kept as (a) a "context" crop around the target object (its box grown by
`CONTEXT_GROW`, at most `CONTEXT_MAX_SIDE` px) from which ROI samples are cut, and (b) the whole
image at the network's full-image input size. Labels: bit 0 = the target's visible mask, bit 1 =
the arm. A few train scenes (every `VAL_EVERY`-th) are held out for the per-epoch validation.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.errors import MarisError
from maris_vision.perception import segnet
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.roi import Roi, clip_roi
from maris_vision.rig import SIDES

log = logging.getLogger(__name__)

CONTEXT_GROW = 1.9  # cached crop: the object box grown by this factor (covers ROI growth + shift)
CONTEXT_MAX_SIDE = 256  # cached crops are down-scaled to at most this longer side
VAL_EVERY = 15  # every VAL_EVERY-th train scene is held out for validation
OBJECT, ARM = 1, 2  # label bits


@dataclass
class Cache:
    """Rectified training images in memory."""

    crops: list[NDArray[np.uint8]] = field(default_factory=list)  # context crops, RGB
    crop_labels: list[NDArray[np.uint8]] = field(default_factory=list)
    crop_boxes: list[Roi] = field(default_factory=list)  # object box in the crop
    full: list[NDArray[np.uint8]] = field(default_factory=list)  # whole images at the full input size
    full_labels: list[NDArray[np.uint8]] = field(default_factory=list)


def open_split(dataset_dir: str | Path, split: str) -> BopStereoDataset:
    """A dataset split with at least one finished scene; MarisError otherwise."""
    directory = Path(dataset_dir)
    if not directory.is_dir():
        raise MarisError("dataset directory not found", directory)
    if not (directory / split).is_dir():
        raise MarisError(f"dataset has no '{split}' split", directory)
    dataset = BopStereoDataset(directory, split)
    if not dataset.scenes():
        raise MarisError(f"no finished scenes in the '{split}' split", directory / split)
    return dataset


def rectified_labels(rectifier: Rectifier, side: str, target: NDArray[np.bool_], arm: NDArray[np.bool_]) -> NDArray[np.uint8]:
    """A camera's label image (bit 0 object, bit 1 arm), rectified."""
    return rectifier.labels(side, target.astype(np.uint8) * OBJECT | arm.astype(np.uint8) * ARM)


def box_of(mask: NDArray[np.bool_] | NDArray[np.uint8]) -> Roi | None:
    """(x0, y0, x1, y1) of a mask's pixels (exclusive x1, y1), None if empty."""
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


def grow_box(box: Roi, gx: float, gy: float, dx: float = 0.0, dy: float = 0.0) -> Roi:
    """The box scaled by (gx, gy) about its centre, shifted by (dx, dy) box sizes, plus 2 px a side."""
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    cx, cy = (x0 + x1) / 2 + dx * w, (y0 + y1) / 2 + dy * h
    hw, hh = gx * w / 2 + 2, gy * h / 2 + 2
    return int(np.floor(cx - hw)), int(np.floor(cy - hh)), int(np.ceil(cx + hw)), int(np.ceil(cy + hh))


def split_scenes(scenes: list[int]) -> tuple[list[int], list[int]]:
    """(train, validation) scene ids: every VAL_EVERY-th scene is held out (at least one kept for training)."""
    if len(scenes) < 2:
        return scenes, scenes
    val = [s for i, s in enumerate(scenes) if i % VAL_EVERY == VAL_EVERY // 2] or scenes[-1:]
    return [s for s in scenes if s not in val], val


def _add_image(cache: Cache, rgb: NDArray[np.uint8], labels: NDArray[np.uint8], with_full: bool) -> None:
    """Cache one rectified camera image: its context crop (if the object shows) and the whole image."""
    height, width = labels.shape
    if with_full:
        size = segnet.full_input_size(width, height)
        cache.full.append(cv2.resize(rgb, size, interpolation=cv2.INTER_AREA))
        cache.full_labels.append(cv2.resize(labels, size, interpolation=cv2.INTER_NEAREST))
    box = box_of(labels & OBJECT)
    if box is None or (box[2] - box[0]) * (box[3] - box[1]) < 16:
        return
    x0, y0, x1, y1 = clip_roi(grow_box(box, CONTEXT_GROW, CONTEXT_GROW), width, height)
    scale = min(1.0, CONTEXT_MAX_SIDE / max(x1 - x0, y1 - y0))
    size = (max(1, round((x1 - x0) * scale)), max(1, round((y1 - y0) * scale)))
    cache.crops.append(cv2.resize(rgb[y0:y1, x0:x1], size, interpolation=cv2.INTER_AREA))
    cache.crop_labels.append(cv2.resize(labels[y0:y1, x0:x1], size, interpolation=cv2.INTER_NEAREST))
    bx0, by0, bx1, by1 = box
    cache.crop_boxes.append(
        (
            int((bx0 - x0) * scale),
            int((by0 - y0) * scale),
            int(np.ceil((bx1 - x0) * scale)),
            int(np.ceil((by1 - y0) * scale)),
        )
    )


def load_cache(dataset: BopStereoDataset, scenes: list[int], frame_stride: int, progress: bool) -> Cache:
    """Rectify and cache the given scenes' camera images (every frame_stride-th frame, both cameras)."""
    rectifier, cache = Rectifier(dataset.rig()), Cache()
    bar = tqdm(scenes, desc="loading", unit="scene", disable=not progress)
    for scene_id in bar:
        for index, frame in enumerate(dataset.frames(scene_id)):
            if index % frame_stride:
                continue
            for side in SIDES:
                rgb = rectifier.image(side, frame.rgb[side])
                labels = rectified_labels(rectifier, side, frame.mask_visib[side][0], frame.mask_arm[side])
                _add_image(cache, rgb, labels, with_full=(index // frame_stride) % 2 == 0)
    log.info("cached %d ROI crops and %d whole images from %d scenes", len(cache.crops), len(cache.full), len(scenes))
    return cache
