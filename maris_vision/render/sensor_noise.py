"""Camera sensor noise: Poisson-Gaussian, added in linear light on the sensor's pixels."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import scipy.special
from numpy.typing import NDArray

F32 = NDArray[np.float32]

# Standard normal quantiles of 256 equiprobable bins, rescaled to unit variance: Gaussian noise
# from random bytes through cv2.LUT is far cheaper than Generator.standard_normal, and after 8-bit
# output quantisation the discreteness (and the tails cut at 2.9 sigma) cannot be seen
# (docs/decisions.md: Gaussian sensor noise from random bytes through a lookup table).
_NORMAL_U8 = scipy.special.ndtri((np.arange(256) + 0.5) / 256.0)
_NORMAL_U8 = (_NORMAL_U8 / _NORMAL_U8.std()).astype(np.float32)


@dataclass(frozen=True)
class SensorNoise:
    """Poisson-Gaussian sensor: photo-electrons at linear value 1 and read noise (linear units)."""

    full_well: float = 1500.0
    read_noise: float = 0.0015

    def apply(self, I_lin: F32, rng: np.random.Generator) -> F32:
        """Add shot noise (variance I / full_well) and read noise to a non-negative linear image."""
        I_lin = np.array(I_lin, dtype=np.float32)
        sigma = cv2.sqrt(cv2.addWeighted(I_lin, 1.0 / self.full_well, I_lin, 0.0, self.read_noise**2))
        normal = cv2.LUT(rng.integers(0, 256, size=I_lin.shape, dtype=np.uint8), _NORMAL_U8)
        return cv2.accumulateProduct(sigma, normal, I_lin)

