"""World assembly with MjSpec: static environment + seeded terrain/clutter + objects + the robot.

A world file (`render/worlds/<name>.xml`) holds the static environment. Its custom text
`world/generator` names the code that adds what depends on the seed (`scenery`): the seabed's
height field and rocks, the harbour's clutter (the pool has none). Objects become free bodies
`obj_1`, `obj_2`, ... resting on the floor in front of the vehicle, clear of the clutter
(`placement`). The robot (`render/uvms.xml`) is attached with its names unchanged, so later code
finds `vehicle`, joints and cameras by the names in uvms.xml. Geom groups: see `geom_groups`.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.errors import MarisError, one_line
from maris_vision.geometry import make_T, quat_wxyz_from_matrix
from maris_vision.objects.model import ObjectModel, load_object
from maris_vision.paths import UVMS_XML, WORLDS_DIR
from maris_vision.render.geom_groups import COLLISION_GROUP, OBJECT_GROUP
from maris_vision.render.placement import FloorProbe, ObjectInstance, ObjectPlacement, place_objects
from maris_vision.render.scenery import GENERATOR_TEXT, generator_for
from maris_vision.robot import STOWED_POSTURE

log = logging.getLogger(__name__)

HOVER_ALTITUDE_M = 1.4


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
    generator = generator_for(spec, path)
    try:
        generator.terrain(spec, np.random.default_rng([seed, 0]))
    except ValueError as exc:  # the world file lacks what its generator needs
        raise MarisError(f"{GENERATOR_TEXT}: {exc}", path) from exc
    floor = FloorProbe(_compile(spec, path))
    T_world_vehicle = _vehicle_pose(vehicle_pose, floor, path)
    clutter = generator.clutter(spec, np.random.default_rng([seed, 1]), floor, T_world_vehicle)
    placements = [o if isinstance(o, ObjectPlacement) else ObjectPlacement(o) for o in objects]
    models = [p.object if isinstance(p.object, ObjectModel) else load_object(p.object) for p in placements]
    poses = place_objects(models, placements, floor, T_world_vehicle, clutter, seed, path)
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


def _vehicle_pose(pose: NDArray | None, floor: FloorProbe, path: Path) -> NDArray[np.float64]:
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


# --- objects as bodies -----------------------------------------------------------------------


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


def vehicle_lamps(model: mujoco.MjModel) -> list[int]:
    """The model's lights mounted on the vehicle body, in model order."""
    vehicle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "vehicle")
    return [i for i in range(model.nlight) if model.light_bodyid[i] == vehicle]
