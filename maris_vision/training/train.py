"""`maris train`: fit the segmentation network on a dataset's train split and write its weights.

The cached, rectified images (`data`) give augmented batches (`augment`): every `full_every`-th
batch is made of whole images, the others of ROIs. Loss: BCE + soft Dice on the object logit, BCE on
the arm logit, on logits up-sampled to the input size. AdamW with a one-cycle schedule. A few train
scenes are held out for the per-epoch validation IoU (`validation`). The same seed and thread count
give the same weights.
"""

from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import torch
from tqdm import tqdm

from maris_vision.errors import MarisError
from maris_vision.perception import segnet
from maris_vision.perception.preprocess import Preprocessor
from maris_vision.training.augment import make_batch
from maris_vision.training.data import Cache, load_cache, open_split, split_scenes
from maris_vision.training.report import write_log
from maris_vision.training.validation import EvalItem, validate, validation_items

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainConfig:
    """Training settings (recorded in the log next to the weights)."""

    epochs: int = 48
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
    preprocess: bool = False  # the network reads lighting-preprocessed input (perception/preprocess.py), at training and in use
    minutes: float | None = None  # stop early (after a whole epoch) once this much time has passed


def _loss(logits: torch.Tensor, target: torch.Tensor, arm_weight: float) -> torch.Tensor:
    """BCE + soft Dice on the object, weighted BCE on the arm; logits up-sampled to the target's size."""
    logits = torch.nn.functional.interpolate(logits, size=target.shape[-2:], mode="bilinear", align_corners=False)
    bce = torch.nn.functional.binary_cross_entropy_with_logits
    obj_logit, obj = logits[:, 0], target[:, 0]
    p = torch.sigmoid(obj_logit)
    dice = 1 - (2 * (p * obj).sum((1, 2)) + 1) / (p.sum((1, 2)) + obj.sum((1, 2)) + 1)
    return bce(obj_logit, obj) + dice.mean() + arm_weight * bce(logits[:, 1], target[:, 1])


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
    preprocess: bool = TrainConfig.preprocess,
) -> dict[str, Any]:
    """Train the segmentation net on a dataset's train split; write weights, `<stem>_training.json` and `.png`."""
    config = TrainConfig(epochs=epochs, steps_per_epoch=steps_per_epoch, frame_stride=frame_stride, seed=seed,
                         threads=threads, minutes=minutes, preprocess=preprocess)  # fmt: skip
    dataset_dir, out_path = Path(dataset_dir), Path(out_path)
    dataset = open_split(dataset_dir, "train")
    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    start = time.monotonic()
    train_scenes, val_scenes = split_scenes(dataset.scenes())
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
        model, out_path,
        {"settings": asdict(config), "val_iou": history[-1]["val_iou"] if history else None},
    )
    write_log(out_path, record)
    log.info("wrote %s (%.0f s)", out_path, record["wall_s"])
    return record


def _fit(
    model: segnet.SegNet, cache: Cache, val_items: list[EvalItem], config: TrainConfig, rng: np.random.Generator,
    start: float, progress: bool,
) -> list[dict[str, float]]:  # fmt: skip
    """The training loop; per-epoch mean loss and validation IoU."""
    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    total = config.epochs * config.steps_per_epoch
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, max_lr=config.lr, total_steps=total, pct_start=0.15)
    history: list[dict[str, float]] = []
    preprocessor = Preprocessor() if config.preprocess else None
    bar = tqdm(total=total, desc="training", unit="step", disable=not progress)
    for epoch in range(config.epochs):
        model.train()
        losses = []
        for step in range(config.steps_per_epoch):
            full = step % config.full_every == config.full_every - 1 and bool(cache.full)
            x, y = make_batch(cache, full, config.full_batch if full else config.batch, rng, preprocessor)
            loss = _loss(model(x), y, config.arm_weight)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            schedule.step()
            losses.append(loss.item())
            bar.update()
        val_iou = validate(model, val_items, preprocessor)
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)), "val_iou": val_iou,
                        "elapsed_s": round(time.monotonic() - start, 1)})  # fmt: skip
        bar.set_postfix(loss=f"{history[-1]['loss']:.3f}", val_iou=f"{val_iou:.3f}")
        log.info("epoch %d: loss %.4f, val IoU %.4f", epoch + 1, history[-1]["loss"], val_iou)
        if config.minutes is not None and time.monotonic() - start > 60 * config.minutes:
            log.warning("stopping after epoch %d: the %.1f-minute budget is spent", epoch + 1, config.minutes)
            break
    bar.close()
    return history
