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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
import yaml
from numpy.typing import NDArray
from scipy.interpolate import PchipInterpolator

from maris_vision.geometry import make_T, quat_xyzw_from_matrix, rotation_about_axis
from maris_vision.objects.model import mesh_diameter
from maris_vision.paths import OBJECTS_DIR

log = logging.getLogger(__name__)

# Per-vertex lighting in MuJoCo's classic renderer needs vertices every few centimetres along
# long surfaces, or a spotlight cone falling on a long triangle leaves it dark.
MAX_EDGE_M = 0.085

PIPE_R_OUT = 0.05
PIPE_WALL = 0.007
PIPE_LENGTH = 1.0
PIPE_SECTIONS = 72  # 5 degrees: a multiple of the 10-degree steps of symmetry_transforms' default


@dataclass
class Primitive:
    """A MuJoCo collision primitive in the object frame (size as in MJCF)."""

    type: str
    size: list[float]
    pos: NDArray[np.float64]
    R: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))

    def to_yaml(self) -> dict:
        """Plain-data form for object.yaml (quaternion xyzw)."""
        return {
            "type": self.type,
            "size": _r(self.size),
            "pos": _r(self.pos),
            "quat_xyzw": _r(quat_xyzw_from_matrix(self.R)),
        }


@dataclass
class Shape:
    """A generated object before writing: mesh, collision set and the object.yaml fields."""

    name: str
    mesh: trimesh.Trimesh
    collision: list[Primitive]
    info: dict
    symmetries_continuous: list[dict] = field(default_factory=list)
    symmetries_discrete: list[NDArray[np.float64]] = field(default_factory=list)
    R_rest: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))


class _FlowListDumper(yaml.SafeDumper):
    """YAML dumper writing lists of numbers on one line, which keeps object.yaml readable."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(isinstance(x, (int, float)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_FlowListDumper.add_representer(list, _represent_list)


def _r(values, digits: int = 7) -> list[float]:
    """Round to stable decimals so regenerated YAML is byte-identical."""
    return [round(float(v), digits) + 0.0 for v in np.asarray(values, dtype=float).ravel()]


def _resample(points: NDArray[np.float64], max_edge: float = MAX_EDGE_M) -> NDArray[np.float64]:
    """Insert points on a 2-D polyline so that no segment is longer than `max_edge`."""
    out = [points[0]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / max_edge)))
        out.extend(a + (b - a) * t for t in np.linspace(0, 1, n + 1)[1:])
    return np.asarray(out)


def _revolve(profile_rz: NDArray[np.float64], sections: int) -> trimesh.Trimesh:
    """Surface of revolution about z of an (r, z) profile (closed loop or ending on the axis)."""
    return trimesh.creation.revolve(profile_rz, sections=sections)


def _tube(r_in: float, r_out: float, z0: float, z1: float, sections: int) -> trimesh.Trimesh:
    """Open-ended tube (annulus revolved) along z with wall rings subdivided for lighting."""
    profile = np.array([[r_in, z0], [r_out, z0], [r_out, z1], [r_in, z1], [r_in, z0]])
    return _revolve(_resample(profile), sections)


def _loft_closed_loops(loops: NDArray[np.float64]) -> trimesh.Trimesh:
    """Watertight shell from (n, k, 3) closed loops, joining loop i to i+1 (cyclically)."""
    n, k, _ = loops.shape
    idx = np.arange(n * k).reshape(n, k)
    a, b = idx, np.roll(idx, -1, axis=0)
    a1, b1 = np.roll(a, -1, axis=1), np.roll(b, -1, axis=1)
    faces = np.concatenate(
        [np.stack([a, b, b1], -1).reshape(-1, 3), np.stack([a, b1, a1], -1).reshape(-1, 3)]
    )
    mesh = trimesh.Trimesh(loops.reshape(-1, 3), faces, process=True)
    mesh.fix_normals()
    return mesh


def _box_ring(
    r_in: float, r_out: float, z0: float, z1: float, n: int, T: NDArray | None = None
) -> list[Primitive]:
    """A tube wall as `n` boxes, so fingers can meet a hollow tube (T places it)."""
    T = np.eye(4) if T is None else T
    half = [(r_out - r_in) / 2, r_out * np.tan(np.pi / n), (z1 - z0) / 2]
    prims = []
    for i in range(n):
        R_local = rotation_about_axis([0, 0, 1], 2 * np.pi * i / n)
        pos = R_local @ [(r_in + r_out) / 2, 0.0, (z0 + z1) / 2]
        prims.append(Primitive("box", half, T[:3, :3] @ pos + T[:3, 3], T[:3, :3] @ R_local))
    return prims


def _capsule_between(a: NDArray, b: NDArray, radius: float) -> Primitive:
    """Capsule whose segment runs from a to b."""
    d = np.asarray(b, float) - np.asarray(a, float)
    length = float(np.linalg.norm(d))
    z = d / length
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return Primitive("capsule", [radius, length / 2], (np.asarray(a) + np.asarray(b)) / 2, R)


def _rot(axis, deg: float) -> NDArray[np.float64]:
    """4x4 rotation about an axis through the origin."""
    return make_T(rotation_about_axis(axis, np.deg2rad(deg)), np.zeros(3))


def _pipe(name: str, rgba: list[float]) -> Shape:
    """The MARIS target: a 0.1 m PVC pipe, 1 m long, with a 7 mm wall and open ends."""
    r_in = PIPE_R_OUT - PIPE_WALL
    mesh = _tube(r_in, PIPE_R_OUT, -PIPE_LENGTH / 2, PIPE_LENGTH / 2, PIPE_SECTIONS)
    collision = _box_ring(r_in, PIPE_R_OUT, -PIPE_LENGTH / 2, PIPE_LENGTH / 2, 16)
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
        [_rot([1, 0, 0], 180)],
        # Lying on the floor, a ring box flat underneath (box 0 sits on the object's +x side).
        rotation_about_axis([0, 1, 0], np.pi / 2),
    )


def _can() -> Shape:
    """A closed metal can, 0.12 m x 0.25 m, with chamfered rims."""
    r, h, c = 0.06, 0.125, 0.004
    profile = np.array([[0, -h], [r - c, -h], [r, -h + c], [r, h - c], [r - c, h], [0, h]])
    mesh = _revolve(_resample(profile, 0.03), 72)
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
        [_rot([1, 0, 0], 180)],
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
        [_rot([1, 0, 0], 180), _rot([0, 1, 0], 180), _rot([0, 0, 1], 180)],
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
    mesh = _revolve(profile, 36)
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
    parts.append(_revolve(hub, 32))
    # Spokes end where their edge meets the rim's inner surface, so pieces barely overlap.
    r_end = R_rim - np.sqrt(r_rim**2 - r_spoke**2)
    for k in range(4):
        spoke = trimesh.creation.cylinder(
            r_spoke,
            r_end - r_hub + 0.001,
            sections=16,
            transform=_rot([0, 0, 1], 90 * k)
            @ _rot([0, 1, 0], 90)
            @ make_T(np.eye(3), [0, 0, (r_end + r_hub - 0.001) / 2]),
        )
        parts.append(spoke)
    mesh = trimesh.util.concatenate(parts)
    n_rim = 24
    rim_pts = [R_rim * np.array([np.cos(a), np.sin(a), 0.0]) for a in np.linspace(0, 2 * np.pi, n_rim + 1)]
    collision = [_capsule_between(a, b, r_rim) for a, b in zip(rim_pts[:-1], rim_pts[1:], strict=True)]
    collision.append(Primitive("cylinder", [r_hub, h_hub], np.zeros(3)))
    for k in range(4):
        d = rotation_about_axis([0, 0, 1], np.pi / 2 * k)[:, 0]
        collision.append(_capsule_between(d * r_hub, d * (R_rim - r_rim), r_spoke))
    discrete = [_rot([0, 0, 1], 90 * k) for k in (1, 2, 3)]
    discrete += [_rot([0, 0, 1], 90 * k) @ _rot([1, 0, 0], 180) for k in range(4)]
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


def _t_branch(R: float, r: float, top: float, sections: int) -> trimesh.Trimesh:
    """Branch tube along +z whose lower end is cut exactly on the run's outer cylinder y²+z²=R².

    Each angle phi gives one closed loop in its half-plane: outer wall up, lip, inner wall down,
    and a strip lying on the run's surface. The branch bore is blind (it ends on the run's wall):
    cutting a hole in the run would need a mesh boolean, and from outside the T looks the same.
    """
    n_wall, n_lip, n_base = 8, 2, 3
    loops = []
    for phi in np.linspace(0, 2 * np.pi, sections, endpoint=False):
        c, s = np.cos(phi), np.sin(phi)

        def on_run(rad: float, c=c, s=s) -> list[float]:
            return [rad * c, rad * s, np.sqrt(R**2 - (rad * s) ** 2)]

        z_out, z_in = on_run(R)[2], on_run(r)[2]
        loop = [[R * c, R * s, z] for z in np.linspace(z_out, top, n_wall, endpoint=False)]
        loop += [[q * c, q * s, top] for q in np.linspace(R, r, n_lip, endpoint=False)]
        loop += [[r * c, r * s, z] for z in np.linspace(top, z_in, n_wall, endpoint=False)]
        loop += [on_run(q) for q in np.linspace(r, R, n_base, endpoint=False)]
        loops.append(loop)
    return _loft_closed_loops(np.asarray(loops))


def _t_junction() -> Shape:
    """Two 0.1 m pipe pieces in a T: a 0.5 m run along x and a branch up to 0.25 m along +z."""
    R, r, half_run, top = PIPE_R_OUT, PIPE_R_OUT - PIPE_WALL, 0.25, 0.25
    to_x = _rot([0, 1, 0], 90)
    run = _tube(r, R, -half_run, half_run, 48)
    run.apply_transform(to_x)
    mesh = trimesh.util.concatenate([run, _t_branch(R, r, top, 48)])
    collision = _box_ring(r, R, -half_run, half_run, 16, to_x)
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
        [_rot([0, 0, 1], 180)],
        rotation_about_axis([1, 0, 0], np.pi / 2),  # both pieces lying on the floor
    )


def _centre(shape: Shape, density: float) -> tuple[float, NDArray[np.float64]]:
    """Move mesh and collision set so the centre of mass is the origin; return mass and inertia."""
    shape.mesh.density = density
    com = np.array(shape.mesh.center_mass)
    shape.mesh.apply_translation(-com)
    for prim in shape.collision:
        prim.pos = np.asarray(prim.pos, float) - com
    return float(shape.mesh.mass), np.array(shape.mesh.moment_inertia)


def object_yaml(shape: Shape) -> dict:
    """The object.yaml content of a centred shape."""
    mass, inertia = _centre(shape, shape.info["density_kg_m3"])
    v = shape.mesh.vertices
    info = {"name": shape.name, "mesh": shape.info.get("mesh", "mesh.obj")}
    info.update({k: shape.info[k] for k in ("rgba", "material", "density_kg_m3")})
    info["mass_kg"] = round(mass, 6)
    info["inertia_kg_m2"] = [_r(row, 9) for row in inertia]
    info["diameter_m"] = round(mesh_diameter(v), 6)
    info["extents_m"] = _r(v.max(axis=0) - v.min(axis=0), 6)
    info["symmetries_continuous"] = shape.symmetries_continuous
    info["symmetries_discrete"] = [_r(T, 9) for T in shape.symmetries_discrete]
    info["graspable"] = shape.info["graspable"]
    info["rest_quat_xyzw"] = _r(quat_xyzw_from_matrix(shape.R_rest))
    info["collision"] = [p.to_yaml() for p in shape.collision]
    return info


def write_obj(mesh: trimesh.Trimesh, path: Path) -> None:
    """Plain OBJ (vertices and triangles only) with fixed precision, byte-stable across runs."""
    lines = [f"# {path.parent.name}: generated by maris_vision.objects.library, metres"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    path.write_text("\n".join(lines) + "\n")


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
            write_obj(shape.mesh, folder / "mesh.obj")
        (folder / "object.yaml").write_text(
            yaml.dump(info, Dumper=_FlowListDumper, sort_keys=False, width=100)
        )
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
