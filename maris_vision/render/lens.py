"""Lens distortion of rendered pinhole images with OpenCV's plumb_bob model (k1, k2, p1, p2, k3).

MuJoCo renders an ideal pinhole image; a real camera's raw image is distorted. For each pixel of
the distorted image, `DistortionMaps` holds where it looks in the pinhole image (same K), so
calibration and rectification downstream are real steps, exactly inverse to `cv2.projectPoints`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from maris_vision.geometry import project_points

log = logging.getLogger(__name__)

# Iterate the undistortion to convergence: the default 5 iterations leave visible errors in the
# corners under strong distortion. EPS is a reprojection error in pixels.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-10)
# A source coordinate whose redistortion misses its pixel by more than this did not converge
# (beyond the fold of a strongly distorting model); such pixels show the border value.
_MAX_REPROJECTION_PX = 1e-3
_INTERPOLATION = {"linear": cv2.INTER_LINEAR, "nearest": cv2.INTER_NEAREST}


@dataclass(frozen=True, eq=False)
class DistortionMaps:
    """Per pixel of the distorted image, its source coordinate (x, y) in the pinhole image."""

    map_x: NDArray[np.float32]
    map_y: NDArray[np.float32]

    @classmethod
    def from_camera(cls, K: ArrayLike, D: ArrayLike, width: int, height: int) -> DistortionMaps:
        """Maps for a camera with matrix K and distortion D (4, 5, 8, 12 or 14 OpenCV coefficients)."""
        K = np.asarray(K, dtype=float).reshape(3, 3)
        D = np.asarray(D, dtype=float).ravel()
        u, v = np.meshgrid(np.arange(width, dtype=float), np.arange(height, dtype=float))
        distorted = np.stack([u, v], axis=-1).reshape(-1, 1, 2)
        normalized = cv2.undistortPoints(distorted, K, D, criteria=_UNDISTORT_CRITERIA).reshape(-1, 2)
        rays = np.column_stack([normalized, np.ones(len(normalized))])
        pinhole = project_points(K, rays)
        redistorted, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), K, D)
        miss = np.linalg.norm(redistorted.reshape(-1, 2) - distorted.reshape(-1, 2), axis=1)
        failed = ~(miss <= _MAX_REPROJECTION_PX)  # NaN counts as failed
        if failed.any():
            log.warning("lens model does not invert at %d of %d pixels: they show the border", failed.sum(), miss.size)
            pinhole[failed] = -1e6
        maps = pinhole.reshape(height, width, 2).astype(np.float32)
        return cls(map_x=np.ascontiguousarray(maps[..., 0]), map_y=np.ascontiguousarray(maps[..., 1]))

    def apply(
        self, img: NDArray, interpolation: Literal["linear", "nearest"] = "linear", border_value: float | None = None
    ) -> NDArray:
        """The distorted image of a pinhole image: "linear" for colour, "nearest" for depth (the
        planar z of the seen point stays exact) and integer segmentation (labels are never mixed).

        Pixels that see beyond the pinhole image get `border_value`: by default inf for a float
        image under "nearest" (depth: no surface), else 0.
        """
        if interpolation not in _INTERPOLATION:
            raise ValueError(f"interpolation must be 'linear' or 'nearest', not {interpolation!r}")
        if border_value is None:
            border_value = np.inf if interpolation == "nearest" and np.issubdtype(img.dtype, np.floating) else 0.0
        return cv2.remap(
            img,
            self.map_x,
            self.map_y,
            _INTERPOLATION[interpolation],
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=border_value,
        )
