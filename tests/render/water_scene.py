"""A small camera, the vehicle's two lamps and a textured scene for the water image-formation tests."""

import numpy as np

from maris_vision.geometry import intrinsics_from_fovy
from maris_vision.render.lights import SpotLight
from maris_vision.render.water import WaterParams, load_water_class

W, H = 96, 72
K = intrinsics_from_fovy(46.8, W, H)
# The vehicle's two lamps as uvms.xml has them: 38 deg cones, MuJoCo attenuation (0.15, 0, 0.85).
LAMPS = [
    SpotLight([side * 0.3, 0.1, 0.0], [-side * 0.2, 0.3, 1.0], 38.0, 6.0, intensity=1.6, attenuation=(0.15, 0, 0.85))
    for side in (1, -1)
]


def water_params(name: str = "coastal", seed: int = 0, **overrides) -> WaterParams:
    """A seeded sample of a water class, with some of its values replaced."""
    sample = load_water_class(name).sample(np.random.default_rng(seed))
    keys = ("beta_D", "beta_B", "B_inf", "forward_scatter", "marine_snow_density")
    fields = {key: getattr(sample, key) for key in keys}
    return WaterParams(name=name, **(fields | overrides))


def scene() -> tuple[np.ndarray, np.ndarray]:
    """A textured slanted floor (1 to 3 m) with open water in the top rows."""
    yy, xx = np.mgrid[0:H, 0:W]
    clean = np.dstack([(xx % 16 < 8) * 180 + 40, (yy % 12 < 6) * 160 + 50, ((xx + yy) % 20 < 10) * 150 + 60])
    depth = (1.0 + 2.0 * yy / H).astype(np.float32)
    depth[:8] = np.inf
    return clean.astype(np.uint8), depth
