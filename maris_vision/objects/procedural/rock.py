"""Rocks: convex cobbles (the hull of a noisy ellipsoid) and non-convex lumps (merged boulders).

A lumpy rock is a union of two to four spheres that all contain its centre, roughened by smooth
noise and flattened: every ray from the centre leaves it once, so radially displacing an
icosphere gives a watertight mesh, and the union's ellipsoids are its collision set. A convex
rock collides through its own mesh (MuJoCo uses the convex hull, which is the rock). Rocks have
no symmetry.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from maris_vision.objects.meshing import MAX_EDGE_M, Primitive, Shape, mesh_diameter, resting_rotation
from maris_vision.objects.procedural.family import Family, shape_info

KINDS = ("cobble", "lumps")
FINISHES = ("basalt", "sandstone", "concrete", "algae_brown")
ROCK_KG_M3 = 2600.0
NOISE_WAVES = 12
NOISE_AMPLITUDE = 0.05  # relative radius change of the roughness


def _noise(directions: NDArray, rng: np.random.Generator) -> NDArray:
    """Smooth random field on the unit sphere, in [-1, 1] (a sum of random plane waves)."""
    waves = rng.normal(0.0, 2.5, (NOISE_WAVES, 3))
    phases = rng.uniform(0, 2 * np.pi, NOISE_WAVES)
    field = np.cos(directions @ waves.T + phases).sum(axis=1)
    return field / np.abs(field).max()


def _cobble(rng: np.random.Generator, flatten: NDArray) -> tuple[trimesh.Trimesh, list[Primitive]]:
    """A convex rock about a unit across."""
    directions = rng.normal(size=(int(rng.integers(30, 80)), 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    points = directions * (1 + 2 * NOISE_AMPLITUDE * _noise(directions, rng))[:, None] * flatten / 2
    return trimesh.convex.convex_hull(points), []


def _lumps(rng: np.random.Generator, flatten: NDArray) -> tuple[trimesh.Trimesh, list[Primitive]]:
    """A non-convex rock about a unit across, and the ellipsoids of its lumps."""
    n = int(rng.integers(2, 5))
    radii = rng.uniform(0.45, 1.0, n)
    # Each centre lies inside its sphere (|c| < radius), so the union is star-shaped about the origin.
    offsets = rng.normal(size=(n, 3))
    centres = offsets / np.linalg.norm(offsets, axis=1, keepdims=True) * (radii * rng.uniform(0.65, 0.95, n))[:, None]
    sphere = trimesh.creation.icosphere(subdivisions=3)
    u = np.asarray(sphere.vertices)
    along = u @ centres.T  # (V, n): where each ray passes its spheres' centres
    reach = along + np.sqrt(along**2 - (centres**2).sum(axis=1) + radii**2)
    r = reach.max(axis=1) * (1 + NOISE_AMPLITUDE * _noise(u, rng))
    mesh = trimesh.Trimesh(u * r[:, None] * flatten, sphere.faces, process=True)
    mesh.fix_normals()
    collision = [
        Primitive("ellipsoid", list(radius * flatten), centre * flatten)
        for radius, centre in zip(radii, centres, strict=True)
    ]
    return mesh, collision


def build(rng: np.random.Generator) -> Shape:
    """A drawn rock, 6-50 cm in diameter."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    size = rng.uniform(0.06, 0.5)
    flatten = np.array([1.0, rng.uniform(0.6, 1.0), rng.uniform(0.35, 0.8)])
    mesh, collision = (_cobble if kind == "cobble" else _lumps)(rng, flatten)
    scale = size / mesh_diameter(mesh.vertices)
    mesh.apply_scale(scale)
    for prim in collision:
        prim.size, prim.pos = [x * scale for x in prim.size], prim.pos * scale
    if kind == "cobble":  # a hull's faces are large: subdivided for lighting, once at scale
        v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=MAX_EDGE_M / 2)
        mesh = trimesh.Trimesh(v, f, process=True)
        mesh.fix_normals()
    info = shape_info(rng, kind, FINISHES, ROCK_KG_M3, precision=size <= 0.15)
    shape = Shape("rock", mesh, collision, info)
    shape.R_rest = resting_rotation(mesh)
    return shape


FAMILY = Family("rock", "convex cobbles and non-convex merged lumps, roughened and flattened", build)
