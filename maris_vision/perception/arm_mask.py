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

    def masks(self, joint_names: tuple[str, ...], joint_angles: NDArray[np.float64]) -> dict[str, NDArray[np.bool_]]:
        """Masks of both rectified images for the given joint angles (NaN angles are an error)."""
        angles = np.asarray(joint_angles, dtype=float)
        if not np.all(np.isfinite(angles)):
            raise ValueError(f"joint angles must be finite, got {angles}")
        q = self._q.copy()
        for name, angle in zip(joint_names, angles, strict=True):
            q[self.robot.joint_q_index(name)] = angle
        self.robot.forward(q)
        placed = [(geom, self.robot.T_world_frame(geom.body) @ geom.T_body_geom) for geom in self.geoms]
        return {side: self._draw(side, placed) for side in SIDES}

    def _draw(self, side: str, placed: list[tuple[LinkGeom, NDArray]]) -> NDArray[np.bool_]:
        w, h = self.rig.size
        mask = np.zeros((h, w), np.uint8)
        rect_from_vehicle, K = self._cams[side]
        f = float(K[0, 0])
        for geom, T_vehicle_geom in placed:
            R, c = rect_from_vehicle[:, :3] @ T_vehicle_geom[:3, :3], rect_from_vehicle @ np.append(T_vehicle_geom[:3, 3], 1.0)
            if geom.type in _SEGMENT_TYPES:
                radius, half = geom.size[0], geom.size[1]
                ends = np.array([c - half * R[:, 2], c + half * R[:, 2]])
                self._segment(mask, ends, radius, K, f)
            elif geom.type == mujoco.mjtGeom.mjGEOM_SPHERE:
                self._segment(mask, np.array([c, c]), geom.size[0], K, f)
            else:  # box (and, conservatively, anything else: its bounding box)
                signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
                corners = c + (signs * (geom.size[:3] + self.margin_m)) @ R.T
                self._hull(mask, corners, K)
        return mask.astype(bool)

    def _segment(self, mask: NDArray[np.uint8], ends: NDArray, radius: float, K: NDArray, f: float) -> None:
        """A thick segment with round caps: covers a capsule or cylinder seen from any angle."""
        if np.any(ends[:, 2] < _MIN_DEPTH_M):
            return  # behind the camera: this generator of masks never needs to clip
        uv = (ends @ K.T)[:, :2] / ends[:, 2:3]
        r_px = f * (radius + self.margin_m) / ends[:, 2].min() + self.margin_px
        p0, p1 = (tuple(np.round(p * 16).astype(int)) for p in uv)
        thickness = max(1, int(np.ceil(2 * r_px)))
        cv2.line(mask, p0, p1, 1, thickness=thickness, lineType=cv2.LINE_8, shift=4)

    def _hull(self, mask: NDArray[np.uint8], corners: NDArray, K: NDArray) -> None:
        if np.any(corners[:, 2] < _MIN_DEPTH_M):
            return
        uv = (corners @ K.T)[:, :2] / corners[:, 2:3]
        hull = cv2.convexHull(np.round(uv * 16).astype(np.int32))
        cv2.fillConvexPoly(mask, hull, 1, lineType=cv2.LINE_8, shift=4)
        if self.margin_px > 0:
            cv2.polylines(mask, [hull], True, 1, thickness=int(np.ceil(2 * self.margin_px)), shift=4)
