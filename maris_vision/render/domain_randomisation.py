"""Domain randomisation: what a real site varies, drawn per scene and applied where it lives.

`draw_randomisation(rng, lamps)` draws one `DomainRandomisation`; its parts act at their sources:
`apply_to_world` changes the compiled world's floor texture, the objects' materials and the
vehicle lamps' mounting (before a renderer opens its GL context, which uploads textures and
materials once); `apply_to_water` tints the water sample's veiling light (the backscatter's
colour); `exposure` is the camera's gain on the linear image, which `StereoRenderer` applies
before the sensor noise. Nothing here moves a geom or changes a label, so depth, masks and poses
stay exact. The ranges, and why, are in docs/decisions.md ("Domain randomisation of the training
sets").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.errors import MarisError
from maris_vision.geometry import rotation_about_axis
from maris_vision.objects.procedural.appearance import FINISHES
from maris_vision.render.water import WaterParams
from maris_vision.render.world import World, vehicle_lamps

FLOOR_GEOM = "floor"  # the geom whose material (and its texture) is the floor's look


@dataclass(frozen=True)
class RandomisationRanges:
    """The bounds every draw stays within (gains are factors; logs are natural unless named)."""

    floor_brightness: tuple[float, float] = (0.55, 1.3)
    floor_log_tint: float = 0.15  # per-channel log gain, then the geometric mean divided out
    floor_contrast: tuple[float, float] = (0.5, 1.5)  # texture deviation from its mean, scaled
    object_albedo: tuple[float, float] = (0.6, 1.1)
    fouling: tuple[float, float] = (0.0, 0.6)  # share of the object's colour replaced by growth/silt
    backscatter_log_tint: float = 0.2  # per-channel log gain on B_inf, geometric mean divided out
    lamp_offset_m: tuple[float, float, float] = (0.05, 0.05, 0.03)  # +- per vehicle axis (fwd, left, up)
    lamp_aim_deg: float = 8.0  # the beam's axis tilted by up to this, in any direction
    exposure_ev: float = 0.7  # camera gain 2^U(-ev, ev)


RANGES = RandomisationRanges()

# What fouls an object left on the bottom: green and brown algae, grey-brown silt. A draw mixes
# them (a Dirichlet share of each), so the fouled colour lies anywhere between.
FOULING_RGB: tuple[tuple[float, float, float], ...] = ((0.20, 0.27, 0.12), FINISHES["algae_brown"].rgb, (0.42, 0.39, 0.32))


@dataclass(frozen=True)
class LampMounting:
    """One vehicle lamp's change: its position offset (vehicle frame, m) and its beam's tilt."""

    offset_m: tuple[float, float, float]
    tilt_axis: tuple[float, float, float]  # unit, perpendicular to the lamp's beam
    tilt_deg: float


@dataclass(frozen=True)
class DomainRandomisation:
    """One scene's draw; `record()` is what the scene's metadata keeps of it."""

    floor_gain: tuple[float, float, float]  # brightness times tint, per channel
    floor_contrast: float
    object_albedo: float
    fouling: float
    fouling_rgb: tuple[float, float, float]
    backscatter_tint: tuple[float, float, float]
    lamps: tuple[LampMounting, ...]
    exposure: float

    def record(self) -> dict:
        """The draw as JSON-ready builtins."""
        return dataclasses.asdict(self)


def draw_randomisation(rng: np.random.Generator, lamp_dirs: NDArray[np.float64], ranges: RandomisationRanges = RANGES) -> DomainRandomisation:
    """Draw a scene's randomisation; `lamp_dirs` (n, 3) are the lamps' beam directions, one row per lamp."""
    brightness = rng.uniform(*ranges.floor_brightness)
    floor_gain = brightness * _unit_tint(rng, ranges.floor_log_tint)
    contrast = rng.uniform(*ranges.floor_contrast)
    albedo = rng.uniform(*ranges.object_albedo)
    fouling = rng.uniform(*ranges.fouling)
    fouling_rgb = rng.dirichlet(np.ones(len(FOULING_RGB))) @ np.asarray(FOULING_RGB)
    backscatter = _unit_tint(rng, ranges.backscatter_log_tint)
    lamps = tuple(_lamp(rng, direction, ranges) for direction in np.asarray(lamp_dirs, dtype=float).reshape(-1, 3))
    exposure = 2.0 ** rng.uniform(-ranges.exposure_ev, ranges.exposure_ev)
    return DomainRandomisation(
        floor_gain=_floats(floor_gain),
        floor_contrast=float(contrast),
        object_albedo=float(albedo),
        fouling=float(fouling),
        fouling_rgb=_floats(fouling_rgb),
        backscatter_tint=_floats(backscatter),
        lamps=lamps,
        exposure=float(exposure),
    )


def apply_to_world(draw: DomainRandomisation, world: World) -> None:
    """Change the compiled model in place: floor look, object materials, lamp mountings.

    Call it before a renderer is made for the world: the GL context takes textures and materials
    when it opens, and the renderer takes the lamps' poses as their rest poses.
    """
    model = world.model
    lamps = vehicle_lamps(model)
    if len(lamps) != len(draw.lamps):
        raise MarisError(f"the randomisation was drawn for {len(draw.lamps)} vehicle lamps, the world has {len(lamps)}", world.robot_xml)
    _floor(draw, model, world)
    for instance in world.objects:
        material = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, f"{instance.body_name}_material")
        rgb = np.clip(model.mat_rgba[material, :3] * draw.object_albedo, 0.0, 1.0)
        model.mat_rgba[material, :3] = (1.0 - draw.fouling) * rgb + draw.fouling * np.asarray(draw.fouling_rgb)
        # Growth and silt are matt: the highlight fades as the fouled share grows.
        model.mat_specular[material] *= 1.0 - draw.fouling
        model.mat_shininess[material] *= 1.0 - draw.fouling
    for light, mounting in zip(lamps, draw.lamps, strict=True):
        model.light_pos[light] += mounting.offset_m
        aim = rotation_about_axis(mounting.tilt_axis, np.deg2rad(mounting.tilt_deg)) @ model.light_dir[light]
        model.light_dir[light] = aim / np.linalg.norm(aim)


def apply_to_water(draw: DomainRandomisation, water: WaterParams) -> WaterParams:
    """The water sample with its veiling light (the backscatter's colour) tinted, within [0, 1]."""
    return dataclasses.replace(water, B_inf=np.clip(water.B_inf * np.asarray(draw.backscatter_tint), 0.0, 1.0))


def _floor(draw: DomainRandomisation, model: mujoco.MjModel, world: World) -> None:
    """Scale the floor texture's contrast about its mean and its colour by the floor gain.

    A floor material without a texture takes the gain on its rgba (contrast has nothing to act on).
    The texture is the floor material's: other materials sharing it (the pool's walls) change too.
    """
    geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
    if geom < 0:
        raise MarisError(f"domain randomisation needs the floor geom named '{FLOOR_GEOM}'; the world has none", world.world_path)
    material = model.geom_matid[geom]
    if material < 0:
        raise MarisError(f"the '{FLOOR_GEOM}' geom has no material to randomise", world.world_path)
    texture = model.mat_texid[material, mujoco.mjtTextureRole.mjTEXROLE_RGB]
    gain = np.asarray(draw.floor_gain)
    if texture < 0:
        model.mat_rgba[material, :3] = np.clip(model.mat_rgba[material, :3] * gain, 0.0, 1.0)
        return
    start = model.tex_adr[texture]
    channels = model.tex_nchannel[texture]
    size = model.tex_width[texture] * model.tex_height[texture] * channels
    pixels = model.tex_data[start : start + size].reshape(-1, channels)
    rgb = pixels[:, :3].astype(np.float64)
    mean = rgb.mean(axis=0)
    rgb = (mean + draw.floor_contrast * (rgb - mean)) * gain
    pixels[:, :3] = np.clip(np.rint(rgb), 0, 255).astype(np.uint8)
    model.tex_data[start : start + size] = pixels.ravel()


def _unit_tint(rng: np.random.Generator, log_spread: float) -> NDArray[np.float64]:
    """Per-channel gains exp(U(-s, s)) with their geometric mean divided out: a hue change, not a brightness one."""
    log_gain = rng.uniform(-log_spread, log_spread, 3)
    return np.exp(log_gain - log_gain.mean())


def _lamp(rng: np.random.Generator, direction: NDArray[np.float64], ranges: RandomisationRanges) -> LampMounting:
    """A lamp's offset within the box and its beam tilted about a random axis perpendicular to it."""
    offset = rng.uniform(-1.0, 1.0, 3) * np.asarray(ranges.lamp_offset_m)
    beam = direction / np.linalg.norm(direction)
    axis = np.cross(beam, rng.normal(size=3))
    axis /= np.linalg.norm(axis)
    return LampMounting(offset_m=_floats(offset), tilt_axis=_floats(axis), tilt_deg=float(rng.uniform(0.0, ranges.lamp_aim_deg)))


def _floats(values: NDArray[np.float64]) -> tuple[float, ...]:
    return tuple(float(v) for v in values)
