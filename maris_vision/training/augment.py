"""Training samples: ROIs cut as the tracker takes them, augmented towards objects and water never seen.

A ROI is the object's box grown by a random 10-50 % per axis and shifted by up to 15 % of its size,
resized to the network's ROI input square; whole-image batches come from the cached full images.
Augmentation: the object's pixels get a random colour (per-channel gains, channel permutation,
desaturation), the whole image a colour cast, brightness/contrast change, blur and noise, and crops
are shifted (mirroring what they uncover) and flipped. Inputs are read as at inference
(`segnet.network_input`: the lighting preprocessing of a network trained with it, then
normalisation per crop).
"""

from __future__ import annotations

import cv2
import numpy as np
import torch
from numpy.typing import NDArray

from maris_vision.perception import segnet
from maris_vision.perception.preprocess import Preprocessor
from maris_vision.perception.roi import clip_roi
from maris_vision.training.data import ARM, OBJECT, Cache, grow_box

SHIFT_SHARE = 0.15  # largest shift of a sample, as a share of its side (`shift_mirrored`)


def roi_sample(cache: Cache, i: int, rng: np.random.Generator) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """A training ROI cut from cached crop i, resized to the ROI input square."""
    crop, labels = cache.crops[i], cache.crop_labels[i]
    gx, gy = rng.uniform(1.1, 1.5, 2)
    dx, dy = rng.uniform(-0.15, 0.15, 2)
    x0, y0, x1, y1 = clip_roi(grow_box(cache.crop_boxes[i], gx, gy, dx, dy), crop.shape[1], crop.shape[0])
    size = (segnet.ROI_INPUT, segnet.ROI_INPUT)
    image = cv2.resize(crop[y0:y1, x0:x1], size, interpolation=cv2.INTER_AREA)
    return image, cv2.resize(labels[y0:y1, x0:x1], size, interpolation=cv2.INTER_NEAREST)


def recolour_object(image: NDArray[np.float32], obj: NDArray[np.bool_], rng: np.random.Generator) -> None:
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


def shift_mirrored(image: NDArray[np.uint8], labels: NDArray[np.uint8], share: NDArray[np.float64]) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """The sample moved by `share` of its width and height, the uncovered band filled with its mirror image (labels alike).

    Without it a network learns that its input's border is where objects end (zero padding tells it
    where the border is) and reads an object the image border cuts as ending there (docs/decisions.md:
    "The network trained for the sea")."""
    h, w = labels.shape
    shift = np.float32([[1, 0, share[0] * w], [0, 1, share[1] * h]])
    moved = cv2.warpAffine(image, shift, (w, h), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REFLECT_101)
    return moved, cv2.warpAffine(labels, shift, (w, h), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REFLECT_101)


def augment(image: NDArray[np.uint8], labels: NDArray[np.uint8], rng: np.random.Generator) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """Colour, blur, noise, mirrored-shift and flip augmentation of one sample."""
    x = image.astype(np.float32)
    recolour_object(x, (labels & OBJECT) > 0, rng)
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
        out, labels = shift_mirrored(out, labels, rng.uniform(-SHIFT_SHARE, SHIFT_SHARE, 2))
    if rng.random() < 0.5:
        out, labels = out[:, ::-1], labels[:, ::-1]
    if rng.random() < 0.3:
        out, labels = out[::-1], labels[::-1]
    return np.ascontiguousarray(out), np.ascontiguousarray(labels)


def network_batch(samples: list[tuple[NDArray[np.uint8], NDArray[np.uint8]]], preprocessor: Preprocessor | None) -> tuple[torch.Tensor, torch.Tensor]:
    """Network inputs (N,3,H,W) and float targets (N,2,H,W) of augmented samples, read as `segnet.network_input` reads them."""
    x = np.stack([segnet.network_input(image, preprocessor) for image, _ in samples])
    y = np.stack([np.stack([(lab & OBJECT) > 0, (lab & ARM) > 0]) for _, lab in samples]).astype(np.float32)
    return torch.from_numpy(x), torch.from_numpy(y)


def make_batch(cache: Cache, full: bool, size: int, rng: np.random.Generator, preprocessor: Preprocessor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """One augmented batch of ROIs or of whole images (preprocessed after augmentation, as the tracker's input would be)."""
    if full:
        idx = rng.integers(0, len(cache.full), size)
        samples = [augment(cache.full[i], cache.full_labels[i], rng) for i in idx]
    else:
        idx = rng.integers(0, len(cache.crops), size)
        samples = [augment(*roi_sample(cache, int(i), rng), rng) for i in idx]
    return network_batch(samples, preprocessor)
