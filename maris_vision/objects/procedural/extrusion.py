"""Extrusions: I-beams, angle irons and channels, cut to length, with the length along z.

The cross-section is a union of rectangles, so the collision set (one box per rectangle) is the
shape itself. Symmetries follow from the section: an I-section has three half turns, an
equal-legged angle the half turn about its leg bisector, a channel the half turn about the axis
through its web's middle.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from maris_vision.objects.meshing import Primitive, Shape, extrude, resting_rotation, rotation_T
from maris_vision.objects.procedural.family import Family, shape_info

KINDS = ("i_beam", "angle", "channel")
FINISHES = ("rust", "galvanised", "faded_red", "faded_blue", "algae_brown", "safety_yellow")
STEEL_KG_M3 = 7850.0


def _i_section(w: float, h: float, t_web: float, t_flange: float) -> tuple[NDArray, list[tuple]]:
    """Counter-clockwise outline and rectangles (x0, y0, x1, y1) of an I-section centred on the origin."""
    a, b, c, d = w / 2, h / 2, t_web / 2, h / 2 - t_flange
    outline = [(-a, -b), (a, -b), (a, -d), (c, -d), (c, d), (a, d), (a, b), (-a, b), (-a, d), (-c, d), (-c, -d), (-a, -d)]
    return np.array(outline), [(-a, -b, a, -d), (-c, -d, c, d), (-a, d, a, b)]


def _angle_section(leg: float, t: float) -> tuple[NDArray, list[tuple]]:
    """An equal-legged angle in the first quadrant, corner at the origin."""
    outline = [(0, 0), (leg, 0), (leg, t), (t, t), (t, leg), (0, leg)]
    return np.array(outline, dtype=float), [(0, 0, leg, t), (0, t, t, leg)]


def _channel_section(w: float, h: float, t_web: float, t_flange: float) -> tuple[NDArray, list[tuple]]:
    """A channel (C-section): web along y at x in [0, t_web], flanges reaching +x."""
    b, d = h / 2, h / 2 - t_flange
    outline = [(0, -b), (w, -b), (w, -d), (t_web, -d), (t_web, d), (w, d), (w, b), (0, b)]
    return np.array(outline), [(0, -b, w, -d), (0, -d, t_web, d), (0, d, w, b)]


def build(rng: np.random.Generator) -> Shape:
    """A drawn extrusion, 8-45 cm long."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    length = rng.uniform(0.08, 0.45)
    if kind == "i_beam":
        h = rng.uniform(0.05, 0.16)
        outline, rects = _i_section(h * rng.uniform(0.5, 1.0), h, rng.uniform(0.004, 0.009), rng.uniform(0.006, 0.014))
        discrete = [rotation_T(axis, 180) for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]
    elif kind == "angle":
        leg = rng.uniform(0.03, 0.1)
        outline, rects = _angle_section(leg, rng.uniform(0.003, 0.01))
        discrete = [rotation_T([1, 1, 0], 180)]  # swaps the legs and the ends
    else:
        h = rng.uniform(0.05, 0.15)
        outline, rects = _channel_section(h * rng.uniform(0.35, 0.6), h, rng.uniform(0.004, 0.009), rng.uniform(0.005, 0.012))
        discrete = [rotation_T([1, 0, 0], 180)]
    mesh = extrude(outline, -length / 2, length / 2)
    collision = [
        Primitive("box", [(x1 - x0) / 2, (y1 - y0) / 2, length / 2], np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0]))
        for x0, y0, x1, y1 in rects
    ]
    # Each half turn's axis passes through the section's centroid, so it holds about the centre of mass.
    info = shape_info(rng, kind, FINISHES, STEEL_KG_M3, precision=True)
    shape = Shape("extrusion", mesh, collision, info, [], discrete)
    shape.R_rest = resting_rotation(mesh)
    return shape


FAMILY = Family("extrusion", "I-beams, equal-legged angle irons and channels, cut to length", build)
