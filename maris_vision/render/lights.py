"""The light sources of the water model: the vehicle's spotlights and the sun's shafts.

`SpotLight` is a vehicle lamp as MuJoCo lights it, in a camera's optical frame; its light reaches
a surface through the water on the lamp's own path, which `lamp_path_transmission` attenuates.
`dynamic_light_state` makes lamps flicker and drift; `SunRays` brightens the veiling light near
the surface with drifting shafts.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from maris_vision.render.water import WaterParams

F32 = NDArray[np.float32]

# Lamp-to-point distances below this (m) are clamped: the lamp is not a point at that scale.
_MIN_LAMP_DISTANCE = 0.02
# Weight of a pseudo-lamp on the camera path alone: unlit points fall back to it smoothly.
_UNLIT_EPS = 1e-9

# Sun shafts: azimuthal harmonics around the sunlight direction (integers, so no seam at +-pi).
_SUN_HARMONICS = 4
_SUN_GAIN = 2.0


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
        irr, dist = self.irradiance_from_products(
            x * x + y * y + z * z, x * lx + y * ly + z * lz, x * ux + y * uy + z * uz
        )
        return irr.reshape(p.shape[:-1]), dist.reshape(p.shape[:-1])

    def irradiance_from_products(self, pp: F32, pl: F32, pu: F32) -> tuple[F32, F32]:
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


def lamp_path_transmission(lamps: Iterable[tuple[F32, F32]], r: F32, beta_D: NDArray[np.float64]) -> F32:
    """(..., 3) transmission exp(-beta_D (r + d)) over camera path r and the lamps' path d.

    `lamps` yields each lamp's (irradiance, distance) at the points; d is the lamp-to-point
    distance averaged over lamps by irradiance, 0 where no lamp reaches (r = 0 gives the lamp path
    alone). Averaging the path instead of the transmissions is exact where one lamp dominates and
    cheaper; with two lamps lighting a point equally over paths that differ by delta, it is low by
    a factor cosh(beta delta / 2): 1% for beta delta = 0.28 (docs/decisions.md: Lamp-path
    transmission averages the path, not the transmissions).
    """
    weighted = np.zeros_like(r)
    total = np.full_like(r, np.float32(_UNLIT_EPS))
    for irr, dist in lamps:
        cv2.accumulate(irr, total)
        cv2.accumulateProduct(irr, dist, weighted)
    path = cv2.divide(weighted, total)
    path += r
    return cv2.merge([cv2.exp(path * np.float32(-b)) for b in beta_D])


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

