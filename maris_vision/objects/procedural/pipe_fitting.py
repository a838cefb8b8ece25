"""Pipe fittings: flanged spools, elbows and tees, hollow, with walls of a few millimetres.

A flanged spool is one revolved profile (bore, wall and the flanges' faces), symmetric about its
axis and end for end. An elbow is a tube swept along two straight stubs and a bend, symmetric
under the half turn about its bend's bisector. A tee is a run along x with a branch along +z
ending on the run's wall, symmetric under the half turn about the branch.
"""

from __future__ import annotations

import numpy as np
import trimesh

from maris_vision.objects.meshing import (
    Primitive,
    Shape,
    box_ring,
    capsule_between,
    resample,
    resting_rotation,
    revolve,
    rotation_T,
    sweep,
    t_branch,
    tube,
)
from maris_vision.objects.procedural.family import Family, shape_info

KINDS = ("flanged", "elbow", "tee")
FINISHES = ("white_pvc", "grey_pvc", "safety_orange", "rust", "galvanised", "algae_brown", "black_rubber")
STEEL_FINISHES = ("rust", "galvanised")
SECTIONS = 48
RING_BOXES = 16
Z_AXIS = {"axis": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0]}


def _flanged(rng: np.random.Generator, r_out: float, wall: float) -> tuple[trimesh.Trimesh, list[Primitive], list, list]:
    """A straight spool with a flange at each end."""
    r_in, half = r_out - wall, rng.uniform(0.08, 0.25)
    r_flange, t_flange = r_out + rng.uniform(0.015, 0.045), rng.uniform(0.008, 0.02)
    # One closed (r, z) loop: bore up, top flange, wall down, bottom flange.
    profile = np.array(
        [
            [r_in, -half],
            [r_flange, -half],
            [r_flange, -half + t_flange],
            [r_out, -half + t_flange],
            [r_out, half - t_flange],
            [r_flange, half - t_flange],
            [r_flange, half],
            [r_in, half],
            [r_in, -half],
        ]
    )
    mesh = revolve(resample(profile), SECTIONS)
    collision = box_ring(r_in, r_out, -half, half, RING_BOXES)
    for z0 in (-half, half - t_flange):
        collision += box_ring(r_out, r_flange, z0, z0 + t_flange, RING_BOXES)
    return mesh, collision, [Z_AXIS], [rotation_T([1, 0, 0], 180)]


def _elbow(rng: np.random.Generator, r_out: float, wall: float) -> tuple[trimesh.Trimesh, list[Primitive], list, list]:
    """A 45 or 90 degree elbow with straight stubs, bending in the xy-plane about the x axis."""
    bend = np.deg2rad(rng.choice([45.0, 90.0]))
    radius, stub = r_out * rng.uniform(1.5, 3.0), rng.uniform(0.0, 0.1)
    angles = np.linspace(-bend / 2, bend / 2, max(8, int(np.ceil(bend / np.deg2rad(7.5)))) + 1)
    arc = radius * np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
    tangent_end = np.array([-np.sin(bend / 2), np.cos(bend / 2), 0.0])
    tangent_start = np.array([-np.sin(bend / 2), -np.cos(bend / 2), 0.0])  # pointing away from the bend
    steps = np.linspace(0.0, stub, max(2, int(np.ceil(stub / 0.02)) + 1))[1:] if stub > 0 else np.zeros(0)
    path = np.concatenate([(arc[0] + steps[:, None] * tangent_start)[::-1], arc, arc[-1] + steps[:, None] * tangent_end])
    mesh = sweep(path, [0, 0, 1], r_out, r_out - wall, SECTIONS)
    knots = path[np.unique(np.r_[np.arange(0, len(path), 3), len(path) - 1])]
    collision = [capsule_between(a, b, r_out) for a, b in zip(knots[:-1], knots[1:], strict=True)]
    return mesh, collision, [], [rotation_T([1, 0, 0], 180)]


def _tee(rng: np.random.Generator, r_out: float, wall: float) -> tuple[trimesh.Trimesh, list[Primitive], list, list]:
    """A run along x and a branch up along +z, both of the same pipe."""
    r_in = r_out - wall
    half_run, top = rng.uniform(2.0, 4.0) * r_out, rng.uniform(1.8, 3.5) * r_out
    to_x = rotation_T([0, 1, 0], 90)
    run = tube(r_in, r_out, -half_run, half_run, SECTIONS)
    run.apply_transform(to_x)
    mesh = trimesh.util.concatenate([run, t_branch(r_out, r_in, top, SECTIONS)])
    collision = box_ring(r_in, r_out, -half_run, half_run, RING_BOXES, to_x)
    collision.append(Primitive("cylinder", [r_out, (top - r_out) / 2], np.array([0.0, 0.0, (top + r_out) / 2])))
    return mesh, collision, [], [rotation_T([0, 0, 1], 180)]


def build(rng: np.random.Generator) -> Shape:
    """A drawn fitting of a pipe 4-12 cm across."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    r_out = rng.uniform(0.02, 0.06)
    wall = rng.uniform(0.1, 0.2) * r_out
    mesh, collision, continuous, discrete = {"flanged": _flanged, "elbow": _elbow, "tee": _tee}[kind](rng, r_out, wall)
    info = shape_info(rng, kind, FINISHES, 1400.0, precision=r_out <= 0.04)  # PVC
    if info["finish"] in STEEL_FINISHES:
        info["density_kg_m3"] = 7850.0
    shape = Shape("pipe_fitting", mesh, collision, info, continuous, discrete)
    shape.R_rest = resting_rotation(mesh)
    return shape



FAMILY = Family("pipe_fitting", "flanged spools, 45 and 90 degree elbows and tees, hollow", build)
