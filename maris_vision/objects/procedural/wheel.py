"""Wheels: a torus rim, a hub and n evenly spaced spokes (3 to 8), flat about z = 0.

Its symmetry group is the dihedral one of the spokes: the n-1 turns by 360/n degrees about the
axis and the n half turns about the spokes and between them (which swap the two faces).
"""

from __future__ import annotations

import numpy as np
import trimesh

from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.meshing import Primitive, Shape, capsule_between, resting_rotation, revolve, rotation_T
from maris_vision.objects.procedural.family import Family, shape_info

FINISHES = ("rust", "faded_red", "black_rubber", "galvanised", "safety_yellow", "algae_brown")
RIM_CAPSULES = 24


def build(rng: np.random.Generator) -> Shape:
    """A drawn wheel 8-56 cm across."""
    spokes = int(rng.integers(3, 9))
    R_rim = rng.uniform(0.04, 0.26)
    r_rim = R_rim * rng.uniform(0.06, 0.14)
    r_hub, h_hub = R_rim * rng.uniform(0.15, 0.3), R_rim * rng.uniform(0.1, 0.3)
    r_spoke = min(r_rim, r_hub) * rng.uniform(0.45, 0.8)
    parts = [trimesh.creation.torus(R_rim, r_rim, major_sections=64, minor_sections=16)]
    chamfer = 0.1 * min(r_hub, h_hub)
    hub = np.array(
        [[0, -h_hub], [r_hub - chamfer, -h_hub], [r_hub, -h_hub + chamfer], [r_hub, h_hub - chamfer], [r_hub - chamfer, h_hub], [0, h_hub]]
    )
    parts.append(revolve(hub, 32))
    # Spokes run from inside the hub to where their edge meets the rim's inner surface.
    r_end = R_rim - np.sqrt(r_rim**2 - r_spoke**2)
    r_start = r_hub - chamfer
    for k in range(spokes):
        parts.append(
            trimesh.creation.cylinder(
                r_spoke,
                r_end - r_start,
                sections=16,
                transform=rotation_T([0, 0, 1], 360.0 * k / spokes)
                @ rotation_T([0, 1, 0], 90)
                @ make_T(np.eye(3), [0, 0, (r_end + r_start) / 2]),
            )
        )
    mesh = trimesh.util.concatenate(parts)
    rim = [R_rim * np.array([np.cos(a), np.sin(a), 0.0]) for a in np.linspace(0, 2 * np.pi, RIM_CAPSULES + 1)]
    collision = [capsule_between(a, b, r_rim) for a, b in zip(rim[:-1], rim[1:], strict=True)]
    collision.append(Primitive("cylinder", [r_hub, h_hub], np.zeros(3)))
    for k in range(spokes):
        d = rotation_about_axis([0, 0, 1], 2 * np.pi * k / spokes)[:, 0]
        collision.append(capsule_between(d * r_hub, d * (R_rim - r_rim), r_spoke))
    turns = [rotation_T([0, 0, 1], 360.0 * k / spokes) for k in range(1, spokes)]
    flips = [rotation_T([0, 0, 1], 360.0 * k / spokes) @ rotation_T([1, 0, 0], 180) for k in range(spokes)]  # axes every 180/n deg
    info = shape_info(rng, f"{spokes}_spokes", FINISHES, 7200.0, precision=True)  # cast iron
    shape = Shape("wheel", mesh, collision, info, [], turns + flips)
    shape.R_rest = resting_rotation(mesh)
    return shape


FAMILY = Family("wheel", "hand wheels with a torus rim, a hub and 3 to 8 spokes", build)
