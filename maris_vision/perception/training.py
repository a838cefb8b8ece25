"""Training and evaluation of the segmentation network (`maris train`) on BOP-stereo renders.

Data: every camera image of a train split is rectified once (image bilinear, masks nearest) and
cached in memory as (a) a "context" crop around the target object (its box grown by
`CONTEXT_GROW`, at most `CONTEXT_MAX_SIDE` px) from which ROI samples are cut, and (b) the whole
image at the network's full-image input size. Labels: bit 0 = the target's visible mask, bit 1 =
the arm.

Samples copy what the tracker does: a ROI is the object's box grown by a random 10-50 % per axis
and shifted by up to 15 % of its size, resized to the ROI input square; every `FULL_EVERY`-th
batch is made of whole images. Augmentation aims at objects never seen: the object's pixels get a
random colour (per-channel gains, channel permutation, desaturation), the whole image a colour
cast, brightness/contrast change, blur and noise, and crops are flipped. Inputs are normalised per
crop as at inference (`segnet.normalise`).

Loss: BCE + soft Dice on the object logit, BCE on the arm logit, on logits up-sampled to the input
size. AdamW with a one-cycle schedule. A few train scenes (every `VAL_EVERY`-th) are held out for
the per-epoch validation IoU. The same seed and thread count give the same weights.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import msgspec
import numpy as np
import torch
from numpy.typing import NDArray
from tqdm import tqdm

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.errors import MarisError
from maris_vision.perception import segnet
from maris_vision.perception.evidence import clip_roi
from maris_vision.render.stereo import SIDES

log = logging.getLogger(__name__)

CONTEXT_GROW = 1.9  # cached crop: the object box grown by this factor (covers ROI growth + shift)
CONTEXT_MAX_SIDE = 256  # cached crops are down-scaled to at most this longer side
VAL_EVERY = 15  # every VAL_EVERY-th train scene is held out for validation
EVAL_ROI_GROW = 1.25  # evaluation ROI: GT box grown by 25 %, as the tracker does
EVAL_JITTER = 0.05  # evaluation ROI: seeded shift of up to 5 % of the box size
WATER_CLASSES = ("clear", "coastal", "turbid")
OBJECT, ARM = 1, 2  # label bits


@dataclass(frozen=True)
class TrainConfig:
    """Training settings (recorded in the log next to the weights)."""

    epochs: int = 24
    steps_per_epoch: int = 150
    batch: int = 24
    full_batch: int = 4  # whole images per full-image batch
    full_every: int = 4  # every full_every-th step is a full-image batch
    lr: float = 4e-3
    weight_decay: float = 1e-4
    frame_stride: int = 1  # use every frame_stride-th frame of each scene
    arm_weight: float = 0.5
    seed: int = 0
    threads: int = 1
    minutes: float | None = None  # stop early (after a whole epoch) once this much time has passed


@dataclass
class _Cache:
    """Rectified training images in memory."""

    crops: list[NDArray[np.uint8]] = field(default_factory=list)  # context crops, RGB
    crop_labels: list[NDArray[np.uint8]] = field(default_factory=list)
    crop_boxes: list[tuple[int, int, int, int]] = field(default_factory=list)  # object box in the crop
    full: list[NDArray[np.uint8]] = field(default_factory=list)  # whole images at the full input size
    full_labels: list[NDArray[np.uint8]] = field(default_factory=list)


# ---------------------------------------------------------------------------------------------
# Data


class _Rectifier:
    """Rectifies images (bilinear) and masks (nearest) of either camera of a dataset's rig."""

    def __init__(self, dataset: BopStereoDataset):
        rig = dataset.rig()
        self.maps = {side: rig.rectification_maps(side, cv2.CV_16SC2) for side in SIDES}

    def image(self, side: str, rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """Rectified colour image."""
        return cv2.remap(rgb, *self.maps[side], cv2.INTER_LINEAR)

    def labels(self, side: str, target: NDArray[np.bool_], arm: NDArray[np.bool_]) -> NDArray[np.uint8]:
        """Rectified label image (bit 0 object, bit 1 arm)."""
        raw = target.astype(np.uint8) * OBJECT | arm.astype(np.uint8) * ARM
        return cv2.remap(raw, *self.maps[side], cv2.INTER_NEAREST)


def _open(dataset_dir: str | Path, split: str) -> BopStereoDataset:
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


def box_of(mask: NDArray[np.bool_] | NDArray[np.uint8]) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1) of a mask's pixels (exclusive x1, y1), None if empty."""
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


def grow_box(
    box: tuple[int, int, int, int], gx: float, gy: float, dx: float = 0.0, dy: float = 0.0
) -> tuple[int, int, int, int]:
    """The box scaled by (gx, gy) about its centre, shifted by (dx, dy) box sizes, plus 2 px a side."""
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    cx, cy = (x0 + x1) / 2 + dx * w, (y0 + y1) / 2 + dy * h
    hw, hh = gx * w / 2 + 2, gy * h / 2 + 2
    return int(np.floor(cx - hw)), int(np.floor(cy - hh)), int(np.ceil(cx + hw)), int(np.ceil(cy + hh))


def _add_image(cache: _Cache, rgb: NDArray[np.uint8], labels: NDArray[np.uint8], with_full: bool) -> None:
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


def load_cache(dataset: BopStereoDataset, scenes: list[int], frame_stride: int, progress: bool) -> _Cache:
    """Rectify and cache the given scenes' camera images (every frame_stride-th frame, both cameras)."""
    rectifier, cache = _Rectifier(dataset), _Cache()
    bar = tqdm(scenes, desc="loading", unit="scene", disable=not progress)
    for scene_id in bar:
        for index, frame in enumerate(dataset.frames(scene_id)):
            if index % frame_stride:
                continue
            for side in SIDES:
                rgb = rectifier.image(side, frame.rgb[side])
                labels = rectifier.labels(side, frame.mask_visib[side][0], frame.mask_arm[side])
                _add_image(cache, rgb, labels, with_full=(index // frame_stride) % 2 == 0)
    log.info("cached %d ROI crops and %d whole images from %d scenes", len(cache.crops), len(cache.full), len(scenes))
    return cache


# ---------------------------------------------------------------------------------------------
# Sampling and augmentation


def _roi_sample(cache: _Cache, i: int, rng: np.random.Generator) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """A training ROI cut from cached crop i, resized to the ROI input square."""
    crop, labels = cache.crops[i], cache.crop_labels[i]
    gx, gy = rng.uniform(1.1, 1.5, 2)
    dx, dy = rng.uniform(-0.15, 0.15, 2)
    x0, y0, x1, y1 = clip_roi(grow_box(cache.crop_boxes[i], gx, gy, dx, dy), crop.shape[1], crop.shape[0])
    size = (segnet.ROI_INPUT, segnet.ROI_INPUT)
    image = cv2.resize(crop[y0:y1, x0:x1], size, interpolation=cv2.INTER_AREA)
    return image, cv2.resize(labels[y0:y1, x0:x1], size, interpolation=cv2.INTER_NEAREST)


def _recolour_object(image: NDArray[np.float32], obj: NDArray[np.bool_], rng: np.random.Generator) -> None:
    """Give the object's pixels a random colour, in place: gains, channel permutation or desaturation."""
    if not obj.any() or rng.random() < 0.15:
        return
    pixels = image[obj]
    if rng.random() < 0.4:
        pixels = pixels[:, rng.permutation(3)]
    if rng.random() < 0.2:
        pixels = np.repeat(pixels.mean(axis=1, keepdims=True), 3, axis=1)
    gains = rng.uniform(0.35, 1.6, 3) * rng.uniform(0.6, 1.4)
    image[obj] = pixels * gains.astype(np.float32)


def _augment(
    image: NDArray[np.uint8], labels: NDArray[np.uint8], rng: np.random.Generator
) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """Colour, blur, noise and flip augmentation of one sample."""
    x = image.astype(np.float32)
    _recolour_object(x, (labels & OBJECT) > 0, rng)
    mean = x.reshape(-1, 3).mean(axis=0)
    x = (x - mean) * rng.uniform(0.6, 1.4) + mean * rng.uniform(0.6, 1.3, 3).astype(np.float32)  # contrast, cast
    x *= rng.uniform(0.6, 1.4)
    if rng.random() < 0.3:
        sigma = rng.uniform(0.5, 2.0)
        x = cv2.GaussianBlur(x, (0, 0), sigma)
    if rng.random() < 0.5:
        x += rng.normal(0.0, rng.uniform(1.0, 8.0), x.shape).astype(np.float32)
    out = np.clip(x, 0, 255).astype(np.uint8)
    if rng.random() < 0.5:
        out, labels = out[:, ::-1], labels[:, ::-1]
    if rng.random() < 0.3:
        out, labels = out[::-1], labels[::-1]
    return np.ascontiguousarray(out), np.ascontiguousarray(labels)


def _batch(samples: list[tuple[NDArray[np.uint8], NDArray[np.uint8]]]) -> tuple[torch.Tensor, torch.Tensor]:
    """Network inputs (N,3,H,W) and float targets (N,2,H,W) of augmented samples."""
    x = np.stack([segnet.normalise(image) for image, _ in samples])
    y = np.stack([np.stack([(lab & OBJECT) > 0, (lab & ARM) > 0]) for _, lab in samples]).astype(np.float32)
    return torch.from_numpy(x), torch.from_numpy(y)


def make_batch(cache: _Cache, full: bool, size: int, rng: np.random.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """One augmented batch of ROIs or of whole images."""
    if full:
        idx = rng.integers(0, len(cache.full), size)
        samples = [_augment(cache.full[i], cache.full_labels[i], rng) for i in idx]
    else:
        idx = rng.integers(0, len(cache.crops), size)
        samples = [_augment(*_roi_sample(cache, int(i), rng), rng) for i in idx]
    return _batch(samples)


# ---------------------------------------------------------------------------------------------
# Training


def _loss(logits: torch.Tensor, target: torch.Tensor, arm_weight: float) -> torch.Tensor:
    """BCE + soft Dice on the object, weighted BCE on the arm; logits up-sampled to the target's size."""
    logits = torch.nn.functional.interpolate(logits, size=target.shape[-2:], mode="bilinear", align_corners=False)
    bce = torch.nn.functional.binary_cross_entropy_with_logits
    obj_logit, obj = logits[:, 0], target[:, 0]
    p = torch.sigmoid(obj_logit)
    dice = 1 - (2 * (p * obj).sum((1, 2)) + 1) / (p.sum((1, 2)) + obj.sum((1, 2)) + 1)
    return bce(obj_logit, obj) + dice.mean() + arm_weight * bce(logits[:, 1], target[:, 1])


def _split_scenes(scenes: list[int]) -> tuple[list[int], list[int]]:
    """(train, validation) scene ids: every VAL_EVERY-th scene is held out (at least one kept for training)."""
    if len(scenes) < 2:
        return scenes, scenes
    val = [s for i, s in enumerate(scenes) if i % VAL_EVERY == VAL_EVERY // 2] or scenes[-1:]
    return [s for s in scenes if s not in val], val


def _spec_record(dataset_dir: Path, spec: str | None) -> dict[str, Any]:
    """The dataset spec the data was generated from (by name, default the dataset folder's name), if found."""
    from maris_vision.datasets.spec import load_spec

    try:
        found = load_spec(spec or dataset_dir.name)
    except MarisError:
        return {"name": spec or None, "found": False}
    return {"found": True, **msgspec.to_builtins(found)}


def train(
    dataset_dir: str | Path,
    out_path: str | Path,
    *,
    epochs: int = TrainConfig.epochs,
    seed: int = 0,
    minutes: float | None = None,
    progress: bool = True,
    threads: int = 1,
    steps_per_epoch: int = TrainConfig.steps_per_epoch,
    frame_stride: int = TrainConfig.frame_stride,
    spec: str | None = None,
) -> dict[str, Any]:
    """Train the segmentation net on a dataset's train split; write weights, `<stem>_training.json` and `.png`."""
    config = TrainConfig(epochs=epochs, steps_per_epoch=steps_per_epoch, frame_stride=frame_stride, seed=seed,
                         threads=threads, minutes=minutes)  # fmt: skip
    dataset_dir, out_path = Path(dataset_dir), Path(out_path)
    dataset = _open(dataset_dir, "train")
    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    start = time.monotonic()
    train_scenes, val_scenes = _split_scenes(dataset.scenes())
    cache = load_cache(dataset, train_scenes, frame_stride, progress)
    val_items = validation_items(dataset, val_scenes, seed)
    if not cache.crops:
        raise MarisError("no frame of the train split shows its target object", dataset_dir / "train")
    model = segnet.SegNet()
    history = _fit(model, cache, val_items, config, rng, start, progress)
    record = {
        "dataset": str(dataset_dir), "spec": _spec_record(dataset_dir, spec), "settings": asdict(config),
        "train_scenes": train_scenes, "val_scenes": val_scenes, "samples": {"roi": len(cache.crops), "full": len(cache.full)},
        "parameters": sum(p.numel() for p in model.parameters()), "history": history,
        "wall_s": round(time.monotonic() - start, 1), "torch": torch.__version__,
    }  # fmt: skip
    segnet.save_weights(
        model, out_path, {"settings": asdict(config), "val_iou": history[-1]["val_iou"] if history else None}
    )
    _write_log(out_path, record)
    log.info("wrote %s (%.0f s)", out_path, record["wall_s"])
    return record


def _fit(
    model: segnet.SegNet, cache: _Cache, val_items: list, config: TrainConfig, rng: np.random.Generator,
    start: float, progress: bool,
) -> list[dict[str, float]]:  # fmt: skip
    """The training loop; per-epoch mean loss and validation IoU."""
    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    total = config.epochs * config.steps_per_epoch
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, max_lr=config.lr, total_steps=total, pct_start=0.15)
    history: list[dict[str, float]] = []
    bar = tqdm(total=total, desc="training", unit="step", disable=not progress)
    for epoch in range(config.epochs):
        model.train()
        losses = []
        for step in range(config.steps_per_epoch):
            full = step % config.full_every == config.full_every - 1 and bool(cache.full)
            x, y = make_batch(cache, full, config.full_batch if full else config.batch, rng)
            loss = _loss(model(x), y, config.arm_weight)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            schedule.step()
            losses.append(loss.item())
            bar.update()
        val_iou = _validate(model, val_items)
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)), "val_iou": val_iou,
                        "elapsed_s": round(time.monotonic() - start, 1)})  # fmt: skip
        bar.set_postfix(loss=f"{history[-1]['loss']:.3f}", val_iou=f"{val_iou:.3f}")
        log.info("epoch %d: loss %.4f, val IoU %.4f", epoch + 1, history[-1]["loss"], val_iou)
        if config.minutes is not None and time.monotonic() - start > 60 * config.minutes:
            log.warning("stopping after epoch %d: the %.1f-minute budget is spent", epoch + 1, config.minutes)
            break
    bar.close()
    return history


def _write_log(out_path: Path, record: dict[str, Any]) -> None:
    """Write `<stem>_training.json` and the training-curve plot `<stem>_training.png`."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    stem = out_path.with_name(out_path.stem + "_training")
    stem.with_suffix(".json").write_text(json.dumps(record, indent=1) + "\n")
    history = record["history"]
    epochs = [h["epoch"] for h in history]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(epochs, [h["loss"] for h in history], "C0-", label="train loss")
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss (BCE + Dice + arm BCE)")
    ax2 = ax.twinx()
    ax2.plot(epochs, [h["val_iou"] for h in history], "C1-", label="val ROI IoU")
    ax2.set_ylabel("validation ROI IoU")
    ax2.set_ylim(0, 1)
    fig.legend(loc="lower right", bbox_to_anchor=(0.85, 0.25))
    ax.set_title(f"segnet training ({record['spec'].get('name')}, seed {record['settings']['seed']})")
    fig.tight_layout()
    fig.savefig(stem.with_suffix(".png"), dpi=90)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# Evaluation


@dataclass
class _EvalItem:
    """One rectified camera image to score: the image, its object mask, the evaluation ROI and water class."""

    rgb: NDArray[np.uint8]
    mask: NDArray[np.bool_]
    roi: tuple[int, int, int, int]
    water: str


def _eval_items(
    dataset: BopStereoDataset, scenes: list[int], stride: int, seed: int, limit: int | None
) -> list[_EvalItem]:
    """Rectified images (every stride-th frame, both cameras) whose target shows, with a seeded ROI each."""
    rectifier, rng, items = _Rectifier(dataset), np.random.default_rng(seed), []
    for scene_id in scenes:
        water = str(dataset.conditions(scene_id).water.get("name", "unknown"))
        for index, frame in enumerate(dataset.frames(scene_id)):
            if index % stride:
                continue
            for side in SIDES:
                labels = rectifier.labels(side, frame.mask_visib[side][0], frame.mask_arm[side])
                box = box_of(labels & OBJECT)
                if box is None or (box[2] - box[0]) * (box[3] - box[1]) < 16:
                    continue
                dx, dy = rng.uniform(-EVAL_JITTER, EVAL_JITTER, 2)
                roi = grow_box(box, EVAL_ROI_GROW, EVAL_ROI_GROW, dx, dy)
                items.append(_EvalItem(rectifier.image(side, frame.rgb[side]), (labels & OBJECT) > 0, roi, water))
            if limit is not None and len(items) >= limit:
                return items[:limit]
    return items


def validation_items(dataset: BopStereoDataset, scenes: list[int], seed: int) -> list[_EvalItem]:
    """The held-out scenes' evaluation items (every 4th frame)."""
    return _eval_items(dataset, scenes, 4, seed, None)


def iou(pred: NDArray[np.bool_], truth: NDArray[np.bool_]) -> float:
    """Intersection over union (1 when both are empty)."""
    union = np.count_nonzero(pred | truth)
    return float(np.count_nonzero(pred & truth) / union) if union else 1.0


def _roi_iou(segmenter: segnet.ObjectSegmenter, item: _EvalItem) -> float:
    """IoU of the thresholded ROI probability against the mask inside the (clipped) ROI."""
    height, width = item.mask.shape
    x0, y0, x1, y1 = clip_roi(item.roi, width, height)
    prob = segmenter.probability(item.rgb, item.roi)
    return iou(prob >= 0.5, item.mask[y0:y1, x0:x1])


def _validate(model: segnet.SegNet, items: list[_EvalItem]) -> float:
    """Mean ROI IoU of the model on validation items."""
    if not items:
        return float("nan")
    model.eval()
    segmenter = segnet.ObjectSegmenter.from_model(model)
    return float(np.mean([_roi_iou(segmenter, item) for item in items]))


def evaluate_iou(
    dataset_dir: str | Path,
    split: str = "test",
    weights: str | Path | None = None,
    limit: int | None = None,
    *,
    stride: int = 3,
    seed: int = 0,
) -> dict[str, Any]:
    """ROI and whole-image IoU (probability >= 0.5 vs mask_visib) per water class and overall, on every stride-th frame."""
    dataset = _open(dataset_dir, split)
    segmenter = segnet.ObjectSegmenter(weights)
    items = _eval_items(dataset, dataset.scenes(), stride, seed, limit)
    roi = {"all": [], **{w: [] for w in WATER_CLASSES}}
    full = {"all": [], **{w: [] for w in WATER_CLASSES}}
    for item in items:
        roi_iou = _roi_iou(segmenter, item)
        full_iou = iou(segmenter.probability(item.rgb) >= 0.5, item.mask)
        for key in ("all", item.water):
            roi.setdefault(key, []).append(roi_iou)
            full.setdefault(key, []).append(full_iou)
    summary = {
        "roi_iou": {k: float(np.mean(v)) for k, v in roi.items() if v},
        "full_iou": {k: float(np.mean(v)) for k, v in full.items() if v},
        "count": {k: len(v) for k, v in roi.items() if v},
        "weights": str(segmenter.weights), "split": split, "stride": stride,
    }  # fmt: skip
    log.info("segmentation IoU (ROI) %s", {k: round(v, 3) for k, v in summary["roi_iou"].items()})
    return summary
