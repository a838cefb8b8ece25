"""sRGB colour encoding: 8-bit sRGB images to linear light and back (IEC 61966-2-1).

Light adds, blurs and attenuates linearly, so image formation and image processing work in
linear RGB (float32); images are stored and sent as 8-bit sRGB. Both conversions go through
lookup tables.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray


def _srgb_encode(lin: NDArray[np.floating]) -> NDArray[np.floating]:
    """IEC 61966-2-1 sRGB transfer function on values clipped to [0, 1]."""
    x = np.clip(lin, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def _srgb_decode(srgb: NDArray[np.floating]) -> NDArray[np.floating]:
    """Inverse sRGB transfer function."""
    return np.where(srgb <= 0.04045, srgb / 12.92, np.power((srgb + 0.055) / 1.055, 2.4))


# Linear value of each 8-bit sRGB level: the decoding lookup table (for cv2.LUT).
SRGB_DECODE_U8 = _srgb_decode(np.arange(256) / 255.0).astype(np.float32)
# Output quantisation through a 14-bit linear index: a bin is 0.2 of an 8-bit level at the
# steepest (dark) end of the curve. Indices to 65535 cover linear values up to 4 (saturated).
_ENCODE_BINS = 16383
_ENCODE_U16 = np.round(255.0 * _srgb_encode((np.arange(65536) + 0.5) / _ENCODE_BINS)).astype(np.uint8)


def srgb_to_linear(srgb: ArrayLike) -> NDArray[np.float32]:
    """sRGB-encoded image (uint8 0..255, or float 0..1) to linear RGB, float32."""
    arr = np.asarray(srgb)
    if arr.dtype == np.uint8:
        return cv2.LUT(arr, SRGB_DECODE_U8)
    return _srgb_decode(arr.astype(np.float32)).astype(np.float32)


def linear_to_srgb_u8(lin: NDArray[np.float32]) -> NDArray[np.uint8]:
    """Linear RGB to 8-bit sRGB through a lookup table (the pipeline's final quantisation)."""
    # take(mode="clip") clips negative and large indices, and is faster than fancy indexing
    # (docs/decisions.md: 8-bit sRGB encoding through `take` with int32 indices).
    idx = (np.asarray(lin, dtype=np.float32) * np.float32(_ENCODE_BINS)).astype(np.int32)
    return _ENCODE_U16.take(idx, mode="clip")
