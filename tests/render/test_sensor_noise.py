"""Sensor noise: Poisson-Gaussian and seeded."""

from __future__ import annotations

import numpy as np
import pytest
from reference_optics import add_sensor_noise
from water_scene import scene

from maris_vision.render.sensor_noise import SensorNoise


def test_sensor_noise_is_poisson_gaussian_and_seeded():
    sensor = SensorNoise(full_well=1500.0, read_noise=0.0015)
    flat = np.full((200, 200, 3), 0.2, np.float32)
    noisy = sensor.apply(flat, np.random.default_rng(0))
    assert noisy.std() == pytest.approx(np.sqrt(0.2 / 1500.0 + 0.0015**2), rel=0.05)
    assert abs(noisy.mean() - 0.2) < 1e-3
    rgb = scene()[0]
    once = add_sensor_noise(rgb, np.random.default_rng(4))
    assert np.array_equal(once, add_sensor_noise(rgb, np.random.default_rng(4))) and not np.array_equal(once, rgb)
