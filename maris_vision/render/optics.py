"""Underwater image formation: the water post-process on a clean pinhole render and its depth.

Works in linear RGB on the range along each pixel's ray. The steps, in pipeline order:
the vehicle lamps' light is attenuated on its path from lamp to surface (`spot_path_transmission`),
the revised model of Akkaynak & Treibitz (CVPR 2018) attenuates the direct signal and adds
backscatter (`attenuate`), with sun shafts (`SunRays`) brightening the veiling light near the
surface; small-angle forward scatter blurs more with range (`forward_scatter`), marine snow is
drawn lit by the lamps (`draw_marine_snow`), then cos^4 vignetting, Poisson-Gaussian sensor noise
(`SensorNoise`, or `add_sensor_noise` on an 8-bit image) and 8-bit sRGB quantisation. `WaterImaging`
holds one camera's constant maps and runs the whole pipeline; `apply_water` is its one-call form.

Speed: the per-pixel steps run on strips of rows whose intermediates stay in the CPU cache, with
cv2 arithmetic (SIMD, no broadcasting) and lookup tables for the transfer curves and noise.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np
import scipy.special
from numpy.typing import ArrayLike, NDArray

from maris_vision.geometry import project_points, ray_range_from_depth, transform_points
from maris_vision.render.water import WaterParams

F32 = NDArray[np.float32]

# Pointwise steps run on strips of this many rows: a strip's intermediates stay in the CPU cache,
# which makes them ~3x faster than the same operations on whole 640x480 images.
STRIP_ROWS = 48

# Forward-scatter PSF: angular sigma at 1 m range; multiple small-angle scattering widens it as
# sqrt(range). Blur levels are sigma0 * (1, 2, 4), i.e. ranges of 1, 4 and 16 m.
FORWARD_PSF_RAD = 0.003
# Lamp-to-point distances below this (m) are clamped: the lamp is not a point at that scale.
_MIN_LAMP_DISTANCE = 0.02
# Background depth is clamped to this (m) for the lamp geometry, which then stays finite.
_FAR_M = 1e4
# Weight of a pseudo-lamp on the camera path alone: unlit points fall back to it smoothly.
_UNLIT_EPS = 1e-9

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

# Sun shafts: azimuthal harmonics around the sunlight direction (integers, so no seam at +-pi),
# evaluated on a coarse grid (shafts are tens of pixels wide) and upsampled.
_SUN_HARMONICS = 4
_SUN_GAIN = 2.0
_SUN_DOWNSAMPLE = 8


def _srgb_encode(lin: NDArray[np.floating]) -> NDArray[np.floating]:
    """IEC 61966-2-1 sRGB transfer function on values clipped to [0, 1]."""
    x = np.clip(lin, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def _srgb_decode(srgb: NDArray[np.floating]) -> NDArray[np.floating]:
    """Inverse sRGB transfer function."""
    return np.where(srgb <= 0.04045, srgb / 12.92, np.power((srgb + 0.055) / 1.055, 2.4))


_DECODE_U8 = _srgb_decode(np.arange(256) / 255.0).astype(np.float32)
# Output quantisation through a 14-bit linear index: a bin is 0.2 of an 8-bit level at the
# steepest (dark) end of the curve. Indices to 65535 cover linear values up to 4 (saturated).
_ENCODE_BINS = 16383
_ENCODE_U16 = np.round(255.0 * _srgb_encode((np.arange(65536) + 0.5) / _ENCODE_BINS)).astype(np.uint8)
# Standard normal quantiles of 256 equiprobable bins, rescaled to unit variance: Gaussian noise
# from random bytes through cv2.LUT costs a tenth of Generator.standard_normal on an image, and
# after 8-bit output quantisation the discreteness (and the tails cut at 2.9 sigma) cannot be seen.
_NORMAL_U8 = scipy.special.ndtri((np.arange(256) + 0.5) / 256.0)
_NORMAL_U8 = (_NORMAL_U8 / _NORMAL_U8.std()).astype(np.float32)


def srgb_to_linear(srgb: ArrayLike) -> F32:
    """sRGB-encoded image (uint8 0..255, or float 0..1) to linear RGB, float32."""
    arr = np.asarray(srgb)
    if arr.dtype == np.uint8:
        return cv2.LUT(arr, _DECODE_U8)
    return _srgb_decode(arr.astype(np.float32)).astype(np.float32)


def linear_to_srgb(lin: ArrayLike) -> F32:
    """Linear RGB to sRGB-encoded float32 in [0, 1] (clipped)."""
    return _srgb_encode(np.asarray(lin, dtype=np.float32)).astype(np.float32)


def linear_to_srgb_u8(lin: F32) -> NDArray[np.uint8]:
    """Linear RGB to 8-bit sRGB through a lookup table (the pipeline's final quantisation)."""
    # take(mode="clip") clips negative and large indices; with int32 indices it is 3x faster
    # than fancy indexing with uint16.
    idx = (np.asarray(lin, dtype=np.float32) * np.float32(_ENCODE_BINS)).astype(np.int32)
    return _ENCODE_U16.take(idx, mode="clip")


def _expand3(m: F32) -> F32:
    """Repeat a single-channel map on three channels; same-shape products beat broadcasting."""
    return cv2.merge([m, m, m])


def _strips(height: int) -> Iterator[slice]:
    """Row slices of STRIP_ROWS (even) covering an image."""
    for start in range(0, height, STRIP_ROWS):
        yield slice(start, min(start + STRIP_ROWS, height))


def _upsample_rows(half: F32, rows: slice) -> F32:
    """Rows `rows` (even bounds) of the bilinear 2x upsampling of `half`, from a band of it.

    Identical to the same rows of cv2.resize(half, (2 w, 2 h)): the band holds every source row
    those rows interpolate from, and its own edges fall outside them.
    """
    first, last = max(rows.start // 2 - 1, 0), min(rows.stop // 2 + 1, half.shape[0])
    band = cv2.resize(half[first:last], (2 * half.shape[1], 2 * (last - first)), interpolation=cv2.INTER_LINEAR)
    offset = rows.start - 2 * first
    return band[offset : offset + rows.stop - rows.start]


def _valid_range(r: NDArray[np.floating]) -> F32:
    """Range with NaN and negative values (no surface) replaced by inf."""
    r = np.asarray(r, dtype=np.float32)
    return np.where(r >= 0, r, np.float32(np.inf))


# --------------------------------------------------------------------------------------- lamps


@dataclass(frozen=True, eq=False)
class SpotLight:
    """A vehicle spotlight in the camera optical frame (x right, y down, z forward), as MuJoCo lights it.

    `intensity` is the linear radiance a white diffuse surface 1 m away on the axis shows in the
    clean render (MuJoCo's diffuse colour over its attenuation at 1 m); `attenuation` is MuJoCo's
    (constant, linear, quadratic) distance falloff, pure inverse square by default. The cone is
    OpenGL's: cos(angle)^exponent inside `cutoff_deg` (at most 90), dark outside.
    """

    position: NDArray[np.float64]
    direction: NDArray[np.float64]
    cutoff_deg: float
    exponent: float
    intensity: float = 1.0
    attenuation: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        direction = np.asarray(self.direction, dtype=float).reshape(3)
        object.__setattr__(self, "position", np.asarray(self.position, dtype=float).reshape(3))
        object.__setattr__(self, "direction", direction / np.linalg.norm(direction))
        if not 0.0 < self.cutoff_deg <= 90.0 or self.exponent < 0.0:
            raise ValueError(
                f"spotlight needs 0 < cutoff_deg <= 90 and exponent >= 0, got {self.cutoff_deg}, {self.exponent}"
            )
        if min(self.attenuation) < 0.0 or max(self.attenuation) <= 0.0:
            raise ValueError(f"spotlight attenuation must be non-negative and not all zero, got {self.attenuation}")

    def irradiance(self, points: ArrayLike) -> tuple[F32, F32]:
        """Cone x distance-falloff irradiance at (..., 3) points and their distances from the lamp."""
        p = np.asarray(points, dtype=np.float32)
        # Columns, not 1-D arrays: cv2 would read a 1-D array of up to 4 values as a scalar.
        x, y, z = (np.ascontiguousarray(p.reshape(-1, 3)[:, k : k + 1]) for k in range(3))
        lx, ly, lz = self.position.astype(np.float32)
        ux, uy, uz = self.direction.astype(np.float32)
        irr, dist = self._from_products(x * x + y * y + z * z, x * lx + y * ly + z * lz, x * ux + y * uy + z * uz)
        return irr.reshape(p.shape[:-1]), dist.reshape(p.shape[:-1])

    def _from_products(self, pp: F32, pl: F32, pu: F32) -> tuple[F32, F32]:
        """Irradiance and distance from |P|^2, P.position and P.direction (cheap to get on a pixel grid)."""
        position = self.position
        d2 = cv2.scaleAdd(pl, -2.0, pp)  # |P - L|^2 = |P|^2 - 2 P.L + |L|^2
        np.add(d2, np.float32(position @ position), out=d2)
        np.maximum(d2, np.float32(_MIN_LAMP_DISTANCE**2), out=d2)
        dist = cv2.sqrt(d2)
        cos = (pu - np.float32(position @ self.direction)) / dist
        # Zero outside the cone (cos <= cos(cutoff), itself >= 0), so pow never sees a negative base.
        cos_cutoff = max(float(np.cos(np.deg2rad(self.cutoff_deg))), 0.0)
        cone = cv2.pow(cv2.threshold(cos, cos_cutoff, 0.0, cv2.THRESH_TOZERO)[1], float(self.exponent))
        a0, a1, a2 = self.attenuation
        if a2 > 0:  # intensity / (a0 + a1 d + a2 d^2) with the a2 factor moved into the scale
            falloff = d2 + np.float32(a0 / a2) if a0 else d2
            if a1:
                falloff = falloff + dist * np.float32(a1 / a2)
            return cv2.divide(cone, falloff, scale=float(self.intensity / a2)), dist
        return cv2.divide(cone, dist * np.float32(a1) + np.float32(a0), scale=float(self.intensity)), dist


def _lamp_direct(lamps: Iterable[tuple[F32, F32]], r: F32, beta_D: NDArray[np.float64]) -> F32:
    """(..., 3) transmission exp(-beta_D (r + d)) over camera path r and the lamps' path d.

    `lamps` yields each lamp's (irradiance, distance) at the points; d is the lamp-to-point
    distance averaged over lamps by irradiance, 0 where no lamp reaches (r = 0 gives the lamp path
    alone). Averaging the path instead of the transmissions is exact where one lamp dominates and
    costs a third of the work; with two lamps lighting a point equally over paths that differ by
    delta, it is low by a factor cosh(beta delta / 2): 1% for beta delta = 0.28.
    """
    weighted = np.zeros_like(r)
    total = np.full_like(r, np.float32(_UNLIT_EPS))
    for irr, dist in lamps:
        cv2.accumulate(irr, total)
        cv2.accumulateProduct(irr, dist, weighted)
    path = cv2.divide(weighted, total)
    path += r
    return cv2.merge([cv2.exp(path * np.float32(-b)) for b in beta_D])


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
    return _lamp_direct(lamps, np.zeros(pts.shape[:-1], np.float32), np.asarray(beta_D, dtype=float))


def dynamic_light_state(
    rng_seed: int,
    t: float,
    flicker: float = 0.1,
    position_amplitude_m: float = 0.02,
    direction_amplitude: float = 0.05,
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """Lamp gain, position offset (m) and direction offset at time t (s): seeded sinusoids, smooth in t.

    The gain flickers within 1 +- `flicker` at 0.5-4 Hz; the pose drifts at 0.05-0.5 Hz. Add the
    offsets to the lamp's position and direction (then renormalise the direction).
    """
    rng = np.random.default_rng(rng_seed)
    n = 3  # sinusoids per signal; rows: gain, position xyz, direction xyz
    low = np.array([0.5] + [0.05] * 6)[:, None]
    high = np.array([4.0] + [0.5] * 6)[:, None]
    freq = rng.uniform(low, high, (7, n))
    phase = rng.uniform(0.0, 2.0 * np.pi, (7, n))
    amp = rng.uniform(0.5, 1.0, (7, n))
    signal = (amp * np.sin(2.0 * np.pi * freq * t + phase)).sum(axis=1) / amp.sum(axis=1)
    return 1.0 + flicker * float(signal[0]), position_amplitude_m * signal[1:4], direction_amplitude * signal[4:7]


# --------------------------------------------------------------------------------------- water


def _backscatter(r: F32, params: WaterParams, veil_gain: F32 | None = None, dst: F32 | None = None) -> F32:
    """(..., 3) backscatter B_inf (1 - exp(-beta_B r)), optionally times a per-pixel gain; r must be
    valid (inf where no surface)."""
    # B - B e is exactly 0 at r = 0 (e = 1) and exactly B at r = inf (e = 0).
    channels = []
    for b, B in zip(params.beta_B, params.B_inf):
        e = cv2.exp(r * np.float32(-b))
        back = cv2.addWeighted(e, -float(B), e, 0.0, float(B))
        channels.append(back if veil_gain is None else cv2.multiply(back, veil_gain))
    return cv2.merge(channels, dst=dst)


def attenuate(J_lin: F32, r: NDArray[np.floating], params: WaterParams) -> F32:
    """Revised image formation I = J exp(-beta_D r) + B_inf (1 - exp(-beta_B r)) per channel.

    `r` is the range along each pixel's ray (m); where it is inf, NaN or negative, I is B_inf exactly.
    """
    r = _valid_range(r)
    direct = cv2.merge([cv2.exp(r * np.float32(-b)) for b in params.beta_D])
    # 0 * J where r is inf needs J finite, which any image is.
    return cv2.accumulateProduct(np.asarray(J_lin, dtype=np.float32), direct, _backscatter(r, params))


def _scatter_mix(half: F32, r_half: F32, sigma0: float) -> F32:
    """Half-resolution forward-scattered image: blur levels sigma0 * (1, 2, 4) (full-resolution
    pixels) mixed per pixel by range. Every level is blurred, so half resolution loses nothing."""
    h, w = half.shape[:2]
    quarter = cv2.resize(half, (w // 2, h // 2), interpolation=cv2.INTER_AREA)
    levels = [
        cv2.GaussianBlur(half, (0, 0), sigma0 / 2),
        cv2.GaussianBlur(half, (0, 0), sigma0),
        cv2.resize(cv2.GaussianBlur(quarter, (0, 0), sigma0), (w, h), interpolation=cv2.INTER_LINEAR),
    ]
    # Level index: sigma(r) = sigma0 sqrt(r), so log2(sigma / sigma0) = log2(r) / 2, in [0, 2].
    r_half = np.clip(r_half, np.float32(1e-3), np.float32(_FAR_M))
    level = np.clip(cv2.log(r_half) * np.float32(0.5 / np.log(2.0)), 0.0, 2.0)
    w0 = np.clip(np.float32(1.0) - level, 0.0, 1.0)
    w2 = np.clip(level - np.float32(1.0), 0.0, 1.0)
    mix = cv2.multiply(levels[0], _expand3(w0))
    cv2.accumulateProduct(levels[1], _expand3(np.float32(1.0) - w0 - w2), mix)
    return cv2.accumulateProduct(levels[2], _expand3(w2), mix)


def _scatter_blend(I_lin: F32, blurred: F32, r: F32, strength: float) -> F32:
    """I exp(-strength r) + blurred (1 - exp(-strength r)): forward scatter spreads a share of each pixel."""
    if strength <= 0.0:
        return I_lin
    sharp = cv2.exp(r * np.float32(-strength))
    # blendLinear divides by the weights' sum (here 1 + 1e-5): far below 8-bit resolution.
    return cv2.blendLinear(I_lin, blurred, sharp, np.float32(1.0) - sharp)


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


def vignetting_map(K: ArrayLike, width: int, height: int, power: float = 4.0) -> F32:
    """Relative illumination cos(theta)^power of each pixel (the cos^4 law by default)."""
    scale = ray_range_from_depth(np.ones((height, width), dtype=np.float32), K)  # 1 / cos(theta)
    return np.power(scale, np.float32(-power)).astype(np.float32)


# --------------------------------------------------------------------------------- marine snow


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


def _snow_layer(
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


def _snow_over(layer: F32) -> tuple[F32, F32]:
    """Compositing terms of a snow layer: the image's share 1 - coverage (capped at 1), on three
    channels, and the particles' premultiplied radiance."""
    keep = np.float32(1.0) - np.minimum(cv2.extractChannel(layer, 3), np.float32(1.0))
    return _expand3(keep), cv2.cvtColor(layer, cv2.COLOR_RGBA2RGB)


def _composite_snow(I_lin: F32, keep: F32, radiance: F32) -> F32:
    """Particles over the image: I keep + radiance (`radiance` is consumed)."""
    return cv2.accumulateProduct(I_lin, keep, radiance)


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
    layer = _snow_layer(depth, np.asarray(K, dtype=float), points_cam, sizes, lights, params)
    if layer is None:
        return I_lin
    h, w = depth.shape
    return _composite_snow(I_lin, *_snow_over(cv2.resize(layer, (w, h), interpolation=cv2.INTER_LINEAR)))


# ------------------------------------------------------------------------------------ sun rays


@dataclass(frozen=True)
class SunRays:
    """Sunlight shafts in the veiling light near the surface, drifting with time `t` (s).

    Stronger when shallow (the downwelling light decays as exp(-mean(beta_D) depth)) and when
    looking towards the sun (forward-peaked scattering). `down_cam` is the direction the sunlight
    travels, in the camera optical frame (straight down for a level camera by default). `seed`
    fixes the shaft pattern of a scene; only `t` should change between its frames.
    """

    depth_below_surface_m: float
    t: float
    seed: int = 0
    strength: float = 1.0
    down_cam: tuple[float, float, float] = (0.0, 1.0, 0.0)

    def pattern(self, rays: F32) -> F32:
        """Shaft brightness (>= 0, mean ~0.2) for unit ray directions `rays` (..., 3)."""
        s = np.asarray(self.down_cam, dtype=float)
        s /= np.linalg.norm(s)
        e1 = np.cross(s, [1.0, 0.0, 0.0] if abs(s[0]) < 0.9 else [0.0, 0.0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(s, e1)
        # A shaft is a sheet along s: every ray in the plane (camera centre, s) crosses the same sheets.
        azimuth = np.arctan2(rays @ e2.astype(np.float32), rays @ e1.astype(np.float32))
        rng = np.random.default_rng(self.seed)
        harmonics = rng.integers(8, 40, _SUN_HARMONICS)
        speed = rng.uniform(0.2, 0.8, _SUN_HARMONICS) * rng.choice([-1.0, 1.0], _SUN_HARMONICS)
        phase = rng.uniform(0.0, 2.0 * np.pi, _SUN_HARMONICS)
        amp = rng.uniform(0.5, 1.0, _SUN_HARMONICS)
        waves = sum(a * np.cos(n * azimuth + sp * self.t + ph) for a, n, sp, ph in zip(amp, harmonics, speed, phase))
        shafts = np.maximum(waves / amp.sum(), 0.0) ** 1.5
        facing = 0.3 + 0.35 * (1.0 - rays @ s.astype(np.float32))  # 1 looking up at the sun, 0.3 looking down
        return (shafts * facing).astype(np.float32)

    def gain(self, params: WaterParams) -> float:
        """Veiling-light gain at full pattern: weaker with depth below the surface."""
        depth_gain = np.exp(-float(np.mean(params.beta_D)) * max(self.depth_below_surface_m, 0.0))
        return _SUN_GAIN * self.strength * float(depth_gain)


# ------------------------------------------------------------------------------- sensor, camera


@dataclass(frozen=True)
class SensorNoise:
    """Poisson-Gaussian sensor: photo-electrons at linear value 1 and read noise (linear units)."""

    full_well: float = 1500.0
    read_noise: float = 0.0015

    def apply(self, I_lin: F32, rng: np.random.Generator) -> F32:
        """Add shot noise (variance I / full_well) and read noise to a non-negative linear image."""
        return self._add(np.array(I_lin, dtype=np.float32), rng)

    def _add(self, I_lin: F32, rng: np.random.Generator) -> F32:
        """`apply` in place on a float32 image (the pipeline's own strip)."""
        sigma = cv2.sqrt(cv2.addWeighted(I_lin, 1.0 / self.full_well, I_lin, 0.0, self.read_noise**2))
        normal = cv2.LUT(rng.integers(0, 256, size=I_lin.shape, dtype=np.uint8), _NORMAL_U8)
        return cv2.accumulateProduct(sigma, normal, I_lin)


def add_sensor_noise(
    rgb: NDArray[np.uint8], rng: np.random.Generator, sensor: SensorNoise = SensorNoise()
) -> NDArray[np.uint8]:
    """Sensor noise on an 8-bit sRGB image, in linear light (for noise after the lens distortion)."""
    return linear_to_srgb_u8(sensor.apply(srgb_to_linear(rgb), rng))


class WaterImaging:
    """Water image formation for one camera: constant maps (ray-range scale, vignetting) computed once.

    It also keeps its full-size work images between calls, as fresh ones cost page faults worth a
    fifth of the frame time; so one instance must not run `apply` in two threads at once. Width
    and height must be even (the pipeline works at half resolution for everything smooth).

    Light in the clean render that comes from none of the `lights` (MuJoCo's headlight, ambient
    light) gets no lamp-path attenuation: switch the headlight off, or pass it as a SpotLight at
    the camera (cutoff 90, exponent 0).
    """

    def __init__(
        self,
        K: ArrayLike,
        width: int,
        height: int,
        sensor: SensorNoise = SensorNoise(),
        vignetting_power: float = 4.0,
    ):
        if width % 2 or height % 2:
            raise ValueError(f"WaterImaging needs an even image size, got {width}x{height}")
        self.K = np.asarray(K, dtype=float).reshape(3, 3)
        self.width, self.height, self.sensor = width, height, sensor
        self._ray_scale = ray_range_from_depth(np.ones((height, width), dtype=np.float32), self.K)
        self._ray_scale2 = self._ray_scale**2
        self._vignette = _expand3(vignetting_map(self.K, width, height, vignetting_power))
        self._x = (np.arange(width) - self.K[0, 2]) / self.K[0, 0]
        self._y = (np.arange(height) - self.K[1, 2]) / self.K[1, 1]
        self._sigma0 = max(float(self.K[0, 0]) * FORWARD_PSF_RAD, 0.3)
        self._sun_rays = self._low_res_rays(_SUN_DOWNSAMPLE)
        self._lamp_cache: tuple[bytes, list[tuple[F32, F32]]] = (b"", [])
        self._depth = np.empty((height, width), np.float32)
        self._range = np.empty((height, width), np.float32)
        self._image = np.empty((height, width, 3), np.float32)
        self._half = np.empty((height // 2, width // 2, 3), np.float32)

    def _low_res_rays(self, factor: int) -> F32:
        """Unit ray directions of a 1/factor grid, at the pixel centres cv2.resize maps it to."""
        wl, hl = self.width // factor, self.height // factor
        u = (np.arange(wl) + 0.5) * (self.width / wl) - 0.5
        v = (np.arange(hl) + 0.5) * (self.height / hl) - 0.5
        x = (u - self.K[0, 2]) / self.K[0, 0]
        y = (v - self.K[1, 2]) / self.K[1, 1]
        rays = np.dstack(np.broadcast_arrays(x[None, :], y[:, None], np.ones((hl, wl))))
        return (rays / np.linalg.norm(rays, axis=-1, keepdims=True)).astype(np.float32)

    def apply(
        self,
        clean_rgb: NDArray[np.uint8],
        depth: NDArray[np.floating],
        params: WaterParams,
        lights: Sequence[SpotLight],
        rng: np.random.Generator,
        snow: tuple[ArrayLike, ArrayLike] | None = None,
        light_gain: float = 1.0,
        sun: SunRays | None = None,
        noise: bool = True,
    ) -> NDArray[np.uint8]:
        """The water-degraded 8-bit sRGB image of a clean render and its planar depth (inf: no surface).

        `lights` are the lamps lit in the render, in this camera's frame; `light_gain` scales the
        clean image (lamp flicker); `snow` is (points, sizes) in this camera's frame (a MarineSnow or
        a plain pair); `sun` adds shafts; `noise=False` leaves the sensor noise for later (e.g.
        `add_sensor_noise` after the lens distortion). Every random draw comes from `rng`.
        """
        self._check(clean_rgb, depth)
        veil_gain = None
        if sun is not None:  # shafts are brighter veiling light, so they scale the backscatter
            low = sun.pattern(self._sun_rays) * np.float32(sun.gain(params))
            veil_gain = cv2.resize(low, (self.width // 2, self.height // 2), interpolation=cv2.INTER_LINEAR)
            veil_gain += np.float32(1.0)
        self._lit_and_attenuated(clean_rgb, depth, params, lights, light_gain, veil_gain)
        I, r = self._image, self._range
        mix = _scatter_mix(self._half, r[::2, ::2], self._sigma0)
        over = None
        if snow is not None and len(snow[0]):
            layer = _snow_layer(self._depth, self.K, snow[0], snow[1], lights, params)
            over = None if layer is None else _snow_over(layer)  # at half resolution: the layer is smooth
        out = np.empty((self.height, self.width, 3), dtype=np.uint8)
        for rows in _strips(self.height):
            x = _scatter_blend(I[rows], _upsample_rows(mix, rows), r[rows], params.forward_scatter)
            if over is not None:
                x = _composite_snow(x, *(_upsample_rows(term, rows) for term in over))
            x = cv2.multiply(x, self._vignette[rows])
            if noise:
                x = self.sensor._add(x, rng)
            out[rows] = linear_to_srgb_u8(x)
        return out

    def _lit_and_attenuated(
        self,
        clean_rgb: NDArray[np.uint8],
        depth: NDArray[np.floating],
        params: WaterParams,
        lights: Sequence[SpotLight],
        light_gain: float,
        veil_gain: F32 | None,
    ) -> None:
        """Fill the depth (inf: no surface), range, image and half-resolution image buffers with the
        linear image after lamp-path transmission, gain and attenuation/backscatter."""
        lamp_maps = self._lamp_maps(lights)
        decode = _DECODE_U8 * np.float32(light_gain)
        for rows in _strips(self.height):
            d = np.asarray(depth[rows], dtype=np.float32)
            d = self._depth[rows] = np.where(d >= 0, d, np.float32(np.inf))  # NaN, negative: no surface
            r = np.multiply(d, self._ray_scale[rows], out=self._range[rows])
            if lights:
                direct = _lamp_direct(self._lamps(cv2.min(d, _FAR_M), rows, lamp_maps), r, params.beta_D)
            else:
                direct = cv2.merge([cv2.exp(r * np.float32(-b)) for b in params.beta_D])
            I = self._image[rows]  # in place: backscatter (times the sun's veil gain), plus J direct
            _backscatter(r, params, None if veil_gain is None else _upsample_rows(veil_gain, rows), dst=I)
            cv2.accumulateProduct(cv2.LUT(clean_rgb[rows], decode), direct, I)
            half = self._half[rows.start // 2 : rows.stop // 2]
            cv2.resize(I, (half.shape[1], half.shape[0]), dst=half, interpolation=cv2.INTER_AREA)

    def _lamp_maps(self, lights: Sequence[SpotLight]) -> list[tuple[SpotLight, F32, F32]]:
        """Per lamp, the maps P.position / z and P.direction / z over the image (P = z (x, y, 1)).

        Kept for the last lamp poses: lamps fixed on the vehicle reuse them every frame.
        """
        key = b"".join(light.position.tobytes() + light.direction.tobytes() for light in lights)
        if key != self._lamp_cache[0]:
            x, y = self._x[None, :], self._y[:, None]
            maps = [
                ((lx * x + ly * y + lz).astype(np.float32), (ux * x + uy * y + uz).astype(np.float32))
                for (lx, ly, lz), (ux, uy, uz) in ((light.position, light.direction) for light in lights)
            ]
            self._lamp_cache = (key, maps)
        return [(light, pl, pu) for light, (pl, pu) in zip(lights, self._lamp_cache[1])]

    def _lamps(self, z: F32, rows: slice, lamp_maps: list[tuple[SpotLight, F32, F32]]) -> Iterator[tuple[F32, F32]]:
        """Each lamp's (irradiance, distance) at the points of a strip, from depth and the lamp maps."""
        pp = z * z * self._ray_scale2[rows]
        for light, pl, pu in lamp_maps:
            yield light._from_products(pp, z * pl[rows], z * pu[rows])

    def _check(self, clean_rgb: NDArray[np.uint8], depth: NDArray[np.floating]) -> None:
        """Shapes and dtype of the inputs against this camera."""
        if clean_rgb.dtype != np.uint8 or clean_rgb.shape != (self.height, self.width, 3):
            expected = (self.height, self.width, 3)
            raise ValueError(f"clean_rgb must be uint8 of shape {expected}, got {clean_rgb.dtype} {clean_rgb.shape}")
        if depth.shape != (self.height, self.width):
            raise ValueError(f"depth must have shape {(self.height, self.width)}, got {depth.shape}")


@functools.lru_cache(maxsize=8)
def _imaging(k_bytes: bytes, width: int, height: int, thread: int) -> WaterImaging:
    """Cached WaterImaging per camera and thread, so apply_water pays for the constant maps once."""
    return WaterImaging(np.frombuffer(k_bytes, dtype=float).reshape(3, 3), width, height)


def apply_water(
    clean_rgb: NDArray[np.uint8],
    depth: NDArray[np.floating],
    K: ArrayLike,
    params: WaterParams,
    lights: Sequence[SpotLight],
    rng: np.random.Generator,
    snow: tuple[ArrayLike, ArrayLike] | None = None,
    light_gain: float = 1.0,
    sun: SunRays | None = None,
    noise: bool = True,
) -> NDArray[np.uint8]:
    """`WaterImaging(K, W, H).apply(...)` with the per-camera maps cached (default sensor, cos^4)."""
    h, w = depth.shape
    imaging = _imaging(np.ascontiguousarray(K, dtype=float).tobytes(), w, h, threading.get_ident())
    return imaging.apply(clean_rgb, depth, params, lights, rng, snow, light_gain, sun, noise)
