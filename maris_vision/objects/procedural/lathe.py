"""Lathe-turned bodies: bollards, bottles, amphorae and floats, solid, with their axis along z.

A body is a smooth radius profile r(z) (monotone cubic through drawn control points) revolved
about z. It is symmetric about its axis (continuous symmetry); a float's profile is also
symmetric about its equator, which adds the half turn that swaps its ends.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import PchipInterpolator

from maris_vision.objects.meshing import Primitive, Shape, resting_rotation, revolve, rotation_T
from maris_vision.objects.procedural.family import Family, shape_info

SECTIONS = 48
PROFILE_POINTS = 40
COLLISION_SLICES = 8
KINDS = ("bollard", "bottle", "amphora", "float")


def _bollard(rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """A mooring bollard: base plate, waisted post and a wider cap."""
    h, r = rng.uniform(0.18, 0.45), rng.uniform(0.04, 0.11)
    waist, cap = rng.uniform(0.75, 0.9), rng.uniform(1.1, 1.35)
    z = np.array([0.0, 0.04, 0.1, 0.5, 0.8, 0.9, 1.0]) * h
    radius = np.array([1.3, 1.25, 1.0, waist, 1.0, cap, cap * 0.9]) * r
    return z, radius


def _bottle(rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """A bottle: cylindrical body, shoulder, neck and lip."""
    h, r = rng.uniform(0.16, 0.34), rng.uniform(0.028, 0.05)
    neck = rng.uniform(0.3, 0.45)
    z = np.array([0.0, 0.02, 0.55, 0.72, 0.8, 0.95, 1.0]) * h
    radius = np.array([0.92, 1.0, 1.0, 0.7, neck, neck, neck * 1.15]) * r
    return z, radius


def _amphora(rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """An amphora without handles: toe, belly, narrow neck and a flared lip (closed)."""
    h, r = rng.uniform(0.28, 0.52), rng.uniform(0.07, 0.13)
    belly = rng.uniform(0.3, 0.5)
    z = np.array([0.0, 0.06, belly - 0.12, belly, belly + 0.15, 0.78, 0.9, 0.97, 1.0]) * h
    radius = np.array([0.2, 0.35, 0.9, 1.0, 0.9, 0.4, 0.36, 0.42, 0.45]) * r
    return z, radius


def _float(rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """A net float: a sphere or a spindle with rounded ends, symmetric about its equator."""
    r = rng.uniform(0.04, 0.15)
    h = min(r * rng.uniform(1.0, 2.2), 0.28)  # half length, the whole within the families' 60 cm
    t = np.linspace(-1.0, 1.0, 11)
    z = h * t
    radius = r * np.sqrt(np.clip(1.0 - np.abs(t) ** rng.uniform(2.0, 4.0), 0.0, 1.0))
    return z, radius


def build(rng: np.random.Generator) -> Shape:
    """A drawn lathe-turned body."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    z_knots, r_knots = {"bollard": _bollard, "bottle": _bottle, "amphora": _amphora, "float": _float}[kind](rng)
    radius = PchipInterpolator(z_knots, r_knots)
    z = np.linspace(z_knots[0], z_knots[-1], PROFILE_POINTS)
    r = np.clip(radius(z), 0.0, None)
    r[0] = r[-1] = 0.0  # the profile starts and ends on the axis: a closed solid
    mesh = revolve(np.column_stack([r, z]), SECTIONS)
    edges = np.linspace(z_knots[0], z_knots[-1], COLLISION_SLICES + 1)
    collision = [
        Primitive("cylinder", [float(radius(np.linspace(a, b, 5)).mean()), (b - a) / 2], np.array([0.0, 0.0, (a + b) / 2]))
        for a, b in zip(edges[:-1], edges[1:], strict=True)
    ]
    density, finishes = {
        "bollard": (7200.0, ("rust", "black_rubber", "faded_red", "safety_yellow", "concrete")),  # cast iron
        "bottle": (2500.0, ("green_glass", "algae_brown", "white_pvc")),  # glass
        "amphora": (1900.0, ("terracotta", "algae_brown", "sandstone")),  # fired clay
        "float": (1050.0, ("safety_orange", "safety_yellow", "faded_red", "black_rubber", "algae_brown")),  # waterlogged foam
    }[kind]
    info = shape_info(rng, kind, finishes, density, precision=2 * float(r.max()) <= 0.15)
    discrete = [rotation_T([1, 0, 0], 180)] if kind == "float" else []
    shape = Shape("lathe", mesh, collision, info, [{"axis": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0]}], discrete)
    shape.R_rest = resting_rotation(mesh)
    return shape


FAMILY = Family("lathe", "bollards, bottles, amphorae and net floats turned about one axis", build)
