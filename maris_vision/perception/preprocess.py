"""Lighting-robust preprocessing: backscatter removal, white balance, CLAHE on lightness.

Each step is a switch, so the tracker's ablation can measure which ones help:
- backscatter: the veiling light B_inf is estimated per channel as the mean of the pixels whose
  underwater dark channel (green and blue only: red is dark everywhere under water; Drews et al.,
  UDCP, 2013, after He et al., CVPR 2009) is brightest, i.e. the farthest, most hazy ones, and a
  share of it is subtracted: what is left is closer to the direct signal J exp(-beta_D r);
- white balance: grey-world gains in linear RGB, so the water's colour cast does not shift the
  object's colour from class to class;
- CLAHE on the L channel of Lab, so contrast is restored locally without amplifying colour noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.colour import linear_to_srgb_u8, srgb_to_linear


@dataclass(frozen=True)
class PreprocessConfig:
    """Which steps run, and their strength."""

    backscatter: bool = True
    backscatter_fraction: float = 0.8  # share of the estimated veiling light removed
    haze_percentile: float = 99.5  # dark-channel percentile that picks the veiling-light pixels
    white_balance: bool = True
    clahe: bool = True
    clahe_clip: float = 2.0
    clahe_tiles: int = 8


def estimate_veiling_light(linear: NDArray[np.float32], percentile: float, patch: int = 15) -> NDArray[np.float32]:
    """B_inf per channel: the mean colour of the pixels with the brightest underwater dark channel."""
    dark = cv2.erode(linear[..., 1:].min(axis=2), np.ones((patch, patch), np.uint8))
    hazy = dark >= np.percentile(dark, percentile)
    return linear[hazy].mean(axis=0).astype(np.float32)


class Preprocessor:
    """Applies the configured steps to a raw (or rectified) RGB uint8 image."""

    def __init__(self, config: PreprocessConfig = PreprocessConfig()):
        self.config = config
        self._clahe = cv2.createCLAHE(clipLimit=config.clahe_clip, tileGridSize=(config.clahe_tiles, config.clahe_tiles))

    def __call__(self, rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The preprocessed image, same shape and dtype."""
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"expected an RGB uint8 image, got {rgb.dtype} {rgb.shape}")
        c = self.config
        image = rgb
        if c.backscatter or c.white_balance:
            linear = srgb_to_linear(rgb)
            if c.backscatter:
                veil = estimate_veiling_light(linear, c.haze_percentile)
                linear = np.maximum(linear - c.backscatter_fraction * veil, 0.0)
            if c.white_balance:
                means = linear.reshape(-1, 3).mean(axis=0)
                linear = linear * (means.mean() / np.maximum(means, 1e-6)).astype(np.float32)
            # Restore the overall level the subtraction took away, so thresholds downstream stay put.
            linear *= np.float32(0.18 / max(float(linear.mean()), 1e-6))
            image = linear_to_srgb_u8(linear)
        if c.clahe:
            lab = cv2.cvtColor(image, cv2.COLOR_RGB2LAB)
            lab[..., 0] = self._clahe.apply(lab[..., 0])
            image = cv2.cvtColor(lab, cv2.COLOR_LAB2RGB)
        return image
