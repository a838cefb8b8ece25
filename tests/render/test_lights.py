"""Vehicle lamps and sun shafts: lamp-path transmission, lamp dynamics, shafts near the surface."""

from __future__ import annotations

import numpy as np
from reference_optics import spot_path_transmission
from water_scene import LAMPS, H, K, W, scene, water_params

from maris_vision.colour import linear_to_srgb_u8
from maris_vision.render.lights import SpotLight, SunRays, dynamic_light_state
from maris_vision.render.water_imaging import WaterImaging


def test_one_lamp_attenuates_its_light_over_its_path():
    lamp = SpotLight([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], cutoff_deg=30.0, exponent=2.0)
    beta = np.array([0.5, 0.2, 0.1])
    points = np.array([[[0.0, 0.0, 2.0], [0.0, 3.0, 1.0], [np.nan, np.nan, np.nan]]], np.float32)
    T = spot_path_transmission(points, [lamp], beta)
    assert np.allclose(T[0, 0], np.exp(-beta * 2.0), rtol=1e-5)
    assert np.allclose(T[0, 1:], 1.0)  # outside the cone; no surface


def test_lamp_share_follows_irradiance():
    near = SpotLight([0.0, 0.0, 1.5], [0.0, 0.0, 1.0], cutoff_deg=60.0, exponent=0.0)
    far = SpotLight([0.0, 0.0, -3.0], [0.0, 0.0, 1.0], cutoff_deg=60.0, exponent=0.0)
    beta = np.full(3, 0.4)
    point = np.array([[[0.0, 0.0, 2.0]]], np.float32)
    T = spot_path_transmission(point, [near, far], beta)[0, 0]
    # Irradiance 1/0.25 against 1/25: the mean path is close to the near lamp's 0.5 m.
    assert np.exp(-0.4 * 5.0) < T[0] < np.exp(-0.4 * 0.5) and T[0] > 0.75


def test_sun_rays_are_stronger_near_the_surface():
    clean, depth = scene()
    params = water_params("clear")
    imaging = WaterImaging(K, W, H)

    def render(sun: SunRays | None) -> np.ndarray:  # in 8-bit sRGB levels
        return linear_to_srgb_u8(imaging.apply(clean, depth, params, LAMPS, sun=sun)).astype(float)

    base = render(None)
    gain = [(render(SunRays(d, t=1.0)) - base).mean() for d in (1.0, 30.0)]
    assert gain[0] > 10 * gain[1] >= 0.0 and gain[0] > 0.3


def test_dynamic_light_state_is_seeded_and_smooth():
    gain, dpos, ddir = dynamic_light_state(7, 2.0)
    again = dynamic_light_state(7, 2.0)
    assert gain == again[0] and np.array_equal(dpos, again[1]) and np.array_equal(ddir, again[2])
    later = dynamic_light_state(7, 2.001)
    assert abs(later[0] - gain) < 0.005 and np.abs(later[1] - dpos).max() < 1e-4
    gains = [dynamic_light_state(7, t)[0] for t in np.linspace(0, 20, 200)]
    assert 0.9 <= min(gains) < max(gains) <= 1.1
    assert dynamic_light_state(8, 2.0)[0] != gain
