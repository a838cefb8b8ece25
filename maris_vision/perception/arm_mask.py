"""The arm and hand mask from kinematics: every arm/gripper geom re-projected into the rectified images.

MARIS's lesson: the robot's own arm is the worst distractor in the view, and it is known exactly
from the joint angles. Pinocchio's forward kinematics of `render/uvms.xml` places each link; each
link geom (capsule, cylinder, box, sphere, as the MJCF gives them) is drawn into both rectified
images, grown by a metric margin (calibration error) and a pixel margin (timing and blur), as a
thick segment with round caps or a filled hull. Pixels under the mask are excluded from every cue.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import invert_T, make_T, matrix_from_quat_wxyz
from maris_vision.rig import SIDES, StereoRig
from maris_vision.robot import UVMSModel

_SEGMENT_TYPES = (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER)
_MIN_DEPTH_M = 0.05


@dataclass(frozen=True)
class LinkGeom:
    """One geom of a robot body: its body, type, MuJoCo size and pose in the body frame."""

    body: str
    type: int
    size: NDArray[np.float64]
    T_body_geom: NDArray[np.float64]


def link_geoms(robot: UVMSModel, exclude_bodies: tuple[str, ...] = ("vehicle",)) -> list[LinkGeom]:
    """The drawable geoms of every robot body but `exclude_bodies` (the hull is not part of the arm)."""
    model = mujoco.MjModel.from_xml_path(str(robot.xml_path))
    geoms = []
    for g in range(model.ngeom):
        body = model.body(model.geom_bodyid[g]).name
        if body in exclude_bodies or model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        T = make_T(matrix_from_quat_wxyz(model.geom_quat[g]), model.geom_pos[g])
        geoms.append(LinkGeom(body, int(model.geom_type[g]), model.geom_size[g].copy(), T))
    return geoms


class ArmMasker:
    """Boolean arm/hand masks of both rectified images from joint angles (the vehicle frame is enough)."""

    def __init__(self, rig: StereoRig, robot: UVMSModel | None = None, margin_m: float = 0.01, margin_px: float = 3.0):
        self.rig, self.robot = rig, robot or UVMSModel()
        self.margin_m, self.margin_px = margin_m, margin_px
        self.geoms = link_geoms(self.robot)
        T_vehicle_left = rig.T_vehicle_cam_left
        # Rectified camera k sees p_rect = R_k p_cam_k and projects with P_k's left 3x3.
        self._cams = {
            "left": (rig.R1 @ invert_T(T_vehicle_left)[:3], rig.P1[:, :3]),
            "right": (rig.R2 @ invert_T(rig.T_vehicle_cam_right)[:3], rig.P2[:, :3]),
        }
        self._q = self.robot.q_from_state(np.eye(4), {})
        # Every geom is a thick segment (capsule, cylinder; a sphere is one of length 0) or a box
        # (anything else, conservatively, by its bounding box): each kind is placed as one array.
        kinds = np.array([g.type for g in self.geoms])
        self._segments = np.flatnonzero(np.isin(kinds, _SEGMENT_TYPES) | (kinds == mujoco.mjtGeom.mjGEOM_SPHERE))
        self._boxes = np.setdiff1d(np.arange(len(self.geoms)), self._segments)
        sizes = np.array([g.size for g in self.geoms]).reshape(-1, 3)
        self._radius = sizes[self._segments, 0] + margin_m
        self._half = np.where(kinds[self._segments] == mujoco.mjtGeom.mjGEOM_SPHERE, 0.0, sizes[self._segments, 1])
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        self._box_corners = signs[None] * (sizes[self._boxes, None, :] + margin_m)  # (B,8,3) in the geom frame

    def masks(self, joint_names: tuple[str, ...], joint_angles: NDArray[np.float64]) -> dict[str, NDArray[np.bool_]]:
        """Masks of both rectified images for the given joint angles (NaN angles are an error)."""
        angles = np.asarray(joint_angles, dtype=float)
        if not np.all(np.isfinite(angles)):
            raise ValueError(f"joint angles must be finite, got {angles}")
        q = self._q.copy()
        for name, angle in zip(joint_names, angles, strict=True):
            q[self.robot.joint_q_index(name)] = angle
        self.robot.forward(q)
        T_vehicle_geoms = np.stack([self.robot.T_world_frame(geom.body) @ geom.T_body_geom for geom in self.geoms])
        return {side: self._draw(side, T_vehicle_geoms) for side in SIDES}

    def _draw(self, side: str, T_vehicle_geoms: NDArray[np.float64]) -> NDArray[np.bool_]:
        """The mask of camera `side` with every geom (G,4,4 in the vehicle frame) drawn grown by the margins."""
        w, h = self.rig.size
        mask = np.zeros((h, w), np.uint8)
        rect_from_vehicle, K = self._cams[side]
        R = rect_from_vehicle[:, :3] @ T_vehicle_geoms[:, :3, :3]  # (G,3,3) geom axes in the rectified frame
        c = T_vehicle_geoms[:, :3, 3] @ rect_from_vehicle[:, :3].T + rect_from_vehicle[:, 3]  # (G,3) geom centres
        axis = R[self._segments, :, 2]
        ends = c[self._segments, None, :] + np.array([-1.0, 1.0])[None, :, None] * (self._half[:, None] * axis)[:, None, :]
        depth = ends[..., 2].min(axis=1)
        visible = depth >= _MIN_DEPTH_M  # a geom reaching behind the camera is skipped: these masks never need clipping
        radius_px = float(K[0, 0]) * self._radius / np.where(visible, depth, 1.0) + self.margin_px
        thickness = np.maximum(1, np.ceil(2 * radius_px)).astype(int)
        for (p0, p1), width in zip(self._fixed_point(ends[visible], K), thickness[visible]):
            # A thick segment with round caps covers a capsule or cylinder seen from any angle.
            cv2.line(mask, tuple(p0), tuple(p1), 1, thickness=int(width), lineType=cv2.LINE_8, shift=4)
        corners = c[self._boxes, None, :] + np.einsum("bij,bkj->bki", R[self._boxes], self._box_corners)
        for box in self._fixed_point(corners[(corners[..., 2] >= _MIN_DEPTH_M).all(axis=1)], K):
            hull = cv2.convexHull(box.astype(np.int32))
            cv2.fillConvexPoly(mask, hull, 1, lineType=cv2.LINE_8, shift=4)
            if self.margin_px > 0:
                cv2.polylines(mask, [hull], True, 1, thickness=int(np.ceil(2 * self.margin_px)), shift=4)
        return mask.astype(bool)

    @staticmethod
    def _fixed_point(points: NDArray[np.float64], K: NDArray[np.float64]) -> NDArray[np.int64]:
        """Pixels of (..., 3) rectified points in OpenCV's 1/16 px fixed point (shift=4)."""
        uvw = points @ K.T
        return np.round(uvw[..., :2] / uvw[..., 2:3] * 16).astype(np.int64)
