"""Object placement: where objects go in a world, resting on its floor and clear of its clutter.

An object is placed as given (`ObjectPlacement.T_world_obj`), `ahead` of the vehicle in its
heading frame, or seeded in front of the vehicle within the arm's reach. Every placed object is
turned in its resting pose and lowered onto the floor, which `FloorProbe` finds by vertical rays
against the floor and walls (geom group 0); footprints (convex polygons seen from above) keep
objects apart from each other and from the clutter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from maris_vision.errors import MarisError, plain_numbers
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import ObjectModel
from maris_vision.render.geom_groups import FLOOR_GROUP

# Where unposed objects go, in the vehicle's heading frame (within the arm's reach).
# In view of the stereo pair (pitched 50 deg down) from the default 1.4 m hover, and within arm reach
# once the vehicle descends.
PLACE_X_M = (1.3, 1.9)
PLACE_Y_M = (-0.3, 0.3)
# Gap left under an object so it starts clear of the floor: the floor is probed at the object's
# vertices only, and a seabed bump between them can rise a few millimetres above the probe.
PLACE_CLEARANCE_M = 0.002
PLACE_GAP_M = 0.02  # gap between object footprints
PLACE_ATTEMPTS = 300


class PlacementError(MarisError):
    """An object placed `ahead` that does not fit there: no floor under it, or it overlaps clutter or another object.

    Its own type so that a caller that drew the place from a seed (the dataset generator) can draw
    again, while a place a user gave stays an error.
    """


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


class FloorProbe:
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


def hull_xy(points: NDArray) -> NDArray[np.float64]:
    """Counter-clockwise convex polygon of (N, 3) world points seen from above."""
    xy = np.asarray(points, dtype=float)[:, :2]
    return xy[ConvexHull(xy).vertices]


def _footprint(model: ObjectModel, T: NDArray) -> NDArray[np.float64]:
    """Counter-clockwise convex polygon of an object's vertices seen from above."""
    return hull_xy(model.vertices @ T[:3, :3].T + T[:3, 3])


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


def heading_frame(T_world_vehicle: NDArray) -> tuple[float, NDArray[np.float64]]:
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
    yaw_v, R_v = heading_frame(T_world_vehicle)
    return _yawed(model, T_world_vehicle[:2, 3] + R_v @ np.asarray(ahead[:2]), yaw_v + ahead[2])


def _lower_onto_floor(model: ObjectModel, T: NDArray, floor: FloorProbe) -> NDArray[np.float64] | None:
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
    model: ObjectModel, T: NDArray, floor: FloorProbe, taken: list[NDArray]
) -> tuple[NDArray[np.float64] | None, str]:
    """(T lowered onto the floor, its footprint added to `taken`; "") or (None, why it does not fit)."""
    footprint = _footprint(model, T)
    if not _clear(footprint, taken, PLACE_GAP_M):
        return None, "it overlaps clutter or another object"
    T = _lower_onto_floor(model, T, floor)
    if T is None:
        return None, "no floor under all of it"
    taken.append(footprint)
    return T, ""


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


def place_objects(
    models: list[ObjectModel],
    placements: list[ObjectPlacement],
    floor: FloorProbe,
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
            poses[i], why = _fit(model, _ahead_pose(model, T_world_vehicle, placement.ahead), floor, taken)
            if poses[i] is None:
                raise PlacementError(f"object {i + 1} ({model.name}) at ahead (x, y, yaw) = {plain_numbers(placement.ahead)} m, m, rad: {why}", path)
    rng = np.random.default_rng([seed, 2])
    for i, model in enumerate(models):
        for _ in range(PLACE_ATTEMPTS if poses[i] is None else 0):
            ahead = (rng.uniform(*PLACE_X_M), rng.uniform(*PLACE_Y_M), rng.uniform(-np.pi, np.pi))
            poses[i], _ = _fit(model, _ahead_pose(model, T_world_vehicle, ahead), floor, taken)
            if poses[i] is not None:
                break
        if poses[i] is None:
            raise MarisError(f"no room for object {i + 1} ({model.name}) in front of the vehicle", path)
    return poses

