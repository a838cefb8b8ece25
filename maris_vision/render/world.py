"""World assembly with MjSpec: static environment + seeded terrain/clutter + objects + the robot.

A world file (`render/worlds/<name>.xml`) holds the static environment. Its custom text
`world/generator` names the code that adds what depends on the seed: the seabed's height field
and rocks, the harbour's clutter (the pool has none). Objects become free bodies `obj_1`,
`obj_2`, ... resting on the floor in front of the vehicle, clear of the clutter. The robot
(`render/uvms.xml`) is attached with its names unchanged, so later code finds `vehicle`, joints
and cameras by the names in uvms.xml.

Geom groups: 0 floor and walls (the only geoms placement rays hit), 1 static clutter and
decoration, 2 object visuals, 3 object collision primitives (hidden by default in renders).

The world textures are committed PNGs; `python -m maris_vision.render.world` regenerates them.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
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

from maris_vision.errors import MarisError, one_line
from maris_vision.geometry import make_T, quat_wxyz_from_matrix, rotation_about_axis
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
# A chain or rope ends where the floor departs more than this from its start height: beyond is a
# wall or a pile, which it would otherwise climb.
PATH_STEP_M = 0.3


@dataclass(frozen=True, eq=False)
class ObjectPlacement:
    """An object to put in the world: at `T_world_obj` as given, `ahead` of the vehicle, or seeded.

    `ahead` is (x, y, yaw) in the vehicle's heading frame (m, m, rad): the object in its resting
    pose, turned by yaw and lowered onto the floor at (x, y), as a seeded object is placed.
    """

    object: str | Path | ObjectModel
    T_world_obj: NDArray[np.float64] | None = None
    ahead: tuple[float, float, float] | None = None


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
    # NumPy's own message for a negative seed speaks of its generator, not of the seed given here.
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise MarisError(f"seed must be a non-negative integer, got {seed!r}")
    path = world_file(world)
    spec = _load_spec(path)
    generator = _generator(spec, path)
    try:
        generator.terrain(spec, np.random.default_rng([seed, 0]))
    except ValueError as exc:  # the world file lacks what its generator needs
        raise MarisError(f"{GENERATOR_TEXT}: {exc}", path) from exc
    floor = _FloorProbe(_compile(spec, path))
    T_world_vehicle = _vehicle_pose(vehicle_pose, floor, path)
    clutter = generator.clutter(spec, np.random.default_rng([seed, 1]), floor, T_world_vehicle)
    placements = [o if isinstance(o, ObjectPlacement) else ObjectPlacement(o) for o in objects]
    models = [p.object if isinstance(p.object, ObjectModel) else load_object(p.object) for p in placements]
    poses = _place_objects(models, placements, floor, T_world_vehicle, clutter, seed, path)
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


def _load_spec(path: Path) -> mujoco.MjSpec:
    """Parse an MJCF file into a spec, or MarisError naming the file."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo raises ValueError; keep any parser error one line
        raise MarisError(f"MuJoCo cannot load it: {one_line(exc)}", path) from exc


def _compile(spec: mujoco.MjSpec, path: Path, robot_xml: Path | None = None) -> mujoco.MjModel:
    """Compile a spec, or MarisError naming the world file (and robot) with MuJoCo's message."""
    try:
        return spec.compile()
    except Exception as exc:
        robot = f" with robot {robot_xml}" if robot_xml else ""
        raise MarisError(f"MuJoCo cannot compile it{robot}: {one_line(exc)}", path) from exc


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
            raise MarisError(f"cannot attach the robot: {one_line(exc)}", robot_xml) from exc
        flat = spec.copy()
    vehicle = flat.body("vehicle")
    if vehicle is None:
        raise MarisError("the robot has no body named 'vehicle'", robot_xml)
    vehicle.pos = T_world_vehicle[:3, 3]
    vehicle.quat = quat_wxyz_from_matrix(T_world_vehicle[:3, :3])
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


def _hull_xy(points: NDArray) -> NDArray[np.float64]:
    """Counter-clockwise convex polygon of (N, 3) world points seen from above."""
    xy = np.asarray(points, dtype=float)[:, :2]
    return xy[ConvexHull(xy).vertices]


def _footprint(model: ObjectModel, T: NDArray) -> NDArray[np.float64]:
    """Counter-clockwise convex polygon of an object's vertices seen from above."""
    return _hull_xy(model.vertices @ T[:3, :3].T + T[:3, 3])


def _separated(p: NDArray, q: NDArray, gap: float) -> bool:
    """Whether two convex polygons are at least `gap` apart along some edge normal (SAT)."""
    edges = np.concatenate([np.roll(p, -1, axis=0) - p, np.roll(q, -1, axis=0) - q])
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    a, b = p @ normals.T, q @ normals.T
    return bool(np.any((a.max(axis=0) + gap <= b.min(axis=0)) | (b.max(axis=0) + gap <= a.min(axis=0))))


def _clear(footprint: NDArray, taken: Sequence[NDArray], gap: float) -> bool:
    """Whether a footprint is at least `gap` from all taken ones (bounding boxes first: most are far)."""
    lo, hi = footprint.min(axis=0) - gap, footprint.max(axis=0) + gap
    near = (q for q in taken if np.all(q.max(axis=0) > lo) and np.all(q.min(axis=0) < hi))
    return all(_separated(footprint, q, gap) for q in near)


def _heading(T_world_vehicle: NDArray) -> tuple[float, NDArray[np.float64]]:
    """Yaw of the vehicle and the 2x2 rotation of its heading frame (the vehicle frame made level).

    Placement and clutter use it, not the vehicle's rotation, so that a pitched or rolled vehicle
    still gets its objects ahead and its keep-out box on the floor in front of it.
    """
    yaw = float(np.arctan2(T_world_vehicle[1, 0], T_world_vehicle[0, 0]))
    return yaw, rotation_about_axis([0, 0, 1], yaw)[:2, :2]


def _yawed(model: ObjectModel, xy: NDArray, yaw: float) -> NDArray[np.float64]:
    """The object's resting orientation turned by `yaw`, at (x, y) and height 0."""
    return make_T(rotation_about_axis([0, 0, 1], yaw) @ model.R_rest, [xy[0], xy[1], 0.0])


def _ahead_pose(model: ObjectModel, T_world_vehicle: NDArray, ahead: Sequence[float]) -> NDArray[np.float64]:
    """The object at rest at height 0, at (x, y, yaw) = `ahead` in the vehicle's heading frame."""
    yaw_v, R_v = _heading(T_world_vehicle)
    return _yawed(model, T_world_vehicle[:2, 3] + R_v @ np.asarray(ahead[:2]), yaw_v + ahead[2])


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


def _fit(
    model: ObjectModel, T: NDArray, floor: _FloorProbe, taken: list[NDArray]
) -> NDArray[np.float64] | None:
    """T lowered onto the floor, its footprint added to `taken`; None if it is not clear of them."""
    footprint = _footprint(model, T)
    if not _clear(footprint, taken, PLACE_GAP_M):
        return None
    T = _lower_onto_floor(model, T, floor)
    if T is not None:
        taken.append(footprint)
    return T


def _given_pose(placement: ObjectPlacement, k: int, path: Path) -> NDArray[np.float64] | None:
    """A placement's T_world_obj (None if it has none), after checking it and its `ahead`."""
    if placement.ahead is not None:
        ahead = np.asarray(placement.ahead, dtype=float)
        if placement.T_world_obj is not None or ahead.shape != (3,) or not np.all(np.isfinite(ahead)):
            raise MarisError(
                f"object {k}: ahead must be 3 finite numbers (x, y, yaw), and no T_world_obj with it", path
            )
    if placement.T_world_obj is None:
        return None
    T = np.asarray(placement.T_world_obj, dtype=float)
    if T.shape != (4, 4):
        raise MarisError(f"object {k}: T_world_obj must be 4x4, got shape {T.shape}", path)
    return T


def _place_objects(
    models: list[ObjectModel],
    placements: list[ObjectPlacement],
    floor: _FloorProbe,
    T_world_vehicle: NDArray,
    clutter: list[NDArray],
    seed: int,
    path: Path,
) -> list[NDArray[np.float64]]:
    """Poses for all objects: given ones as they are, then those placed `ahead`, then seeded ones.

    Objects placed here start clear of the clutter's footprints and of the objects before them:
    the floor probe sees only the floor and walls, so clutter under an object would go unnoticed.
    """
    poses = [_given_pose(p, k, path) for k, p in enumerate(placements, start=1)]
    taken = list(clutter) + [_footprint(m, T) for m, T in zip(models, poses, strict=True) if T is not None]
    for i, (model, placement) in enumerate(zip(models, placements, strict=True)):
        if placement.ahead is not None:
            poses[i] = _fit(model, _ahead_pose(model, T_world_vehicle, placement.ahead), floor, taken)
            if poses[i] is None:
                raise MarisError(
                    f"object {i + 1} ({model.name}) at ahead={tuple(placement.ahead)}: no floor under it, "
                    "or it overlaps clutter or another object",
                    path,
                )
    rng = np.random.default_rng([seed, 2])
    for i, model in enumerate(models):
        for _ in range(PLACE_ATTEMPTS if poses[i] is None else 0):
            ahead = (rng.uniform(*PLACE_X_M), rng.uniform(*PLACE_Y_M), rng.uniform(-np.pi, np.pi))
            poses[i] = _fit(model, _ahead_pose(model, T_world_vehicle, ahead), floor, taken)
            if poses[i] is not None:
                break
        if poses[i] is None:
            raise MarisError(f"no room for object {i + 1} ({model.name}) in front of the vehicle", path)
    return poses


def _add_object(spec: mujoco.MjSpec, k: int, model: ObjectModel, T: NDArray) -> ObjectInstance:
    """Add object k as a free body with explicit mass properties, visual mesh and collision set."""
    name = f"obj_{k}"
    body = spec.worldbody.add_body(name=name, pos=T[:3, 3], quat=quat_wxyz_from_matrix(T[:3, :3]))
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
            quat=quat_wxyz_from_matrix(prim.T_obj_geom[:3, :3]),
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


# --- seeded terrain and clutter --------------------------------------------------------------
# Clutter generators return the footprints (convex polygons seen from above, world x, y) of what
# they add, so that objects can be placed clear of it.


@dataclass(frozen=True)
class _Generator:
    """What a world adds from its seed: terrain (before the floor is probed), then clutter."""

    terrain: Callable[[mujoco.MjSpec, np.random.Generator], None]
    clutter: Callable[[mujoco.MjSpec, np.random.Generator, _FloorProbe, NDArray], list[NDArray]]


def _no_terrain(_spec: mujoco.MjSpec, _rng: np.random.Generator) -> None:
    """A terrain step that adds nothing."""


def _no_clutter(
    _spec: mujoco.MjSpec, _rng: np.random.Generator, _floor: _FloorProbe, _T_wv: NDArray
) -> list[NDArray]:
    """A clutter step that adds nothing."""
    return []


def _generator(spec: mujoco.MjSpec, path: Path) -> _Generator:
    """The generator a world file names in its `world/generator` custom text (none: nothing)."""
    text = next((t for t in spec.texts if t.name == GENERATOR_TEXT), None)
    if text is None:
        return _Generator(_no_terrain, _no_clutter)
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


def _in_keep_out(xy: NDArray, T_world_vehicle: NDArray, margin: float) -> bool:
    """Whether a floor point lies in the keep-out box grown by `margin` on every side."""
    _, R = _heading(T_world_vehicle)
    x, y = R.T @ (np.asarray(xy) - T_world_vehicle[:2, 3])
    inside_x = KEEP_OUT_X_M[0] - margin < x < KEEP_OUT_X_M[1] + margin
    return inside_x and KEEP_OUT_Y_M[0] - margin < y < KEEP_OUT_Y_M[1] + margin


def _clutter_sites(
    rng: np.random.Generator, reaches: Sequence[float], floor: _FloorProbe, T_world_vehicle: NDArray
) -> list[NDArray[np.float64]]:
    """Seeded floor points (x, y, z) near the vehicle, one per reach, away from walls and piles.

    The i-th site is at least `reaches[i]` (how far its piece extends from it) outside the keep-out
    box. A world of walls may give fewer sites than asked: the attempts are bounded.
    """
    origin = T_world_vehicle[:2, 3]
    z_ref = floor.height(*origin)
    sites: list[NDArray[np.float64]] = []
    for _ in range(20 * len(reaches)):
        if len(sites) == len(reaches):
            break
        # Radius uniform in [0, R]: denser near the vehicle, where the cameras look.
        angle, radius = rng.uniform(-np.pi, np.pi), rng.uniform(0.0, CLUTTER_RADIUS_M)
        xy = origin + radius * np.array([np.cos(angle), np.sin(angle)])
        if _in_keep_out(xy, T_world_vehicle, reaches[len(sites)]):
            continue
        z = floor.height(*xy)
        if np.isfinite(z) and abs(z - z_ref) < 1.0:  # not on top of a wall or pile
            sites.append(np.array([xy[0], xy[1], z]))
    return sites


def _random_rotation(rng: np.random.Generator, tilt_deg: float) -> NDArray[np.float64]:
    """Random yaw, then a tilt of up to `tilt_deg` about a random horizontal axis."""
    axis = rotation_about_axis([0, 0, 1], rng.uniform(0, 2 * np.pi))[:, 0]
    tilt = rotation_about_axis(axis, np.deg2rad(rng.uniform(0, tilt_deg)))
    return tilt @ rotation_about_axis([0, 0, 1], rng.uniform(-np.pi, np.pi))


def _box_corners(half: Sequence[float]) -> NDArray[np.float64]:
    """The 8 corners of a box with half-sizes `half`, about its centre."""
    return np.array(list(itertools.product(*((-h, h) for h in half))), dtype=float)


def _mesh_points(mesh: mujoco.MjsMesh) -> NDArray[np.float64]:
    """A spec mesh's vertices, scaled, in its geom's frame."""
    return np.reshape(mesh.uservert, (-1, 3)) * np.asarray(mesh.scale)


def _reach(points: NDArray) -> float:
    """How far points lie from their frame's origin: a bound on their horizontal distance in any pose."""
    return float(np.linalg.norm(points, axis=1).max())


def _static_geom(
    spec: mujoco.MjSpec, name: str, R: NDArray, pos: NDArray, points: NDArray, **kwargs
) -> NDArray[np.float64]:
    """A clutter geom fixed to the world; returns its footprint, the hull of `points` (geom frame)."""
    spec.worldbody.add_geom(name=name, pos=pos, quat=quat_wxyz_from_matrix(R), group=CLUTTER_GROUP, **kwargs)
    return _hull_xy(points @ np.asarray(R).T + pos)


ROCK_RADIUS_M = (0.04, 0.6)
ROCK_JITTER = (0.8, 1.1)  # radial scale of a rock's points about its ellipsoid


def _seabed_rocks(
    spec: mujoco.MjSpec, rng: np.random.Generator, floor: _FloorProbe, T_wv: NDArray
) -> list[NDArray]:
    """Scatter half-buried rocks: convex hulls of jittered ellipsoid points, mostly small."""
    reach = ROCK_RADIUS_M[1] * ROCK_JITTER[1]  # the farthest a rock's point lies from its site
    footprints = []
    for i, site in enumerate(_clutter_sites(rng, [reach] * int(rng.integers(60, 80)), floor, T_wv)):
        radius = float(np.clip(rng.lognormal(np.log(0.12), 0.6), *ROCK_RADIUS_M))
        axes = radius * np.array([1.0, rng.uniform(0.6, 1.0), rng.uniform(0.35, 0.7)])
        dirs = rng.normal(size=(28, 3))
        unit = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
        points = unit * axes * rng.uniform(*ROCK_JITTER, (28, 1))
        spec.add_mesh(name=f"rock_{i}", uservert=points.ravel().tolist())  # MuJoCo takes the hull
        shade = rng.uniform(0.7, 1.2)
        footprint = _static_geom(
            spec,
            f"clutter_rock_{i}",
            _random_rotation(rng, 25),
            site + [0.0, 0.0, -0.4 * axes[2]],
            points,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"rock_{i}",
            material="rock",
            rgba=[0.55 * shade, 0.52 * shade, 0.47 * shade, 1.0],
        )
        footprints.append(footprint)
    return footprints


def _floor_path(
    rng: np.random.Generator,
    site: NDArray,
    n: int,
    step: float,
    reach: float,
    floor: _FloorProbe,
    T_world_vehicle: NDArray,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Up to n points (x, y) of a smoothly wandering path from `site`, `step` apart, and their floor heights.

    The path ends before its first point off the floor, more than PATH_STEP_M above or below the
    site, or within `reach` + step/2 of the keep-out box: every point of a kept segment, being
    within step/2 of one of its ends, is then at least `reach` outside the box.
    """
    heading = rng.uniform(0, 2 * np.pi) + np.cumsum(rng.normal(0, 0.25, n))
    xy = site[:2] + np.cumsum(step * np.column_stack([np.cos(heading), np.sin(heading)]), axis=0)
    z = floor.heights(xy)
    kept = np.abs(z - site[2]) <= PATH_STEP_M  # False where there is no floor (NaN)
    kept &= [not _in_keep_out(p, T_world_vehicle, reach + step / 2) for p in xy]
    end = n if kept.all() else int(np.argmin(kept))
    return xy[:end], z[:end]


def _harbour_chain(
    spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, floor: _FloorProbe, T_wv: NDArray, name: str
) -> list[NDArray]:
    """A mooring chain: torus links along a wandering path, alternately flat and on edge."""
    link = spec.add_mesh(name="chain_link", scale=[0.055, 0.035, 0.035])
    link.make_supertorus(16, 0.3, 1.0, 1.0)
    points = _mesh_points(link)
    xy, z = _floor_path(rng, site, int(rng.integers(30, 50)), 0.075, _reach(points), floor, T_wv)
    footprints = []
    for j in range(len(xy) - 1):
        a, b = xy[j], xy[j + 1]
        R = rotation_about_axis([0, 0, 1], np.arctan2(*(b - a)[::-1])) @ rotation_about_axis(
            [1, 0, 0], np.pi / 2 * (j % 2)
        )
        lift = 0.035 * 1.3 if j % 2 else 0.035 * 0.3
        pos = np.array([*(a + b) / 2, (z[j] + z[j + 1]) / 2 + lift])
        footprints.append(
            _static_geom(
                spec,
                f"{name}_{j}",
                R,
                pos,
                points,
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname="chain_link",
                material="rust",
            )
        )
    return footprints


def _harbour_rope(
    spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, floor: _FloorProbe, T_wv: NDArray, name: str
) -> list[NDArray]:
    """A lost rope: capsules along a wandering path on the floor."""
    r = 0.015
    corners = _box_corners([r, r, r])  # about each end: a capsule's bounding box reaches this far
    xy, z = _floor_path(rng, site, int(rng.integers(25, 45)), 0.1, _reach(corners), floor, T_wv)
    ends = np.column_stack([xy, z + r])
    return [
        _static_geom(
            spec,
            f"{name}_{j}",
            np.eye(3),
            np.zeros(3),
            np.vstack([a + corners, b + corners]),
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[*a, *b],
            size=[r, 0, 0],
            material="rope",
        )
        for j, (a, b) in enumerate(itertools.pairwise(ends))
    ]


# Debris: name -> (geom type, size, material, height of its centre above the floor when lying).
_DEBRIS = {
    "brick": (mujoco.mjtGeom.mjGEOM_BOX, [0.11, 0.055, 0.035], "concrete", 0.035),
    "plank": (mujoco.mjtGeom.mjGEOM_BOX, [0.6, 0.08, 0.015], "wood", 0.015),
    "bottle": (mujoco.mjtGeom.mjGEOM_CAPSULE, [0.035, 0.09, 0], "plastic", 0.035),
    "crate": (mujoco.mjtGeom.mjGEOM_BOX, [0.2, 0.15, 0.12], "wood", 0.12),
}
BLOCK_HALF_M = ((0.2, 0.2, 0.15), (0.6, 0.4, 0.35))  # range of a concrete block's half-sizes


def _debris_corners(gtype: mujoco.mjtGeom, size: Sequence[float]) -> NDArray[np.float64]:
    """Corners of the box bounding a debris box or capsule (MuJoCo's size convention)."""
    return _box_corners(size if gtype == mujoco.mjtGeom.mjGEOM_BOX else [size[0], size[0], size[0] + size[1]])


def _harbour_tyre(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> NDArray:
    """A tyre lying flat, slightly tilted and sunk into the silt."""
    return _static_geom(
        spec,
        name,
        _random_rotation(rng, 12),
        site + [0, 0, 0.08],
        _mesh_points(spec.mesh("tyre")),
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="tyre",
        material="rubber",
    )


def _harbour_block(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> NDArray:
    """A concrete block, tilted a little and partly sunk."""
    half = rng.uniform(*BLOCK_HALF_M)
    return _static_geom(
        spec,
        name,
        _random_rotation(rng, 10),
        site + [0, 0, half[2] * 0.85],
        _box_corners(half),
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        material="concrete",
    )


def _harbour_debris(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> NDArray:
    """A brick, plank, bottle or crate lying on the floor."""
    kind = list(_DEBRIS)[int(rng.integers(len(_DEBRIS)))]
    gtype, size, material, lift = _DEBRIS[kind]
    R = rotation_about_axis([0, 0, 1], rng.uniform(-np.pi, np.pi))
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        R = R @ rotation_about_axis([0, 1, 0], np.pi / 2)  # bottles lie on their side
    corners = _debris_corners(gtype, size)
    pos = site + [0, 0, lift]
    return _static_geom(spec, f"{name}_{kind}", R, pos, corners, type=gtype, size=size, material=material)


def _harbour_clutter(
    spec: mujoco.MjSpec, rng: np.random.Generator, floor: _FloorProbe, T_wv: NDArray
) -> list[NDArray]:
    """Tyres, concrete blocks, a chain, a rope and debris on the harbour floor."""
    # A tyre: squarish-section supertorus, 0.6 m across and 0.18 m wide.
    tyre = spec.add_mesh(name="tyre", scale=[0.21, 0.21, 0.21])
    tyre.make_supertorus(24, 0.42, 0.5, 1.0)
    # How far each kind extends from its site; a chain or rope is cut at the keep-out box instead.
    reach = {
        "tyre": _reach(_mesh_points(tyre)),
        "block": float(np.linalg.norm(BLOCK_HALF_M[1])),
        "debris": max(_reach(_debris_corners(gtype, size)) for gtype, size, _, _ in _DEBRIS.values()),
        "chain": 0.0,
        "rope": 0.0,
    }
    plan = ["tyre"] * 5 + ["block"] * 6 + ["chain", "rope"] + ["debris"] * 16
    sites = _clutter_sites(rng, [reach[kind] for kind in plan], floor, T_wv)  # fewer if walled in
    footprints = []
    for i, (kind, site) in enumerate(zip(plan, sites, strict=False)):
        name = f"clutter_{kind}_{i}"
        if kind in _HARBOUR_PATHS:
            footprints += _HARBOUR_PATHS[kind](spec, rng, site, floor, T_wv, name)
        else:
            footprints.append(_HARBOUR_PIECES[kind](spec, rng, site, name))
    return footprints


_HARBOUR_PIECES = {"tyre": _harbour_tyre, "block": _harbour_block, "debris": _harbour_debris}
_HARBOUR_PATHS = {"chain": _harbour_chain, "rope": _harbour_rope}


GENERATORS: dict[str, _Generator] = {
    "pool": _Generator(_no_terrain, _no_clutter),
    "seabed": _Generator(_seabed_terrain, _seabed_rocks),
    "harbour": _Generator(_no_terrain, _harbour_clutter),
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
