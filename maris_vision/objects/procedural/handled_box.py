"""Boxes with handles: a case with one carrying handle on top or a grip on each end.

A handle is a solid rod swept along a U (straight legs, rounded corners, a straight grip), its
legs sunk a few millimetres into the box. A top handle along x leaves the box the half turn
about z; two end grips at mid-height leave it all three half turns.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from maris_vision.geometry import make_T
from maris_vision.objects.meshing import MAX_EDGE_M, Primitive, Shape, capsule_between, resting_rotation, rotation_T, sweep
from maris_vision.objects.procedural.family import Family, shape_info

KINDS = ("top_handle", "end_grips")
FINISHES = ("safety_yellow", "safety_orange", "faded_blue", "grey_pvc", "black_rubber", "algae_brown", "rust")
SINK_M = 0.004  # how deep a handle's legs reach into the box
CORNER_STEPS = 6


def _u_path(span: float, rise: float, corner: float) -> NDArray[np.float64]:
    """A U in the xz-plane: legs at x = ±span/2 rising from z = 0 to `rise`, joined by a grip."""
    a, corner = span / 2, min(corner, span / 2 - 1e-3, rise - 1e-3)
    arc = np.linspace(0.0, np.pi / 2, CORNER_STEPS + 1)
    left_leg = np.column_stack([np.full(3, -a), np.linspace(0.0, rise - corner, 3)])
    left_corner = np.column_stack([-a + corner * (1 - np.cos(arc)), rise - corner + corner * np.sin(arc)])[1:]
    grip = np.column_stack([np.linspace(-a + corner, a - corner, 5), np.full(5, rise)])[1:-1]
    half = np.concatenate([left_leg, left_corner])
    right = half[::-1] * [-1.0, 1.0]
    xz = np.concatenate([half, grip, right])
    return np.column_stack([xz[:, 0], np.zeros(len(xz)), xz[:, 1]])


def build(rng: np.random.Generator) -> Shape:
    """A drawn box, 10-40 cm long, with its handles."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    half = np.array([rng.uniform(0.05, 0.2), rng.uniform(0.035, 0.13), rng.uniform(0.03, 0.11)])
    half[1] = min(half[1], half[0])
    box = trimesh.creation.box(extents=2 * half)
    v, f = trimesh.remesh.subdivide_to_size(box.vertices, box.faces, max_edge=MAX_EDGE_M * 0.7)
    parts = [trimesh.Trimesh(v, f, process=True)]
    collision = [Primitive("box", list(half), np.zeros(3))]
    r_bar = rng.uniform(0.005, 0.011)
    rise = rng.uniform(0.025, 0.06)
    if kind == "top_handle":
        span = 2 * half[0] * rng.uniform(0.4, 0.7)
        placements = [make_T(np.eye(3), [0.0, 0.0, half[2] - SINK_M])]
        discrete = [rotation_T([0, 0, 1], 180)]
    else:
        span = 2 * half[1] * rng.uniform(0.45, 0.75)
        # The U stands on the box's +x end (legs along x, grip along y), and turned by a half turn on -x.
        on_end = make_T(np.column_stack([[0.0, 1, 0], [0.0, 0, 1], [1.0, 0, 0]]), [half[0] - SINK_M, 0.0, 0.0])
        placements = [rotation_T([0, 0, 1], 180 * k) @ on_end for k in (0, 1)]
        discrete = [rotation_T(axis, 180) for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]
    path = _u_path(span, rise + SINK_M, corner=rng.uniform(0.3, 0.6) * rise)
    for T in placements:
        handle = sweep(path, [0, 1, 0], r_bar, sections=16)
        handle.apply_transform(T)
        parts.append(handle)
        knots = path[[0, 3 + CORNER_STEPS // 2, len(path) - 4 - CORNER_STEPS // 2, len(path) - 1]] @ T[:3, :3].T + T[:3, 3]
        collision += [capsule_between(a, b, r_bar) for a, b in zip(knots[:-1], knots[1:], strict=True)]
    info = shape_info(rng, kind, FINISHES, 1300.0, precision=False)  # a filled plastic case: it sinks
    shape = Shape("handled_box", trimesh.util.concatenate(parts), collision, info, [], discrete)
    shape.R_rest = resting_rotation(shape.mesh)
    return shape


FAMILY = Family("handled_box", "cases with a carrying handle on top or a grip on each end", build)
