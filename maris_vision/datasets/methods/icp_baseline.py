"""`icp-baseline`: rectify, OpenCV StereoSGBM, crop around the last pose, Open3D point-to-plane ICP.

The cloud holds only the pixels with texture of their own, their disparities refined by
Lucas-Kanade steps (`roi_stereo.texture`, `roi_stereo.refine`): what the matcher fills in on a
textureless body reads too far (docs/decisions.md: "Stereo without its bias").

What a user would assemble from stock libraries, and the reference every later method is compared
with. It tracks from the first frame's true pose: each frame's prediction is the previous estimate
carried along by the camera's motion as navigation reports it (the object rests, the camera moves
with the vehicle), the disparity cloud is cropped to a sphere around the predicted object centre,
and the model's surface points are registered to it by ICP starting from the prediction.

Frames: the rectified left camera frame is `R1 @` the left optical frame, so points from
`cv2.reprojectImageTo3D(disparity, Q)` are rotated by `R1.T` into the optical frame in which the
ground truth (and every estimate) is given. ICP moves model points (object frame) onto the scene
cloud (left optical frame), so its transformation is `T_cam_left_obj` itself.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np
import open3d as o3d
import trimesh
from numpy.typing import NDArray

from maris_vision.datasets.methods.base import Method
from maris_vision.estimate import PoseEstimate
from maris_vision.geometry import invert_T, transform_points
from maris_vision.objects.model import ObjectModel
from maris_vision.perception.frame import LiveFrame
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.roi_stereo import StereoParams, refine, semi_global_matcher, texture
from maris_vision.rig import SIDES, StereoRig

# Open3D's ICP error terms by name; point-to-plane is the baseline's.
ESTIMATORS = {
    "point_to_plane": o3d.pipelines.registration.TransformationEstimationPointToPlane,
    "point_to_point": o3d.pipelines.registration.TransformationEstimationPointToPoint,
    "generalized": o3d.pipelines.registration.TransformationEstimationForGeneralizedICP,
}


@dataclass(frozen=True)
class IcpParams:
    """Tuning of the baseline (metres, pixels); the defaults suit 640x480, a 0.12 m baseline, 0.4-3 m."""

    num_disparities: int = 176  # multiple of 16 covering f*B/0.4 m (about 172 px here)
    block_size: int = 5
    uniqueness_ratio: int = 10
    speckle_window: int = 100  # pixels: smaller disparity blobs are removed as speckles
    speckle_range: int = 2  # px: largest disparity step inside one blob (OpenCV scales it by 16)
    texture_min: float = StereoParams.texture_min  # mean |d/dx| over the block a disparity needs to count
    refine_iterations: int = StereoParams.refine_iterations
    refine_window: int = StereoParams.refine_window
    crop_radius_factor: float = 0.75  # crop sphere radius, in object diameters
    voxel_m: float = 0.005
    normal_radius_m: float = 0.015
    max_correspondence_m: float = 0.02
    iterations: int = 30
    estimation: str = "point_to_plane"  # or "point_to_point", "generalized" (Open3D's estimators)
    model_points: int = 5000
    min_scene_points: int = 100
    min_fitness: float = 0.3
    seed: int = 0  # of the model's surface sampling

    def __post_init__(self) -> None:
        """ValueError on settings OpenCV or Open3D would reject later, mid-sequence."""
        if self.num_disparities <= 0 or self.num_disparities % 16:
            raise ValueError(f"num_disparities must be a positive multiple of 16, got {self.num_disparities}")
        if self.block_size < 1 or self.block_size % 2 == 0:
            raise ValueError(f"block_size must be odd and positive, got {self.block_size}")
        if self.estimation not in ESTIMATORS:
            raise ValueError(f"estimation must be one of {', '.join(ESTIMATORS)}, got {self.estimation!r}")


class IcpBaseline(Method):
    """Tracking by stereo disparity and point-to-plane ICP from the previous pose (no learned parts)."""

    name = "icp-baseline"
    needs_first_pose = True

    def __init__(self, params: IcpParams | None = None):
        """A baseline with `params` (defaults if None); `start_sequence` readies it for a sequence."""
        self.params = params or IcpParams()
        self._rig: StereoRig | None = None
        self._rectifier: Rectifier | None = None
        self._sgbm: cv2.StereoSGBM | None = None
        self._model_cloud: o3d.geometry.PointCloud | None = None
        self._centre_obj = np.zeros(3)
        self._radius_m = 0.0
        self._T_cam_obj: NDArray[np.float64] = np.eye(4)
        self._T_world_cam_prev: NDArray[np.float64] | None = None

    def start_sequence(self, rig: StereoRig, model: ObjectModel, first_pose: NDArray[np.float64] | None) -> None:
        """Compute the rectification maps, the SGBM matcher and the model's surface samples; start at `first_pose`."""
        if first_pose is None:
            raise ValueError(f"{self.name} needs the first frame's pose (needs_first_pose)")
        p = self.params
        self._rig = rig
        self._rectifier = Rectifier(rig)
        self._sgbm = make_sgbm(p)
        self._model_cloud = sample_model_cloud(model, p.model_points, p.seed)
        lo, hi = np.min(model.vertices, axis=0), np.max(model.vertices, axis=0)
        self._centre_obj = 0.5 * (lo + hi)  # the bounding-box centre: the crop must cover the whole object
        self._radius_m = p.crop_radius_factor * float(model.diameter_m)
        self._T_cam_obj = np.array(first_pose, dtype=float)
        self._T_world_cam_prev = None

    def process(self, frame: LiveFrame) -> PoseEstimate:
        """Track the object into this frame: predict, triangulate, crop, register.

        Timings: "rectify" (remap and grey), "sgbm" (disparity and 3-D points), "icp" (crop,
        downsampling, normals and registration).
        """
        if self._rig is None or self._rectifier is None or self._sgbm is None or self._model_cloud is None:
            raise RuntimeError("process() called before start_sequence()")
        p = self.params
        T_pred = self._predict(frame.T_world_vehicle_nav)
        t0 = time.perf_counter()
        left, right = (grey(self._rectifier.image(side, frame.rgb[side])) for side in SIDES)
        t1 = time.perf_counter()
        points = disparity_cloud(self._sgbm, left, right, self._rig, p)
        t2 = time.perf_counter()
        centre = transform_points(T_pred, self._centre_obj)[0]
        near = points[np.sum((points - centre) ** 2, axis=1) <= self._radius_m**2]
        timings = {"rectify": 1e3 * (t1 - t0), "sgbm": 1e3 * (t2 - t1)}
        scene = scene_cloud(near, p.voxel_m, p.normal_radius_m) if len(near) >= p.min_scene_points else None
        if scene is None or len(scene.points) < p.min_scene_points:  # nothing to register to: keep the prediction
            timings["icp"] = 1e3 * (time.perf_counter() - t2)
            return self._report(PoseEstimate(T_pred, "lost", 0.0, timings_ms=timings))
        T_cam_obj, fitness = register(self._model_cloud, scene, T_pred, centre, p)
        timings["icp"] = 1e3 * (time.perf_counter() - t2)
        state = "tracking" if fitness >= p.min_fitness else "lost"
        return self._report(PoseEstimate(T_cam_obj, state, fitness, timings_ms=timings))

    def _predict(self, T_world_vehicle_nav: NDArray[np.float64]) -> NDArray[np.float64]:
        """The previous pose moved by the camera's motion since the previous frame (navigation's estimate)."""
        assert self._rig is not None
        T_world_cam = np.asarray(T_world_vehicle_nav, dtype=float) @ self._rig.T_vehicle_cam_left
        T_prev = self._T_world_cam_prev
        self._T_world_cam_prev = T_world_cam
        if T_prev is None:
            return self._T_cam_obj.copy()
        return invert_T(T_world_cam) @ T_prev @ self._T_cam_obj

    def _report(self, estimate: PoseEstimate) -> PoseEstimate:
        """Keep the estimate as the next frame's starting point and return it."""
        self._T_cam_obj = np.array(estimate.T_cam_left_obj, dtype=float)
        return estimate


def register(
    model: o3d.geometry.PointCloud, scene: o3d.geometry.PointCloud, T_init: NDArray[np.float64],
    centre: NDArray[np.float64], p: IcpParams,
) -> tuple[NDArray[np.float64], float]:
    """(T_cam_obj, fitness) by ICP (`p.estimation`) of the model (object frame) onto the scene (camera frame).

    ICP runs with the scene shifted so that `centre` (the predicted object centre) is the origin.
    Open3D linearises each step's rotation about the origin; about the camera, 1 m away, a large
    step about a nearly free direction (spin about a pipe's axis) would add a second-order
    translation error of centimetres to decimetres.
    """
    shift = np.eye(4)
    shift[:3, 3] = -np.asarray(centre, dtype=float)
    local = o3d.geometry.PointCloud(scene).translate(shift[:3, 3])
    result = o3d.pipelines.registration.registration_icp(
        model, local, p.max_correspondence_m, shift @ T_init,
        ESTIMATORS[p.estimation](),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=p.iterations),
    )  # fmt: skip
    return invert_T(shift) @ np.array(result.transformation), float(np.clip(result.fitness, 0.0, 1.0))


def make_sgbm(p: IcpParams) -> cv2.StereoSGBM:
    """The baseline's semi-global matcher over the full disparity range."""
    return semi_global_matcher(0, p.num_disparities, p.block_size, p.uniqueness_ratio, p.speckle_window, p.speckle_range)


def grey(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """An RGB image as grey (a grey one as it is)."""
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)


def disparity_cloud(
    sgbm: cv2.StereoSGBM, left: NDArray[np.uint8], right: NDArray[np.uint8], rig: StereoRig, p: IcpParams
) -> NDArray[np.float64]:
    """(N,3) points in the left optical frame from a rectified grey pair: its textured pixels' refined disparities.

    Both images are padded on the left by `num_disparities` columns so that SGBM also matches the
    band at the left border, where it would otherwise have no full disparity range.
    """
    pad = ((0, 0), (p.num_disparities, 0))
    disp16 = sgbm.compute(np.pad(left, pad), np.pad(right, pad))[:, p.num_disparities :]
    whole = (0, 0, left.shape[1], left.shape[0])
    matched = np.where(disp16 > 0, disp16.astype(np.float32) / 16.0, np.nan).astype(np.float32)
    disparity = refine(left, right, whole, matched, p.refine_window, p.refine_iterations)
    disparity[~(texture(left, whole, p.block_size) >= p.texture_min)] = np.nan
    xyz_rect = cv2.reprojectImageTo3D(np.nan_to_num(disparity, nan=0.0), rig.Q)
    valid = np.isfinite(disparity) & (disparity > 0) & np.all(np.isfinite(xyz_rect), axis=2)
    # p_rect = R1 @ p_optical, so p_optical = R1.T @ p_rect: row vectors times R1.
    return xyz_rect[valid].astype(np.float64) @ rig.R1


def scene_cloud(points: NDArray[np.float64], voxel_m: float, normal_radius_m: float) -> o3d.geometry.PointCloud:
    """The points voxel-downsampled, with normals oriented towards the camera (the origin)."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud = cloud.voxel_down_sample(voxel_m)
    if len(cloud.points) >= 3:
        cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=normal_radius_m, max_nn=30))
        cloud.orient_normals_towards_camera_location(np.zeros(3))
    return cloud


def sample_model_cloud(model: ObjectModel, n: int, seed: int) -> o3d.geometry.PointCloud:
    """`n` points sampled uniformly on the model's surface (object frame), with their faces' normals."""
    mesh = trimesh.Trimesh(np.asarray(model.vertices), np.asarray(model.faces), process=False)
    points, faces = trimesh.sample.sample_surface(mesh, n, seed=seed)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=float)))
    cloud.normals = o3d.utility.Vector3dVector(np.asarray(mesh.face_normals[faces], dtype=float))
    return cloud
