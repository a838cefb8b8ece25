"""Deterministic generator of the object library in `render/objects/` (meshes and object.yaml).

Run `python -m maris_vision.objects.library` to regenerate; the generated files are committed.
Every object is built in metres with its frame at the centre of mass and its symmetry axis along
z. Mass properties, diameter (BOP: largest vertex distance), extents and symmetries (BOP
convention, offsets in metres) are computed here once and stored in object.yaml.

Each shape also gets a collision set of MuJoCo primitives (boxes, capsules, cylinders) that
follows the real, non-convex shape: MuJoCo collides a mesh through its convex hull, which would
turn the hollow pipe into a solid rod and the valve wheel into a disc.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np
import trimesh
from scipy.interpolate import PchipInterpolator

from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.meshing import (
    Primitive,
    Shape,
    box_ring,
    capsule_between,
    dump_object_yaml,
    object_yaml,
    resample,
    revolve,
    rotation_T,
    t_branch,
    tube,
    write_obj,
)
from maris_vision.paths import OBJECTS_DIR

log = logging.getLogger(__name__)

PIPE_R_OUT = 0.05
PIPE_WALL = 0.007
PIPE_LENGTH = 1.0
PIPE_SECTIONS = 72  # 5 degrees: a multiple of the 10-degree steps of symmetry_transforms' default


def _pipe(name: str, rgba: list[float]) -> Shape:
    """The MARIS target: a 0.1 m PVC pipe, 1 m long, with a 7 mm wall and open ends."""
    r_in = PIPE_R_OUT - PIPE_WALL
    mesh = tube(r_in, PIPE_R_OUT, -PIPE_LENGTH / 2, PIPE_LENGTH / 2, PIPE_SECTIONS)
    collision = box_ring(r_in, PIPE_R_OUT, -PIPE_LENGTH / 2, PIPE_LENGTH / 2, 16)
    return Shape(
        name,
        mesh,
        collision,
        {
            "rgba": rgba,
            "material": {"specular": 0.3, "shininess": 0.4},
            "density_kg_m3": 1400.0,  # PVC
            "graspable": {"power": True, "precision": False},
            "mesh": "mesh.obj" if name == "pipe_orange" else "../pipe_orange/mesh.obj",
        },
        [{"axis": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0]}],
        [rotation_T([1, 0, 0], 180)],
        # Lying on the floor, a ring box flat underneath (box 0 sits on the object's +x side).
        rotation_about_axis([0, 1, 0], np.pi / 2),
    )


def _can() -> Shape:
    """A closed metal can, 0.12 m x 0.25 m, with chamfered rims."""
    r, h, c = 0.06, 0.125, 0.004
    profile = np.array([[0, -h], [r - c, -h], [r, -h + c], [r, h - c], [r - c, h], [0, h]])
    mesh = revolve(resample(profile, 0.03), 72)
    return Shape(
        "can",
        mesh,
        [Primitive("cylinder", [r, h], np.zeros(3))],
        {
            "rgba": [0.62, 0.64, 0.67, 1.0],
            "material": {"specular": 0.9, "shininess": 0.8},
            "density_kg_m3": 1100.0,  # a sealed can with its contents
            "graspable": {"power": True, "precision": False},
        },
        [{"axis": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0]}],
        [rotation_T([1, 0, 0], 180)],
    )


def _box() -> Shape:
    """A yellow 0.25 x 0.15 x 0.1 m case (faces subdivided for lighting)."""
    half = np.array([0.125, 0.075, 0.05])
    mesh = trimesh.creation.box(extents=2 * half)
    v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=0.06)
    mesh = trimesh.Trimesh(v, f, process=True)
    return Shape(
        "box",
        mesh,
        [Primitive("box", list(half), np.zeros(3))],
        {
            "rgba": [0.95, 0.78, 0.08, 1.0],
            "material": {"specular": 0.4, "shininess": 0.5},
            "density_kg_m3": 1300.0,  # a filled plastic case: it sinks
            "graspable": {"power": True, "precision": False},
        },
        [],
        [rotation_T([1, 0, 0], 180), rotation_T([0, 1, 0], 180), rotation_T([0, 0, 1], 180)],
    )


def _amphora_profiles() -> tuple[PchipInterpolator, PchipInterpolator]:
    """Outer and inner radius as functions of height (z from 0 at the toe to 0.5 at the lip)."""
    z_o = [0.0, 0.03, 0.09, 0.18, 0.24, 0.30, 0.36, 0.40, 0.44, 0.48, 0.50]
    r_o = [0.025, 0.036, 0.07, 0.105, 0.11, 0.10, 0.07, 0.045, 0.04, 0.043, 0.05]
    z_i = [0.05, 0.09, 0.18, 0.24, 0.30, 0.36, 0.40, 0.44, 0.48, 0.50]
    r_i = [0.0, 0.056, 0.093, 0.098, 0.088, 0.058, 0.033, 0.028, 0.031, 0.037]
    return PchipInterpolator(z_o, r_o), PchipInterpolator(z_i, r_i)


def _amphora() -> Shape:
    """A terracotta amphora without handles: hollow, 1 cm-ish wall, open mouth, 0.5 m tall."""
    outer, inner = _amphora_profiles()
    zo = np.linspace(0.0, 0.5, 30)
    zi = np.linspace(0.5, 0.05, 24)
    profile = np.concatenate(
        [[[0.0, 0.0]], np.column_stack([outer(zo), zo]), np.column_stack([inner(zi), zi])]
    )
    profile[-1, 0] = 0.0  # the inner bottom ends on the axis, closing the solid
    mesh = revolve(profile, 36)
    # Stacked cylinders follow the neck, where the convex hull would fill the waist.
    edges = np.linspace(0.0, 0.5, 11)
    collision = [
        Primitive("cylinder", [float(outer(np.linspace(a, b, 5)).mean()), (b - a) / 2], [0, 0, (a + b) / 2])
        for a, b in zip(edges[:-1], edges[1:], strict=True)
    ]
    return Shape(
        "amphora",
        mesh,
        collision,
        {
            "rgba": [0.72, 0.36, 0.22, 1.0],
            "material": {"specular": 0.05, "shininess": 0.1},
            "density_kg_m3": 1900.0,  # fired clay
            "graspable": {"power": True, "precision": True},
        },
        [{"axis": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0]}],
        [],
        rotation_about_axis([0, 1, 0], np.pi / 2),  # lying on its belly
    )


def _valve_wheel() -> Shape:
    """A 0.3 m hand wheel: torus rim, hub and four regular spokes, symmetric about z = 0."""
    R_rim, r_rim, r_hub, h_hub, r_spoke = 0.135, 0.015, 0.03, 0.02, 0.009
    parts = [trimesh.creation.torus(R_rim, r_rim, major_sections=64, minor_sections=16)]
    hub = np.array(
        [
            [0, -h_hub],
            [r_hub - 0.003, -h_hub],
            [r_hub, -h_hub + 0.003],
            [r_hub, h_hub - 0.003],
            [r_hub - 0.003, h_hub],
            [0, h_hub],
        ]
    )
    parts.append(revolve(hub, 32))
    # Spokes end where their edge meets the rim's inner surface, so pieces barely overlap.
    r_end = R_rim - np.sqrt(r_rim**2 - r_spoke**2)
    for k in range(4):
        spoke = trimesh.creation.cylinder(
            r_spoke,
            r_end - r_hub + 0.001,
            sections=16,
            transform=rotation_T([0, 0, 1], 90 * k)
            @ rotation_T([0, 1, 0], 90)
            @ make_T(np.eye(3), [0, 0, (r_end + r_hub - 0.001) / 2]),
        )
        parts.append(spoke)
    mesh = trimesh.util.concatenate(parts)
    n_rim = 24
    rim_pts = [R_rim * np.array([np.cos(a), np.sin(a), 0.0]) for a in np.linspace(0, 2 * np.pi, n_rim + 1)]
    collision = [capsule_between(a, b, r_rim) for a, b in zip(rim_pts[:-1], rim_pts[1:], strict=True)]
    collision.append(Primitive("cylinder", [r_hub, h_hub], np.zeros(3)))
    for k in range(4):
        d = rotation_about_axis([0, 0, 1], np.pi / 2 * k)[:, 0]
        collision.append(capsule_between(d * r_hub, d * (R_rim - r_rim), r_spoke))
    discrete = [rotation_T([0, 0, 1], 90 * k) for k in (1, 2, 3)]
    discrete += [rotation_T([0, 0, 1], 90 * k) @ rotation_T([1, 0, 0], 180) for k in range(4)]
    return Shape(
        "valve_wheel",
        mesh,
        collision,
        {
            "rgba": [0.68, 0.08, 0.06, 1.0],
            "material": {"specular": 0.4, "shininess": 0.5},
            "density_kg_m3": 7200.0,  # cast iron
            "graspable": {"power": True, "precision": True},
        },
        [],
        discrete,
    )


def _t_junction() -> Shape:
    """Two 0.1 m pipe pieces in a T: a 0.5 m run along x and a branch up to 0.25 m along +z."""
    R, r, half_run, top = PIPE_R_OUT, PIPE_R_OUT - PIPE_WALL, 0.25, 0.25
    to_x = rotation_T([0, 1, 0], 90)
    run = tube(r, R, -half_run, half_run, 48)
    run.apply_transform(to_x)
    mesh = trimesh.util.concatenate([run, t_branch(R, r, top, 48)])
    collision = box_ring(r, R, -half_run, half_run, 16, to_x)
    collision.append(Primitive("cylinder", [R, (top - R) / 2], [0, 0, (top + R) / 2]))
    return Shape(
        "t_junction",
        mesh,
        collision,
        {
            "rgba": [0.86, 0.86, 0.82, 1.0],
            "material": {"specular": 0.3, "shininess": 0.4},
            "density_kg_m3": 1400.0,  # PVC
            "graspable": {"power": True, "precision": False},
        },
        [],
        [rotation_T([0, 0, 1], 180)],
        rotation_about_axis([1, 0, 0], np.pi / 2),  # both pieces lying on the floor
    )


def library() -> list[Shape]:
    """All shapes of the library, in a fixed order."""
    return [
        _pipe("pipe_orange", [1.0, 0.42, 0.04, 1.0]),
        _pipe("pipe_grey", [0.52, 0.54, 0.56, 1.0]),
        _can(),
        _box(),
        _amphora(),
        _valve_wheel(),
        _t_junction(),
    ]


def generate(out_dir: Path = OBJECTS_DIR) -> list[Path]:
    """Write every object's mesh.obj (when it owns one) and object.yaml under `out_dir`."""
    written = []
    for shape in library():
        folder = out_dir / shape.name
        folder.mkdir(parents=True, exist_ok=True)
        info = object_yaml(shape)
        if info["mesh"] == "mesh.obj":
            write_obj(shape.mesh, folder / "mesh.obj", f"{shape.name}: generated by maris_vision.objects.library")
        (folder / "object.yaml").write_text(dump_object_yaml(info))
        log.info("%s: %d faces, %.3f kg", shape.name, len(shape.mesh.faces), info["mass_kg"])
        written.append(folder)
    return written


def main() -> None:
    """Command-line entry: regenerate the object library."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OBJECTS_DIR, help="output folder")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    generate(args.out)


if __name__ == "__main__":
    main()
