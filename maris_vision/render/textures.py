"""The world textures: grey-level, tiling PNGs in `render/worlds/textures/`, fixed and committed.

Run `python -m maris_vision.render.textures` to regenerate them (byte-identical on every run).
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import map_coordinates

from maris_vision.errors import MarisError
from maris_vision.paths import WORLDS_DIR

log = logging.getLogger(__name__)

TEXTURES_DIR = WORLDS_DIR / "textures"
TEXTURE_SEED = 1516  # fixed: the PNGs are committed; per-seed variety comes from terrain and clutter


def _tileable_noise(rng: np.random.Generator, size: int, cells: int) -> NDArray[np.float64]:
    """Seamlessly tiling smooth noise of about unit amplitude on a size x size image."""
    coarse = rng.uniform(-1.0, 1.0, (cells, cells))
    u = np.arange(size) * cells / size
    rows, cols = np.meshgrid(u, u, indexing="ij")
    return map_coordinates(coarse, [rows, cols], order=3, mode="grid-wrap")


def _octaves(rng: np.random.Generator, size: int, cells: Sequence[int], gain: float) -> NDArray[np.float64]:
    """Sum of tileable noise octaves, amplitude falling by `gain` per octave."""
    return sum(gain**i * _tileable_noise(rng, size, c) for i, c in enumerate(cells))


def _to_gray(img: NDArray[np.float64], lo: float, hi: float) -> NDArray[np.uint8]:
    """Scale an image's 1st..99th percentile range to grey levels lo..hi (0..1)."""
    a, b = np.percentile(img, [1, 99])
    return (255 * (lo + (hi - lo) * np.clip((img - a) / (b - a), 0, 1))).astype(np.uint8)


def texture_images(seed: int = TEXTURE_SEED) -> dict[str, NDArray[np.uint8]]:
    """Grey-level, tiling textures (the material colour tints them): sand, silt, rock.

    Stereo needs texture at the scale of a few pixels, which MuJoCo's builtin textures lack:
    these mix octaves from decimetres down to millimetres.
    """
    rng = np.random.default_rng(seed)
    n = 256
    u = np.arange(n) / n
    # Sand (1 m tile): wave ripples of 1/8 m, wobbling, over blotches and grain.
    wobble = _tileable_noise(rng, n, 4)
    ripples = np.sin(2 * np.pi * (8 * u[None, :] + 0.35 * wobble))
    sand = 0.9 * ripples + _octaves(rng, n, (4, 16, 64, 256), 0.6) + 0.5 * rng.normal(size=(n, n))
    # Silt on concrete slabs (2 m tile): mud blotches, fine noise, slab joints at the edges.
    silt = _octaves(rng, n, (3, 8, 32, 128), 0.55) + 0.3 * rng.normal(size=(n, n))
    joint = np.zeros((n, n), dtype=bool)
    joint[:2, :] = joint[:, :2] = True
    silt[joint] = silt.min() - 0.5 * silt.std()
    rock = _octaves(rng, n, (6, 24, 96), 0.7) + 0.4 * rng.normal(size=(n, n))
    return {
        "sand": _to_gray(sand, 0.62, 1.0),
        "silt": _to_gray(silt, 0.45, 1.0),
        "rock": _to_gray(rock, 0.5, 1.0),
    }


def write_textures(out_dir: Path = TEXTURES_DIR) -> list[Path]:
    """Write the world textures as PNGs under out_dir (byte-identical on every run)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, img in texture_images().items():
        path = out_dir / f"{name}.png"
        if not cv2.imwrite(str(path), img):
            raise MarisError("cannot write texture", path)
        paths.append(path)
    return paths


def main() -> None:
    """Command-line entry: regenerate render/worlds/textures/."""
    parser = argparse.ArgumentParser(description="Regenerate the world textures.")
    parser.add_argument("--out", type=Path, default=TEXTURES_DIR, help="output folder")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    for path in write_textures(args.out):
        log.info("wrote %s", path)


if __name__ == "__main__":
    main()
