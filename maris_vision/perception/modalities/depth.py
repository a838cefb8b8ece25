"""Depth modality: point-to-plane alignment of the model's visible surface to the ROI's stereo depth.

As in ICG's depth modality, correspondences come from projection, not a nearest-neighbour search:
each model surface point facing the camera is projected into the left rectified image, and the
stereo point on the same ray, at the disparity found there, is its partner. The residual is the
partner's offset along the model normal, weighted by the stereo depth noise at that range
(sigma_z = z^2 / (f B) * sigma_disparity, sigma_disparity set per frame by the residuals' own
spread); partners farther than the gate are dropped, which keeps background and arm pixels out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.body import Body, projection
from maris_vision.perception.modalities.base import Iteration, Measurements, Modality, NormalEquations, twist_rows
from maris_vision.perception.roi_stereo import DisparityImage


@dataclass(frozen=True)
class DepthParams:
    """Noise model and outlier rejection."""

    # Sigma is set per frame by the stereo's own spread: at least `disparity_sigma_px`, and at least
    # `spread_factor` times the robust spread (1.4826 MAD) of the partners' residuals, along the
    # normals, in disparity units. On a textureless body in haze the matcher reads too far, more so the
    # murkier the water, and its residuals spread with that bias; in clear water they stay within a pixel
    # or so (docs/decisions.md: "Depth noise from the residuals' spread").
    disparity_sigma_px: float = 2.5
    spread_factor: float = 2.5
    weight: float = 1.0  # scales this modality's information against the region modality's
    max_points: int = 300
    # Partners farther than this from the model surface are dropped: gross outliers only (the seabed or
    # the arm behind the ROI; docs/decisions.md: "Depth gate").
    gate_m: float = 0.15


class DepthModality(Modality):
    """Normal equations from the left ROI's disparity for the body at a pose."""

    def __init__(self, body: Body, P_left: NDArray[np.float64], baseline_m: float, params: DepthParams = DepthParams()):
        self.body, self.P, self.params = body, P_left, params
        self.fB = float(P_left[0, 0]) * baseline_m
        outer = body.outer_surface()
        points, normals = body.surface_points[outer], body.surface_normals[outer]
        step = max(1, len(points) // params.max_points)
        self._points, self._normals = points[::step], normals[::step]

    def equations(self, T_rect_obj: NDArray[np.float64], measurements: Measurements, iteration: Iteration) -> NormalEquations:
        """Point-to-plane equations (residuals in metres, weighted by 1/sigma_z^2) for partners within the gate; none without stereo."""
        disparity = measurements.disparity
        if disparity is None:
            return NormalEquations.zero()
        X, n, facing = self._placed(T_rect_obj)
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
        near = np.abs(residual) <= self.params.gate_m
        if near.sum() < 6:
            return NormalEquations.zero()
        idx, residual, z = idx[near], residual[near], z[near]
        px_per_m = self.fB / z**2  # disparity change per metre of depth at each partner
        sigma_px = max(self.params.disparity_sigma_px, self.params.spread_factor * robust_spread(residual * px_per_m))
        sigma = sigma_px / px_per_m
        J = twist_rows(self._points[idx], self._normals[idx])
        return NormalEquations.from_rows(J, residual, self.params.weight / sigma**2)

    def agreement(self, T_rect_obj: NDArray[np.float64], disparity: DisparityImage, sigma_px: float) -> float:
        """In [0, 1], how well the stereo agrees with the body at a pose: the mean of exp(-r^2 / 2 sigma^2) over
        the visible samples' disparity residuals r (px), a sample without a disparity counting 0.

        Counting the unmatched ones keeps a pose that puts the body off the stereo's object pixels
        (where they are blank) from scoring on the few samples left on them."""
        X, _, facing = self._placed(T_rect_obj)
        X = X[facing & (X[:, 2] > 0)]
        if len(X) == 0:
            return 0.0
        d = disparity.at(projection(self.P, X))
        ok = np.isfinite(d) & (d > 0)
        residual = d[ok] - self.fB / X[ok, 2]
        return float(np.sum(np.exp(-0.5 * (residual / sigma_px) ** 2)) / len(X))

    def _placed(self, T_rect_obj: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """The samples and their normals at a pose (rectified left frame), and which face the camera."""
        R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
        X = self._points @ R.T + t
        n = self._normals @ R.T
        return X, n, np.einsum("ij,ij->i", n, X) < 0


def robust_spread(values: NDArray[np.float64]) -> float:
    """The standard deviation a normal distribution with these values' median absolute deviation would have."""
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))
