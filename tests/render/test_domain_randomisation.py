"""Domain randomisation: draws within their bounds and different per seed; applied at the source, truth untouched."""

import mujoco
import numpy as np
import pytest

from maris_vision.colour import srgb_to_linear
from maris_vision.errors import MarisError
from maris_vision.paths import WORLDS_DIR
from maris_vision.render.domain_randomisation import (
    FOULING_RGB,
    RANGES,
    apply_to_water,
    apply_to_world,
    draw_randomisation,
)
from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.stereo import StereoRenderer
from maris_vision.render.water import load_water_class
from maris_vision.render.world import build_world, make_data, vehicle_lamps

BEAMS = np.array([[0.64, -0.1, -0.77], [0.64, 0.1, -0.77]])


def _draws(n=200):
    return [draw_randomisation(np.random.default_rng([5, i]), BEAMS) for i in range(n)]


def test_draws_stay_within_their_bounds():
    palette = np.asarray(FOULING_RGB)
    for d in _draws():
        brightness = np.exp(np.mean(np.log(d.floor_gain)))
        assert RANGES.floor_brightness[0] <= brightness <= RANGES.floor_brightness[1]
        # A tint with its geometric mean divided out moves each channel by at most 4/3 of the spread.
        assert np.all(np.abs(np.log(np.asarray(d.floor_gain) / brightness)) <= 4 / 3 * RANGES.floor_log_tint + 1e-12)
        assert RANGES.floor_contrast[0] <= d.floor_contrast <= RANGES.floor_contrast[1]
        assert RANGES.object_albedo[0] <= d.object_albedo <= RANGES.object_albedo[1]
        assert RANGES.fouling[0] <= d.fouling <= RANGES.fouling[1]
        assert np.all(palette.min(0) - 1e-12 <= d.fouling_rgb) and np.all(d.fouling_rgb <= palette.max(0) + 1e-12)
        tint = np.log(d.backscatter_tint)
        assert abs(tint.sum()) < 1e-12 and np.all(np.abs(tint) <= 4 / 3 * RANGES.backscatter_log_tint + 1e-12)
        assert len(d.lamps) == 2
        for lamp, beam in zip(d.lamps, BEAMS):
            assert np.all(np.abs(lamp.offset_m) <= RANGES.lamp_offset_m)
            assert 0.0 <= lamp.tilt_deg <= RANGES.lamp_aim_deg
            assert abs(np.dot(lamp.tilt_axis, beam / np.linalg.norm(beam))) < 1e-9
        assert 2 ** -RANGES.exposure_ev <= d.exposure <= 2**RANGES.exposure_ev


def test_draws_differ_between_seeds_and_repeat_for_one():
    draws = _draws(50)
    assert len({d.record().__repr__() for d in draws}) == 50
    assert draw_randomisation(np.random.default_rng([5, 3]), BEAMS) == draws[3]
    # The ranges are used, not a corner of them.
    exposures = [d.exposure for d in draws]
    assert min(exposures) < 0.8 and max(exposures) > 1.25


def test_applied_to_the_floor_texture_objects_and_lamps_only():
    placement = [ObjectPlacement("pipe_orange", ahead=(1.5, 0.0, 0.3))]
    plain, changed = build_world("harbour", placement, seed=3), build_world("harbour", placement, seed=3)
    lamps = vehicle_lamps(changed.model)
    draw = draw_randomisation(np.random.default_rng(1), changed.model.light_dir[lamps])
    apply_to_world(draw, changed)
    a, b = plain.model, changed.model
    floor_tex = a.mat_texid[a.geom_matid[a.geom("floor").id], mujoco.mjtTextureRole.mjTEXROLE_RGB]
    start, size = a.tex_adr[floor_tex], a.tex_width[floor_tex] * a.tex_height[floor_tex] * a.tex_nchannel[floor_tex]
    assert not np.array_equal(a.tex_data[start : start + size], b.tex_data[start : start + size])
    assert np.array_equal(a.tex_data[:start], b.tex_data[:start]) and np.array_equal(a.tex_data[start + size :], b.tex_data[start + size :])
    obj = a.material("obj_1_material").id
    others = [m for m in range(a.nmat) if m != obj]
    assert not np.allclose(a.mat_rgba[obj], b.mat_rgba[obj]) and b.mat_specular[obj] < a.mat_specular[obj]
    assert np.array_equal(a.mat_rgba[others], b.mat_rgba[others])
    moved = np.linalg.norm(b.light_pos[lamps] - a.light_pos[lamps], axis=1)
    assert np.all(moved > 0) and np.all(moved <= np.linalg.norm(RANGES.lamp_offset_m))
    tilt = np.degrees(np.arccos(np.clip(np.sum(a.light_dir[lamps] * b.light_dir[lamps], axis=1), -1, 1)))
    assert np.allclose(tilt, [lamp.tilt_deg for lamp in draw.lamps], atol=1e-3)
    # Nothing that places or labels a pixel moves: geoms, bodies, cameras.
    for field in ("geom_pos", "geom_quat", "geom_size", "body_pos", "body_quat", "cam_pos", "cam_quat", "hfield_data"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field


def test_water_tint_changes_the_veiling_light_colour_only():
    water = load_water_class("coastal").sample(np.random.default_rng(0))
    draw = draw_randomisation(np.random.default_rng(2), BEAMS)
    tinted = apply_to_water(draw, water)
    assert np.allclose(tinted.B_inf, water.B_inf * np.asarray(draw.backscatter_tint))
    assert np.array_equal(tinted.beta_D, water.beta_D) and np.array_equal(tinted.beta_B, water.beta_B)


def test_a_world_without_a_floor_geom_or_with_other_lamps_is_a_clear_error(tmp_path):
    path = tmp_path / "tank.xml"
    path.write_text((WORLDS_DIR / "pool.xml").read_text().replace('name="floor"', 'name="ground"'))
    placement = [ObjectPlacement("can", ahead=(1.5, 0.0, 0.0))]
    with pytest.raises(MarisError, match="floor geom named 'floor'") as err:
        apply_to_world(draw_randomisation(np.random.default_rng(0), BEAMS), build_world(path, placement, seed=0))
    assert "tank.xml" in str(err.value)
    three_lamps = draw_randomisation(np.random.default_rng(0), np.vstack([BEAMS, BEAMS[:1]]))
    with pytest.raises(MarisError, match="drawn for 3 vehicle lamps, the world has 2"):
        apply_to_world(three_lamps, build_world("pool", placement, seed=0))


def test_exposure_is_a_gain_on_the_linear_image():
    world = build_world("pool", [ObjectPlacement("can", ahead=(1.5, 0.0, 0.0))], seed=0)
    data = make_data(world)
    images = {}
    for exposure in (1.0, 0.5):
        with StereoRenderer(world, None, seed=0, exposure=exposure) as renderer:
            images[exposure] = srgb_to_linear(renderer.render(data).left.rgb)
    bright = images[1.0] > 0.05  # away from the 8-bit floor, where quantisation dominates the ratio
    ratio = np.median(images[0.5][bright] / images[1.0][bright])
    assert ratio == pytest.approx(0.5, abs=0.02)
    with pytest.raises(ValueError, match="exposure must be positive"):
        StereoRenderer(world, None, exposure=0.0)
