"""Fused water image formation: the physics of each step and the pipeline against the steps composed."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from reference_optics import (
    attenuate,
    forward_scatter,
    points_from_depth,
    spot_path_transmission,
)
from water_scene import LAMPS, H, K, W, scene, water_params

from maris_vision.colour import srgb_to_linear
from maris_vision.geometry import ray_range_from_depth
from maris_vision.render import water_imaging
from maris_vision.render.lights import SpotLight, SunRays
from maris_vision.render.marine_snow import sample_marine_snow
from maris_vision.render.water import WATER_CLASSES, load_water_class
from maris_vision.render.water_imaging import WaterImaging, vignetting_map


def test_zero_range_gives_the_clean_image():
    J = srgb_to_linear(scene()[0])
    assert np.array_equal(attenuate(J, np.zeros((H, W), np.float32), water_params()), J)


@pytest.mark.parametrize("no_surface", [np.inf, np.nan, -1.0])
def test_no_surface_gives_the_veiling_light_exactly(no_surface):
    params = water_params()
    I = attenuate(srgb_to_linear(scene()[0]), np.full((H, W), no_surface, np.float32), params)
    assert np.array_equal(I, np.broadcast_to(params.B_inf.astype(np.float32), I.shape))


@pytest.mark.parametrize("name", WATER_CLASSES)
def test_each_channel_tends_to_the_veiling_light(name):
    params = water_params(name)
    r = np.array([[0.0, 1.0, 10.0, 100.0, 1000.0]], np.float32)
    for J in (0.0, 0.5, 1.0):
        I = attenuate(np.full(r.shape + (3,), J, np.float32), r, params)
        gap = np.abs(I - params.B_inf.astype(np.float32))
        assert np.all(gap[0, -1] < 1e-6)
        assert np.all(gap[0, -2] <= gap[0, 1] + 1e-7)


def test_red_fades_first_in_oceanic_water():
    water = load_water_class("clear")
    rng = np.random.default_rng(1)
    for _ in range(50):
        params = water_params("clear", B_inf=np.zeros(3), beta_D=water.sample(rng).beta_D)
        direct = attenuate(np.ones((1, 1, 3), np.float32), np.full((1, 1), 5.0, np.float32), params)[0, 0]
        assert direct[0] < direct[1] and direct[0] < direct[2]


@pytest.mark.parametrize("name", WATER_CLASSES)
def test_backscatter_grows_monotonically_with_range(name):
    params = water_params(name)
    r = np.linspace(0.0, 30.0, 301, dtype=np.float32)[None, :]
    back = attenuate(np.zeros(r.shape + (3,), np.float32), r, params)[0]
    assert np.all(np.diff(back, axis=0) >= 0.0)
    assert np.all(back[0] == 0.0) and np.all(back[-1] <= params.B_inf + 1e-6)


def test_forward_scatter_blurs_more_with_range():
    J = srgb_to_linear(scene()[0])
    params = water_params("turbid", forward_scatter=0.5)
    contrast = [forward_scatter(J, np.full((H, W), r, np.float32), params, K[0, 0]).std() for r in (0.0, 2.0, 12.0)]
    assert contrast[0] == pytest.approx(J.std(), rel=1e-4)
    assert contrast[0] > contrast[1] > contrast[2]


def test_vignetting_falls_off_to_the_corners():
    v = vignetting_map(K, W, H)
    assert v.max() <= 1.0 and v[H // 2, W // 2] > 0.999 and v[0, 0] < 0.8


def test_strip_upsampling_equals_whole_image_resize():
    half = np.random.default_rng(0).random((36, 48, 4), dtype=np.float32)
    full = cv2.resize(half, (96, 72), interpolation=cv2.INTER_LINEAR)
    strips = np.concatenate([water_imaging._upsample_rows(half, rows) for rows in water_imaging._strips(72)])
    assert np.array_equal(strips, full)


def test_pipeline_matches_the_physics_functions():
    clean, depth = scene()
    params = water_params("turbid", forward_scatter=0.0)
    imaging = WaterImaging(K, W, H, vignetting_power=0.0)
    out = imaging.apply(clean, depth, params, LAMPS, light_gain=0.8)
    J = srgb_to_linear(clean) * 0.8 * spot_path_transmission(points_from_depth(depth, K), LAMPS, params.beta_D)
    expected = attenuate(J, ray_range_from_depth(depth, K), params)
    # Both in linear float32: they differ by float32 rounding only.
    assert out.dtype == np.float32 and np.allclose(out, expected, rtol=1e-5, atol=1e-7)


def test_same_inputs_same_bytes_other_snow_other_image():
    clean, depth = scene()
    params = water_params("turbid")
    volume = [[-1.0, -1.0, 0.1], [1.0, 1.0, 3.0]]
    imaging = WaterImaging(K, W, H)

    def render(imaging: WaterImaging, snow_seed: int) -> np.ndarray:
        snow = sample_marine_snow(np.random.default_rng(snow_seed), params, volume)
        return imaging.apply(clean, depth, params, LAMPS, snow=snow, light_gain=1.1, sun=SunRays(3.0, t=0.5))

    first = render(imaging, 5)
    assert first.dtype == np.float32 and first.shape == (H, W, 3)
    assert np.array_equal(first, render(imaging, 5)), "the reused work images leave nothing behind"
    assert np.array_equal(first, render(WaterImaging(K, W, H), 5))
    assert not np.array_equal(first, render(imaging, 6))


def test_changed_lamp_settings_are_not_stale():
    clean, depth = scene()
    params = water_params("turbid")
    imaging = WaterImaging(K, W, H)
    first = imaging.apply(clean, depth, params, LAMPS)
    narrow = [SpotLight(lamp.position, lamp.direction, cutoff_deg=10.0, exponent=6.0) for lamp in LAMPS]
    assert not np.array_equal(first, imaging.apply(clean, depth, params, narrow))


def test_odd_image_size_is_refused():
    with pytest.raises(ValueError, match="even"):
        WaterImaging(K, W + 1, H)
