"""Regions of interest: where around a predicted pose the tracker looks, in each rectified camera.

A ROI is the projected box of the body's hull at the pose, grown by a share of its size and a few
pixels, clipped to the image. Tracking rectifies only the ROIs (plus the band the evidence learns
from), matches stereo only there, over the depths the body can have around the pose.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import transform_points
from maris_vision.perception.body import Body, projection

Roi = tuple[int, int, int, int]  # x0, y0, x1, y1 (exclusive)

NEAR_PLANE_M = 0.05  # vertices nearer the camera plane than this have no meaningful projection


def clip_roi(roi: Roi, width: int, height: int) -> Roi:
    """(x0, y0, x1, y1) clipped to a width x height image."""
    x0, y0, x1, y1 = (int(v) for v in roi)
    return max(0, x0), max(0, y0), min(width, x1), min(height, y1)


def covering(boxes: Iterable[Roi]) -> Roi:
    """The smallest rectangle covering every box."""
    boxes = list(boxes)
    return min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes)


class RoiGeometry:
    """The body's regions of interest and depth span around a pose, for cameras `projections` (side -> 3x4 P) of `size`."""

    def __init__(self, body: Body, projections: dict[str, NDArray[np.float64]], size: tuple[int, int], growth: float, pad_px: int):
        """ROI = projected hull box grown by `growth` of its size, plus `pad_px` pixels."""
        self.body, self.projections, self.size = body, projections, size
        self.growth, self.pad_px = growth, pad_px

    def rois(self, T_rect_obj: NDArray[np.float64]) -> dict[str, Roi]:
        """Each camera's ROI around the pose."""
        return {side: self.roi(T_rect_obj, P) for side, P in self.projections.items()}

    def covering(self, poses: list[NDArray[np.float64]]) -> dict[str, Roi]:
        """Each camera's rectangle covering every pose's ROI."""
        return {side: covering(self.roi(T, P) for T in poses) for side, P in self.projections.items()}

    def roi(self, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64]) -> Roi:
        """The projected bounding box of the model's vertices, grown, clipped to the image (the whole image if degenerate)."""
        X = transform_points(T_rect_obj, self.body.hull_vertices)
        if np.any(X[:, 2] <= NEAR_PLANE_M):  # the body reaches the camera plane: its box is that of the vertices in front
            X = transform_points(T_rect_obj, self.body.vertices)
            X = X[X[:, 2] > NEAR_PLANE_M]
        w, h = self.size
        if len(X) == 0:
            return 0, 0, w, h
        uv = projection(P, X)
        return self.around(uv.min(axis=0), uv.max(axis=0))

    def around(self, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> Roi:
        """The ROI of an image box from corner `lo` to `hi` (u, v): grown, clipped to the image (the whole image if degenerate)."""
        w, h = self.size
        grow = self.growth * (hi - lo) / 2 + self.pad_px
        x0, y0 = np.floor(np.maximum(lo - grow, 0)).astype(int)
        x1, y1 = np.ceil(np.minimum(hi + grow, [w, h])).astype(int)
        if x1 - x0 < 8 or y1 - y0 < 8:
            return 0, 0, w, h
        return int(x0), int(y0), int(x1), int(y1)

    def in_view(self, T_rect_obj: NDArray[np.float64]) -> float:
        """The share of the body's hull vertices (its extreme points: where its ends are) that project inside the
        image, in front of the camera, in the camera that sees fewer of them."""
        X = transform_points(T_rect_obj, self.body.hull_vertices)
        front = X[:, 2] > NEAR_PLANE_M
        w, h = self.size
        shares = []
        for P in self.projections.values():
            uv = projection(P, X[front])
            inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
            shares.append(np.count_nonzero(inside) / len(X))
        return float(min(shares))

    def depth_span(self, T_rect_obj: NDArray[np.float64]) -> tuple[float, float]:
        """The nearest and farthest depth the body can have around this pose (its own span plus a margin)."""
        z = transform_points(T_rect_obj, self.body.hull_vertices)[:, 2]
        margin = 0.1 + 0.05 * float(np.max(z))
        return max(float(np.min(z)) - margin, 0.1), float(np.max(z)) + margin

    def depth_span_of(self, poses: list[NDArray[np.float64]]) -> tuple[float, float]:
        """The depth span covering every pose's."""
        spans = [self.depth_span(T) for T in poses]
        return min(s[0] for s in spans), max(s[1] for s in spans)

    def regions(self, rois: dict[str, Roi], margin_px: int) -> dict[str, Roi]:
        """Each ROI grown by `margin_px` on every side (what the evidence's learning reads around it), clipped."""
        w, h = self.size
        return {side: clip_roi((x0 - margin_px, y0 - margin_px, x1 + margin_px, y1 + margin_px), w, h) for side, (x0, y0, x1, y1) in rois.items()}
