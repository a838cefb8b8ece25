"""Preprocessing steps: the veiling-light estimate recovers B_inf, each switch works, bad input is refused."""

import numpy as np
import pytest

from maris_vision.perception.preprocess import PreprocessConfig, Preprocessor, estimate_veiling_light


def _hazy(B, transmission):
    """A synthetic underwater image: random scene J seen through water with the given transmission map."""
    rng = np.random.default_rng(0)
    J = rng.uniform(0.05, 0.6, size=(120, 160, 3)).astype(np.float32)
    t = transmission[..., None]
    return (J * t + np.asarray(B, np.float32) * (1 - t)).astype(np.float32)


def test_veiling_light_estimate_recovers_B_inf_from_the_far_pixels():
    B = [0.03, 0.20, 0.16]
    t = np.ones((120, 160), np.float32)
    t[:, 100:] = 0.0  # the right side is open water: nothing but veiling light
    estimate = estimate_veiling_light(_hazy(B, t), percentile=99.0)
    np.testing.assert_allclose(estimate, B, atol=1e-3)


def test_switches_and_output_format():
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, size=(48, 64, 3), dtype=np.uint8)
    off = Preprocessor(PreprocessConfig(backscatter=False, white_balance=False, clahe=False))
    np.testing.assert_array_equal(off(rgb), rgb)
    out = Preprocessor()(rgb)
    assert out.shape == rgb.shape and out.dtype == np.uint8
    np.testing.assert_array_equal(Preprocessor()(rgb), out)  # deterministic


def test_white_balance_removes_a_colour_cast():
    rng = np.random.default_rng(2)
    grey = rng.integers(40, 200, size=(64, 64, 1), dtype=np.uint8).repeat(3, axis=2)
    cast = np.clip(grey.astype(int) * [0.5, 1.0, 0.9], 0, 255).astype(np.uint8)  # red lost, as in water
    balanced = Preprocessor(PreprocessConfig(backscatter=False, clahe=False))(cast)
    means = balanced.reshape(-1, 3).mean(axis=0)
    assert np.ptp(means) < 0.05 * means.mean() < np.ptp(cast.reshape(-1, 3).mean(axis=0))


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="RGB uint8"):
        Preprocessor()(np.zeros((10, 10), np.uint8))
