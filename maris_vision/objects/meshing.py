"""Mesh-building helpers shared by the object library and the procedural families.

Everything is in metres. A `Shape` is an object before it is written: its mesh, the MuJoCo
collision primitives that follow its real (possibly non-convex) shape, the object.yaml fields,
its symmetries (BOP convention) and its resting rotation. `object_yaml` centres a shape on its
centre of mass and turns it into the object.yaml content; `write_obj` and `dump_object_yaml`
write it byte-stably.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
import yaml
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.distance import cdist

from maris_vision.geometry import make_T, quat_xyzw_from_matrix, rotation_about_axis

# Per-vertex lighting in MuJoCo's classic renderer needs vertices every few centimetres along
# long surfaces, or a spotlight cone falling on a long triangle leaves it dark.
MAX_EDGE_M = 0.085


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
            "size": rounded(self.size),
            "pos": rounded(self.pos),
            "quat_xyzw": rounded(quat_xyzw_from_matrix(self.R)),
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


def dump_object_yaml(info: dict) -> str:
    """object.yaml text: keys in the order given, lists of numbers on one line."""
    return yaml.dump(info, Dumper=_FlowListDumper, sort_keys=False, width=100)


def rounded(values, digits: int = 7) -> list[float]:
    """Round to stable decimals so regenerated YAML is byte-identical."""
    return [round(float(v), digits) + 0.0 for v in np.asarray(values, dtype=float).ravel()]


def mesh_diameter(vertices: NDArray[np.float64]) -> float:
    """BOP diameter: the largest distance between two vertices, searched among the extreme ones (the hull's)."""
    pts = _extreme_points(np.unique(np.asarray(vertices, dtype=float), axis=0))
    # Blocks of rows keep the distance matrix small for a hull of many thousand vertices.
    return float(max(cdist(pts[i : i + 1024], pts).max() for i in range(0, len(pts), 1024)))


def _extreme_points(pts: NDArray[np.float64]) -> NDArray[np.float64]:
    """The vertices of the convex hull of a point set, in the plane or on the line it spans if it is flat."""
    if len(pts) < 3:
        return pts
    centred = pts - pts.mean(axis=0)
    _, singular, axes = np.linalg.svd(centred, full_matrices=False)
    rank = int(np.sum(singular > 1e-9 * max(singular[0], 1e-300)))
    try:
        if rank == 3:
            return pts[ConvexHull(pts).vertices]
        if rank == 2:
            return pts[ConvexHull(centred @ axes[:2].T).vertices]
    except QhullError:  # nearly flat beyond what the rank test saw: every point is a candidate
        return pts
    along = centred @ axes[0]
    return pts[[int(np.argmin(along)), int(np.argmax(along))]]


def resample(points: NDArray[np.float64], max_edge: float = MAX_EDGE_M) -> NDArray[np.float64]:
    """Insert points on a polyline so that no segment is longer than `max_edge`."""
    out = [points[0]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / max_edge)))
        out.extend(a + (b - a) * t for t in np.linspace(0, 1, n + 1)[1:])
    return np.asarray(out)


def revolve(profile_rz: NDArray[np.float64], sections: int) -> trimesh.Trimesh:
    """Surface of revolution about z of an (r, z) profile (closed loop or ending on the axis)."""
    return trimesh.creation.revolve(profile_rz, sections=sections)


def tube(r_in: float, r_out: float, z0: float, z1: float, sections: int) -> trimesh.Trimesh:
    """Open-ended tube (annulus revolved) along z with wall rings subdivided for lighting."""
    profile = np.array([[r_in, z0], [r_out, z0], [r_out, z1], [r_in, z1], [r_in, z0]])
    return revolve(resample(profile), sections)


def loft_closed_loops(loops: NDArray[np.float64]) -> trimesh.Trimesh:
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


def sweep(path: NDArray[np.float64], normal, r_out: float, r_in: float = 0.0, sections: int = 24) -> trimesh.Trimesh:
    """Watertight tube of radius `r_out` along a smooth planar polyline (m, 3) whose plane has `normal`.

    With `r_in` 0 it is a solid rod with flat end caps; otherwise a hollow tube with open ends.
    """
    path = np.asarray(path, dtype=float)
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    u = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    v = np.cross(tangent, u)
    phi = 2 * np.pi * np.arange(sections) / sections

    def rings(r: float) -> NDArray[np.float64]:  # (m, sections, 3)
        return path[:, None] + r * (np.cos(phi)[None, :, None] * u + np.sin(phi)[None, :, None] * v[:, None])

    if r_in > 0:
        # One closed loop per angle: outer wall forward, inner wall back; the loft closes the lips.
        loops = np.concatenate([rings(r_out), rings(r_in)[::-1]], axis=0).transpose(1, 0, 2)
        return loft_closed_loops(np.ascontiguousarray(loops))
    m = len(path)
    idx = np.arange(m * sections).reshape(m, sections)
    a, b = idx[:-1], idx[1:]
    a1, b1 = np.roll(a, -1, axis=1), np.roll(b, -1, axis=1)
    start, end = m * sections, m * sections + 1
    faces = np.concatenate(
        [
            np.stack([a, b, b1], -1).reshape(-1, 3),
            np.stack([a, b1, a1], -1).reshape(-1, 3),
            np.column_stack([np.full(sections, start), idx[0], np.roll(idx[0], -1)]),
            np.column_stack([np.full(sections, end), idx[-1], np.roll(idx[-1], -1)]),
        ]
    )
    vertices = np.concatenate([rings(r_out).reshape(-1, 3), path[[0, -1]]])
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    mesh.fix_normals()
    return mesh


def extrude(section_xy: NDArray[np.float64], z0: float, z1: float, max_edge: float = MAX_EDGE_M) -> trimesh.Trimesh:
    """Watertight prism of a simple polygon (counter-clockwise, no collinear corners) from z0 to z1."""
    section = np.asarray(section_xy, dtype=float)
    n = len(section)
    caps = _ear_clip(section)
    faces = [[i, j, k] for i, j, k in caps] + [[n + i, n + k, n + j] for i, j, k in caps]
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, n + j, j], [i, n + i, n + j]]
    vertices = np.concatenate([np.column_stack([section, np.full(n, z1)]), np.column_stack([section, np.full(n, z0)])])
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=max_edge)
    mesh = trimesh.Trimesh(v, f, process=True)
    mesh.fix_normals()
    return mesh


def _ear_clip(polygon: NDArray[np.float64]) -> list[tuple[int, int, int]]:
    """Triangles (counter-clockwise index triples) of a simple counter-clockwise polygon."""
    remaining = list(range(len(polygon)))
    triangles = []
    while len(remaining) > 3:
        for pos, i in enumerate(remaining):
            h, j = remaining[pos - 1], remaining[(pos + 1) % len(remaining)]
            a, b, c = polygon[h], polygon[i], polygon[j]
            if _cross(b - a, c - b) <= 1e-12:
                continue  # a reflex corner is no ear
            others = (polygon[k] for k in remaining if k not in (h, i, j))
            if not any(_in_triangle(p, a, b, c) for p in others):
                triangles.append((h, i, j))
                remaining.pop(pos)
                break
        else:
            raise ValueError("polygon is not simple or not counter-clockwise")
    triangles.append(tuple(remaining))
    return triangles


def _cross(p: NDArray, q: NDArray) -> float:
    return float(p[0] * q[1] - p[1] * q[0])


def _in_triangle(p: NDArray, a: NDArray, b: NDArray, c: NDArray) -> bool:
    """Whether p lies inside or on the counter-clockwise triangle abc."""
    return _cross(b - a, p - a) >= 0 and _cross(c - b, p - b) >= 0 and _cross(a - c, p - c) >= 0


def t_branch(R: float, r: float, top: float, sections: int) -> trimesh.Trimesh:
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
    return loft_closed_loops(np.asarray(loops))


def box_ring(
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


def capsule_between(a: NDArray, b: NDArray, radius: float) -> Primitive:
    """Capsule whose segment runs from a to b."""
    d = np.asarray(b, float) - np.asarray(a, float)
    length = float(np.linalg.norm(d))
    z = d / length
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return Primitive("capsule", [radius, length / 2], (np.asarray(a) + np.asarray(b)) / 2, R)


def rotation_T(axis, deg: float) -> NDArray[np.float64]:
    """4x4 rotation about an axis through the origin."""
    return make_T(rotation_about_axis(axis, np.deg2rad(deg)), np.zeros(3))


def resting_rotation(mesh: trimesh.Trimesh, margin_m: float = 1e-4) -> NDArray[np.float64]:
    """Rotation that sets the mesh on its most stable convex-hull face (lowest centre of mass).

    A face is a resting face when the centre of mass projects inside it (by `margin_m`); of those,
    the one nearest the centre of mass holds it lowest. Coplanar hull triangles count as one face.
    """
    hull = mesh.convex_hull
    com = np.asarray(mesh.center_mass, dtype=float)
    normals = np.asarray(hull.face_normals)
    offsets = np.einsum("ij,ij->i", normals, hull.triangles[:, 0])
    groups: dict[tuple, list[int]] = {}
    for i, (n, d) in enumerate(zip(normals, offsets, strict=True)):
        groups.setdefault(tuple(np.round(np.r_[n, d], 6)), []).append(i)
    faces_of = list(groups.values())
    heights = [float(offsets[faces[0]] - normals[faces[0]] @ com) for faces in faces_of]
    for g in np.argsort(heights, kind="stable"):
        n = normals[faces_of[g][0]]
        points = hull.triangles[faces_of[g]].reshape(-1, 3)
        e1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        try:
            edges = ConvexHull(np.column_stack([points @ e1, points @ e2])).equations  # a x + b y + c <= 0 inside
        except Exception:  # a sliver face has no 2-D hull: no resting face
            continue
        if np.all(edges[:, :2] @ [com @ e1, com @ e2] + edges[:, 2] <= -margin_m):
            return _turning(n, np.array([0.0, 0.0, -1.0]))
    return np.eye(3)


def _turning(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest rotation taking unit vector a onto unit vector b."""
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(a @ b)
    if s < 1e-12:
        return np.eye(3) if c > 0 else rotation_about_axis([1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0], np.pi)
    return rotation_about_axis(axis / s, float(np.arctan2(s, c)))


def _centre(shape: Shape, density: float) -> tuple[float, NDArray[np.float64]]:
    """Move mesh and collision set so the centre of mass is the origin; return mass and inertia."""
    shape.mesh.density = density
    com = np.array(shape.mesh.center_mass)
    shape.mesh.apply_translation(-com)
    for prim in shape.collision:
        prim.pos = np.asarray(prim.pos, float) - com
    return float(shape.mesh.mass), np.array(shape.mesh.moment_inertia)


def object_yaml(shape: Shape) -> dict:
    """The object.yaml content of a shape, which it centres on its centre of mass."""
    mass, inertia = _centre(shape, shape.info["density_kg_m3"])
    v = shape.mesh.vertices
    info = {"name": shape.name, "mesh": shape.info.get("mesh", "mesh.obj")}
    info.update({k: shape.info[k] for k in ("rgba", "material", "density_kg_m3")})
    info["mass_kg"] = round(mass, 6)
    info["inertia_kg_m2"] = [rounded(row, 9) for row in inertia]
    info["diameter_m"] = round(mesh_diameter(v), 6)
    info["extents_m"] = rounded(v.max(axis=0) - v.min(axis=0), 6)
    info["symmetries_continuous"] = shape.symmetries_continuous
    info["symmetries_discrete"] = [rounded(T, 9) for T in shape.symmetries_discrete]
    info["graspable"] = shape.info["graspable"]
    info["rest_quat_xyzw"] = rounded(quat_xyzw_from_matrix(shape.R_rest))
    info["collision"] = [p.to_yaml() for p in shape.collision]
    return info


def write_obj(mesh: trimesh.Trimesh, path: Path, title: str) -> None:
    """Plain OBJ (vertices and triangles only) with fixed precision, byte-stable across runs."""
    lines = [f"# {title}, metres"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    path.write_text("\n".join(lines) + "\n")
