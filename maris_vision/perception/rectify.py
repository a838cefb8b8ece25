"""Undistortion and rectification of the rig's raw images, whole or inside regions (one set of maps per camera)."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.roi import Roi
from maris_vision.rig import SIDES, StereoRig


class Rectifier:
    """Rectifies raw images (bilinear) and label masks (nearest) of either camera of a stereo rig."""

    def __init__(self, rig: StereoRig):
        self.size = rig.size
        self.maps = {side: rig.rectification_maps(side, cv2.CV_16SC2) for side in SIDES}

    def image(self, side: str, raw: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """One camera's raw image, undistorted and rectified."""
        return cv2.remap(np.ascontiguousarray(raw), *self.maps[side], cv2.INTER_LINEAR)

    def labels(self, side: str, raw: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """One camera's label image (integer values kept: nearest neighbour), rectified."""
        return cv2.remap(raw, *self.maps[side], cv2.INTER_NEAREST)

    def pair(self, raw: dict[str, NDArray[np.uint8]], regions: dict[str, Roi] | None = None) -> dict[str, NDArray[np.uint8]]:
        """Both raw images rectified, whole (`regions` None) or only inside each side's region (zeros elsewhere)."""
        if regions is None:
            return {side: self.image(side, raw[side]) for side in SIDES}
        w, h = self.size
        out = {}
        for side in SIDES:
            x0, y0, x1, y1 = regions[side]
            image = np.zeros((h, w, 3), np.uint8)
            map1, map2 = (np.ascontiguousarray(m[y0:y1, x0:x1]) for m in self.maps[side])
            image[y0:y1, x0:x1] = cv2.remap(np.ascontiguousarray(raw[side]), map1, map2, cv2.INTER_LINEAR)
            out[side] = image
        return out
