"""Reference implementations of the water image-formation steps, each on whole images.

The renderer runs them fused in `WaterImaging` (strips of rows, reused buffers, half resolution);
here each step is one function built from the same pieces (some private to water_imaging), so
that the tests can check each step's physics on its own and compare the fused pipeline against
the steps composed.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from maris_vision.colour import linear_to_srgb_u8, srgb_to_linear
from maris_vision.render.lights import SpotLight, lamp_path_transmission
from maris_vision.render.marine_snow import composite_snow, snow_layer, snow_over
from maris_vision.render.sensor_noise import SensorNoise
from maris_vision.render.water import WaterParams
from maris_vision.render.water_imaging import FORWARD_PSF_RAD, _backscatter, _scatter_blend, _scatter_mix

F32 = NDArray[np.float32]


def _valid_range(r: NDArray[np.floating]) -> F32:
    """Range with NaN and negative values (no surface) replaced by inf."""
    r = np.asarray(r, dtype=np.float32)
    return np.where(r >= 0, r, np.float32(np.inf))


def points_from_depth(depth: NDArray[np.floating], K: ArrayLike) -> F32:
    """(H, W, 3) camera-frame points from planar depth; NaN where depth is not finite or negative."""
    K = np.asarray(K, dtype=float)
    h, w = depth.shape
    x = ((np.arange(w) - K[0, 2]) / K[0, 0]).astype(np.float32)
    y = ((np.arange(h) - K[1, 2]) / K[1, 1]).astype(np.float32)
    z = np.where(np.isfinite(depth) & (depth >= 0), depth, np.nan).astype(np.float32)
    return np.dstack([x[None, :] * z, y[:, None] * z, z])


def spot_path_transmission(points_cam: F32, lights: Sequence[SpotLight], beta_D: ArrayLike) -> F32:
    """(H, W, 3) transmission of the lamps' light from lamp to point, each lamp weighted by its irradiance.

    Multiplies the clean image, which already holds the lamps' cone and distance falloff; 1 where
    a point is invalid (NaN/inf) or no lamp reaches it.
    """
    pts = np.asarray(points_cam, dtype=np.float32)
    valid = np.isfinite(pts).all(axis=-1)
    pts = np.where(valid[..., None], pts, np.float32(0.0))
    mask = valid.astype(np.float32)
    lamps = ((irr * mask, dist) for irr, dist in (light.irradiance(pts) for light in lights))
    return lamp_path_transmission(lamps, np.zeros(pts.shape[:-1], np.float32), np.asarray(beta_D, dtype=float))


def attenuate(J_lin: F32, r: NDArray[np.floating], params: WaterParams) -> F32:
    """Revised image formation I = J exp(-beta_D r) + B_inf (1 - exp(-beta_B r)) per channel.

    `r` is the range along each pixel's ray (m); where it is inf, NaN or negative, I is B_inf exactly.
    """
    r = _valid_range(r)
    direct = cv2.merge([cv2.exp(r * np.float32(-b)) for b in params.beta_D])
    # 0 * J where r is inf needs J finite, which any image is.
    return cv2.accumulateProduct(np.asarray(J_lin, dtype=np.float32), direct, _backscatter(r, params))


def forward_scatter(I_lin: F32, r: NDArray[np.floating], params: WaterParams, focal_px: float) -> F32:
    """Blur a share 1 - exp(-s r) of each pixel with a PSF whose width grows as sqrt(range).

    The PSF's sigma is FORWARD_PSF_RAD * sqrt(r / 1 m) in angle, `focal_px` converts it to pixels.
    """
    r = _valid_range(r)
    h, w = r.shape
    half = cv2.resize(I_lin, (w // 2, h // 2), interpolation=cv2.INTER_AREA)
    mix = _scatter_mix(half, r[: 2 * (h // 2) : 2, : 2 * (w // 2) : 2], max(focal_px * FORWARD_PSF_RAD, 0.3))
    blurred = cv2.resize(mix, (w, h), interpolation=cv2.INTER_LINEAR)
    return _scatter_blend(I_lin, blurred, r, params.forward_scatter)


def draw_marine_snow(
    I_lin: F32,
    depth: NDArray[np.floating],
    K: ArrayLike,
    points_cam: ArrayLike,
    sizes: ArrayLike,
    lights: Sequence[SpotLight],
    params: WaterParams,
) -> F32:
    """Composite particles (camera-frame points, diameters in m) in front of the scene depth as soft
    blobs of size ~ 1/z.

    Brightness is the lamps' irradiance at each particle (through the water) plus ambient light,
    seen through the water between camera and particle; a blob covers its projected disc's area.
    """
    layer = snow_layer(depth, np.asarray(K, dtype=float), points_cam, sizes, lights, params)
    if layer is None:
        return I_lin
    h, w = depth.shape
    return composite_snow(I_lin, *snow_over(cv2.resize(layer, (w, h), interpolation=cv2.INTER_LINEAR)))


def add_sensor_noise(
    rgb: NDArray[np.uint8], rng: np.random.Generator, sensor: SensorNoise = SensorNoise()
) -> NDArray[np.uint8]:
    """Sensor noise on an 8-bit sRGB image, added in linear light."""
    return linear_to_srgb_u8(sensor.apply(srgb_to_linear(rgb), rng))
