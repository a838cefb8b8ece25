"""The interface of a procedural object family: a name and a seeded builder of shapes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from maris_vision.objects.meshing import Shape
from maris_vision.objects.procedural.appearance import draw_finish

# Sizes a 1 m arm handles: every shape's BOP diameter lies in this range (metres).
DIAMETER_RANGE_M = (0.05, 0.60)


@dataclass(frozen=True)
class Family:
    """A family of shapes: `build(rng)` draws one, in metres, with its collision set, symmetries and rest.

    The builder draws everything from the generator it is given, so one seed gives one shape.
    The shape's `info` holds rgba, material, density_kg_m3 and graspable (as the library's do) and
    `kind` and `finish` (what was drawn, for reports); the registry names it.
    """

    name: str
    summary: str  # one line for the docs: what the family draws
    build: Callable[[np.random.Generator], Shape]


def shape_info(rng: np.random.Generator, kind: str, finishes: tuple[str, ...], density_kg_m3: float, precision: bool) -> dict:
    """The `info` of a drawn shape: its kind, a finish drawn from `finishes`, density and graspability."""
    finish, rgba, material = draw_finish(rng, finishes)
    return {
        "kind": kind,
        "finish": finish,
        "rgba": rgba,
        "material": material,
        "density_kg_m3": density_kg_m3,
        "graspable": {"power": True, "precision": precision},
    }
