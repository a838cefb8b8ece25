"""Marine snow: seeded particles, drawn lit by the lamps in front of the scene only."""

from __future__ import annotations

import numpy as np
import pytest
from reference_optics import draw_marine_snow
from water_scene import LAMPS, H, K, W, water_params

from maris_vision.render.marine_snow import sample_marine_snow


def test_marine_snow_is_drawn_only_in_front_of_thescene():
    params = water_params("turbid")
    depth = np.full((H, W), 1.0, np.float32)
    I = np.full((H, W, 3), 0.05, np.float32)
    points = np.array([[0.0, 0.1, 0.3], [0.2, 0.1, 1.5]])  # in the lamps' cones: in front; behind the wall
    out = draw_marine_snow(I, depth, K, points, np.full(2, 0.005), LAMPS, params)
    (u0, v0), (u1, v1) = np.rint(points[:, :2] / points[:, 2:] * K[0, 0] + K[:2, 2]).astype(int)
    assert np.all(out[v0, u0] > I[v0, u0] + 0.03)  # lit by the lamps: it glows
    assert np.allclose(out[v1, u1], I[v1, u1], atol=1e-4)


def test_lamp_lit_snow_glows_brighter_than_unlit():
    params = water_params("coastal")
    depth = np.full((H, W), 5.0, np.float32)
    I = np.zeros((H, W, 3), np.float32)
    lit = draw_marine_snow(I, depth, K, [[0.0, 0.0, 0.8]], [0.004], LAMPS, params).max()
    unlit = draw_marine_snow(I, depth, K, [[0.0, 0.0, 0.8]], [0.004], [], params).max()
    assert lit > 5 * unlit > 0


def test_marine_snow_sample_is_seeded_and_in_its_volume():
    params = water_params("turbid")
    volume = [[0.0, -1.0, -1.0], [2.0, 1.0, 0.5]]
    a = sample_marine_snow(np.random.default_rng(3), params, volume)
    b = sample_marine_snow(np.random.default_rng(3), params, volume)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.sizes, b.sizes)
    assert np.all(a.points >= volume[0]) and np.all(a.points <= volume[1])
    assert len(a.points) == pytest.approx(params.marine_snow_density * 6.0, rel=0.3)
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    assert np.allclose(a.transformed(T).points, a.points + [1.0, 2.0, 3.0])
