"""The calibrated stereo rig: OpenCV FileStorage rig files, ROS camera_info, and the model's truth.

A rig file holds `image_width`, `image_height`, `K1`, `D1`, `K2`, `D2`, `R`, `T` (left camera
coordinates to right: `p_right = R @ p_left + T`, metres), the rectification `R1`, `R2`, `P1`, `P2`,
`Q` (OpenCV `stereoRectify`), and `T_vehicle_cam_left` (4x4, metres, optical frame).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import mujoco
import numpy as np
import yaml
from numpy.typing import NDArray

from maris_vision.errors import MarisError, one_line
from maris_vision.geometry import intrinsics_from_fovy, invert_T, make_T, matrix_from_quat_wxyz, optical_from_mjcam
from maris_vision.paths import UVMS_XML
from maris_vision.robot import read_custom_numerics

SIDES = ("left", "right")
_MATRIX_SHAPES = {
    "K1": (3, 3), "D1": (5,), "K2": (3, 3), "D2": (5,), "R": (3, 3), "T": (3,),
    "R1": (3, 3), "R2": (3, 3), "P1": (3, 4), "P2": (3, 4), "Q": (4, 4), "T_vehicle_cam_left": (4, 4),
}  # fmt: skip


@dataclass
class StereoRig:
    """Intrinsics, distortion, extrinsics and rectification of the stereo pair (SI units)."""

    image_width: int
    image_height: int
    K1: NDArray[np.float64]
    D1: NDArray[np.float64]
    K2: NDArray[np.float64]
    D2: NDArray[np.float64]
    R: NDArray[np.float64]
    T: NDArray[np.float64]
    R1: NDArray[np.float64]
    R2: NDArray[np.float64]
    P1: NDArray[np.float64]
    P2: NDArray[np.float64]
    Q: NDArray[np.float64]
    T_vehicle_cam_left: NDArray[np.float64]

    @classmethod
    def from_calibration(
        cls, size: tuple[int, int], K1, D1, K2, D2, R, T, T_vehicle_cam_left
    ) -> StereoRig:
        """A rig from intrinsics and extrinsics, with the rectification computed by OpenCV."""
        width, height = size
        R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(
            np.asarray(K1, float), np.asarray(D1, float), np.asarray(K2, float), np.asarray(D2, float),
            (width, height), np.asarray(R, float), np.asarray(T, float).reshape(3, 1),
            flags=cv2.CALIB_ZERO_DISPARITY, alpha=0.0,
        )  # fmt: skip
        return cls(
            width, height, np.asarray(K1, float), np.asarray(D1, float).reshape(5), np.asarray(K2, float),
            np.asarray(D2, float).reshape(5), np.asarray(R, float), np.asarray(T, float).reshape(3),
            R1, R2, P1, P2, Q, np.asarray(T_vehicle_cam_left, float),
        )  # fmt: skip

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.image_width, self.image_height

    @property
    def T_cam_right_cam_left(self) -> NDArray[np.float64]:
        """Left optical frame to right optical frame."""
        return make_T(self.R, self.T)

    @property
    def T_vehicle_cam_right(self) -> NDArray[np.float64]:
        """Pose of the right optical frame in the vehicle frame."""
        return self.T_vehicle_cam_left @ invert_T(self.T_cam_right_cam_left)

    @property
    def T_rect_cam_left(self) -> NDArray[np.float64]:
        """Left optical frame to the rectified left frame (the rotation R1; both share the optical centre)."""
        return make_T(self.R1, np.zeros(3))

    @property
    def baseline_m(self) -> float:
        """Distance between the two optical centres."""
        return float(np.linalg.norm(self.T))

    def K(self, side: str) -> NDArray[np.float64]:
        """Camera matrix of 'left' or 'right'."""
        return {"left": self.K1, "right": self.K2}[side]

    def D(self, side: str) -> NDArray[np.float64]:
        """Distortion coefficients (k1 k2 p1 p2 k3) of 'left' or 'right'."""
        return {"left": self.D1, "right": self.D2}[side]

    def left_disparity(self, depth: NDArray[np.float64]) -> NDArray[np.float64]:
        """The left rectified image's disparity (px) from its depth map: z of the left optical frame at each rectified pixel."""
        h, w = depth.shape
        u, v = np.meshgrid(np.arange(w), np.arange(h))
        rays = np.stack([u, v, np.ones_like(u)], -1).reshape(-1, 3) @ np.linalg.inv(self.P1[:3, :3]).T @ self.R1  # optical frame
        points = rays / rays[:, 2:3] * np.asarray(depth, dtype=float).reshape(-1, 1)
        return (-self.P2[0, 3] / (points @ self.R1.T)[:, 2]).reshape(h, w)

    def rectification_maps(self, side: str, map_type: int = cv2.CV_32FC1) -> tuple[NDArray, NDArray]:
        """`cv2.remap` maps that undistort and rectify a raw image of 'left' or 'right'."""
        R, P = {"left": (self.R1, self.P1), "right": (self.R2, self.P2)}[side]
        return cv2.initUndistortRectifyMap(self.K(side), self.D(side), R, P[:3, :3], self.size, map_type)

    def save(self, path: str | Path) -> None:
        """Write the rig as an OpenCV FileStorage YAML file."""
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
        fs.write("image_width", self.image_width)
        fs.write("image_height", self.image_height)
        for key, shape in _MATRIX_SHAPES.items():
            value = getattr(self, key)
            fs.write(key, value.reshape(-1, 1) if len(shape) == 1 else value)
        fs.release()

    @classmethod
    def load(cls, path: str | Path) -> StereoRig:
        """Read a rig file, checking that every field is present, of the right shape and finite."""
        path = Path(path)
        if not path.is_file():
            raise MarisError("rig file not found", path)
        try:
            fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
        except (cv2.error, SystemError) as exc:  # cv2 wraps its parse error in a SystemError
            raise MarisError("not a readable OpenCV FileStorage YAML file (parse error)", path) from exc
        if not fs.isOpened():
            raise MarisError("not a readable OpenCV FileStorage file", path)
        fields: dict = {}
        for key in ("image_width", "image_height"):
            node = fs.getNode(key)
            if node.empty() or not node.isInt() or node.real() <= 0:
                raise MarisError(f"missing or invalid integer field {key!r}", path)
            fields[key] = int(node.real())
        for key, shape in _MATRIX_SHAPES.items():
            node = fs.getNode(key)
            try:
                mat = None if node.empty() else node.mat()
            except cv2.error as exc:
                raise MarisError(f"field {key!r} is not a valid matrix (rows x cols != data length)", path) from exc
            if mat is None:
                raise MarisError(f"missing matrix field {key!r}", path)
            if mat.size != int(np.prod(shape)):
                raise MarisError(f"field {key!r} has shape {mat.shape}, expected {shape}", path)
            if not np.all(np.isfinite(mat)):
                raise MarisError(f"field {key!r} has non-finite values", path)
            fields[key] = mat.astype(float).reshape(shape)
        fs.release()
        return cls(**fields)

    def camera_info(self, side: str) -> dict:
        """ROS sensor_msgs/CameraInfo fields (camera_calibration_parsers YAML layout) of one camera."""
        K, D, Rr, P = {
            "left": (self.K1, self.D1, self.R1, self.P1),
            "right": (self.K2, self.D2, self.R2, self.P2),
        }[side]

        def mat(m: NDArray) -> dict:
            m2 = np.atleast_2d(m)
            return {"rows": m2.shape[0], "cols": m2.shape[1], "data": [float(x) for x in m2.ravel()]}

        return {
            "image_width": self.image_width,
            "image_height": self.image_height,
            "camera_name": f"maris_{side}",
            "camera_matrix": mat(K),
            "distortion_model": "plumb_bob",
            "distortion_coefficients": mat(D.reshape(1, 5)),
            "rectification_matrix": mat(Rr),
            "projection_matrix": mat(P),
        }

    def write_camera_infos(self, directory: str | Path, stem: str = "maris") -> list[Path]:
        """Write `<stem>_left.yaml` and `<stem>_right.yaml` ROS camera_info files; returns their paths."""
        paths = []
        for side in SIDES:
            path = Path(directory) / f"{stem}_{side}.yaml"
            path.write_text(yaml.safe_dump(self.camera_info(side), sort_keys=False, default_flow_style=None))
            paths.append(path)
        return paths


def model_camera(model: mujoco.MjModel, name: str, xml_path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(K, T_body_optical) of a MuJoCo camera, in the frame of the body that carries it."""
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cam < 0:
        raise MarisError(f"robot model has no camera named {name!r}", xml_path)
    width, height = model.cam_resolution[cam]
    if width % 2 or height % 2:
        raise MarisError(f"camera {name!r} resolution {width}x{height} must be even (the water model works at half size)", xml_path)
    K = intrinsics_from_fovy(float(model.cam_fovy[cam]), int(width), int(height))
    T_body_mjcam = make_T(matrix_from_quat_wxyz(model.cam_quat[cam]), model.cam_pos[cam])
    return K, optical_from_mjcam(T_body_mjcam)


def rig_from_model(xml_path: str | Path = UVMS_XML) -> StereoRig:
    """The true rig of the simulated cameras: intrinsics and poses from the MJCF, distortion from its numerics."""
    xml_path = Path(xml_path)
    try:
        model = mujoco.MjModel.from_xml_path(str(xml_path))
    except ValueError as exc:
        raise MarisError(f"MJCF does not compile: {one_line(exc)}", xml_path) from exc
    numerics = read_custom_numerics(xml_path)
    for side in SIDES:
        if f"camera/cam_{side}/distortion" not in numerics or numerics[f"camera/cam_{side}/distortion"].size != 5:
            raise MarisError(f"missing custom numeric 'camera/cam_{side}/distortion' (5 plumb_bob coefficients)", xml_path)
    K1, T_vehicle_left = model_camera(model, "cam_left", xml_path)
    K2, T_vehicle_right = model_camera(model, "cam_right", xml_path)
    width, height = (int(v) for v in model.cam_resolution[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "cam_left")])
    T_right_left = invert_T(T_vehicle_right) @ T_vehicle_left
    return StereoRig.from_calibration(
        (width, height), K1, numerics["camera/cam_left/distortion"], K2, numerics["camera/cam_right/distortion"],
        T_right_left[:3, :3], T_right_left[:3, 3], T_vehicle_left,
    )  # fmt: skip
