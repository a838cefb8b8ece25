"""BOP-stereo datasets: writer and lazy reader of the BOP format with a per-camera suffix.

The layout is BOP's (https://github.com/thodan/bop_toolkit/blob/master/docs/bop_datasets_format.md)
with every per-camera file suffixed `_left` / `_right`:

    DIR/camera_rig.yaml                        the rig (`StereoRig.save`)
    DIR/models/obj_NNNNNN.ply, models_info.json
    DIR/SPLIT/SCENE/rgb_C/IMID.png             BGR on disk
    DIR/SPLIT/SCENE/depth_C/IMID.png           uint16, units of DEPTH_SCALE_MM; 0 = no depth
    DIR/SPLIT/SCENE/mask_C/IMID_GTID.png, mask_visib_C/IMID_GTID.png, mask_arm_C/IMID.png
    DIR/SPLIT/SCENE/scene_camera_C.json, scene_gt_C.json, scene_gt_info_C.json
    DIR/SPLIT/SCENE/scene_robot.json           water, lighting, robot state per image (SI)
    DIR/SPLIT/SCENE/scene_done.json            written last: the scene is complete

BOP's files are in millimetres; this module is the only place that converts. Everything in memory
(arguments, returned values) is SI: metres, radians, 4x4 `T_a_b` transforms.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import shutil
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, NamedTuple, TypeVar

import cv2
import msgspec
import numpy as np
import trimesh
from numpy.typing import NDArray

from maris_vision.errors import MarisError
from maris_vision.geometry import make_T
from maris_vision.objects.model import ObjectModel, load_object
from maris_vision.objects.symmetry import ContinuousSymmetry, MeshSymmetries
from maris_vision.perception.frame import LiveFrame
from maris_vision.render.stereo import LIGHTING_MODES
from maris_vision.rig import SIDES, StereoRig

log = logging.getLogger(__name__)

MM_PER_M = 1000.0
# Depth PNG unit in mm: 0.1 mm resolves the 0.05 mm round trip and reaches 6553.5 mm in uint16.
DEPTH_SCALE_MM = 0.1
RIG_FILE = "camera_rig.yaml"
MODELS_DIR = "models"
MODELS_INFO_FILE = "models_info.json"
DONE_FILE = "scene_done.json"
ROBOT_FILE = "scene_robot.json"
ROBOT_KEYS = ("stamp_ns", "joint_names", "joint_angles", "T_world_vehicle_nav", "T_world_vehicle_true")
EMPTY_BBOX = [-1, -1, -1, -1]

# The JSON schema, shared by writer and reader; msgspec checks it on reading and names the place
# of a mismatch (unknown fields are ignored, as BOP readers do).
_Vec3 = Annotated[list[float], msgspec.Meta(min_length=3, max_length=3)]
_Vec9 = Annotated[list[float], msgspec.Meta(min_length=9, max_length=9)]
_Vec16 = Annotated[list[float], msgspec.Meta(min_length=16, max_length=16)]
_Box = Annotated[list[int], msgspec.Meta(min_length=4, max_length=4)]


class _Camera(msgspec.Struct):
    cam_K: _Vec9
    cam_R_w2c: _Vec9
    cam_t_w2c: _Vec3  # mm
    depth_scale: float  # mm per depth PNG unit


class _Gt(msgspec.Struct):
    obj_id: int
    cam_R_m2c: _Vec9
    cam_t_m2c: _Vec3  # mm


class _GtInfo(msgspec.Struct):
    bbox_obj: _Box
    bbox_visib: _Box
    px_count_all: int
    px_count_valid: int
    px_count_visib: int
    visib_fract: float


class _RobotImage(msgspec.Struct):
    stamp_ns: int
    joint_names: list[str]
    joint_angles: list[float]  # rad
    T_world_vehicle_nav: _Vec16  # m
    T_world_vehicle_true: _Vec16  # m


class _SceneRobot(msgspec.Struct, omit_defaults=True):
    water: dict[str, Any]
    lighting: str
    # Free-form so that keys beyond _RobotImage's (a caller's extras) survive; each is checked on reading.
    images: dict[int, dict[str, Any]]
    # Written only when given, so scenes without them keep their bytes.
    world: str | None = None
    randomisation: dict[str, Any] | None = None


class _SymmetryContinuous(msgspec.Struct):
    axis: _Vec3
    offset: _Vec3  # mm


class _ModelInfo(msgspec.Struct):
    diameter: float  # mm, as all lengths here
    min_x: float
    min_y: float
    min_z: float
    size_x: float
    size_y: float
    size_z: float
    symmetries_continuous: list[_SymmetryContinuous] = []
    symmetries_discrete: list[_Vec16] = []  # row-major 4x4, translation in mm


class _Done(msgspec.Struct):
    frames: int


_T = TypeVar("_T")


# ---------------------------------------------------------------------------------------------
# Models


@dataclass(frozen=True)
class ObjectEntry:
    """One object of models_info.json, in SI: BOP diameter, bounding box and symmetries (metres)."""

    diameter_m: float
    min_m: NDArray[np.float64]  # (3,) smallest vertex coordinates
    size_m: NDArray[np.float64]  # (3,) vertex bounding-box size
    symmetries_continuous: list[ContinuousSymmetry]
    symmetries_discrete: list[NDArray[np.float64]]  # 4x4, translation in metres

    @classmethod
    def from_model(cls, model: ObjectModel) -> ObjectEntry:
        """The entry of an object model (bounding box of its vertices, as BOP computes it)."""
        v = np.asarray(model.vertices, dtype=float)
        return cls(
            diameter_m=float(model.diameter_m),
            min_m=v.min(axis=0),
            size_m=v.max(axis=0) - v.min(axis=0),
            symmetries_continuous=list(model.symmetries_continuous),
            symmetries_discrete=[np.asarray(T, dtype=float) for T in model.symmetries_discrete],
        )

    def _to_bop(self) -> _ModelInfo:
        """The models_info.json record (millimetres)."""
        lo, size = (self.min_m * MM_PER_M).tolist(), (self.size_m * MM_PER_M).tolist()
        return _ModelInfo(
            self.diameter_m * MM_PER_M, *lo, *size,
            symmetries_continuous=[
                _SymmetryContinuous(_flat(s.axis), _flat(np.asarray(s.offset) * MM_PER_M))
                for s in self.symmetries_continuous
            ],
            symmetries_discrete=[_flat(_T_to_mm(T)) for T in self.symmetries_discrete],
        )  # fmt: skip

    @classmethod
    def _from_bop(cls, info: _ModelInfo) -> ObjectEntry:
        """The entry of a models_info.json record."""
        return cls(
            diameter_m=info.diameter / MM_PER_M,
            min_m=np.array([info.min_x, info.min_y, info.min_z]) / MM_PER_M,
            size_m=np.array([info.size_x, info.size_y, info.size_z]) / MM_PER_M,
            symmetries_continuous=[
                ContinuousSymmetry(np.array(s.axis), np.array(s.offset) / MM_PER_M) for s in info.symmetries_continuous
            ],
            symmetries_discrete=[_T_from_mm(np.reshape(T, (4, 4))) for T in info.symmetries_discrete],
        )


def write_models(out_dir: str | Path, models: Sequence[ObjectModel]) -> None:
    """Write `out_dir/models/`: one PLY per model (millimetres) and models_info.json; ids are 1..N in order.

    `out_dir` is the dataset directory.
    """
    models_dir = Path(out_dir) / MODELS_DIR
    models_dir.mkdir(parents=True, exist_ok=True)
    info = {}
    for obj_id, model in enumerate(models, start=1):
        mesh = trimesh.Trimesh(np.asarray(model.vertices) * MM_PER_M, model.faces, process=False)
        # Binary PLY with float x/y/z and uchar/int faces: the types bop_toolkit's load_ply reads.
        _write_atomic(models_dir / f"obj_{obj_id:06d}.ply", mesh.export(file_type="ply", encoding="binary"))
        info[obj_id] = ObjectEntry.from_model(model)._to_bop()
    _write_json(models_dir / MODELS_INFO_FILE, info)
    log.info("wrote %d object models to %s", len(info), models_dir)


def write_rig(out_dir: str | Path, rig: StereoRig) -> None:
    """Write the rig of the dataset to `out_dir/camera_rig.yaml` (atomically)."""
    path = Path(out_dir) / RIG_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp_{path.name}")  # keeps the .yaml suffix FileStorage picks its format by
    rig.save(tmp)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------------
# Writer


@dataclass
class FrameAnnotation:
    """Ground truth of one camera image: camera pose, intrinsics, object instances, arm pixels.

    The per-instance lists run in parallel; an instance's GT id is its index in them.
    """

    T_cam_world: NDArray[np.float64]  # 4x4, metres, optical frame
    K: NDArray[np.float64]  # 3x3
    obj_ids: list[int]
    T_cam_obj: list[NDArray[np.float64]]  # 4x4, metres
    mask_visib: list[NDArray[np.bool_]]  # HxW, the visible part
    mask_all: list[NDArray[np.bool_]]  # HxW, the full silhouette (occluders ignored)
    mask_arm: NDArray[np.bool_]  # HxW, arm and gripper pixels


def scene_dir(dataset_dir: str | Path, split: str, scene_id: int) -> Path:
    """Directory of one scene."""
    return Path(dataset_dir) / split / f"{scene_id:06d}"


def scene_is_done(dataset_dir: str | Path, split: str, scene_id: int) -> bool:
    """Whether the scene was finished (its scene_done.json exists)."""
    return (scene_dir(dataset_dir, split, scene_id) / DONE_FILE).is_file()


class SceneWriter:
    """Writes one scene: images as frames arrive, the JSON files (atomically) on `finish`."""

    def __init__(
        self,
        dataset_dir: str | Path,
        split: str,
        scene_id: int,
        water: Mapping[str, Any],
        lighting: str,
        world: str | None = None,
        randomisation: Mapping[str, Any] | None = None,
    ):
        """Start the scene afresh; an unfinished one left by an earlier run is removed first.

        `water` is the water's parameters (numbers or numpy arrays), `lighting` 'static' or 'dynamic';
        `world` (the scene's world, where a dataset has several) and `randomisation` (its domain
        randomisation draw) are written when given.
        """
        if lighting not in LIGHTING_MODES:
            raise ValueError(f"lighting must be one of {LIGHTING_MODES}, not {lighting!r}")
        self.dir = scene_dir(dataset_dir, split, scene_id)
        if (self.dir / DONE_FILE).is_file():
            raise MarisError("scene is already finished; remove it to write it again", self.dir)
        if self.dir.exists():
            log.warning("removing unfinished scene %s (no %s) to write it again", self.dir, DONE_FILE)
            shutil.rmtree(self.dir)
        for side in SIDES:
            for kind in ("rgb", "depth", "mask", "mask_visib", "mask_arm"):
                (self.dir / f"{kind}_{side}").mkdir(parents=True)
        self._water = msgspec.to_builtins(dict(water), enc_hook=_numpy_builtin)
        json.dumps(self._water, allow_nan=False)  # fail now, not at finish, on what JSON cannot hold
        self._lighting = lighting
        self._world = world
        self._randomisation = None if randomisation is None else msgspec.to_builtins(dict(randomisation), enc_hook=_numpy_builtin)
        self._camera: dict[str, dict[int, _Camera]] = {side: {} for side in SIDES}
        self._gt: dict[str, dict[int, list[_Gt]]] = {side: {} for side in SIDES}
        self._gt_info: dict[str, dict[int, list[_GtInfo]]] = {side: {} for side in SIDES}
        self._robot: dict[int, dict[str, Any]] = {}
        self._finished = False

    def add_frame(
        self,
        im_id: int,
        rgb: Mapping[str, NDArray[np.uint8]],
        depth: Mapping[str, NDArray[np.float32]],
        annotations: Mapping[str, FrameAnnotation],
        robot: Mapping[str, Any],
    ) -> None:
        """Write one stereo frame's images now and keep its annotations for `finish`.

        `rgb`, `depth` (metres, inf where nothing is seen) and `annotations` are keyed by side;
        `robot` has stamp_ns, joint_names, joint_angles (rad), T_world_vehicle_nav/_true (4x4, m).
        """
        if self._finished:
            raise ValueError(f"{self.dir}: scene already finished")
        if im_id < 0 or im_id in self._robot:
            raise ValueError(f"{self.dir}: image id {im_id} is negative or already added")
        for name, per_side in (("rgb", rgb), ("depth", depth), ("annotations", annotations)):
            if set(per_side) != set(SIDES):
                raise ValueError(f"{name} must have exactly the sides {SIDES}, got {sorted(per_side)}")
        # Everything is checked and converted before the first file is written, so a frame either
        # goes in whole or raises without leaving half of itself in the scene.
        robot_entry = _robot_entry(robot)
        for side in SIDES:
            _check_images(side, rgb[side], depth[side], annotations[side])
        depth_png = {side: _encode_depth(depth[side]) for side in SIDES}
        entries = {side: _camera_entries(annotations[side], depth_png[side] > 0) for side in SIDES}
        for side in SIDES:
            self._write_images(side, im_id, rgb[side], depth_png[side], annotations[side])
            self._camera[side][im_id], self._gt[side][im_id], self._gt_info[side][im_id] = entries[side]
        self._robot[im_id] = robot_entry

    def _write_images(
        self, side: str, im_id: int, rgb: NDArray[np.uint8], depth_png: NDArray[np.uint16], ann: FrameAnnotation
    ) -> None:
        """Write one camera's PNGs: colour, depth, arm mask and both masks of every instance."""
        stem = f"{im_id:06d}"
        _write_png(self.dir / f"rgb_{side}" / f"{stem}.png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        _write_png(self.dir / f"depth_{side}" / f"{stem}.png", depth_png)
        _write_png(self.dir / f"mask_arm_{side}" / f"{stem}.png", _mask_png(ann.mask_arm))
        for gt_id, (full, visib) in enumerate(zip(ann.mask_all, ann.mask_visib)):
            _write_png(self.dir / f"mask_{side}" / f"{stem}_{gt_id:06d}.png", _mask_png(full))
            _write_png(self.dir / f"mask_visib_{side}" / f"{stem}_{gt_id:06d}.png", _mask_png(visib))

    def finish(self) -> None:
        """Write every JSON file (each atomically), then scene_done.json, which marks the scene complete."""
        if not self._robot:
            raise ValueError(f"{self.dir}: no frames added")
        for side in SIDES:
            _write_json(self.dir / f"scene_camera_{side}.json", self._camera[side])
            _write_json(self.dir / f"scene_gt_{side}.json", self._gt[side])
            _write_json(self.dir / f"scene_gt_info_{side}.json", self._gt_info[side])
        _write_json(self.dir / ROBOT_FILE, _SceneRobot(self._water, self._lighting, self._robot, self._world, self._randomisation))
        _write_json(self.dir / DONE_FILE, _Done(len(self._robot)))
        self._finished = True
        log.info("finished scene %s (%d frames)", self.dir, len(self._robot))


def mask_bbox(mask: NDArray[np.bool_]) -> list[int]:
    """BOP bounding box [x, y, w, h] of a mask, [-1, -1, -1, -1] if empty.

    As bop_toolkit's calc_2d_bbox, w = x_max - x_min and h = y_max - y_min (a single pixel has w = 0).
    """
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        return list(EMPTY_BBOX)
    return [int(xs.min()), int(ys.min()), int(xs.max() - xs.min()), int(ys.max() - ys.min())]


def _gt_info(mask_all: NDArray[np.bool_], mask_visib: NDArray[np.bool_], depth_valid: NDArray[np.bool_]) -> _GtInfo:
    """scene_gt_info entry of one instance: boxes, pixel counts (valid: silhouette with depth), visible fraction."""
    px_all, px_visib = int(np.count_nonzero(mask_all)), int(np.count_nonzero(mask_visib))
    return _GtInfo(
        bbox_obj=mask_bbox(mask_all),
        bbox_visib=mask_bbox(mask_visib),
        px_count_all=px_all,
        px_count_valid=int(np.count_nonzero(mask_all & depth_valid)),
        px_count_visib=px_visib,
        visib_fract=px_visib / px_all if px_all else 0.0,
    )


def _check_images(side: str, rgb: NDArray, depth: NDArray, ann: FrameAnnotation) -> None:
    """ValueError unless rgb is HxWx3 uint8 and depth and every mask are HxW."""
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"{side} rgb must be HxWx3 uint8, got {rgb.shape} {rgb.dtype}")
    hw = rgb.shape[:2]
    n = len(ann.obj_ids)
    if not len(ann.T_cam_obj) == len(ann.mask_visib) == len(ann.mask_all) == n:
        raise ValueError(f"{side}: obj_ids, T_cam_obj, mask_visib and mask_all must have one entry per instance")
    masks = [ann.mask_arm, *ann.mask_all, *ann.mask_visib]
    if depth.shape != hw or any(m.shape != hw or m.dtype != np.bool_ for m in masks):
        raise ValueError(f"{side}: depth and masks must be {hw} (masks bool) like the rgb image")


def _camera_entries(ann: FrameAnnotation, depth_valid: NDArray[np.bool_]) -> tuple[_Camera, list[_Gt], list[_GtInfo]]:
    """scene_camera, scene_gt and scene_gt_info entries of one camera image (millimetres)."""
    T_cw = _T_to_mm(ann.T_cam_world)
    camera = _Camera(_flat(ann.K), _flat(T_cw[:3, :3]), _flat(T_cw[:3, 3]), DEPTH_SCALE_MM)
    gts = [_gt_entry(obj_id, T) for obj_id, T in zip(ann.obj_ids, ann.T_cam_obj)]
    infos = [_gt_info(full, visib, depth_valid) for full, visib in zip(ann.mask_all, ann.mask_visib)]
    return camera, gts, infos


def _gt_entry(obj_id: int, T_cam_obj: NDArray[np.float64]) -> _Gt:
    """scene_gt entry of one instance (translation in mm)."""
    T = _T_to_mm(T_cam_obj)
    return _Gt(int(obj_id), _flat(T[:3, :3]), _flat(T[:3, 3]))


def _robot_entry(robot: Mapping[str, Any]) -> dict[str, Any]:
    """scene_robot image entry from the caller's robot dict; keys beyond ROBOT_KEYS are kept as given.

    ValueError naming missing keys, or if a value cannot go to JSON (checked now, not at `finish`).
    """
    missing = [key for key in ROBOT_KEYS if key not in robot]
    if missing:
        raise ValueError(f"robot entry lacks {', '.join(missing)}")
    required = _RobotImage(
        stamp_ns=int(robot["stamp_ns"]),
        joint_names=[str(name) for name in robot["joint_names"]],
        joint_angles=_flat(robot["joint_angles"]),
        T_world_vehicle_nav=_flat(robot["T_world_vehicle_nav"]),
        T_world_vehicle_true=_flat(robot["T_world_vehicle_true"]),
    )
    entry = msgspec.to_builtins({**robot, **msgspec.structs.asdict(required)}, enc_hook=_numpy_builtin)
    json.dumps(entry, allow_nan=False)
    return entry


def _encode_depth(depth_m: NDArray) -> NDArray[np.uint16]:
    """Depth PNG in DEPTH_SCALE_MM units; 0 where there is no surface or it is beyond the uint16 range."""
    units = np.asarray(depth_m, dtype=np.float64) * (MM_PER_M / DEPTH_SCALE_MM)
    valid = np.isfinite(units) & (units > 0) & (units <= np.iinfo(np.uint16).max)
    return np.where(valid, np.round(np.where(valid, units, 0)), 0).astype(np.uint16)


def _mask_png(mask: NDArray[np.bool_]) -> NDArray[np.uint8]:
    """A mask as a 0/255 image."""
    return np.where(mask, 255, 0).astype(np.uint8)


def _write_png(path: Path, image: NDArray) -> None:
    """Write a PNG (a crash mid-way leaves the scene unfinished, so it is rewritten: no atomic rename)."""
    if not cv2.imwrite(str(path), image):
        raise MarisError("cannot write PNG", path)


# ---------------------------------------------------------------------------------------------
# Reader


class GtInstance(NamedTuple):
    """One ground-truth object instance of a camera image."""

    obj_id: int
    T_cam_obj: NDArray[np.float64]  # 4x4, metres
    visib_fract: float


@dataclass
class StereoSample:
    """One stereo frame read back: images, calibration, poses (SI) and robot state; masks load on access."""

    scene_id: int
    im_id: int
    scene_dir: Path
    rgb: dict[str, NDArray[np.uint8]]
    depth: dict[str, NDArray[np.float32]]  # metres, inf where there is no depth
    K: dict[str, NDArray[np.float64]]
    T_cam_world: dict[str, NDArray[np.float64]]
    gt: dict[str, list[GtInstance]]
    robot: dict[str, Any]  # stamp_ns, joint_names, joint_angles, T_world_vehicle_nav/_true (4x4)

    @cached_property
    def mask_visib(self) -> dict[str, list[NDArray[np.bool_]]]:
        """Per side, the visible mask of every GT instance (in `gt` order)."""
        return self._instance_masks("mask_visib")

    @cached_property
    def mask_all(self) -> dict[str, list[NDArray[np.bool_]]]:
        """Per side, the full silhouette of every GT instance (in `gt` order)."""
        return self._instance_masks("mask")

    @cached_property
    def mask_arm(self) -> dict[str, NDArray[np.bool_]]:
        """Per side, the arm and gripper pixels."""
        return {side: self._mask(f"mask_arm_{side}/{self.im_id:06d}.png", side) for side in SIDES}

    def live_frame(self) -> LiveFrame:
        """The frame a live system would have received for this sample: raw images and the robot's report, no ground truth."""
        robot = self.robot
        return LiveFrame(
            rgb=self.rgb,
            stamp_ns=int(robot["stamp_ns"]),
            joint_names=tuple(robot["joint_names"]),
            joint_angles=np.asarray(robot["joint_angles"], dtype=float),
            T_world_vehicle_nav=np.asarray(robot["T_world_vehicle_nav"], dtype=float).reshape(4, 4),
        )

    def _instance_masks(self, kind: str) -> dict[str, list[NDArray[np.bool_]]]:
        """Masks of one kind for every instance of both sides."""
        return {
            side: [
                self._mask(f"{kind}_{side}/{self.im_id:06d}_{gt_id:06d}.png", side) for gt_id in range(len(self.gt[side]))
            ]
            for side in SIDES
        }

    def _mask(self, relative: str, side: str) -> NDArray[np.bool_]:
        """One mask PNG of this frame as a bool array."""
        return _read_png(self.scene_dir / relative, np.uint8, self.rgb[side].shape[:2]) != 0


@dataclass(frozen=True)
class SceneConditions:
    """What a scene was rendered under."""

    water: dict[str, Any]
    lighting: str
    world: str | None = None  # recorded where a dataset's scenes span several worlds
    randomisation: dict[str, Any] | None = None  # the scene's domain randomisation draw, if it had one


@dataclass
class _SceneTables:
    """A scene's JSON files, decoded."""

    camera: dict[str, dict[int, _Camera]]
    gt: dict[str, dict[int, list[_Gt]]]
    gt_info: dict[str, dict[int, list[_GtInfo]]]
    robot: _SceneRobot


class BopStereoDataset:
    """Reads one split of a BOP-stereo dataset, one frame at a time."""

    def __init__(self, dataset_dir: str | Path, split: str):
        """A reader of `dataset_dir/split`; nothing is read until asked for."""
        self.dir = Path(dataset_dir)
        self.split = split

    def rig(self) -> StereoRig:
        """The stereo rig the dataset was rendered with."""
        return StereoRig.load(self.dir / RIG_FILE)

    def models_info(self) -> dict[int, ObjectEntry]:
        """models_info.json by object id, in metres."""
        info = _read_json(self.dir / MODELS_DIR / MODELS_INFO_FILE, dict[int, _ModelInfo])
        return {obj_id: ObjectEntry._from_bop(entry) for obj_id, entry in sorted(info.items())}

    def model_path(self, obj_id: int) -> Path:
        """PLY mesh of an object (millimetres, as BOP stores it)."""
        return self.dir / MODELS_DIR / f"obj_{obj_id:06d}.ply"

    def model(self, obj_id: int) -> ObjectModel:
        """An object as the dataset stores it (mesh in metres, symmetries from models_info.json)."""
        entry = self.models_info().get(obj_id)
        if entry is None:
            raise MarisError(f"obj_id {obj_id} is not in {MODELS_INFO_FILE}", self.dir / MODELS_DIR)
        recorded = MeshSymmetries(list(entry.symmetries_continuous), list(entry.symmetries_discrete))
        model = load_object(self.model_path(obj_id), mesh_unit_m=0.001, mesh_symmetries=recorded)
        return dataclasses.replace(model, name=f"obj_{obj_id:06d}")

    def scenes(self) -> list[int]:
        """Ids of the finished scenes of the split, sorted (unfinished ones are left out)."""
        split_dir = self.dir / self.split
        if not split_dir.is_dir():
            raise MarisError("missing split directory", split_dir)
        names = (d.name for d in split_dir.iterdir() if (d / DONE_FILE).is_file())
        return sorted(int(name) for name in names if name.isdigit() and len(name) == 6)

    def conditions(self, scene_id: int) -> SceneConditions:
        """Water parameters, lighting mode and (where recorded) world and domain randomisation of a scene."""
        robot = _read_json(self._scene_dir(scene_id) / ROBOT_FILE, _SceneRobot)
        return SceneConditions(robot.water, robot.lighting, robot.world, robot.randomisation)

    def frames(self, scene_id: int) -> Iterator[StereoSample]:
        """The frames of a finished scene in image-id order, each read when it is reached."""
        directory = self._scene_dir(scene_id)
        tables = _load_tables(directory)
        for im_id in sorted(tables.camera[SIDES[0]]):
            yield _sample(directory, scene_id, im_id, tables)

    def _scene_dir(self, scene_id: int) -> Path:
        """Directory of a finished scene; MarisError if it is missing or unfinished."""
        directory = scene_dir(self.dir, self.split, scene_id)
        if not (directory / DONE_FILE).is_file():
            raise MarisError(f"scene is missing or unfinished (no {DONE_FILE})", directory)
        return directory


def _load_tables(directory: Path) -> _SceneTables:
    """Decode a scene's JSON files, checking that they cover the frames scene_done.json counts."""
    done = _read_json(directory / DONE_FILE, _Done)
    tables = _SceneTables(
        camera={s: _read_json(directory / f"scene_camera_{s}.json", dict[int, _Camera]) for s in SIDES},
        gt={s: _read_json(directory / f"scene_gt_{s}.json", dict[int, list[_Gt]]) for s in SIDES},
        gt_info={s: _read_json(directory / f"scene_gt_info_{s}.json", dict[int, list[_GtInfo]]) for s in SIDES},
        robot=_read_json(directory / ROBOT_FILE, _SceneRobot),
    )
    n_images = len(tables.camera[SIDES[0]])
    if n_images != done.frames:
        problem = f"{DONE_FILE} counts {done.frames} frames but scene_camera_{SIDES[0]}.json has {n_images}"
        raise MarisError(problem, directory)
    return tables


def _sample(directory: Path, scene_id: int, im_id: int, tables: _SceneTables) -> StereoSample:
    """Read one frame: both cameras' images and annotations, converted to SI."""
    stem = f"{im_id:06d}"
    rgb, depth, K, T_cam_world, gt = {}, {}, {}, {}, {}
    for side in SIDES:
        camera = _entry(tables.camera[side], im_id, directory / f"scene_camera_{side}.json")
        gts = _entry(tables.gt[side], im_id, directory / f"scene_gt_{side}.json")
        infos = _entry(tables.gt_info[side], im_id, directory / f"scene_gt_info_{side}.json")
        if len(infos) != len(gts):
            problem = f"image {im_id}: {len(infos)} entries but scene_gt_{side}.json has {len(gts)}"
            raise MarisError(problem, directory / f"scene_gt_info_{side}.json")
        bgr = _read_png(directory / f"rgb_{side}" / f"{stem}.png", np.uint8, None, channels=3)
        rgb[side] = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        depth_png = _read_png(directory / f"depth_{side}" / f"{stem}.png", np.uint16, rgb[side].shape[:2])
        depth[side] = _decode_depth(depth_png, camera.depth_scale)
        K[side] = np.reshape(camera.cam_K, (3, 3))
        T_cam_world[side] = _T_from_mm(make_T(np.reshape(camera.cam_R_w2c, (3, 3)), camera.cam_t_w2c))
        gt[side] = [
            GtInstance(g.obj_id, _T_from_mm(make_T(np.reshape(g.cam_R_m2c, (3, 3)), g.cam_t_m2c)), info.visib_fract)
            for g, info in zip(gts, infos)
        ]
    robot = _robot_dict(_entry(tables.robot.images, im_id, directory / ROBOT_FILE), im_id, directory / ROBOT_FILE)
    return StereoSample(scene_id, im_id, directory, rgb, depth, K, T_cam_world, gt, robot)


def _robot_dict(entry: dict[str, Any], im_id: int, path: Path) -> dict[str, Any]:
    """A scene_robot image entry with arrays: joint angles (rad) and 4x4 vehicle poses (m); extras as stored."""
    try:
        robot = msgspec.convert(entry, _RobotImage)
    except msgspec.ValidationError as exc:
        raise MarisError(f"unexpected JSON content in image {im_id}: {exc}", path) from exc
    return {
        **entry,
        "stamp_ns": robot.stamp_ns,
        "joint_names": list(robot.joint_names),
        "joint_angles": np.array(robot.joint_angles),
        "T_world_vehicle_nav": np.reshape(robot.T_world_vehicle_nav, (4, 4)),
        "T_world_vehicle_true": np.reshape(robot.T_world_vehicle_true, (4, 4)),
    }


def _entry(table: Mapping[int, _T], im_id: int, path: Path) -> _T:
    """table[im_id], or MarisError naming the file that lacks the image."""
    if im_id not in table:
        raise MarisError(f"missing image id {im_id}", path)
    return table[im_id]


def _decode_depth(depth_png: NDArray[np.uint16], depth_scale_mm: float) -> NDArray[np.float32]:
    """Depth in metres from a BOP depth PNG, inf where it is 0 (no depth)."""
    depth_m = depth_png.astype(np.float64) * (depth_scale_mm / MM_PER_M)
    return np.where(depth_png > 0, depth_m, np.inf).astype(np.float32)


def _read_png(path: Path, dtype: type, shape: tuple[int, int] | None, channels: int = 1) -> NDArray:
    """A PNG as stored (no colour conversion), checked for type, channels and size; MarisError if not."""
    if not path.is_file():
        raise MarisError("missing file", path)
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise MarisError("unreadable PNG (corrupt or truncated)", path)
    got_channels = 1 if image.ndim == 2 else image.shape[2]
    if image.dtype != dtype or got_channels != channels or (shape is not None and image.shape[:2] != shape):
        expected = f"{np.dtype(dtype).name}, {channels} channel(s)" + (f", {shape[1]}x{shape[0]}" if shape else "")
        got = f"{image.dtype.name}, {got_channels} channel(s), {image.shape[1]}x{image.shape[0]}"
        raise MarisError(f"PNG is {got}; expected {expected}", path)
    return image


# ---------------------------------------------------------------------------------------------
# JSON and units


def _read_json(path: Path, schema: type[_T]) -> _T:
    """Decode a JSON file against its schema; MarisError naming the file and the problem."""
    try:
        data = path.read_bytes()
    except FileNotFoundError as exc:
        raise MarisError("missing file", path) from exc
    except OSError as exc:
        raise MarisError(f"cannot read file: {exc.strerror}", path) from exc
    try:
        return msgspec.json.decode(data, type=schema)
    except msgspec.ValidationError as exc:
        raise MarisError(f"unexpected JSON content: {exc}", path) from exc
    except msgspec.DecodeError as exc:
        raise MarisError(f"JSON decode error: {exc}", path) from exc


def _write_json(path: Path, content: Any) -> None:
    """Write JSON atomically: keys sorted (integer keys numerically), one top-level entry per line, as BOP does.

    Non-finite numbers raise ValueError: JSON cannot hold them and a NaN pose is a bug upstream.
    """
    # int keys stay ints until json.dumps, whose sort_keys then orders them numerically.
    builtins = msgspec.to_builtins(content, str_keys=False, enc_hook=_numpy_builtin)
    lines = [
        f"  {json.dumps(str(key))}: {json.dumps(value, sort_keys=True, allow_nan=False)}"
        for key, value in sorted(builtins.items())
    ]
    _write_atomic(path, ("{\n" + ",\n".join(lines) + "\n}\n" if lines else "{}\n").encode())


def _write_atomic(path: Path, data: bytes) -> None:
    """Write a file through a temporary one and a rename, so a crash never leaves half a file."""
    tmp = path.with_name(f".tmp_{path.name}")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _numpy_builtin(value: Any) -> Any:
    """msgspec encoding hook: numpy arrays and scalars as lists and Python numbers."""
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    raise NotImplementedError(f"cannot write {type(value).__name__} to JSON")


def _flat(values: Any) -> list[float]:
    """Numbers as a flat list of Python floats (row-major for matrices); ValueError if any is not finite.

    Checked here, when a frame is added, rather than when JSON refuses the NaN at `finish`.
    """
    a = np.asarray(values, dtype=np.float64).ravel()
    if not np.all(np.isfinite(a)):
        raise ValueError(f"non-finite value in {a.tolist()}")
    return a.tolist()


def _T_to_mm(T_m: NDArray) -> NDArray[np.float64]:
    """A 4x4 transform with its translation in millimetres."""
    T = np.array(T_m, dtype=np.float64)
    T[:3, 3] *= MM_PER_M
    return T


def _T_from_mm(T_mm: NDArray) -> NDArray[np.float64]:
    """A 4x4 transform with its translation in metres."""
    T = np.array(T_mm, dtype=np.float64)
    T[:3, 3] /= MM_PER_M
    return T
