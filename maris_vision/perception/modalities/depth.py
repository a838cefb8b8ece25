"""Depth modality: point-to-plane alignment of the model's visible surface to the ROI's stereo depth.

As in ICG's depth modality, correspondences come from projection, not a nearest-neighbour search:
each model surface point facing the camera is projected into the left rectified image, and the
stereo point on the same ray, at the disparity found there, is its partner. The residual is the
partner's offset along the model normal, weighted by the stereo depth noise at that range
(sigma_z = z^2 / (f B) * sigma_disparity); partners farther than the iteration's threshold are
dropped, which keeps background and arm pixels out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.body import Body, projection
from maris_vision.perception.modalities.base import NormalEquations, twist_rows
from maris_vision.perception.roi_stereo import DisparityImage


@dataclass(frozen=True)
class DepthParams:
    """Noise model and outlier rejection."""

    # Textureless, turbid surfaces: SGBM's spread is wide. At the true poses of 15 train scenes the
    # partners' depth is off by a median absolute deviation of 10-35 mm at 1-1.5 m (1-1.5 px of
    # disparity) and biased far by 10-20 mm (about 0.5 px); 2.5 px counts both as noise, so that the
    # modality no longer overrules the outline's size (at 1 px the amphora came out 4 mm further off).
    disparity_sigma_px: float = 2.5
    weight: float = 1.0  # scales this modality's information against the region modality's
    max_points: int = 300


class DepthModality:
    """Normal equations from the left ROI's disparity for the body at a pose."""

    def __init__(self, body: Body, P_left: NDArray[np.float64], baseline_m: float, params: DepthParams = DepthParams()):
        self.body, self.P, self.params = body, P_left, params
        self.fB = float(P_left[0, 0]) * baseline_m
        step = max(1, len(body.surface_points) // params.max_points)
        self._points, self._normals = body.surface_points[::step], body.surface_normals[::step]

    def equations(self, T_rect_obj: NDArray[np.float64], disparity: DisparityImage, max_distance_m: float) -> NormalEquations:
        """Point-to-plane equations (residuals in metres, weighted by 1/sigma_z^2) for partners within `max_distance_m`."""
        R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
        X = self._points @ R.T + t
        n = self._normals @ R.T
        facing = np.einsum("ij,ij->i", n, X) < 0
        uv = projection(self.P, X[facing])
        d = disparity.at(uv)
        ok = np.isfinite(d) & (d > 0)
        if ok.sum() < 6:
            return NormalEquations.zero()
        idx = np.flatnonzero(facing)[ok]
        z = self.fB / d[ok]
        ray = X[idx] / X[idx, 2:3]  # the model point's own ray, so the partner lies on it
        partner = ray * z[:, None]
        residual = np.einsum("ij,ij->i", n[idx], partner - X[idx])
        near = np.abs(residual) <= max_distance_m
        if near.sum() < 6:
            return NormalEquations.zero()
        idx, residual, z = idx[near], residual[near], z[near]
        sigma = z**2 / self.fB * self.params.disparity_sigma_px
        J = twist_rows(self._points[idx], self._normals[idx])
        return NormalEquations.from_rows(J, residual, self.params.weight / sigma**2)
