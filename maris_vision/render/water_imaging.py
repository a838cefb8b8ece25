"""Underwater image formation, fused: the water post-process on a clean pinhole render and its depth.

`WaterImaging` holds one camera's constant maps and runs the whole pipeline in linear RGB on the
range along each pixel's ray. The steps, in pipeline order: the vehicle lamps' light is attenuated
on its path from lamp to surface (`lights.lamp_path_transmission`); the revised model of Akkaynak
& Treibitz (CVPR 2018) attenuates the direct signal and adds backscatter, with sun shafts
(`lights.SunRays`) brightening the veiling light near the surface; small-angle forward scatter
blurs more with range; marine snow is drawn lit by the lamps (`marine_snow`); then cos^4
vignetting. The result stays linear float32 for the lens stage: `StereoRenderer` blurs and
distorts it, adds sensor noise on the sensor's pixels (`sensor_noise`) and quantises to 8-bit
sRGB (`colour`) last, once.
Each step on its own, on whole images, is in tests/render/reference_optics.py, which the tests
compare this fused path against.

Speed: the per-pixel steps run on strips of rows whose intermediates stay in the CPU cache, with
cv2 arithmetic (SIMD, no broadcasting) and lookup tables for the transfer curves.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from maris_vision.colour import SRGB_DECODE_U8
from maris_vision.geometry import ray_range_from_depth
from maris_vision.render.lights import SpotLight, SunRays, lamp_path_transmission
from maris_vision.render.marine_snow import composite_snow, snow_layer, snow_over
from maris_vision.render.water import WaterParams

F32 = NDArray[np.float32]

# Pointwise steps run on strips of this many rows: a strip's intermediates stay in the CPU cache
# (docs/decisions.md: Water imaging runs on strips of rows).
STRIP_ROWS = 48

# Forward-scatter PSF: angular sigma at 1 m range; multiple small-angle scattering widens it as
# sqrt(range). Blur levels are sigma0 * (1, 2, 4), i.e. ranges of 1, 4 and 16 m.
FORWARD_PSF_RAD = 0.003
# Background depth is clamped to this (m) for the lamp geometry, which then stays finite.
_FAR_M = 1e4
# Sun shafts are tens of pixels wide: their pattern is evaluated on a grid this much coarser, then upsampled.
_SUN_DOWNSAMPLE = 8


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


def vignetting_map(K: ArrayLike, width: int, height: int, power: float = 4.0) -> F32:
    """Relative illumination cos(theta)^power of each pixel (the cos^4 law by default): WaterImaging's vignette."""
    scale = ray_range_from_depth(np.ones((height, width), dtype=np.float32), K)  # 1 / cos(theta)
    return np.power(scale, np.float32(-power)).astype(np.float32)


class WaterImaging:
    """Water image formation for one camera: constant maps (ray-range scale, vignetting) computed once.

    It also keeps its full-size work images between calls, as fresh ones cost page faults
    (docs/decisions.md: WaterImaging keeps its work images between calls); so one instance must
    not run `apply` in two threads at once. Width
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
        vignetting_power: float = 4.0,
    ):
        if width % 2 or height % 2:
            raise ValueError(f"WaterImaging needs an even image size, got {width}x{height}")
        self.K = np.asarray(K, dtype=float).reshape(3, 3)
        self.width, self.height = width, height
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
        snow: tuple[ArrayLike, ArrayLike] | None = None,
        light_gain: float = 1.0,
        sun: SunRays | None = None,
    ) -> F32:
        """The water-degraded linear RGB image (float32) of a clean 8-bit sRGB render and its planar
        depth (inf: no surface). Values above 1 (overexposed) are kept: they clip only at the final
        8-bit encoding, after the lens has spread them.

        `lights` are the lamps lit in the render, in this camera's frame; `light_gain` scales the
        clean image (lamp flicker); `snow` is (points, sizes) in this camera's frame (a MarineSnow or
        a plain pair); `sun` adds shafts.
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
            layer = snow_layer(self._depth, self.K, snow[0], snow[1], lights, params)
            over = None if layer is None else snow_over(layer)  # at half resolution: the layer is smooth
        out = np.empty((self.height, self.width, 3), dtype=np.float32)
        for rows in _strips(self.height):
            x = _scatter_blend(I[rows], _upsample_rows(mix, rows), r[rows], params.forward_scatter)
            if over is not None:
                x = composite_snow(x, *(_upsample_rows(term, rows) for term in over))
            cv2.multiply(x, self._vignette[rows], dst=out[rows])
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
        decode = SRGB_DECODE_U8 * np.float32(light_gain)
        for rows in _strips(self.height):
            d = np.asarray(depth[rows], dtype=np.float32)
            d = self._depth[rows] = np.where(d >= 0, d, np.float32(np.inf))  # NaN, negative: no surface
            r = np.multiply(d, self._ray_scale[rows], out=self._range[rows])
            if lights:
                direct = lamp_path_transmission(self._lamps(cv2.min(d, _FAR_M), rows, lamp_maps), r, params.beta_D)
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
            yield light.irradiance_from_products(pp, z * pl[rows], z * pu[rows])

    def _check(self, clean_rgb: NDArray[np.uint8], depth: NDArray[np.floating]) -> None:
        """Shapes and dtype of the inputs against this camera."""
        if clean_rgb.dtype != np.uint8 or clean_rgb.shape != (self.height, self.width, 3):
            expected = (self.height, self.width, 3)
            raise ValueError(f"clean_rgb must be uint8 of shape {expected}, got {clean_rgb.dtype} {clean_rgb.shape}")
        if depth.shape != (self.height, self.width):
            raise ValueError(f"depth must have shape {(self.height, self.width)}, got {depth.shape}")

