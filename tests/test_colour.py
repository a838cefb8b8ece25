"""sRGB encoding: 8-bit levels survive the round trip; the encoding table follows the standard's curve."""

import numpy as np

from maris_vision.colour import linear_to_srgb_u8, srgb_to_linear


def _srgb_encode(lin: np.ndarray) -> np.ndarray:
    """The IEC 61966-2-1 transfer function on values clipped to [0, 1], in float64."""
    x = np.clip(np.asarray(lin, dtype=float), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def test_srgb_round_trip_and_8_bit_encoding():
    levels = np.arange(256, dtype=np.uint8)
    assert np.array_equal(linear_to_srgb_u8(srgb_to_linear(levels)), levels)
    lin = np.linspace(-0.1, 1.5, 20001, dtype=np.float32)
    exact = np.round(255 * _srgb_encode(lin)).astype(int)
    assert np.abs(linear_to_srgb_u8(lin).astype(int) - exact).max() <= 1
