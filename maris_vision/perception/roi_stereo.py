"""Stereo depth on the object's region of interest only, with the disparity range the prediction allows.

Semi-global matching (OpenCV SGBM) runs on the left ROI against the right image strip that can
hold its matches: the predicted depth range [z_near, z_far] bounds the disparity to
[f B / z_far, f B / z_near], so the search is a few dozen pixels wide instead of the full range and
the crop is a fraction of the frame. The result is a disparity map of the left ROI (px, NaN where
invalid) in rectified coordinates. `ObjectStereo` matches only the pixels the evidence calls object
(a textureless body has little of its own to match; the background would lend it its disparity).

Semi-global matching fills a textureless patch with what its smoothness term carries in from the
patch's edges. On a convex body those edges are its limbs, farther from the camera than the surface
facing it, so the filled disparities read too far (1-1.4 px on the renders, docs/decisions.md:
"Stereo without its bias"). Every disparity is refined to sub-pixel precision by Lucas-Kanade steps
on the full-resolution pair, which removes the part of the bias the body's own texture can correct.
The tracker keeps the fill: with only the textured pixels (`texture`) its depth was unbiased but
too sparse to tell a lock end over end from the right one; icp-baseline, which registers the
points themselves, keeps only textured pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.evidence import UNINFORMATIVE, EvidenceImage
from maris_vision.perception.roi import Roi
from maris_vision.rig import SIDES


@dataclass(frozen=True)
class StereoParams:
    """Matcher settings; disparity ranges are rounded up to multiples of 16 as SGBM requires."""

    block_size: int = 5
    uniqueness_ratio: int = 5
    speckle_window: int = 50
    speckle_range: int = 2
    min_range_px: int = 16
    scale: float = 0.5  # matching runs on images resized by this (4x fewer pixels, half the disparities)
    # A disparity is measured, not filled in, where the left image's mean |d/dx| (3x3 Sobel, grey
    # levels) over the block reaches this (`texture`; used by icp-baseline).
    texture_min: float = 12.0
    refine_iterations: int = 2  # Lucas-Kanade steps on each disparity, at full resolution
    refine_window: int = 7  # px side of the window each step fits one disparity offset over


@dataclass(frozen=True)
class DisparityImage:
    """Disparities (px) of a left ROI; NaN where the matcher found none."""

    disparity: NDArray[np.float32]
    x0: int
    y0: int

    def at(self, uv: NDArray[np.float64]) -> NDArray[np.float64]:
        """Disparity at the nearest pixel of each (u, v), NaN outside the ROI or where invalid."""
        h, w = self.disparity.shape
        x = np.round(uv[:, 0]).astype(int) - self.x0
        y = np.round(uv[:, 1]).astype(int) - self.y0
        inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
        out = np.full(len(uv), np.nan)
        out[inside] = self.disparity[y[inside], x[inside]]
        return out


class RoiStereo:
    """Disparity of a rectified pair's left ROI for a bounded disparity interval."""

    def __init__(self, params: StereoParams = StereoParams()):
        self.params = params

    def compute(
        self, left: NDArray[np.uint8], right: NDArray[np.uint8], roi: tuple[int, int, int, int], disparity_range: tuple[float, float]
    ) -> DisparityImage:
        """Match the left ROI (grey rectified images) for disparities in `disparity_range` (px, full resolution)."""
        matched = self._match(left, right, roi, disparity_range)
        p = self.params
        return DisparityImage(refine(left, right, roi, matched.disparity, p.refine_window, p.refine_iterations), roi[0], roi[1])

    def _match(self, left, right, roi, disparity_range) -> DisparityImage:
        """SGBM's disparity of the left ROI at full resolution, matched at `scale`."""
        s = self.params.scale
        if s == 1.0:
            return self._compute(left, right, roi, disparity_range)
        x0, y0, x1, y1 = roi
        small = [cv2.resize(image, None, fx=s, fy=s, interpolation=cv2.INTER_AREA) for image in (left, right)]
        h, w = small[0].shape
        small_roi = (int(x0 * s), int(y0 * s), max(int(x0 * s) + 1, min(w, int(np.ceil(x1 * s)))), max(int(y0 * s) + 1, min(h, int(np.ceil(y1 * s)))))
        coarse = self._compute(small[0], small[1], small_roi, (disparity_range[0] * s, disparity_range[1] * s))
        # Back to full resolution: each coarse pixel covers 1/s x 1/s pixels, disparities scale by 1/s.
        ys = np.clip(((np.arange(y0, y1) + 0.5) * s).astype(int) - small_roi[1], 0, coarse.disparity.shape[0] - 1)
        xs = np.clip(((np.arange(x0, x1) + 0.5) * s).astype(int) - small_roi[0], 0, coarse.disparity.shape[1] - 1)
        return DisparityImage(coarse.disparity[np.ix_(ys, xs)] / s, x0, y0)

    def _compute(self, left, right, roi, disparity_range) -> DisparityImage:
        """SGBM on the ROI at the images' own resolution."""
        p = self.params
        x0, y0, x1, y1 = roi
        d_min = max(0, int(np.floor(disparity_range[0])) - 2)
        span = max(p.min_range_px, int(np.ceil(disparity_range[1])) + 2 - d_min)
        span = 16 * int(np.ceil(span / 16))
        # The right strip starts d_min + span left of the ROI so every match is inside it; the left
        # crop is padded the same way, since SGBM leaves the first numDisparities columns empty.
        pad = d_min + span + p.block_size
        xs = max(0, x0 - pad)
        sgbm = semi_global_matcher(d_min, span, p.block_size, p.uniqueness_ratio, p.speckle_window, p.speckle_range)
        # Zero columns make up what the image border cuts off of the strip, so SGBM always has its range.
        fill = ((0, 0), (pad - (x0 - xs), 0))
        disp16 = sgbm.compute(np.pad(left[y0:y1, xs:x1], fill), np.pad(right[y0:y1, xs:x1], fill))[:, pad:]
        disparity = disp16.astype(np.float32) / 16.0
        disparity[disp16 < 16 * d_min] = np.nan  # SGBM marks invalid pixels with minDisparity - 1
        return DisparityImage(disparity, x0, y0)


def texture(grey: NDArray[np.uint8], roi: Roi, block: int) -> NDArray[np.float32]:
    """Mean |d/dx| (3x3 Sobel) over a block x block window at each pixel of the ROI of a grey image."""
    x0, y0, x1, y1 = roi
    gradient = np.abs(cv2.Sobel(grey[y0:y1, x0:x1], cv2.CV_32F, 1, 0, ksize=3))
    return cv2.blur(gradient, (block, block))


def refine(left: NDArray[np.uint8], right: NDArray[np.uint8], roi: Roi, disparity: NDArray[np.float32],
           window: int, iterations: int) -> NDArray[np.float32]:  # fmt: skip
    """The ROI's disparities after Lucas-Kanade steps along the epipolar line (NaN stays NaN).

    Each step warps the right image by the current disparity and solves, over a window, for the one
    offset that best aligns it with the left (Gauss-Newton on the brightness difference), limited to
    a pixel a step: a matcher's sub-pixel fit is biased towards whole pixels, this one is not.
    """
    x0, y0, x1, y1 = roi
    h, w = disparity.shape
    if iterations == 0 or h == 0 or w == 0:
        return disparity
    L = left[y0:y1, x0:x1].astype(np.float32)
    R = np.ascontiguousarray(right[y0:y1]).astype(np.float32)
    gradient = cv2.Sobel(R, cv2.CV_32F, 1, 0, ksize=3) / 8.0  # the 3x3 Sobel is 8 times the slope
    columns = np.broadcast_to(np.arange(x0, x1, dtype=np.float32), (h, w))
    rows = np.ascontiguousarray(np.broadcast_to(np.arange(h, dtype=np.float32)[:, None], (h, w)))
    valid = np.isfinite(disparity)
    d = np.where(valid, disparity, 0).astype(np.float32)
    for _ in range(iterations):
        at = np.ascontiguousarray(columns - d)
        g = np.where(valid, cv2.remap(gradient, at, rows, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE), 0)
        residual = np.where(valid, cv2.remap(R, at, rows, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE) - L, 0)
        num = cv2.boxFilter(g * residual, -1, (window, window), normalize=False)
        den = cv2.boxFilter(g * g, -1, (window, window), normalize=False)
        d += np.clip(num / np.maximum(den, 1e-3), -1.0, 1.0) * (den > 1e-3)
    return np.where(valid, d, np.nan).astype(np.float32)


def semi_global_matcher(
    min_disparity: int, num_disparities: int, block_size: int, uniqueness_ratio: int, speckle_window: int, speckle_range: int
) -> cv2.StereoSGBM:  # fmt: skip
    """OpenCV's semi-global matcher for single-channel images, smoothness P1/P2 = 8/32 * block^2."""
    return cv2.StereoSGBM.create(
        minDisparity=min_disparity, numDisparities=num_disparities, blockSize=block_size,
        P1=8 * block_size**2, P2=32 * block_size**2, disp12MaxDiff=1,
        uniquenessRatio=uniqueness_ratio, speckleWindowSize=speckle_window, speckleRange=speckle_range,
        mode=cv2.STEREO_SGBM_MODE_SGBM,
    )  # fmt: skip


class ObjectStereo:
    """Disparity of a left ROI's object pixels in a rectified pair, searched over a depth span's disparities."""

    def __init__(self, focal_baseline: float, stereo: RoiStereo | None = None):
        """`focal_baseline`: f B of the rectified pair (disparity = f B / depth)."""
        self.fB, self.stereo = focal_baseline, stereo or RoiStereo()

    def disparity(self, rectified: dict[str, NDArray[np.uint8]], masks: dict[str, NDArray[np.bool_]] | None,
                  evidence: dict[str, EvidenceImage], roi: Roi, span: tuple[float, float]) -> DisparityImage:  # fmt: skip
        """The left ROI's disparity (arm pixels NaN), its object pixels matched against the right strip the span allows."""
        near, far = span
        x_lo = self._strip_start(roi[0], near)
        box = (x_lo, roi[1], roi[2], roi[3])
        grey = {side: object_only(cv2.cvtColor(rectified[side][roi[1] : roi[3], x_lo : roi[2]], cv2.COLOR_RGB2GRAY), evidence[side], box)
                for side in SIDES}  # fmt: skip
        local = self.stereo.compute(grey["left"], grey["right"], (roi[0] - x_lo, 0, roi[2] - x_lo, roi[3] - roi[1]), (self.fB / far, self.fB / near))
        disparity = local.disparity
        if masks is not None:
            disparity = np.where(masks["left"][roi[1] : roi[3], roi[0] : roi[2]], np.nan, disparity)
        return DisparityImage(disparity, roi[0], roi[1])

    def _strip_start(self, x0: int, near: float) -> int:
        """The first column the stereo strip of a ROI starting at x0 needs: the largest disparity (depth `near`) further left."""
        return max(0, x0 - int(self.fB / near) - 16)


def object_only(grey: NDArray[np.uint8], evidence: EvidenceImage, box: Roi) -> NDArray[np.uint8]:
    """The grey crop `box` (full-image coordinates) with every pixel the evidence does not call object set to black.

    A textureless body has little of its own to match: semi-global matching gives its pixels the
    disparity of the seabed's texture that shares their blocks. Black around the object leaves its
    outline as the texture to match (docs/decisions.md: "Object-only stereo").
    """
    x0, y0, x1, y1 = box
    keep = np.zeros(grey.shape, bool)
    h, w = evidence.probability.shape
    ex0, ey0 = max(x0, evidence.x0), max(y0, evidence.y0)
    ex1, ey1 = min(x1, evidence.x0 + w), min(y1, evidence.y0 + h)
    if ex1 > ex0 and ey1 > ey0:
        object_pixels = evidence.probability[ey0 - evidence.y0 : ey1 - evidence.y0, ex0 - evidence.x0 : ex1 - evidence.x0] > UNINFORMATIVE
        keep[ey0 - y0 : ey1 - y0, ex0 - x0 : ex1 - x0] = object_pixels
    return np.where(keep, grey, 0).astype(np.uint8)
