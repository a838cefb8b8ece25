"""Water classes and underwater image formation: the physics, the presets and the error messages."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from maris_vision.errors import MarisError
from maris_vision.geometry import intrinsics_from_fovy, ray_range_from_depth
from maris_vision.paths import WATER_DIR
from maris_vision.render import optics
from maris_vision.render.optics import (
    SensorNoise,
    SpotLight,
    SunRays,
    WaterImaging,
    add_sensor_noise,
    apply_water,
    attenuate,
    draw_marine_snow,
    dynamic_light_state,
    forward_scatter,
    linear_to_srgb,
    linear_to_srgb_u8,
    points_from_depth,
    sample_marine_snow,
    spot_path_transmission,
    srgb_to_linear,
    vignetting_map,
)
from maris_vision.render.water import WATER_CLASSES, WaterParams, load_water_class

W, H = 96, 72
K = intrinsics_from_fovy(46.8, W, H)
# The vehicle's two lamps as uvms.xml has them: 38 deg cones, MuJoCo attenuation (0.15, 0, 0.85).
LAMPS = [
    SpotLight([side * 0.3, 0.1, 0.0], [-side * 0.2, 0.3, 1.0], 38.0, 6.0, intensity=1.6, attenuation=(0.15, 0, 0.85))
    for side in (1, -1)
]


def _params(name: str = "coastal", seed: int = 0, **overrides) -> WaterParams:
    sample = load_water_class(name).sample(np.random.default_rng(seed))
    keys = ("beta_D", "beta_B", "B_inf", "forward_scatter", "marine_snow_density")
    fields = {key: getattr(sample, key) for key in keys}
    return WaterParams(name=name, **(fields | overrides))


def _scene() -> tuple[np.ndarray, np.ndarray]:
    """A textured slanted floor (1 to 3 m) with open water in the top rows."""
    yy, xx = np.mgrid[0:H, 0:W]
    clean = np.dstack([(xx % 16 < 8) * 180 + 40, (yy % 12 < 6) * 160 + 50, ((xx + yy) % 20 < 10) * 150 + 60])
    depth = (1.0 + 2.0 * yy / H).astype(np.float32)
    depth[:8] = np.inf
    return clean.astype(np.uint8), depth


# --------------------------------------------------------------------------- image formation


def test_zero_range_gives_the_clean_image():
    J = srgb_to_linear(_scene()[0])
    assert np.array_equal(attenuate(J, np.zeros((H, W), np.float32), _params()), J)


@pytest.mark.parametrize("no_surface", [np.inf, np.nan, -1.0])
def test_no_surface_gives_the_veiling_light_exactly(no_surface):
    params = _params()
    I = attenuate(srgb_to_linear(_scene()[0]), np.full((H, W), no_surface, np.float32), params)
    assert np.array_equal(I, np.broadcast_to(params.B_inf.astype(np.float32), I.shape))


@pytest.mark.parametrize("name", WATER_CLASSES)
def test_each_channel_tends_to_the_veiling_light(name):
    params = _params(name)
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
        params = _params("clear", B_inf=np.zeros(3), beta_D=water.sample(rng).beta_D)
        direct = attenuate(np.ones((1, 1, 3), np.float32), np.full((1, 1), 5.0, np.float32), params)[0, 0]
        assert direct[0] < direct[1] and direct[0] < direct[2]


@pytest.mark.parametrize("name", WATER_CLASSES)
def test_backscatter_grows_monotonically_with_range(name):
    params = _params(name)
    r = np.linspace(0.0, 30.0, 301, dtype=np.float32)[None, :]
    back = attenuate(np.zeros(r.shape + (3,), np.float32), r, params)[0]
    assert np.all(np.diff(back, axis=0) >= 0.0)
    assert np.all(back[0] == 0.0) and np.all(back[-1] <= params.B_inf + 1e-6)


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


def test_forward_scatter_blurs_more_with_range():
    J = srgb_to_linear(_scene()[0])
    params = _params("turbid", forward_scatter=0.5)
    contrast = [forward_scatter(J, np.full((H, W), r, np.float32), params, K[0, 0]).std() for r in (0.0, 2.0, 12.0)]
    assert contrast[0] == pytest.approx(J.std(), rel=1e-4)
    assert contrast[0] > contrast[1] > contrast[2]


def test_marine_snow_is_drawn_only_in_front_of_the_scene():
    params = _params("turbid")
    depth = np.full((H, W), 1.0, np.float32)
    I = np.full((H, W, 3), 0.05, np.float32)
    points = np.array([[0.0, 0.1, 0.3], [0.2, 0.1, 1.5]])  # in the lamps' cones: in front; behind the wall
    out = draw_marine_snow(I, depth, K, points, np.full(2, 0.005), LAMPS, params)
    (u0, v0), (u1, v1) = np.rint(points[:, :2] / points[:, 2:] * K[0, 0] + K[:2, 2]).astype(int)
    assert np.all(out[v0, u0] > I[v0, u0] + 0.03)  # lit by the lamps: it glows
    assert np.allclose(out[v1, u1], I[v1, u1], atol=1e-4)


def test_lamp_lit_snow_glows_brighter_than_unlit():
    params = _params("coastal")
    depth = np.full((H, W), 5.0, np.float32)
    I = np.zeros((H, W, 3), np.float32)
    lit = draw_marine_snow(I, depth, K, [[0.0, 0.0, 0.8]], [0.004], LAMPS, params).max()
    unlit = draw_marine_snow(I, depth, K, [[0.0, 0.0, 0.8]], [0.004], [], params).max()
    assert lit > 5 * unlit > 0


def test_marine_snow_sample_is_seeded_and_in_its_volume():
    params = _params("turbid")
    volume = [[0.0, -1.0, -1.0], [2.0, 1.0, 0.5]]
    a = sample_marine_snow(np.random.default_rng(3), params, volume)
    b = sample_marine_snow(np.random.default_rng(3), params, volume)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.sizes, b.sizes)
    assert np.all(a.points >= volume[0]) and np.all(a.points <= volume[1])
    assert len(a.points) == pytest.approx(params.marine_snow_density * 6.0, rel=0.3)
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    assert np.allclose(a.transformed(T).points, a.points + [1.0, 2.0, 3.0])


def test_sun_rays_are_stronger_near_the_surface():
    clean, depth = _scene()
    params = _params("clear")
    imaging = WaterImaging(K, W, H)

    def render(sun: SunRays | None) -> np.ndarray:
        return imaging.apply(clean, depth, params, LAMPS, np.random.default_rng(0), sun=sun, noise=False).astype(float)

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


def test_vignetting_falls_off_to_the_corners():
    v = vignetting_map(K, W, H)
    assert v.max() <= 1.0 and v[H // 2, W // 2] > 0.999 and v[0, 0] < 0.8


def test_srgb_round_trip_and_8_bit_encoding():
    levels = np.arange(256, dtype=np.uint8)
    assert np.array_equal(linear_to_srgb_u8(srgb_to_linear(levels)), levels)
    lin = np.linspace(-0.1, 1.5, 20001, dtype=np.float32)
    exact = np.round(255 * linear_to_srgb(lin)).astype(int)
    assert np.abs(linear_to_srgb_u8(lin).astype(int) - exact).max() <= 1


def test_strip_upsampling_equals_whole_image_resize():
    half = np.random.default_rng(0).random((36, 48, 4), dtype=np.float32)
    full = cv2.resize(half, (96, 72), interpolation=cv2.INTER_LINEAR)
    strips = np.concatenate([optics._upsample_rows(half, rows) for rows in optics._strips(72)])
    assert np.array_equal(strips, full)


def test_pipeline_matches_the_physics_functions():
    clean, depth = _scene()
    params = _params("turbid", forward_scatter=0.0)
    imaging = WaterImaging(K, W, H, vignetting_power=0.0)
    out = imaging.apply(clean, depth, params, LAMPS, np.random.default_rng(0), light_gain=0.8, noise=False)
    J = srgb_to_linear(clean) * 0.8 * spot_path_transmission(points_from_depth(depth, K), LAMPS, params.beta_D)
    expected = linear_to_srgb_u8(attenuate(J, ray_range_from_depth(depth, K), params))
    assert np.abs(out.astype(int) - expected).max() <= 1


def test_same_seed_same_bytes_and_different_seeds_differ():
    clean, depth = _scene()
    params = _params("turbid")
    snow = sample_marine_snow(np.random.default_rng(5), params, [[-1.0, -1.0, 0.1], [1.0, 1.0, 3.0]])

    def render(seed: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        return apply_water(clean, depth, K, params, LAMPS, rng, snow=snow, light_gain=1.1, sun=SunRays(3.0, t=0.5))

    first = render(11)
    assert first.dtype == np.uint8 and first.shape == (H, W, 3)
    assert np.array_equal(first, render(11))
    assert not np.array_equal(first, render(12))


def test_sensor_noise_is_poisson_gaussian_and_seeded():
    sensor = SensorNoise(full_well=1500.0, read_noise=0.0015)
    flat = np.full((200, 200, 3), 0.2, np.float32)
    noisy = sensor.apply(flat, np.random.default_rng(0))
    assert noisy.std() == pytest.approx(np.sqrt(0.2 / 1500.0 + 0.0015**2), rel=0.05)
    assert abs(noisy.mean() - 0.2) < 1e-3
    rgb = _scene()[0]
    once = add_sensor_noise(rgb, np.random.default_rng(4))
    assert np.array_equal(once, add_sensor_noise(rgb, np.random.default_rng(4))) and not np.array_equal(once, rgb)


def test_changed_lamp_settings_are_not_stale():
    clean, depth = _scene()
    params = _params("turbid")
    imaging = WaterImaging(K, W, H)
    first = imaging.apply(clean, depth, params, LAMPS, np.random.default_rng(0), noise=False)
    narrow = [SpotLight(lamp.position, lamp.direction, cutoff_deg=10.0, exponent=6.0) for lamp in LAMPS]
    assert not np.array_equal(first, imaging.apply(clean, depth, params, narrow, np.random.default_rng(0), noise=False))


def test_odd_image_size_is_refused():
    with pytest.raises(ValueError, match="even"):
        WaterImaging(K, W + 1, H)


# --------------------------------------------------------------------------- water classes


@pytest.mark.parametrize("name", WATER_CLASSES)
def test_samples_lie_in_the_yaml_ranges(name):
    doc = yaml.safe_load((WATER_DIR / f"{name}.yaml").read_text())
    water = load_water_class(name)
    assert water.name == name and water.sources and water.jerlov_types
    rng = np.random.default_rng(0)
    for _ in range(200):
        params = water.sample(rng)
        assert params.name == name
        for key in ("beta_D", "beta_B", "B_inf"):
            value = getattr(params, key)
            assert value.shape == (3,)
            assert np.all(value >= doc[key]["low"]) and np.all(value <= doc[key]["high"])
        for key in ("forward_scatter", "marine_snow_density"):
            low, high = doc[key]
            assert low <= getattr(params, key) <= high


def test_classes_are_ordered_by_turbidity():
    def mean_beta(name: str) -> float:
        low, high = load_water_class(name).ranges["beta_D"]
        return float(np.mean(low + high) / 2)

    betas = [mean_beta(name) for name in WATER_CLASSES]
    assert WATER_CLASSES == ("clear", "coastal", "turbid", "extreme")
    assert betas == sorted(betas) and len(set(betas)) == 4


def test_oceanic_veil_is_blue_and_turbid_veil_green():
    assert np.argmax(sum(load_water_class("clear").ranges["B_inf"])) == 2
    assert np.argmax(sum(load_water_class("turbid").ranges["B_inf"])) == 1


def test_load_by_path(tmp_path: Path):
    path = tmp_path / "mine.yaml"
    path.write_text((WATER_DIR / "coastal.yaml").read_text())
    assert load_water_class(path).path == path


def _broken(tmp_path: Path, edit) -> Path:
    doc = yaml.safe_load((WATER_DIR / "clear.yaml").read_text())
    edit(doc)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize(
    ("edit", "problem"),
    [
        (lambda doc: doc.pop("beta_B"), "missing key"),
        (lambda doc: doc["beta_D"].update(low=[0.1, 0.2]), "3 values"),
        (lambda doc: doc["beta_B"]["low"].__setitem__(0, -0.1), "non-negative"),
        (lambda doc: doc.update(forward_scatter=[0.5, 0.1]), "exceeds"),
        (lambda doc: doc.update(colour="blue"), "unknown key"),
    ],
)
def test_bad_yaml_names_the_file_and_the_problem(tmp_path: Path, edit, problem):
    path = _broken(tmp_path, edit)
    with pytest.raises(MarisError, match=problem) as err:
        load_water_class(path)
    assert str(path) in str(err.value)


def test_malformed_yaml_names_the_file(tmp_path: Path):
    path = tmp_path / "bad.yaml"
    path.write_text("beta_D: [0.1,\n")
    with pytest.raises(MarisError, match="malformed YAML") as err:
        load_water_class(path)
    assert str(path) in str(err.value)


def test_unknown_class_name_names_the_file_it_looked_for():
    with pytest.raises(MarisError, match="unknown water class 'murky'") as err:
        load_water_class("murky")
    assert str(WATER_DIR / "murky.yaml") in str(err.value)


def test_missing_file_is_named(tmp_path: Path):
    path = tmp_path / "nowhere.yaml"
    with pytest.raises(MarisError, match="not found") as err:
        load_water_class(path)
    assert str(path) in str(err.value)
