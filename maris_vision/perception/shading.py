"""How well a pose explains the object's shading: a cue that tells a body from its outline's twins.

A flipped or turned pose of a compact, irregular body (a rock end over end, a box on another face)
can fit both outlines and the stereo nearly as well as the true pose, but it puts the body's
surface normals in the wrong places. Under the vehicle's lamps a surface's brightness follows its
normal smoothly; over an object a few decimetres across, at a metre, that is close to a linear
function of the normal plus a constant (the first spherical harmonics; the constant also takes the
backscatter veil, and the fit's scale the water's attenuation). So the share of the visible
surface's brightness variance that the best such fit explains is high at the true pose and low at
a pose that lays the normals out wrongly (docs/decisions.md: "Shading tells twins apart").
A plain or evenly fouled surface explains nothing at any pose: the cue is then silent, not wrong.
Nor can it tell anything for a faceted body (a box, a beam): it shows a few flat faces, and a linear
function of a few normals plus a constant fits any few face brightnesses, at the true pose or a
wrong one; such a body's shading is not `informative`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import transform_points
from maris_vision.perception.body import Body, camera_centre, in_image, projection
from maris_vision.perception.view import FrameView

LUMA = np.array([0.299, 0.587, 0.114])  # brightness of an RGB pixel (ITU-R BT.601 weights)


class Shading:
    """The shading fit of a body's surface samples at a pose, in both rectified cameras."""

    def __init__(self, body: Body, projections: dict[str, NDArray[np.float64]], samples: int = 1500, seed: int = 0,
                 min_samples: int = 30, grazing_cos: float = 0.25, cell_px: float = 4.0):  # fmt: skip
        """`samples` on the surface (seeded); a camera with fewer than `min_samples` visible ones explains nothing.
        A sample counts as visible when it faces the camera more squarely than `grazing_cos` (near the outline a
        pixel mixes object and background) and is the nearest, within a fiftieth of the diameter, of the samples
        falling in its `cell_px` square (the body hides some of its own front faces)."""
        self._points, self._normals = body.sample_surface(samples, seed)  # denser than the depth modality's samples
        self.projections = projections
        self._centres = {side: camera_centre(P) for side, P in projections.items()}
        self._min_samples, self._grazing_cos, self._cell_px = min_samples, grazing_cos, cell_px
        self._depth_tolerance_m = 0.02 * body.diameter_m
        self.informative = not faceted(body.face_normals, body.face_areas)

    def explained(self, T_rect_obj: NDArray[np.float64], view: FrameView) -> float:
        """In [0, 1]: the mean over both cameras of the share of the visible samples' brightness variance that a
        linear function of their normals explains (0 for a camera that sees too few of them)."""
        return float(np.mean([self._explained(side, T_rect_obj, view) for side in self.projections]))

    def _explained(self, side: str, T_rect_obj: NDArray[np.float64], view: FrameView) -> float:
        X, n = transform_points(T_rect_obj, self._points), self._normals @ T_rect_obj[:3, :3].T
        to_camera = self._centres[side] - X
        cos = np.einsum("ij,ij->i", n, to_camera) / np.linalg.norm(to_camera, axis=1)
        front = (cos > self._grazing_cos) & (X[:, 2] > 0)
        X, n = X[front], n[front]
        image = view.rectified[side]
        h, w = image.shape[:2]
        uv = projection(self.projections[side], X) if len(X) else np.zeros((0, 2))
        inside = in_image(uv, (w, h))
        X, n, pixel = X[inside], n[inside], np.rint(uv[inside]).astype(np.int64)
        if view.masks is not None:
            seen = ~view.masks[side][pixel[:, 1], pixel[:, 0]]
            X, n, pixel = X[seen], n[seen], pixel[seen]
        if len(X) < self._min_samples:
            return 0.0
        cell = np.floor(pixel / self._cell_px).astype(np.int64)
        key = cell[:, 1] * (w // int(self._cell_px) + 2) + cell[:, 0]
        cells, slot = np.unique(key, return_inverse=True)
        nearest = np.full(len(cells), np.inf)
        np.minimum.at(nearest, slot, X[:, 2])
        visible = X[:, 2] <= nearest[slot] + self._depth_tolerance_m
        n, pixel = n[visible], pixel[visible]
        if len(n) < self._min_samples:
            return 0.0
        brightness = image[pixel[:, 1], pixel[:, 0]].astype(float) @ LUMA
        spread = brightness.var()
        if spread < 1.0:  # an evenly lit, even surface (or one the water has washed out) explains nothing
            return 0.0
        A = np.c_[np.ones(len(n)), n]
        coefficients, *_ = np.linalg.lstsq(A, brightness, rcond=None)
        return float(max(0.0, 1.0 - (brightness - A @ coefficients).var() / spread))


def faceted(normals: NDArray[np.float64], areas: NDArray[np.float64], planes: int = 8, share: float = 0.8) -> bool:
    """Whether at least `share` of a mesh's area faces along its `planes` most common directions (unit normals binned
    by their components to a tenth, about 6 deg)."""
    _, direction = np.unique(np.round(normals / 0.1).astype(np.int64), axis=0, return_inverse=True)
    area_per_direction = np.bincount(direction.ravel(), weights=areas)
    return float(np.sort(area_per_direction)[::-1][:planes].sum()) >= share * float(areas.sum())
