"""Meshes with known symmetry groups, built with trimesh, for the symmetry and mesh-file tests."""

import numpy as np
import trimesh


def cylinder(sections: int = 64) -> trimesh.Trimesh:
    """A 0.1 m x 0.3 m cylinder along z, centred: continuous about z, flipped end for end."""
    return trimesh.creation.cylinder(radius=0.05, height=0.3, sections=sections)


def stepped_cylinder(step_m: float) -> trimesh.Trimesh:
    """A cylinder along z whose upper half is `step_m` wider: continuous about z, end for end only if the step is small."""
    profile = [[0, -0.15], [0.05, -0.15], [0.05, 0.0], [0.05 + step_m, 0.0], [0.05 + step_m, 0.15], [0, 0.15]]
    return trimesh.creation.revolve(np.array(profile), sections=64)


def box(extents=(0.2, 0.12, 0.07), offset=(0.1, -0.03, 0.02)) -> trimesh.Trimesh:
    """A box, its centre away from the file origin: three half turns about the centre."""
    mesh = trimesh.creation.box(extents=extents)
    mesh.apply_translation(offset)
    return mesh


def wheel(spokes: int = 5) -> trimesh.Trimesh:
    """A 0.3 m wheel in the xy plane: torus rim, hub, `spokes` round spokes along +x turned by 2 pi k / spokes."""
    parts = [trimesh.creation.torus(0.135, 0.015, major_sections=60, minor_sections=16), trimesh.creation.cylinder(0.03, 0.04, sections=30)]
    for k in range(spokes):
        spoke = trimesh.creation.cylinder(0.009, 0.1, sections=16)
        spoke.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
        spoke.apply_translation([0.075, 0, 0])
        spoke.apply_transform(trimesh.transformations.rotation_matrix(2 * np.pi * k / spokes, [0, 0, 1]))
        parts.append(spoke)
    return trimesh.util.concatenate(parts)


def rock(seed: int = 3) -> trimesh.Trimesh:
    """A lumpy rock about 0.2 m across: an icosphere with a dozen seeded bumps and dents, no symmetry at all."""
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    direction = np.asarray(sphere.vertices)
    rng = np.random.default_rng(seed)
    radius = np.full(len(direction), 0.1)
    for centre in rng.normal(size=(12, 3)):
        radius += rng.uniform(-0.025, 0.025) * np.exp(6 * (direction @ (centre / np.linalg.norm(centre)) - 1))
    return trimesh.Trimesh(direction * radius[:, None], sphere.faces)


def near_square_box(difference_m: float) -> trimesh.Trimesh:
    """A 0.2 m bar with a 0.1 m x (0.1 m + difference) section: four-fold about x only if the difference is small."""
    return trimesh.creation.box(extents=(0.2, 0.1, 0.1 + difference_m))

