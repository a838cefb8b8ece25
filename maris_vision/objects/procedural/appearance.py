"""Finishes of procedural objects: colour (rgba) and MuJoCo material, new and fouled.

Each finish is a base colour with a seeded spread, so two rusty beams are not the same rust.
The dull ones (rust, faded paint, algae, rubber, concrete) are what a site's debris looks like
after months under water; the bright ones are fresh plastic and paint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maris_vision.objects.meshing import rounded


@dataclass(frozen=True)
class Finish:
    """A surface: base rgb, relative spread per channel, and MuJoCo specular and shininess."""

    rgb: tuple[float, float, float]
    spread: float
    specular: float
    shininess: float


FINISHES = {
    "safety_orange": Finish((1.0, 0.42, 0.04), 0.08, 0.35, 0.4),
    "safety_yellow": Finish((0.95, 0.78, 0.08), 0.08, 0.35, 0.4),
    "white_pvc": Finish((0.88, 0.88, 0.85), 0.05, 0.3, 0.4),
    "grey_pvc": Finish((0.52, 0.54, 0.56), 0.08, 0.3, 0.4),
    "galvanised": Finish((0.62, 0.64, 0.66), 0.06, 0.7, 0.6),
    "rust": Finish((0.45, 0.20, 0.09), 0.18, 0.08, 0.1),
    "faded_red": Finish((0.62, 0.25, 0.22), 0.15, 0.15, 0.2),
    "faded_blue": Finish((0.30, 0.42, 0.55), 0.15, 0.15, 0.2),
    "algae_brown": Finish((0.34, 0.30, 0.16), 0.20, 0.05, 0.05),
    "black_rubber": Finish((0.07, 0.07, 0.08), 0.25, 0.15, 0.2),
    "concrete": Finish((0.55, 0.55, 0.52), 0.10, 0.05, 0.05),
    "terracotta": Finish((0.72, 0.36, 0.22), 0.10, 0.05, 0.1),
    "green_glass": Finish((0.18, 0.42, 0.22), 0.15, 0.9, 0.9),
    "basalt": Finish((0.20, 0.20, 0.21), 0.20, 0.05, 0.05),
    "sandstone": Finish((0.66, 0.56, 0.40), 0.12, 0.03, 0.05),
}


def draw_finish(rng: np.random.Generator, names: tuple[str, ...]) -> tuple[str, list[float], dict[str, float]]:
    """One of `names` with its colour spread drawn: (finish name, rgba, material)."""
    name = names[int(rng.integers(len(names)))]
    finish = FINISHES[name]
    rgb = np.clip(np.asarray(finish.rgb) * (1.0 + finish.spread * rng.uniform(-1.0, 1.0, 3)), 0.02, 1.0)
    return name, rounded(np.r_[rgb, 1.0], 3), {"specular": finish.specular, "shininess": finish.shininess}
