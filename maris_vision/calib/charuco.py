"""ChArUco board, corner detection and stereo calibration with OpenCV.

The board is a plain OpenCV ChArUco board; the calibration follows the usual recipe: intrinsics
and distortion of each camera from its own detections (`calibrateCamera`), then the extrinsics
from the views both cameras saw, intrinsics fixed (`stereoCalibrate`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.errors import MarisError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BoardSpec:
    """A ChArUco board: squares along x and y, square and marker side (m), ArUco dictionary."""

    squares_x: int = 9
    squares_y: int = 6
    square_m: float = 0.065
    marker_m: float = 0.048
    dictionary: int = cv2.aruco.DICT_5X5_100

    @property
    def size_m(self) -> tuple[float, float]:
        """Board width and height in metres."""
        return self.squares_x * self.square_m, self.squares_y * self.square_m

    def board(self) -> cv2.aruco.CharucoBoard:
        """The OpenCV board object."""
        aruco_dict = cv2.aruco.getPredefinedDictionary(self.dictionary)
        return cv2.aruco.CharucoBoard((self.squares_x, self.squares_y), self.square_m, self.marker_m, aruco_dict)

    def image(self, pixels_per_square: int = 120) -> NDArray[np.uint8]:
        """The printed board as a grayscale image with no margin (row 0 is the board's top edge)."""
        size = (self.squares_x * pixels_per_square, self.squares_y * pixels_per_square)
        return self.board().generateImage(size, marginSize=0, borderBits=1)


@dataclass
class CornerDetection:
    """ChArUco corners seen in one image: ids and sub-pixel image points."""

    ids: NDArray[np.int32]
    image_points: NDArray[np.float32]  # (N, 2)


def detect(board: BoardSpec, image_rgb: NDArray[np.uint8], min_corners: int = 8) -> CornerDetection | None:
    """Detect the board's inner corners; None where fewer than `min_corners` are found."""
    gray = cv2.cvtColor(image_rgb, cv2.COLOR_RGB2GRAY)
    # Water lowers contrast: equalise before the marker detector thresholds the image.
    gray = cv2.createCLAHE(clipLimit=2.0, tileGridSize=(8, 8)).apply(gray)
    detector = cv2.aruco.CharucoDetector(board.board())
    corners, ids, _, _ = detector.detectBoard(gray)
    if ids is None or len(ids) < min_corners:
        return None
    return CornerDetection(ids=ids.reshape(-1).astype(np.int32), image_points=corners.reshape(-1, 2).astype(np.float32))


def _object_points(board: BoardSpec, ids: NDArray[np.int32]) -> NDArray[np.float32]:
    return board.board().getChessboardCorners()[ids].astype(np.float32)


@dataclass
class CameraCalibration:
    """Intrinsics and distortion of one camera, with its reprojection RMS (px) over `n_views`."""

    K: NDArray[np.float64]
    D: NDArray[np.float64]
    rms_px: float
    n_views: int


@dataclass
class StereoCalibration:
    """Both cameras, the left-to-right extrinsics (R, T in metres) and the stereo reprojection RMS."""

    left: CameraCalibration
    right: CameraCalibration
    R: NDArray[np.float64]
    T: NDArray[np.float64]
    rms_px: float
    n_pairs: int
    per_view_rms_px: list[tuple[float, float]] = field(default_factory=list)  # (left, right) per pair


def calibrate_camera(
    board: BoardSpec, detections: list[CornerDetection], size: tuple[int, int]
) -> CameraCalibration:
    """Intrinsics and 5-coefficient distortion from the views of one camera."""
    if len(detections) < 4:
        raise MarisError(f"only {len(detections)} usable board views; calibration needs at least 4")
    obj = [_object_points(board, d.ids) for d in detections]
    img = [d.image_points for d in detections]
    rms, K, D, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    return CameraCalibration(K=K, D=D.reshape(-1)[:5], rms_px=float(rms), n_views=len(detections))


def calibrate_stereo(
    board: BoardSpec,
    pairs: list[tuple[CornerDetection, CornerDetection]],
    left_only: list[CornerDetection],
    right_only: list[CornerDetection],
    size: tuple[int, int],
) -> StereoCalibration:
    """Calibrate both cameras (all their views) and the extrinsics (views both cameras saw)."""
    left = calibrate_camera(board, [p[0] for p in pairs] + left_only, size)
    right = calibrate_camera(board, [p[1] for p in pairs] + right_only, size)
    obj, img_l, img_r = [], [], []
    for det_l, det_r in pairs:
        common, i_l, i_r = np.intersect1d(det_l.ids, det_r.ids, return_indices=True)
        if len(common) < 6:
            continue
        obj.append(_object_points(board, common))
        img_l.append(det_l.image_points[i_l])
        img_r.append(det_r.image_points[i_r])
    if len(obj) < 3:
        raise MarisError(f"only {len(obj)} board views seen by both cameras; stereo calibration needs 3")
    rms, _, _, _, _, R, T, _, _, _, _, per_view = cv2.stereoCalibrateExtended(
        obj, img_l, img_r, left.K, left.D, right.K, right.D, size, None, None,
        flags=cv2.CALIB_FIX_INTRINSIC,
    )  # fmt: skip
    return StereoCalibration(
        left=left, right=right, R=R, T=T.reshape(3), rms_px=float(rms), n_pairs=len(obj),
        per_view_rms_px=[(float(l), float(r)) for l, r in np.asarray(per_view).reshape(-1, 2)],
    )  # fmt: skip
