"""Marine snow: seeded particles in the water, drawn lit by the lamps in front of the scene.

`sample_marine_snow` draws the particles of one frame; `snow_layer` turns those a camera sees into
a half-resolution layer of soft blobs (premultiplied radiance and coverage), which `snow_over`
and `composite_snow` composite over the image.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from maris_vision.geometry import project_points, transform_points
from maris_vision.render.lights import SpotLight
from maris_vision.render.water import WaterParams

F32 = NDArray[np.float32]

# Marine snow: aggregates >= 0.5 mm by definition (Alldredge & Silver 1988); sizes log-uniform.
SNOW_SIZE_RANGE_M = (0.0005, 0.005)
# Default particle box in the vehicle frame (x forward, y left, z up), [low corner, high corner]:
# the stereo cameras sit at x = 0.775 m and look 50 deg down, so this covers both view frusta out
# to ~4 m (particles behind the scene are not drawn, and past a few metres they are invisible).
SNOW_VOLUME_VEHICLE = ((0.8, -1.6, -3.5), (3.8, 1.6, 0.3))
_SNOW_ALBEDO = 0.6
# A particle in ambient light scatters more than the same water volume (its albedo is high), so
# it shows slightly brighter than the veiling light; lamp-lit ones glow.
_SNOW_AMBIENT = 1.3
_SNOW_OPACITY = 0.6
_SNOW_NEAR_M = 0.05
# Blob size classes k = 1..4: a bilinear splat at 1/2^k resolution, upsampled bilinearly, is a
# blob of sigma ~0.58 * 2^k px. The finest class is at half resolution: far particles are
# sub-pixel and faint, and a full-resolution splat would cost more than the rest of the snow.
_SNOW_BLOB_SIGMA = 0.58
_SNOW_LEVELS = range(1, 5)


class MarineSnow(NamedTuple):
    """Marine-snow particles: (N, 3) positions (m) and (N,) diameters (m); unpacks as (points, sizes)."""

    points: NDArray[np.float64]
    sizes: NDArray[np.float64]

    def transformed(self, T_a_b: ArrayLike) -> MarineSnow:
        """The same particles with positions mapped from frame b to frame a (e.g. vehicle to camera)."""
        return MarineSnow(transform_points(T_a_b, self.points), self.sizes)


def sample_marine_snow(rng: np.random.Generator, params: WaterParams, volume: ArrayLike) -> MarineSnow:
    """Poisson number of particles uniformly in a box `volume` = [[x0, y0, z0], [x1, y1, z1]] (m)."""
    lo, hi = np.asarray(volume, dtype=float).reshape(2, 3)
    if np.any(hi <= lo):
        raise ValueError(f"marine-snow volume must have low < high corners, got {lo} and {hi}")
    n = rng.poisson(params.marine_snow_density * float(np.prod(hi - lo)))
    points = lo + (hi - lo) * rng.random((n, 3))
    sizes = np.exp(rng.uniform(*np.log(SNOW_SIZE_RANGE_M), n))
    return MarineSnow(points, sizes)


def _snow_radiance(pts: F32, lights: Sequence[SpotLight], params: WaterParams) -> F32:
    """(N, 3) radiance of particles at the camera: lamp and ambient light reflected, seen through water."""
    beta_d, beta_b = params.beta_D.astype(np.float32), params.beta_B.astype(np.float32)
    b_inf = params.B_inf.astype(np.float32)
    lit = np.zeros_like(pts)
    for light in lights:
        irr, dist = light.irradiance(pts)
        lit += irr[:, None] * np.exp(-beta_d * dist[:, None])
    own = np.float32(_SNOW_ALBEDO) * (lit + np.float32(_SNOW_AMBIENT) * b_inf)
    r = np.linalg.norm(pts, axis=1, keepdims=True)
    return own * np.exp(-beta_d * r) + b_inf * (np.float32(1.0) - np.exp(-beta_b * r))


def _splat(u: F32, v: F32, values: F32, width: int, height: int) -> F32:
    """Bilinear splat of (N, C) values at pixel positions (u, v) into an (H, W, C) image.

    Corners beyond the border fold onto it (positions are pixel centres inside the image).
    """
    x0, y0 = np.floor(u), np.floor(v)
    wx, wy = np.stack([x0 + 1 - u, u - x0]), np.stack([y0 + 1 - v, v - y0])  # (2, N) corner weights
    xs = np.clip(np.stack([x0, x0 + 1]).astype(np.int64), 0, width - 1)
    ys = np.clip(np.stack([y0, y0 + 1]).astype(np.int64), 0, height - 1)
    pixel = (ys[:, None, :] * width + xs[None, :, :]).ravel()  # (2, 2, N) corners, flattened
    weight = (wy[:, None, :] * wx[None, :, :]).reshape(4, -1)
    # One bincount per channel: each plane's bins stay in cache, unlike interleaved channels.
    planes = [np.bincount(pixel, (weight * values[:, c]).ravel(), minlength=width * height) for c in range(values.shape[1])]
    return cv2.merge([plane.reshape(height, width).astype(np.float32) for plane in planes])


def snow_layer(
    depth: NDArray[np.floating],
    K: NDArray[np.float64],
    points_cam: ArrayLike,
    sizes: ArrayLike,
    lights: Sequence[SpotLight],
    params: WaterParams,
) -> F32 | None:
    """Half-resolution (ceil(H/2), ceil(W/2), 4) premultiplied radiance (RGB) and coverage (A) of the
    visible particles, to be upsampled bilinearly; None if none is visible."""
    h, w = depth.shape
    pts = np.asarray(points_cam, dtype=np.float32).reshape(-1, 3)
    z = pts[:, 2]
    # Project with z clamped in front of the camera (no division by zero); those behind are dropped.
    uv = project_points(K, np.column_stack([pts[:, :2], np.maximum(z, _SNOW_NEAR_M)]))
    col, row = np.rint(uv[:, 0]), np.rint(uv[:, 1])
    inside = (z > _SNOW_NEAR_M) & (col >= 0) & (col < w) & (row >= 0) & (row < h)
    scene = depth[np.clip(row, 0, h - 1).astype(np.int64), np.clip(col, 0, w - 1).astype(np.int64)]
    seen = np.flatnonzero(inside & (z < scene))
    if not len(seen):
        return None
    pts, uv, z = pts[seen], uv[seen].astype(np.float32), z[seen]
    radius_px = (0.5 * K[0, 0] * np.asarray(sizes)[seen] / z).astype(np.float32)
    alpha = np.float32(_SNOW_OPACITY * np.pi) * radius_px**2  # the projected disc's area
    radiance = _snow_radiance(pts, lights, params)
    # A disc of radius R has sigma R/2 per axis; pick the size class of the nearest blob sigma.
    sigma_px = np.maximum(0.5 * radius_px, _SNOW_BLOB_SIGMA)
    level = np.clip(np.rint(np.log2(sigma_px / _SNOW_BLOB_SIGMA)), _SNOW_LEVELS[0], _SNOW_LEVELS[-1])
    values = np.concatenate([alpha[:, None] * radiance, alpha[:, None]], axis=1)
    return _snow_pyramid(uv, values, level.astype(int), w, h)


def _snow_pyramid(uv: F32, values: F32, level: NDArray[np.int_], width: int, height: int) -> F32:
    """Splat each size class at its resolution, coarsest first, upsampling the running sum to level 1."""
    acc = None
    for k in range(_SNOW_LEVELS[-1], _SNOW_LEVELS[0] - 1, -1):
        wk, hk = -(-width // 2**k), -(-height // 2**k)
        if acc is not None:
            acc = cv2.resize(acc, (wk, hk), interpolation=cv2.INTER_LINEAR)
        sel = level == k
        if sel.any():
            # Same pixel-centre mapping as cv2.resize, so a splat lands where the upsampling puts it.
            u = (uv[sel, 0] + 0.5) * (wk / width) - 0.5
            v = (uv[sel, 1] + 0.5) * (hk / height) - 0.5
            # Upsampling interpolates values, so a coarse pixel holds its mass per full-res pixel.
            layer = _splat(u, v, values[sel] * np.float32(wk * hk / (width * height)), wk, hk)
            if k >= 2:  # rounds off the square footprint of upsampled bilinear blobs
                layer = cv2.GaussianBlur(layer, (0, 0), 0.7)
            acc = layer if acc is None else cv2.add(acc, layer)
    assert acc is not None  # level 1 is always reached
    return acc


def snow_over(layer: F32) -> tuple[F32, F32]:
    """Compositing terms of a snow layer: the image's share 1 - coverage (capped at 1), on three
    channels, and the particles' premultiplied radiance."""
    keep = np.float32(1.0) - np.minimum(cv2.extractChannel(layer, 3), np.float32(1.0))
    return cv2.merge([keep, keep, keep]), cv2.cvtColor(layer, cv2.COLOR_RGBA2RGB)


def composite_snow(I_lin: F32, keep: F32, radiance: F32) -> F32:
    """Particles over the image: I keep + radiance (`radiance` is consumed)."""
    return cv2.accumulateProduct(I_lin, keep, radiance)

