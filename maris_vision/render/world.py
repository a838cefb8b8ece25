"""World assembly with MjSpec: static environment + seeded terrain/clutter + objects + the robot.

A world file (`render/worlds/<name>.xml`) holds the static environment. Its custom text
`world/generator` names the code that adds what depends on the seed: the seabed's height field
and rocks, the harbour's clutter (the pool has none). Objects become free bodies `obj_1`,
`obj_2`, ... resting on the floor in front of the vehicle. The robot (`render/uvms.xml`) is
attached with its names unchanged, so later code finds `vehicle`, joints and cameras by the names
in uvms.xml.

Geom groups: 0 floor and walls (the only geoms placement rays hit), 1 static clutter and
decoration, 2 object visuals, 3 object collision primitives (hidden by default in renders).

The world textures are committed PNGs; `python -m maris_vision.render.world` regenerates them.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import map_coordinates
from scipy.spatial import ConvexHull

from maris_vision.errors import MarisError
from maris_vision.geometry import (
    make_T,
    quat_xyzw_from_matrix,
    quat_xyzw_to_wxyz,
    rotation_about_axis,
)
from maris_vision.objects import ObjectModel, load_object
from maris_vision.paths import UVMS_XML, WORLDS_DIR
from maris_vision.robot import STOWED_POSTURE

log = logging.getLogger(__name__)

FLOOR_GROUP, CLUTTER_GROUP, OBJECT_GROUP, COLLISION_GROUP = 0, 1, 2, 3
GENERATOR_TEXT = "world/generator"
HOVER_ALTITUDE_M = 1.4
# Where unposed objects go, in the vehicle's heading frame (within the arm's reach).
# In view of the stereo pair (pitched 50 deg down) from the default 1.4 m hover, and within arm reach
# once the vehicle descends.
PLACE_X_M = (1.3, 1.9)
PLACE_Y_M = (-0.3, 0.3)
# Gap left under an object so it starts clear of the floor: the floor is probed at the object's hull
# vertices only, and a seabed bump between them can rise a few millimetres above the probe.
PLACE_CLEARANCE_M = 0.002
PLACE_GAP_M = 0.02  # gap between object footprints
PLACE_ATTEMPTS = 300
# Clutter stays out of this box (heading frame): under the vehicle, the arm and the objects.
KEEP_OUT_X_M = (-1.3, 2.0)
KEEP_OUT_Y_M = (-1.0, 1.0)
CLUTTER_RADIUS_M = 7.0  # clutter is scattered within this distance of the vehicle


@dataclass(frozen=True, eq=False)
class ObjectPlacement:
    """An object to put in the world; T_world_obj None: placed from the seed."""

    object: str | Path | ObjectModel
    T_world_obj: NDArray[np.float64] | None = None


@dataclass(frozen=True, eq=False)
class ObjectInstance:
    """An object in an assembled world: k-th (from 1), body `obj_<k>`, pose at placement."""

    k: int
    model: ObjectModel
    body_name: str
    T_world_obj: NDArray[np.float64]


@dataclass(eq=False)
class World:
    """An assembled world: its spec, compiled model, objects and how it was made."""

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    world_name: str
    objects: list[ObjectInstance]
    seed: int
    vehicle_pose: NDArray[np.float64]  # T_world_vehicle at qpos0
    world_path: Path
    robot_xml: Path = UVMS_XML  # the robot file, for Pinocchio and the true rig


def list_worlds() -> list[str]:
    """Names of the worlds in `render/worlds/`, sorted."""
    return sorted(p.stem for p in WORLDS_DIR.glob("*.xml"))


def world_file(world: str | Path) -> Path:
    """The MJCF file of a world name or path; MarisError listing the worlds if there is none."""
    text = str(world)
    path = (
        Path(world)
        if isinstance(world, Path) or text.endswith(".xml") or "/" in text
        else WORLDS_DIR / f"{text}.xml"
    )
    if not path.is_file():
        raise MarisError(f"no such world; available worlds: {', '.join(list_worlds())}", path)
    return path


def build_world(
    world: str | Path,
    objects: Sequence[str | Path | ObjectModel | ObjectPlacement] = ("pipe_orange",),
    seed: int = 0,
    vehicle_pose: NDArray[np.float64] | None = None,
    robot_xml: Path = UVMS_XML,
) -> World:
    """Assemble and compile a world with the robot and objects; the same seed gives the same model."""
    path = world_file(world)
    spec = _load_spec(path)
    generator = _generator(spec, path)
    try:
        generator.terrain(spec, np.random.default_rng([seed, 0]))
    except ValueError as exc:  # the world file lacks what its generator needs
        raise MarisError(f"{GENERATOR_TEXT}: {exc}", path) from exc
    floor = _FloorProbe(_compile(spec, path))
    T_world_vehicle = _vehicle_pose(vehicle_pose, floor, path)
    generator.clutter(spec, np.random.default_rng([seed, 1]), floor, T_world_vehicle)
    placements = [o if isinstance(o, ObjectPlacement) else ObjectPlacement(o) for o in objects]
    models = [p.object if isinstance(p.object, ObjectModel) else load_object(p.object) for p in placements]
    poses = _place_objects(models, [p.T_world_obj for p in placements], floor, T_world_vehicle, seed, path)
    instances = [
        _add_object(spec, k, model, T)
        for k, (model, T) in enumerate(zip(models, poses, strict=True), start=1)
    ]
    spec = _attach_robot(spec, robot_xml, T_world_vehicle)
    model = _compile(spec, path, robot_xml)
    return World(spec, model, path.stem, instances, seed, T_world_vehicle, path, Path(robot_xml))


def make_data(world: World) -> mujoco.MjData:
    """Data at the assembled configuration (vehicle pose, objects at rest, arm stowed), forward done."""
    data = mujoco.MjData(world.model)
    set_joint_angles(world.model, data, STOWED_POSTURE)
    return data


def set_joint_angles(model: mujoco.MjModel, data: mujoco.MjData, angles: dict[str, float]) -> None:
    """Set named one-DOF joints (names the model lacks are skipped) and update kinematics."""
    for name, angle in angles.items():
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if joint >= 0:
            data.qpos[model.jnt_qposadr[joint]] = angle
    mujoco.mj_forward(model, data)


# --- loading and compiling -------------------------------------------------------------------


def _one_line(exc: Exception) -> str:
    """MuJoCo's multi-line error message as one line."""
    return " ".join(str(exc).split())


def _load_spec(path: Path) -> mujoco.MjSpec:
    """Parse an MJCF file into a spec, or MarisError naming the file."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo raises ValueError; keep any parser error one line
        raise MarisError(f"MuJoCo cannot load it: {_one_line(exc)}", path) from exc


def _compile(spec: mujoco.MjSpec, path: Path, robot_xml: Path | None = None) -> mujoco.MjModel:
    """Compile a spec, or MarisError naming the world file (and robot) with MuJoCo's message."""
    try:
        return spec.compile()
    except Exception as exc:
        robot = f" with robot {robot_xml}" if robot_xml else ""
        raise MarisError(f"MuJoCo cannot compile it{robot}: {_one_line(exc)}", path) from exc


@contextlib.contextmanager
def _mujoco_warnings_logged() -> Iterator[None]:
    """Route MuJoCo's warnings to the log, not to MUJOCO_LOG.TXT in the working directory."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: log.debug("MuJoCo: %s", msg.strip()))
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
            yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _attach_robot(spec: mujoco.MjSpec, robot_xml: Path, T_world_vehicle: NDArray) -> mujoco.MjSpec:
    """The world spec with the robot attached under its own names and the vehicle at its pose.

    MjSpec.attach with an empty prefix keeps every robot name. MuJoCo warns that such a spec may
    not save correctly, on attach and on every later compile/to_xml, because it keeps the
    attachment; the copy taken here is a plain spec without it, which compiles and saves cleanly.
    """
    robot = _load_spec(robot_xml)
    with _mujoco_warnings_logged():
        try:
            spec.attach(robot, prefix="", frame=spec.worldbody.add_frame())
        except ValueError as exc:
            raise MarisError(f"cannot attach the robot: {_one_line(exc)}", robot_xml) from exc
        flat = spec.copy()
    vehicle = flat.body("vehicle")
    if vehicle is None:
        raise MarisError("the robot has no body named 'vehicle'", robot_xml)
    vehicle.pos = T_world_vehicle[:3, 3]
    vehicle.quat = quat_xyzw_to_wxyz(quat_xyzw_from_matrix(T_world_vehicle[:3, :3]))
    return flat


def _vehicle_pose(pose: NDArray | None, floor: _FloorProbe, path: Path) -> NDArray[np.float64]:
    """The given vehicle pose, or level at the origin, hovering HOVER_ALTITUDE_M above the floor."""
    if pose is not None:
        pose = np.asarray(pose, dtype=float)
        if pose.shape != (4, 4):
            raise MarisError(f"vehicle_pose must be a 4x4 transform, got shape {pose.shape}", path)
        return pose
    z = floor.height(0.0, 0.0)
    if not np.isfinite(z):
        raise MarisError("no floor (group 0 geom) under the world origin", path)
    return make_T(np.eye(3), [0.0, 0.0, z + HOVER_ALTITUDE_M])


class _FloorProbe:
    """Floor height by vertical rays against the static world's group-0 geoms."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        mujoco.mj_forward(model, self.data)
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[FLOOR_GROUP] = 1
        self._geom = np.zeros(1, dtype=np.int32)

    def height(self, x: float, y: float) -> float:
        """Height of the highest floor surface at (x, y), NaN if there is none."""
        top = 1e3
        dist = mujoco.mj_ray(
            self.model,
            self.data,
            np.array([x, y, top]),
            np.array([0.0, 0.0, -1.0]),
            self._groups,
            1,
            -1,
            self._geom,
        )
        return top - dist if dist >= 0 else float("nan")

    def heights(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Floor heights at (N, 2) points."""
        return np.array([self.height(x, y) for x, y in xy])


# --- objects ---------------------------------------------------------------------------------


def _footprint(model: ObjectModel, T: NDArray) -> NDArray[np.float64]:
    """Counter-clockwise convex polygon of an object's vertices seen from above."""
    xy = (model.vertices @ T[:3, :3].T + T[:3, 3])[:, :2]
    return xy[ConvexHull(xy).vertices]


def _separated(p: NDArray, q: NDArray, gap: float) -> bool:
    """Whether two convex polygons are at least `gap` apart along some edge normal (SAT)."""
    edges = np.concatenate([np.roll(p, -1, axis=0) - p, np.roll(q, -1, axis=0) - q])
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    a, b = p @ normals.T, q @ normals.T
    return bool(np.any((a.max(axis=0) + gap <= b.min(axis=0)) | (b.max(axis=0) + gap <= a.min(axis=0))))


def _yawed(model: ObjectModel, xy: NDArray, yaw: float) -> NDArray[np.float64]:
    """The object's resting orientation turned by `yaw`, at (x, y) and height 0."""
    return make_T(rotation_about_axis([0, 0, 1], yaw) @ model.R_rest, [xy[0], xy[1], 0.0])


def _lower_onto_floor(model: ObjectModel, T: NDArray, floor: _FloorProbe) -> NDArray[np.float64] | None:
    """T raised or lowered so that no mesh vertex is less than PLACE_CLEARANCE_M above the floor."""
    # Every vertex, not just the hull's: a long pipe's hull has vertices only at its ends, and the
    # seabed between them can rise above both.
    v = model.vertices @ T[:3, :3].T + T[:3, 3]
    ground = floor.heights(v[:, :2])
    if not np.all(np.isfinite(ground)):
        return None
    T = T.copy()
    T[2, 3] += float(np.max(ground - v[:, 2])) + PLACE_CLEARANCE_M
    return T


def _place_objects(
    models: list[ObjectModel],
    given: list[NDArray | None],
    floor: _FloorProbe,
    T_world_vehicle: NDArray,
    seed: int,
    path: Path,
) -> list[NDArray[np.float64]]:
    """Poses for all objects: given ones as they are, the others seeded and non-overlapping."""
    rng = np.random.default_rng([seed, 2])
    poses = [None if T is None else np.asarray(T, dtype=float) for T in given]
    for i, T in enumerate(poses):
        if T is not None and T.shape != (4, 4):
            raise MarisError(f"object {i + 1}: T_world_obj must be 4x4, got shape {T.shape}", path)
    taken = [_footprint(m, T) for m, T in zip(models, poses, strict=True) if T is not None]
    yaw_v = np.arctan2(T_world_vehicle[1, 0], T_world_vehicle[0, 0])
    R_v = rotation_about_axis([0, 0, 1], yaw_v)[:2, :2]
    for i, model in enumerate(models):
        for _ in range(PLACE_ATTEMPTS if poses[i] is None else 0):
            offset = [rng.uniform(*PLACE_X_M), rng.uniform(*PLACE_Y_M)]
            T = _yawed(model, T_world_vehicle[:2, 3] + R_v @ offset, yaw_v + rng.uniform(-np.pi, np.pi))
            footprint = _footprint(model, T)
            if all(_separated(footprint, q, PLACE_GAP_M) for q in taken):
                poses[i] = _lower_onto_floor(model, T, floor)
                if poses[i] is not None:
                    taken.append(footprint)
                    break
        if poses[i] is None:
            raise MarisError(f"no room for object {i + 1} ({model.name}) in front of the vehicle", path)
    return poses


def _add_object(spec: mujoco.MjSpec, k: int, model: ObjectModel, T: NDArray) -> ObjectInstance:
    """Add object k as a free body with explicit mass properties, visual mesh and collision set."""
    name = f"obj_{k}"
    body = spec.worldbody.add_body(name=name, pos=T[:3, 3], quat=_wxyz(T[:3, :3]))
    body.add_freejoint(name=f"{name}_free")
    body.mass = model.mass_kg
    body.ipos = model.center_of_mass
    inertia = model.inertia
    body.fullinertia = [inertia[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]
    body.explicitinertial = True
    spec.add_mesh(
        name=f"{name}_mesh",
        uservert=model.vertices.ravel().tolist(),
        userface=model.faces.ravel().tolist(),
        inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX,
    )
    spec.add_material(name=f"{name}_material", rgba=list(model.rgba), **model.material)
    collides = not model.collision  # without primitives, the mesh (its convex hull) collides
    body.add_geom(
        name=f"{name}_visual",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname=f"{name}_mesh",
        material=f"{name}_material",
        group=OBJECT_GROUP,
        contype=int(collides),
        conaffinity=int(collides),
    )
    for j, prim in enumerate(model.collision):
        body.add_geom(
            name=f"{name}_collision_{j}",
            type=_GEOM_TYPES[prim.type],
            size=_padded(prim.size),
            pos=prim.T_obj_geom[:3, 3],
            quat=_wxyz(prim.T_obj_geom[:3, :3]),
            group=COLLISION_GROUP,
        )
    return ObjectInstance(k, model, name, T)


_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
}


def _padded(size: Sequence[float]) -> list[float]:
    """A geom size padded to MuJoCo's three numbers."""
    return list(size) + [0.0] * (3 - len(size))


def _wxyz(R: NDArray) -> list[float]:
    """MuJoCo quaternion of a rotation matrix."""
    return quat_xyzw_to_wxyz(quat_xyzw_from_matrix(R)).tolist()


# --- seeded terrain and clutter --------------------------------------------------------------


@dataclass(frozen=True)
class _Generator:
    """What a world adds from its seed: terrain (before the floor is probed), then clutter."""

    terrain: Callable[[mujoco.MjSpec, np.random.Generator], None]
    clutter: Callable[[mujoco.MjSpec, np.random.Generator, _FloorProbe, NDArray], None]


def _nothing(*_args: object) -> None:
    """A generator step that adds nothing."""


def _generator(spec: mujoco.MjSpec, path: Path) -> _Generator:
    """The generator a world file names in its `world/generator` custom text (none: nothing)."""
    text = next((t for t in spec.texts if t.name == GENERATOR_TEXT), None)
    if text is None:
        return _Generator(_nothing, _nothing)
    if text.data not in GENERATORS:
        raise MarisError(f"unknown {GENERATOR_TEXT} '{text.data}'; known: {', '.join(GENERATORS)}", path)
    return GENERATORS[text.data]


def _value_noise(rng: np.random.Generator, shape: tuple[int, int], cells: int) -> NDArray[np.float64]:
    """Smooth noise of about unit amplitude: a random (cells+1)^2 grid, cubic-spline interpolated."""
    coarse = rng.uniform(-1.0, 1.0, (cells + 1, cells + 1))
    rows, cols = np.meshgrid(np.linspace(0, cells, shape[0]), np.linspace(0, cells, shape[1]), indexing="ij")
    return map_coordinates(coarse, [rows, cols], order=3, mode="nearest")


def _seabed_terrain(spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
    """Fill the floor's height field: a 2-5 degree slope, dunes, bumps and sand ripples."""
    geom = spec.geom("floor")
    if geom is None or geom.type != mujoco.mjtGeom.mjGEOM_HFIELD:
        raise ValueError("the seabed generator needs a height-field geom named 'floor'")
    hf = spec.hfield(geom.hfieldname)
    rx, ry = hf.size[0], hf.size[1]
    X, Y = np.meshgrid(np.linspace(-rx, rx, hf.ncol), np.linspace(-ry, ry, hf.nrow))
    slope, heading = np.deg2rad(rng.uniform(2.0, 5.0)), rng.uniform(0.0, 2 * np.pi)
    h = np.tan(slope) * (np.cos(heading) * X + np.sin(heading) * Y)
    for cells, amplitude in ((4, 0.25), (12, 0.08), (40, 0.02)):
        h += amplitude * _value_noise(rng, X.shape, cells)
    crest = rng.uniform(0.0, np.pi)  # ripples run across the (random) current
    phase = (np.cos(crest) * X + np.sin(crest) * Y) * 2 * np.pi / rng.uniform(0.45, 0.7)
    h += (
        0.025
        * np.sin(phase + 2.0 * _value_noise(rng, X.shape, 8))
        * (0.6 + 0.4 * _value_noise(rng, X.shape, 6))
    )
    h -= h[hf.nrow // 2, hf.ncol // 2]  # the world origin lies on the seabed
    lo, hi = float(h.min()), float(h.max())
    hf.size = [rx, ry, hi - lo, hf.size[3]]
    hf.userdata = ((h - lo) / (hi - lo)).ravel().tolist()  # rows run from -y to +y
    geom.pos = [0.0, 0.0, lo]


def _clutter_sites(
    rng: np.random.Generator, n: int, floor: _FloorProbe, T_world_vehicle: NDArray
) -> list[NDArray[np.float64]]:
    """Up to n seeded floor points (x, y, z) near the vehicle, outside the keep-out box and walls."""
    origin, R = T_world_vehicle[:2, 3], T_world_vehicle[:2, :2]
    z_ref = floor.height(*origin)
    sites: list[NDArray[np.float64]] = []
    for _ in range(20 * n):  # bounded: a world of walls gets fewer sites, not an endless loop
        # Radius uniform in [0, R]: denser near the vehicle, where the cameras look.
        angle, radius = rng.uniform(-np.pi, np.pi), rng.uniform(0.0, CLUTTER_RADIUS_M)
        xy = origin + radius * np.array([np.cos(angle), np.sin(angle)])
        local = R.T @ (xy - origin)
        if KEEP_OUT_X_M[0] < local[0] < KEEP_OUT_X_M[1] and KEEP_OUT_Y_M[0] < local[1] < KEEP_OUT_Y_M[1]:
            continue
        z = floor.height(*xy)
        if np.isfinite(z) and abs(z - z_ref) < 1.0:  # not on top of a wall or pile
            sites.append(np.array([xy[0], xy[1], z]))
        if len(sites) == n:
            break
    return sites


def _random_rotation(rng: np.random.Generator, tilt_deg: float) -> NDArray[np.float64]:
    """Random yaw, then a tilt of up to `tilt_deg` about a random horizontal axis."""
    axis = rotation_about_axis([0, 0, 1], rng.uniform(0, 2 * np.pi))[:, 0]
    tilt = rotation_about_axis(axis, np.deg2rad(rng.uniform(0, tilt_deg)))
    return tilt @ rotation_about_axis([0, 0, 1], rng.uniform(-np.pi, np.pi))


def _static_geom(spec: mujoco.MjSpec, name: str, R: NDArray, pos: NDArray, **kwargs) -> None:
    """A clutter geom fixed to the world."""
    spec.worldbody.add_geom(name=name, pos=pos, quat=_wxyz(R), group=CLUTTER_GROUP, **kwargs)


def _seabed_rocks(spec: mujoco.MjSpec, rng: np.random.Generator, floor: _FloorProbe, T_wv: NDArray) -> None:
    """Scatter half-buried rocks: convex hulls of jittered ellipsoid points, mostly small."""
    for i, site in enumerate(_clutter_sites(rng, int(rng.integers(60, 80)), floor, T_wv)):
        radius = float(np.clip(rng.lognormal(np.log(0.12), 0.6), 0.04, 0.6))
        axes = radius * np.array([1.0, rng.uniform(0.6, 1.0), rng.uniform(0.35, 0.7)])
        dirs = rng.normal(size=(28, 3))
        points = dirs / np.linalg.norm(dirs, axis=1, keepdims=True) * axes * rng.uniform(0.8, 1.1, (28, 1))
        spec.add_mesh(name=f"rock_{i}", uservert=points.ravel().tolist())  # MuJoCo takes the hull
        shade = rng.uniform(0.7, 1.2)
        pos = site + [0.0, 0.0, -0.4 * axes[2]]
        _static_geom(
            spec,
            f"clutter_rock_{i}",
            _random_rotation(rng, 25),
            pos,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"rock_{i}",
            material="rock",
            rgba=[0.55 * shade, 0.52 * shade, 0.47 * shade, 1.0],
        )


def _polyline(rng: np.random.Generator, start: NDArray, n: int, step: float) -> NDArray[np.float64]:
    """A smoothly wandering n-point path on the floor plane, `step` apart."""
    heading = rng.uniform(0, 2 * np.pi) + np.cumsum(rng.normal(0, 0.25, n))
    steps = step * np.column_stack([np.cos(heading), np.sin(heading)])
    return start[:2] + np.cumsum(steps, axis=0)


def _harbour_chain(
    spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, floor: _FloorProbe, name: str
) -> None:
    """A mooring chain: torus links along a wandering path, alternately flat and on edge."""
    spec.add_mesh(name="chain_link", scale=[0.055, 0.035, 0.035]).make_supertorus(16, 0.3, 1.0, 1.0)
    path = _polyline(rng, site, int(rng.integers(30, 50)), 0.075)
    for j, (a, b) in enumerate(zip(path[:-1], path[1:], strict=True)):
        yaw = np.arctan2(*(b - a)[::-1])
        R = rotation_about_axis([0, 0, 1], yaw) @ rotation_about_axis([1, 0, 0], np.pi / 2 * (j % 2))
        lift = 0.035 * 1.3 if j % 2 else 0.035 * 0.3
        pos = [*(a + b) / 2, floor.height(*(a + b) / 2) + lift]
        _static_geom(
            spec,
            f"{name}_{j}",
            R,
            pos,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname="chain_link",
            material="rust",
        )


def _harbour_rope(
    spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, floor: _FloorProbe, name: str
) -> None:
    """A lost rope: capsules along a wandering path on the floor."""
    r = 0.015
    path = _polyline(rng, site, int(rng.integers(25, 45)), 0.1)
    for j, (a, b) in enumerate(zip(path[:-1], path[1:], strict=True)):
        za, zb = floor.height(*a) + r, floor.height(*b) + r
        _static_geom(
            spec,
            f"{name}_{j}",
            np.eye(3),
            np.zeros(3),
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[a[0], a[1], za, b[0], b[1], zb],
            size=[r, 0, 0],
            material="rope",
        )


# Debris: name -> (geom type, size, material, height of its centre above the floor when lying).
_DEBRIS = {
    "brick": (mujoco.mjtGeom.mjGEOM_BOX, [0.11, 0.055, 0.035], "concrete", 0.035),
    "plank": (mujoco.mjtGeom.mjGEOM_BOX, [0.6, 0.08, 0.015], "wood", 0.015),
    "bottle": (mujoco.mjtGeom.mjGEOM_CAPSULE, [0.035, 0.09, 0], "plastic", 0.035),
    "crate": (mujoco.mjtGeom.mjGEOM_BOX, [0.2, 0.15, 0.12], "wood", 0.12),
}


def _harbour_tyre(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> None:
    """A tyre lying flat, slightly tilted and sunk into the silt."""
    _static_geom(
        spec,
        name,
        _random_rotation(rng, 12),
        site + [0, 0, 0.08],
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="tyre",
        material="rubber",
    )


def _harbour_block(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> None:
    """A concrete block, tilted a little and partly sunk."""
    half = rng.uniform([0.2, 0.2, 0.15], [0.6, 0.4, 0.35])
    _static_geom(
        spec,
        name,
        _random_rotation(rng, 10),
        site + [0, 0, half[2] * 0.85],
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        material="concrete",
    )


def _harbour_debris(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> None:
    """A brick, plank, bottle or crate lying on the floor."""
    kind = list(_DEBRIS)[int(rng.integers(len(_DEBRIS)))]
    gtype, size, material, lift = _DEBRIS[kind]
    R = rotation_about_axis([0, 0, 1], rng.uniform(-np.pi, np.pi))
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        R = R @ rotation_about_axis([0, 1, 0], np.pi / 2)  # bottles lie on their side
    _static_geom(spec, f"{name}_{kind}", R, site + [0, 0, lift], type=gtype, size=size, material=material)


def _harbour_clutter(
    spec: mujoco.MjSpec, rng: np.random.Generator, floor: _FloorProbe, T_wv: NDArray
) -> None:
    """Tyres, concrete blocks, a chain, a rope and debris on the harbour floor."""
    # A tyre: squarish-section supertorus, 0.6 m across and 0.18 m wide.
    spec.add_mesh(name="tyre", scale=[0.21, 0.21, 0.21]).make_supertorus(24, 0.42, 0.5, 1.0)
    plan = ["tyre"] * 5 + ["block"] * 6 + ["chain", "rope"] + ["debris"] * 16
    sites = _clutter_sites(rng, len(plan), floor, T_wv)  # fewer than planned in a walled-in world
    for i, (kind, site) in enumerate(zip(plan, sites, strict=False)):
        name = f"clutter_{kind}_{i}"
        if kind in ("chain", "rope"):
            _HARBOUR_PATHS[kind](spec, rng, site, floor, name)
        else:
            _HARBOUR_PIECES[kind](spec, rng, site, name)


_HARBOUR_PIECES = {"tyre": _harbour_tyre, "block": _harbour_block, "debris": _harbour_debris}
_HARBOUR_PATHS = {"chain": _harbour_chain, "rope": _harbour_rope}


GENERATORS: dict[str, _Generator] = {
    "pool": _Generator(_nothing, _nothing),
    "seabed": _Generator(_seabed_terrain, _seabed_rocks),
    "harbour": _Generator(_nothing, _harbour_clutter),
}


# --- world textures (fixed, committed PNGs) --------------------------------------------------

TEXTURES_DIR = WORLDS_DIR / "textures"
TEXTURE_SEED = 1516  # fixed: the PNGs are committed; per-seed variety comes from terrain and clutter


def _tileable_noise(rng: np.random.Generator, size: int, cells: int) -> NDArray[np.float64]:
    """Seamlessly tiling smooth noise of about unit amplitude on a size x size image."""
    coarse = rng.uniform(-1.0, 1.0, (cells, cells))
    u = np.arange(size) * cells / size
    rows, cols = np.meshgrid(u, u, indexing="ij")
    return map_coordinates(coarse, [rows, cols], order=3, mode="grid-wrap")


def _octaves(rng: np.random.Generator, size: int, cells: Sequence[int], gain: float) -> NDArray[np.float64]:
    """Sum of tileable noise octaves, amplitude falling by `gain` per octave."""
    return sum(gain**i * _tileable_noise(rng, size, c) for i, c in enumerate(cells))


def _to_gray(img: NDArray[np.float64], lo: float, hi: float) -> NDArray[np.uint8]:
    """Scale an image's 1st..99th percentile range to grey levels lo..hi (0..1)."""
    a, b = np.percentile(img, [1, 99])
    return (255 * (lo + (hi - lo) * np.clip((img - a) / (b - a), 0, 1))).astype(np.uint8)


def texture_images(seed: int = TEXTURE_SEED) -> dict[str, NDArray[np.uint8]]:
    """Grey-level, tiling textures (the material colour tints them): sand, silt, rock.

    Stereo needs texture at the scale of a few pixels, which MuJoCo's builtin textures lack:
    these mix octaves from decimetres down to millimetres.
    """
    rng = np.random.default_rng(seed)
    n = 256
    u = np.arange(n) / n
    # Sand (1 m tile): wave ripples of 1/8 m, wobbling, over blotches and grain.
    wobble = _tileable_noise(rng, n, 4)
    ripples = np.sin(2 * np.pi * (8 * u[None, :] + 0.35 * wobble))
    sand = 0.9 * ripples + _octaves(rng, n, (4, 16, 64, 256), 0.6) + 0.5 * rng.normal(size=(n, n))
    # Silt on concrete slabs (2 m tile): mud blotches, fine noise, slab joints at the edges.
    silt = _octaves(rng, n, (3, 8, 32, 128), 0.55) + 0.3 * rng.normal(size=(n, n))
    joint = np.zeros((n, n), dtype=bool)
    joint[:2, :] = joint[:, :2] = True
    silt[joint] = silt.min() - 0.5 * silt.std()
    rock = _octaves(rng, n, (6, 24, 96), 0.7) + 0.4 * rng.normal(size=(n, n))
    return {
        "sand": _to_gray(sand, 0.62, 1.0),
        "silt": _to_gray(silt, 0.45, 1.0),
        "rock": _to_gray(rock, 0.5, 1.0),
    }


def write_textures(out_dir: Path = TEXTURES_DIR) -> list[Path]:
    """Write the world textures as PNGs under out_dir (byte-identical on every run)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, img in texture_images().items():
        path = out_dir / f"{name}.png"
        if not cv2.imwrite(str(path), img):
            raise MarisError("cannot write texture", path)
        paths.append(path)
    return paths


def main() -> None:
    """Command-line entry: regenerate render/worlds/textures/."""
    parser = argparse.ArgumentParser(description="Regenerate the world textures.")
    parser.add_argument("--out", type=Path, default=TEXTURES_DIR, help="output folder")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    for path in write_textures(args.out):
        log.info("wrote %s", path)


if __name__ == "__main__":
    main()
